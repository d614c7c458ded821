#include "core/scene_config.h"

#include <filesystem>

#include "core/error.h"

namespace offsite {
namespace fs = std::filesystem;

SceneConfig ReadSceneConfig(const std::string& path) {
  return SceneConfigFromJson(ReadJsonFile(path), path);
}

SceneConfig SceneConfigFromJson(const Json& j, const std::string& path) {
  SceneConfig c;
  c.path = path;
  c.dir = path.empty() ? fs::current_path().string()
                       : fs::absolute(fs::path(path)).parent_path().string();
  StrictJson r(j, path);
  r.Require("name", &c.name);
  const bool has_mesh = r.Has("mesh"), has_gen = r.Has("generator");
  OFFSITE_REQUIRE(has_mesh != has_gen, "{}: give exactly one of \"mesh\" or \"generator\"", path);
  if (has_mesh) {
    StrictJson m = r.Child("mesh");
    std::string file;
    m.Require("path", &file);
    c.mesh_path = fs::path(file).is_absolute() ? file : (fs::path(c.dir) / file).lexically_normal().string();
    m.Get("unit_scale", &c.unit_scale);
    m.Get("up_axis", &c.up_axis);
    std::vector<double> off;
    if (m.Get("offset", &off)) {
      OFFSITE_REQUIRE(off.size() == 3, "{}: mesh.offset must be [x, y, z]", path);
      c.offset = Eigen::Vector3d(off[0], off[1], off[2]);
    }
    m.Get("crs", &c.crs);
    if (m.Has("lod")) {
      const Json lod = m.Raw("lod");
      OFFSITE_REQUIRE(lod.is_string() || lod.is_number(),
                      "{}: mesh.lod must be an LoD such as 2 or \"2.2\"", path);
      c.lod = lod.is_string() ? lod.get<std::string>() : lod.dump();
    }
    m.Finish();
  } else {
    StrictJson g = r.Child("generator");
    g.Require("name", &c.generator);
    g.Get("seed", &c.seed);
    if (g.Has("params")) c.generator_params = g.Raw("params");
    g.Finish();
  }
  OFFSITE_REQUIRE(c.unit_scale > 0 && std::isfinite(c.unit_scale), "{}: unit_scale must be > 0", path);
  OFFSITE_REQUIRE(c.up_axis == "z" || c.up_axis == "y", "{}: up_axis must be \"z\" or \"y\", got \"{}\"",
                  path, c.up_axis);
  OFFSITE_REQUIRE(c.offset.allFinite(), "{}: offset must be finite", path);
  if (r.Has("origin")) {
    StrictJson o = r.Child("origin");
    double lat = 0, lon = 0, alt = 0;
    o.Require("lat_deg", &lat);
    o.Require("lon_deg", &lon);
    o.Get("alt_m", &alt);
    o.Finish();
    OFFSITE_REQUIRE(std::abs(lat) <= 90 && std::abs(lon) <= 180, "{}: origin lat/lon out of range", path);
    c.origin_lat_lon_alt = Eigen::Vector3d(lat, lon, alt);
  }
  if (r.Has("roi")) {
    StrictJson roi = r.Child("roi");
    std::vector<double> mn, mx;
    roi.Require("min", &mn);
    roi.Require("max", &mx);
    roi.Finish();
    OFFSITE_REQUIRE(mn.size() == 2 && mx.size() == 2, "{}: roi.min/max must be [x, y]", path);
    Roi box;
    box.min = Vec2(mn[0], mn[1]);
    box.max = Vec2(mx[0], mx[1]);
    OFFSITE_REQUIRE(box.valid(), "{}: roi needs min < max", path);
    c.roi = box;
  }
  r.Get("roi_margin_m", &c.roi_margin_m);
  r.Get("ground_z_m", &c.ground_z_m);
  if (r.Has("camera")) c.camera = CameraOptions::FromJson(r.Raw("camera"), path + ": camera");
  if (r.Has("nofly")) c.nofly = NoFlyOptions::FromJson(r.Raw("nofly"), path + ": nofly", c.nofly);
  if (r.Has("planner")) c.planner = r.Raw("planner");
  if (r.Has("proxy")) c.proxy = r.Raw("proxy");
  if (r.Has("evaluate")) c.evaluate = r.Raw("evaluate");
  if (r.Has("render")) c.render = r.Raw("render");
  r.Finish();
  return c;
}

Json SceneConfigToJson(const SceneConfig& c) {
  Json j = Provenance(1);
  j["name"] = c.name;
  if (!c.mesh_path.empty()) {
    j["mesh"] = {{"path", c.mesh_path},
                 {"unit_scale", c.unit_scale},
                 {"up_axis", c.up_axis},
                 {"offset", {c.offset.x(), c.offset.y(), c.offset.z()}},
                 {"crs", c.crs},
                 {"lod", c.lod}};
  } else {
    j["generator"] = {{"name", c.generator}, {"seed", c.seed}, {"params", c.generator_params}};
  }
  if (c.origin_lat_lon_alt)
    j["origin"] = {{"lat_deg", c.origin_lat_lon_alt->x()},
                   {"lon_deg", c.origin_lat_lon_alt->y()},
                   {"alt_m", c.origin_lat_lon_alt->z()}};
  if (c.roi) j["roi"] = {{"min", {c.roi->min.x(), c.roi->min.y()}}, {"max", {c.roi->max.x(), c.roi->max.y()}}};
  j["roi_margin_m"] = c.roi_margin_m;
  j["ground_z_m"] = c.ground_z_m;
  j["camera"] = c.camera.ToJson();
  // min_altitude_m as written (null: follows the radius), unlike NoFlyOptions::ToJson.
  j["nofly"] = WriteFields(c.nofly);
  j["planner"] = c.planner;
  j["proxy"] = c.proxy;
  j["evaluate"] = c.evaluate;
  j["render"] = c.render;
  return j;
}

}  // namespace offsite
