// PLY files: binary little-endian writing (points or meshes, with normals, colours and
// scalar fields), and reading of ascii / binary little- and big-endian files.
#pragma once

#include <Eigen/Core>

#include <map>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace offsite {

struct PointCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3f> normals;          // empty or one per point
  std::vector<Eigen::Matrix<uint8_t, 3, 1>> colors;  // empty or one per point, 0..255
  std::map<std::string, std::vector<float>> scalars;  // extra per-point fields
  size_t size() const { return points.size(); }
};

// Writes a point cloud (x, y, z as double when `double_precision`, else float).
void WritePointCloudPly(const std::string& path, const PointCloud& cloud,
                        bool double_precision = false);
// Writes a mesh with its vertex colours (as uchar), normals, and per-face labels.
void WriteMeshPly(const std::string& path, const TriangleMesh& mesh);

// Reads a PLY: vertices (x, y, z; nx, ny, nz; red, green, blue; other scalars) and faces
// (vertex_indices or vertex_index lists; polygons are fanned into triangles).
// Throws offsite::Error naming the file on bad headers, truncated data or NaNs.
struct PlyData {
  PointCloud vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<int32_t> face_labels;  // from a "label" face property, if present
  std::vector<int32_t> face_building_ids;  // from a "building" face property, if present
};
PlyData ReadPly(const std::string& path);

}  // namespace offsite
