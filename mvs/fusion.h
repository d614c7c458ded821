// Fusion of filtered depth maps into one point cloud, in the manner of COLMAP's
// StereoFusion without its recursion: the views are visited in order; each unused pixel of
// the current view starts a cluster, its 3D point is projected into every neighbour view
// not yet visited, and the neighbour's pixel joins when its depth agrees (relative error),
// the point reprojects near it and the normals agree. A cluster of at least min_views
// pixels becomes one point: mean position, normal and colour. Every pixel joins at most one
// cluster. Claims are computed in parallel and accepted in pixel order, so the result is
// the sequential one whatever the thread count.
// With FusionOptions::revisit, neighbours visited before lend their unused pixels too, and
// a cluster below min_views gives its pixels back (its views' masks are then kept to the
// end: one byte per pixel of every view).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/ply_io.h"
#include "mvs/mvs_options.h"

namespace offsite {

struct FusionView {
  std::shared_ptr<const ImageF32> depth;   // 0 = no depth
  std::shared_ptr<const ImageF32> normal;  // camera frame
  std::shared_ptr<const ImageRgb8> color;  // same size
  PinholeCamera camera;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
};
using FusionViewProvider = std::function<FusionView(int view)>;

// A view's depth and normal maps (camera frame), as the filter writes them and fusion
// reads them.
struct DepthNormalMaps {
  ImageF32 depth, normal;
  size_t Bytes() const { return (depth.data.size() + normal.data.size()) * sizeof(float); }
};

// The FusionView of a view with its maps and colour image (null maps: no depth); the view
// keeps both alive.
FusionView MakeFusionView(const PinholeCamera& camera, const Eigen::Isometry3d& cam_from_world,
                          std::shared_ptr<const DepthNormalMaps> maps,
                          std::shared_ptr<const ImageRgb8> color);

// FuseDepthMaps' neighbour lists from each view's check views: every pair both ways.
std::vector<std::vector<int>> NeighboursBothWays(const std::vector<std::vector<int>>& check);

// A fused point seen in several views (pixel centres in continuous coordinates).
struct FusedTrack {
  int point = -1;  // index into the cloud
  std::vector<std::pair<int, Eigen::Vector2f>> observations;  // (view, pixel)
};

struct FusionResult {
  PointCloud cloud;                 // points, normals, colours, scalar "num_views"
  std::vector<FusedTrack> tracks;   // an evenly thinned subset (<= max_sparse_points)
  size_t clusters = 0;              // clusters started
  size_t dropped_few_views = 0;     // clusters below min_views (not written)
  size_t pixels_fused = 0;          // pixels in written points
  double time_s = 0;
};

// `neighbours[i]`: the views pixels of view i may join with (any order).
// `on_view_done(i)` (optional) is called after each view, for progress.
FusionResult FuseDepthMaps(int num_views, const std::vector<std::vector<int>>& neighbours,
                           const FusionViewProvider& provider, const FusionOptions& options,
                           const std::function<void(int)>& on_view_done = nullptr);

}  // namespace offsite
