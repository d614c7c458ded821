// Fusion run again on the filtered depth and normal maps of an `offsite mvs` folder
// (depth/ and normal/ PFMs) with other fusion options, estimating nothing again: the same
// views, working resolution and check views (mvs.json) as the run that made the maps, so
// that with the same options it writes the same fused.ply. `offsite fuse`; the harness's
// fusion settings (--fusion-min-views) share one MVS run this way.
#pragma once

#include <string>

#include "core/json_io.h"
#include "mvs/fusion.h"
#include "mvs/mvs_options.h"

namespace offsite {

struct RefusionResult {
  std::string mvs_dir, render_dir;
  FusionOptions options;
  int num_views = 0, views_with_depth = 0;
  int width = 0, height = 0;  // working resolution
  size_t fused_points = 0, clusters = 0, dropped_few_views = 0, pixels_fused = 0;
  double time_s = 0;
  double peak_rss_mb = 0;
  Json ToJson() const;  // fuse.json
};

// The fusion options the folder's run used (mvs.json "options"."fusion").
FusionOptions FolderFusionOptions(const std::string& mvs_dir);

// Fuses `mvs_dir`'s maps with `options` into out_dir/fused.ply and writes out_dir/fuse.json.
// Throws offsite::Error naming the file when mvs.json, a map or an image is missing or does
// not match (nothing is written then).
RefusionResult RefuseMvsFolder(const std::string& mvs_dir, const FusionOptions& options,
                               const std::string& out_dir, int threads = 0);

}  // namespace offsite
