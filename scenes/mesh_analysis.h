// Cheap analyses of ground-truth meshes: labels from normals and heights when a file has
// none, buildings as connected components, and the figures `offsite scene info` prints.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace offsite {

// Labels triangles from geometry: up-facing triangles within ground_tol_m of ground_z_m are
// ground; near-vertical ones (|n_z| < 0.2) walls; other up-facing ones roofs; down-facing
// ones (building floors, e.g. CityGML GroundSurfaces, and undersides) stay kUnknown: they
// are not seen from the air. Overwrites the labels.
void InferSurfaceLabels(TriangleMesh* mesh, double ground_z_m, double ground_tol_m = 0.3);

// Terrain: connected components with (almost) no walls (< 2% of their area near-vertical),
// facing up, and spanning at least min_extent_m in x or y, are relabelled ground (a TIN
// terrain in a city model is one such sheet; a building always has walls). Returns the
// number of triangles relabelled.
size_t LabelTerrainComponents(TriangleMesh* mesh, double min_extent_m);

// Connected components over triangles with include[t] (vertices welded at weld_m, so
// unshared duplicates from file formats still connect). Returns one id per triangle
// (-1 where excluded), components numbered in order of their first triangle.
std::vector<int32_t> ConnectedComponents(const TriangleMesh& mesh, const std::vector<bool>& include,
                                         int* num_components, double weld_m = 1e-3);

// Buildings from a mesh: connected components of the non-ground triangles; writes them to
// triangle_building_ids (ground -1) and returns their number.
int AssignBuildingsByComponents(TriangleMesh* mesh);

// Buildings from a file's own objects (scenes/mesh_file_io.h MeshObjects): each object's
// non-ground triangles (not ground, bridge or vegetation) are one building, numbered in
// order of their first triangle. Objects are buildings only where they are compact: when
// more than 5% of the building triangles lie in objects wider (x/y bounds' diagonal) than
// max(150 m, 30% of the scene's diagonal), the objects are not buildings (a file with a
// node per material, say) and nothing is written: returns -1, with the widest object's
// diagonal in *widest_m. Else writes triangle_building_ids (ground -1) and returns the
// number of buildings.
int AssignBuildingsByObjects(TriangleMesh* mesh, const std::vector<int32_t>& triangle_object,
                             double* widest_m = nullptr);

struct BuildingStats {
  int id = -1;
  double top_z_m = 0;     // highest vertex of the building
  double base_z_m = 0;    // lowest vertex
  double area_m2 = 0;     // surface area of its triangles
  size_t triangles = 0;
};
struct MeshStats {
  std::map<std::string, double> area_by_label_m2;  // label name -> m^2
  std::map<std::string, size_t> triangles_by_label;
  std::vector<BuildingStats> buildings;  // by building id (ids with triangles only)
  double total_area_m2 = 0;
};
MeshStats ComputeMeshStats(const TriangleMesh& mesh);

// A 64-bit FNV-1a hash of the vertex, triangle, label, building id and colour arrays:
// two meshes with the same hash are (for all practical purposes) byte-identical.
uint64_t MeshHash(const TriangleMesh& mesh);

}  // namespace offsite
