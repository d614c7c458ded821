// scene.json: what a scene is made of, how its coordinates map to the local frame, and its
// defaults. Loading the geometry itself lives in scenes/.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>

#include "core/camera.h"
#include "core/json_io.h"
#include "core/proxy.h"

namespace offsite {

struct SceneConfig {
  std::string name;
  std::string path;  // the scene.json file ("" for a bare mesh path)
  std::string dir;   // its folder; relative paths resolve from here

  // Geometry: exactly one of a mesh file or a generator.
  std::string mesh_path;       // absolute after parsing
  std::string generator;       // procedural generator name, e.g. "ny1"
  uint64_t seed = 1;           // generator seed
  Json generator_params = Json::object();  // parsed strictly by the generator

  // File coordinates to the scene's CRS: p_crs = unit_scale * Up(p_file) + offset.
  double unit_scale = 1.0;                         // e.g. 0.001 for millimetres
  std::string up_axis = "z";                       // "z" or "y" (y-up files are rotated)
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // metres, added after scaling
  std::string crs;                                 // e.g. "EPSG:28992"; "" = local only
  // CityJSON meshes: the LoD to read ("2", "2.2"); "" = the highest LoD of each object.
  std::string lod;
  // Geodetic origin of the local frame, for exports (optional).
  std::optional<Eigen::Vector3d> origin_lat_lon_alt;

  // Region of interest in the local frame; unset = mesh bounds grown by roi_margin_m.
  std::optional<Roi> roi;
  double roi_margin_m = 0.0;  // metres
  double ground_z_m = 0.0;    // metres, local frame

  CameraOptions camera;        // default camera
  NoFlyOptions nofly;          // default no-fly zone
  Json planner = Json::object();   // planner defaults (parsed by the planner)
  Json proxy = Json::object();     // proxy-extraction defaults (parsed by scenes/)
  Json evaluate = Json::object();  // evaluation defaults (parsed by evaluate/)
  Json render = Json::object();    // render defaults (parsed by render/)
};

// Parses and checks a scene.json (unknown keys are errors, naming the file).
SceneConfig ReadSceneConfig(const std::string& path);
SceneConfig SceneConfigFromJson(const Json& j, const std::string& path);
Json SceneConfigToJson(const SceneConfig& c);

}  // namespace offsite
