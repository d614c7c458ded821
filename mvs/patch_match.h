// PatchMatch stereo with slanted planes (in the manner of Gipuma / ACMM / COLMAP), on the
// CPU, coarse to fine:
//  - per pixel a hypothesis (depth along the optical axis, unit normal in the camera frame);
//  - random initialisation at the coarsest level (inverse depth uniform in the range,
//    normals facing the camera), plane-exact upsampling to each finer level;
//  - red-black (checkerboard) sweeps: each pixel takes the best of its current plane, the
//    planes of its 4 adjacent neighbours and of the best-cost pixel on each of 4 longer
//    lines, then a few random perturbations of depth and normal that shrink over time;
//  - cost: bilateral-weighted NCC over a sparse window against each source through the
//    plane-induced homography, aggregated as the mean of the best top_k source costs.
// Red and black pixels are updated in parallel over rows (TBB); every random draw is keyed
// by pixel, level and iteration, so the result does not depend on the thread count.
#pragma once

#include <Eigen/Geometry>

#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "mvs/mvs_options.h"
#include "mvs/view_selection.h"

namespace offsite {

// Grey pyramid of one view, level 0 at the working resolution, intensities in [0, 1].
struct GreyPyramid {
  std::vector<ImageF32> levels;
  std::vector<std::vector<uint64_t>> quads;  // per level, see MakeBilinearQuads
  size_t Bytes() const;
};
GreyPyramid MakeGreyPyramid(const ImageRgb8& rgb, int num_levels);
// Levels used for an image of this size under `options` (num_levels, or automatic).
int PatchMatchLevels(int width, int height, const PatchMatchOptions& options);

struct StereoView {
  const GreyPyramid* image = nullptr;
  PinholeCamera camera;  // working resolution (level 0)
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
};

struct DepthNormalMap {
  ImageF32 depth;   // m along the optical axis; 0 = no estimate
  ImageF32 normal;  // 3 channels: unit normal in the camera frame, facing it; 0 where none
  ImageF32 cost;    // aggregated 1 - NCC of the estimate; kInvalidCost where none
  size_t Bytes() const;
};

struct PatchMatchStats {
  size_t pixels = 0;          // at the finest level
  size_t textured = 0;        // windows not flatter than min_texture_std
  size_t estimated = 0;       // kept (cost <= max_cost)
  size_t dropped_cost = 0;    // textured but costlier than max_cost
  int levels = 0;
  double time_s = 0;           // wall
  double cpu_s = 0;            // process CPU time over the call (all threads)
  size_t hypotheses = 0;      // hypothesis evaluations (each against every source)
  size_t settled = 0;         // geometric pass: pixels consistent from the start, not swept
  size_t from_views = 0;      // geometric pass: pixels that took a source's splatted plane
};

// Depth and normal map of `ref` from `sources` (at least one), with depths searched in
// [depth_min_m, depth_max_m] (grown by options.depth_range_margin). The levels below
// `output_level` are skipped: the map has that pyramid level's size (a quick first pass).
// With `tiles` (its pool = sources), each pixel matches with its tile's sources only.
DepthNormalMap RunPatchMatch(const StereoView& ref, const std::vector<StereoView>& sources,
                             double depth_min_m, double depth_max_m,
                             const PatchMatchOptions& options, uint64_t image_key,
                             PatchMatchStats* stats = nullptr, int output_level = 0,
                             const SourceTiles* tiles = nullptr);

// The geometric pass (COLMAP's geom_consistency): `ref`'s photometric map
// (initial_depth, initial_normal; depth 0 = none, a random start there) refined at the
// finest level for options.geometric_iterations, each source's cost adding
// geometric_weight * min(forward-backward reprojection error, geometric_max_error_px)
// against source_depths[j], the photometric depth map of sources[j] (nullptr = none:
// maximal error). With iterations:
//  - pixels whose start already agrees with geometric_settled_views sources' maps (within
//    geometric_agree_px) are not swept;
//  - with geometric_view_hypotheses, each source's map (source_normals[j] with its depths;
//    empty or nullptr = none) is splatted into the reference and its planes tried first,
//    taken where cheaper and agreeing with geometric_view_hypothesis_views sources.
// Same output as RunPatchMatch: cost and max_cost are photometric (the geometric term
// steers the search only). `initial_cost` (optional): the photometric pass's cost map with
// the initial maps (same sources and tiles); settled pixels then keep their start without
// being evaluated again (the same maps, less work).
DepthNormalMap RunPatchMatchGeometric(const StereoView& ref, const std::vector<StereoView>& sources,
                                      const std::vector<const ImageF32*>& source_depths,
                                      const std::vector<const ImageF32*>& source_normals,
                                      const ImageF32& initial_depth, const ImageF32& initial_normal,
                                      double depth_min_m, double depth_max_m,
                                      const PatchMatchOptions& options, uint64_t image_key,
                                      PatchMatchStats* stats = nullptr,
                                      const SourceTiles* tiles = nullptr,
                                      const ImageF32* initial_cost = nullptr);

}  // namespace offsite
