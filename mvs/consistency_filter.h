// Geometric consistency of a depth map against the depth maps of other views: a pixel is
// kept when at least min_consistent_views other views agree, each by a forward-backward
// check (reference pixel -> 3D -> other view's pixel -> its depth -> 3D -> back into the
// reference within max_reproj_error_px), the relative depth difference in the other view
// and the angle between the two normals.
#pragma once

#include <Eigen/Geometry>

#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "mvs/mvs_options.h"

namespace offsite {

// A depth map (1 channel, m along the axis, 0 = none) and its normal map (3 channels,
// camera frame), with the camera they were computed for.
struct DepthView {
  const ImageF32* depth = nullptr;
  const ImageF32* normal = nullptr;
  PinholeCamera camera;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
};

struct FilterStats {
  size_t input = 0;  // pixels with a depth before filtering
  size_t kept = 0;   // after
};

// Writes the filtered copies of ref's maps into depth_out / normal_out.
void FilterDepthMap(const DepthView& ref, const std::vector<DepthView>& others,
                    const ConsistencyFilterOptions& options, ImageF32* depth_out,
                    ImageF32* normal_out, FilterStats* stats);

// World point of pixel (x, y) (index coordinates, centre at +0.5) at depth d.
inline Eigen::Vector3d BackProject(const DepthView& v, int x, int y, double d) {
  const Eigen::Vector3d p_cam = v.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * d;
  return v.cam_from_world.inverse() * p_cam;
}

}  // namespace offsite
