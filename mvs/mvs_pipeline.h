// The whole built-in MVS on a render folder: source-view selection from the poses, a quick
// coarse first pass whose maps choose the sources and depth ranges again (occlusion-aware),
// PatchMatch depth and normal maps, geometric-consistency filtering, fusion, and the outputs
// (fused.ply, depth/ and normal/ PFMs, the COLMAP dense workspace, mvs.json).
#pragma once

#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "core/json_io.h"
#include "mvs/consistency_filter.h"
#include "mvs/depth_metrics.h"
#include "mvs/fusion.h"
#include "mvs/mvs_options.h"
#include "mvs/patch_match.h"
#include "mvs/view_selection.h"

namespace offsite {

struct MvsImageReport {
  std::string name;
  std::vector<std::string> sources;   // PatchMatch sources, best first
  std::vector<std::string> check_views;  // the views its map was filtered and fused against
  double depth_min_m = 0, depth_max_m = 0;
  std::vector<std::string> pose_sources;  // as chosen from the poses (the first pass's)
  double pose_depth_min_m = 0, pose_depth_max_m = 0;
  PatchMatchStats first_pass;         // the coarse first pass (pixels 0 when it did not run)
  PatchMatchStats patch_match;
  PatchMatchStats geometric;          // the geometric pass (pixels 0 when it did not run)
  FilterStats filter;
  double filter_time_s = 0;
  size_t working_set_bytes = 0;  // images, pyramids and maps held while estimating it
  std::optional<DepthAccuracy> raw_accuracy, filtered_accuracy;  // vs depth/ if present
  std::optional<DepthAccuracy> geometric_accuracy;  // after the geometric pass, unfiltered
};

struct MvsResult {
  std::string render_dir, out_dir;
  MvsOptions options;
  int width = 0, height = 0;   // working resolution
  int num_views = 0;
  std::string depth_range_source;
  int views_without_sources = 0;
  ReselectionStats reselection;       // sources chosen again from the first pass
  std::vector<MvsImageReport> images;
  size_t pixels = 0, pixels_estimated = 0, pixels_kept = 0;
  size_t fused_points = 0, fusion_clusters = 0, fusion_dropped_few_views = 0;
  size_t sparse_points_written = 0;
  bool uses_avx2 = false;
  int threads = 0;
  int views_in_flight = 1;  // views estimated side by side (per-image times overlap then)
  // Timings (wall seconds) and process CPU seconds.
  double view_selection_s = 0, first_pass_s = 0, reselection_s = 0, patch_match_s = 0, geometric_s = 0, filter_s = 0, fusion_s = 0, write_s = 0,
         total_s = 0, cpu_s = 0;
  double peak_rss_mb = 0;
  std::optional<DepthAccuracy> raw_accuracy, filtered_accuracy;  // over all images
  std::optional<DepthAccuracy> geometric_accuracy;
  Json ToJson() const;
};

// Where an `offsite mvs` folder keeps a view's filtered map: DIR/<kind>/<stem>.pfm, kind
// "depth" or "normal".
std::string FilteredMapPath(const std::string& mvs_dir, const char* kind, const std::string& stem);
// A view's filtered depth and normal maps read from an `offsite mvs` folder.
std::shared_ptr<const DepthNormalMaps> ReadFilteredMaps(const std::string& mvs_dir,
                                                        const std::string& stem);

// Runs everything; `out_dir` is created. Inputs are validated before anything is written.
// `check_ground_truth`: compare with the render's depth/ when present (measurement only).
MvsResult RunMvs(const std::string& render_dir, const std::string& out_dir,
                 const MvsOptions& options, bool check_ground_truth = true);

}  // namespace offsite
