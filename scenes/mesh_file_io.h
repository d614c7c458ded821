// Mesh file reading with full-precision positions, for the scene loader (ReadMeshFile and
// WriteMeshFile themselves are declared in scenes/scene_loader.h).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/mesh.h"

namespace offsite {

// A file's own objects: glTF nodes, OBJ groups and objects, the nodes of any format assimp
// reads. A node's object is its name less a trailing "_<number>" (CityJSON2glTF writes a
// city object's geometries as nodes "<id>_1", "<id>_2", ...); an unnamed node is an object
// of its own. Empty for PLY files, for offsite's own group names (they carry building ids)
// and for files with fewer than two objects.
struct MeshObjects {
  std::vector<int32_t> triangle_object;  // per triangle, an index into names
  std::vector<std::string> names;
};

// As ReadMeshFile, and also the positions as stored in the file in double precision
// (PLY files with double coordinates keep them; other formats are float already) and, when
// `objects` is given, the file's objects.
TriangleMesh ReadMeshFileWithPositions(const std::string& path,
                                       std::vector<Eigen::Vector3d>* positions,
                                       MeshObjects* objects = nullptr);

}  // namespace offsite
