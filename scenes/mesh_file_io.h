// Mesh file reading with full-precision positions, for the scene loader (ReadMeshFile and
// WriteMeshFile themselves are declared in scenes/scene_loader.h).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/mesh.h"

namespace offsite {

// As ReadMeshFile, and also the positions as stored in the file in double precision
// (PLY files with double coordinates keep them; other formats are float already).
TriangleMesh ReadMeshFileWithPositions(const std::string& path,
                                       std::vector<Eigen::Vector3d>* positions);

}  // namespace offsite
