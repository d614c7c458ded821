// CityJSON city models (versions 0.8 to 2.0) read directly: vertices with the file's
// transform in double, its reference system, its CityObjects as the mesh's objects, semantic
// surfaces as labels, one LoD per object. See docs/scenes.md ("CityJSON").
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "scenes/mesh_file_io.h"

namespace offsite {

// True when `path` ends in .json and its top level reads "type": "CityJSON".
bool IsCityJsonFile(const std::string& path);

struct CityJsonMesh {
  TriangleMesh mesh;                       // vertices: `positions` as float
  std::vector<Eigen::Vector3d> positions;  // file CRS, metres (transform applied, double)
  // One object per top-level CityObject of a Building type (Building, BuildingPart, ...),
  // its children folded in; triangles of other objects are -1. Empty below two objects.
  MeshObjects objects;
  std::string version;           // the file's "version"
  std::string reference_system;  // metadata.referenceSystem as written ("" if none)
  std::string crs;               // "EPSG:<code>": the horizontal CRS of a compound one
  int num_city_objects = 0;      // all CityObjects
  int num_top_level = 0;         // without parents
  int num_buildings = 0;         // top-level CityObjects of type "Building"
  size_t num_geometries_used = 0;
  size_t num_surfaces = 0;         // surfaces triangulated
  size_t skipped_other_lod = 0;    // geometries of an LoD not chosen
  size_t skipped_instances = 0;    // GeometryInstance (templates are not read)
  size_t skipped_non_surface = 0;  // MultiPoint, MultiLineString
  size_t skipped_degenerate = 0;   // surfaces with no area or that do not triangulate
  int objects_without_lod = 0;     // objects with geometry, none at the requested LoD
  size_t semantic_triangles = 0;   // triangles labelled from semantic surfaces
};

// Reads a CityJSON file. lod: "" takes the highest LoD of each CityObject; else the LoD to
// keep ("2", "2.2", ...; compared as numbers). Throws offsite::Error naming the file on
// malformed files: not CityJSON, no vertices, a bad vertex index, an unknown geometry type.
CityJsonMesh ReadCityJson(const std::string& path, const std::string& lod = "");

}  // namespace offsite
