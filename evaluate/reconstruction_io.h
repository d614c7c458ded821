// Reading a reconstruction to evaluate: a point cloud or a triangle mesh from PLY, PCD,
// OBJ or XYZ, whatever made it (offsite's MVS, COLMAP, OpenMVS, RealityCapture, LiDAR).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace offsite {

struct Reconstruction {
  std::string path;
  std::string format;                       // "ply", "pcd", "obj" or "xyz"
  std::vector<Eigen::Vector3d> points;      // points, or the mesh's vertices; file frame
  std::vector<Eigen::Vector3i> triangles;   // empty for a point cloud
  // Counted, never hidden: polygons of more than 3 vertices fanned into triangles, and
  // the not-a-number "no return" points of a non-dense PCD (PCL's convention) that were
  // dropped. Any other non-finite coordinate is an error.
  size_t polygons_fanned = 0;
  size_t non_finite_dropped = 0;
  bool is_mesh() const { return !triangles.empty(); }
};

// Reads by extension (case-insensitive): .ply / .pcd / .obj through PCL (PLY and PCD keep
// double-precision fields; PCL's OBJ reader stores float), .xyz by offsite (one point per
// line, 3 or more numbers separated by spaces, tabs or commas, '#' comments; extra columns
// ignored). A PLY or OBJ with faces is a mesh. Missing, unreadable, corrupt or empty files,
// bad face indices and non-finite coordinates are offsite::Error naming the file.
Reconstruction ReadReconstruction(const std::string& path);

}  // namespace offsite
