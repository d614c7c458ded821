// Depth ranges and source views per reference image, from the known poses alone.
//
// Probe points: a grid of rays across each reference image, sampled along the part of each
// ray inside the scene (a depth range option, the scene bounds of render.json, sparse
// points, or, failing those, the poses: the depths where the optical axes of the views
// meet and where the frustum meets the ground plane ground_z_m). A
// source view scores, over the probe points it sees, the reconstructability weighting of
// the planner (w1(alpha) * w3(alpha), Zhou et al. Sec. 4) times the ratio of the two
// viewing distances, so that views with good parallax at a similar scale come first.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/json_io.h"
#include "mvs/mvs_dataset.h"
#include "mvs/mvs_options.h"

namespace offsite {

struct SourceView {
  int view = -1;                  // index into dataset.views
  double score = 0;               // mean weighted probe score (see above)
  double shared_fraction = 0;     // share of the reference's probe points it sees
  double median_parallax_deg = 0; // over the shared probe points
};

// Which of a reference view's PatchMatch sources each tile of its image matches with: the
// view matches with the first `pool` of its sources, each tile (tile_px square at the
// working resolution, row-major) with those of its mask (bit k = sources[k]).
struct SourceTiles {
  int pool = 0;     // sources in the pool (<= 32); 0: no tiles, the first num_sources everywhere
  int tile_px = 0;  // px at the working resolution
  int cols = 0, rows = 0;
  std::vector<uint32_t> masks;
  // Mask at working-resolution pixel (x, y) (clamped into the image).
  uint32_t At(int x, int y) const {
    const int tx = std::clamp(x / tile_px, 0, cols - 1), ty = std::clamp(y / tile_px, 0, rows - 1);
    return masks[static_cast<size_t>(ty) * cols + tx];
  }
};

struct ViewSelection {
  std::vector<std::vector<SourceView>> sources;  // per reference view, best first (see keep)
  std::vector<SourceTiles> tiles;  // per view after reselection with a source pool; else empty
  std::vector<double> depth_min_m, depth_max_m;   // per view, along the optical axis
  std::string depth_range_source;  // "options", "render.json bounds", "sparse points", "poses"
  int views_without_sources = 0;   // reference views no source qualified for
};

// Throws offsite::Error when no depth range can be found (no bounds, points, meeting
// optical axes or ground in view: set depth_min_m/depth_max_m then).
// Keeps the best max(num_sources, keep_at_least) sources per view (the consistency filter
// checks against more views than PatchMatch matches with).
ViewSelection SelectViews(const MvsDataset& dataset, const ViewSelectionOptions& options,
                          double depth_min_m = 0, double depth_max_m = 0, int keep_at_least = 0);

struct ReselectionStats {
  int views_reselected = 0;   // new sources and depth range from the first-pass maps
  int views_kept = 0;         // too few agreeing points (or no first-pass map): pose choice kept
  int views_filled = 0;       // fewer agreeing candidates than num_sources: the rest pose-ranked
  size_t probes = 0;          // first-pass estimates probed, over all views
  size_t agreeing = 0;        // of those, agreeing with at least one candidate's map
  size_t sources_changed = 0;  // PatchMatch sources that were not among the pose-based ones
  Json ToJson() const;
};

// Sources and depth ranges chosen again from first-pass depth maps (see
// SourceReselectionOptions): `depths[i]` is view i's first-pass depth map at any resolution
// of the dataset camera's aspect (0 = no estimate; an empty image = no map), `pose` the
// selection that pass used, its sources being the candidates (the first num_candidates).
// Keeps the best max(num_sources, keep_at_least) sources per view.
ViewSelection ReselectViews(const MvsDataset& dataset, const ViewSelection& pose,
                            const std::vector<ImageF32>& depths,
                            const SourceReselectionOptions& options, int num_sources,
                            int keep_at_least, ReselectionStats* stats = nullptr);

// How many of view i's sources PatchMatch matches with: its tiles' pool, or num_sources.
int PatchMatchSourceCount(const ViewSelection& selection, int i, int num_sources);
// Its tiles, or nullptr when it has none.
const SourceTiles* TilesOf(const ViewSelection& selection, int i);

// The reconstructability parallax weight w1(alpha) * w3(alpha) (k1 = 32, a1 = pi/16,
// k3 = 8, a3 = pi/4), in [0, 1].
double ParallaxWeight(double alpha_rad);

}  // namespace offsite
