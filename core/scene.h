// A loaded scene: its configuration, the ground-truth mesh in the local frame, and the
// double-precision origin that maps local coordinates back to the input frame.
#pragma once

#include <Eigen/Core>

#include "core/mesh.h"
#include "core/proxy.h"
#include "core/scene_config.h"

namespace offsite {

struct Scene {
  SceneConfig config;
  TriangleMesh mesh;  // ground truth, local frame (x east, y north, z up), metres
  // Input-frame (CRS) coordinates of the local origin: p_crs = origin + p_local. Double,
  // so that UTM-sized offsets keep millimetre precision.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Roi roi;                 // resolved region of interest, local frame
  int num_buildings = -1;  // known building count (generator or labels), -1 if unknown

  Eigen::Vector3d ToInputFrame(const Eigen::Vector3d& local) const { return origin + local; }
  Eigen::Vector3d ToLocal(const Eigen::Vector3d& input) const { return input - origin; }
};

}  // namespace offsite
