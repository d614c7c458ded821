#include "mvs/patch_match.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <ctime>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "core/stopwatch.h"
#include "mvs/level_solver.h"
#include "mvs/photo_consistency.h"

namespace offsite {

size_t GreyPyramid::Bytes() const {
  size_t b = 0;
  for (const auto& l : levels) b += l.data.size() * sizeof(float);
  for (const auto& q : quads) b += q.size() * sizeof(uint64_t);
  return b;
}

size_t DepthNormalMap::Bytes() const {
  return (depth.data.size() + normal.data.size() + cost.data.size()) * sizeof(float);
}

int PatchMatchLevels(int width, int height, const PatchMatchOptions& o) {
  if (o.num_levels > 0) return o.num_levels;
  int levels = 1;
  int longer = std::max(width, height);
  while (longer / 2 >= o.min_level_px && levels < 8) {
    longer /= 2;
    ++levels;
  }
  return levels;
}

GreyPyramid MakeGreyPyramid(const ImageRgb8& rgb, int num_levels) {
  OFFSITE_CHECK(rgb.width > 0 && rgb.height > 0 && num_levels >= 1, "empty image");
  GreyPyramid p;
  ImageF32 base(rgb.width, rgb.height, 1);
  const size_t n = static_cast<size_t>(rgb.width) * rgb.height;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* c = &rgb.data[i * 3];
    base.data[i] = (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]) * (1.0f / 255.0f);
  }
  p.levels.push_back(std::move(base));
  for (int l = 1; l < num_levels; ++l) {
    const ImageF32& prev = p.levels.back();
    const int w = std::max(1, (prev.width + 1) / 2), h = std::max(1, (prev.height + 1) / 2);
    cv::Mat src(prev.height, prev.width, CV_32F, const_cast<float*>(prev.data.data()));
    ImageF32 next(w, h, 1);
    cv::Mat dst(h, w, CV_32F, next.data.data());
    cv::resize(src, dst, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    p.levels.push_back(std::move(next));
  }
  for (const auto& l : p.levels) p.quads.push_back(MakeBilinearQuads(l.data.data(), l.width, l.height));
  return p;
}

namespace {

using patch_match_internal::LevelCamera;
using patch_match_internal::LevelSolver;
using patch_match_internal::LevelState;
using patch_match_internal::MakeGeomSources;
using patch_match_internal::MakeLevelCamera;
using patch_match_internal::MakeSourceLevels;

DepthNormalMap MakeOutput(const LevelState& st, size_t textured, double max_cost, int levels,
                          size_t evals, const Stopwatch& t0, double cpu0,
                          PatchMatchStats* stats) {
  DepthNormalMap out;
  out.depth = ImageF32(st.width, st.height, 1, 0.f);
  out.normal = ImageF32(st.width, st.height, 3, 0.f);
  out.cost = ImageF32(st.width, st.height, 1, kInvalidCost);
  PatchMatchStats s;
  s.pixels = static_cast<size_t>(st.width) * st.height;
  s.levels = levels;
  s.textured = textured;
  for (size_t i = 0; i < s.pixels; ++i) {
    out.cost.data[i] = st.cost[i];
    if (st.cost[i] <= max_cost) {
      out.depth.data[i] = st.d[i];
      out.normal.data[i * 3 + 0] = st.nx[i];
      out.normal.data[i * 3 + 1] = st.ny[i];
      out.normal.data[i * 3 + 2] = st.nz[i];
      ++s.estimated;
    }
  }
  s.dropped_cost = s.textured >= s.estimated ? s.textured - s.estimated : 0;
  s.hypotheses = evals;
  s.time_s = t0.ElapsedS();
  s.cpu_s = ProcessCpuSeconds() - cpu0;
  if (stats) *stats = s;
  return out;
}

// What both passes share: the checked inputs, the depth bounds with their margin and the
// colour-weight table.
struct PassSetup {
  static constexpr int kLut = 1024;
  float dmin = 0, dmax = 0;
  std::vector<float> lut = std::vector<float>(kLut);
  PassSetup(const std::vector<StereoView>& sources, double depth_min_m, double depth_max_m,
            const PatchMatchOptions& o) {
    OFFSITE_CHECK(o.Check(), "invalid PatchMatchOptions");
    OFFSITE_CHECK(!sources.empty() && sources.size() <= 32,
                  "PatchMatch needs 1..32 sources, got {}", sources.size());
    OFFSITE_CHECK(depth_min_m > 0 && depth_max_m > depth_min_m, "bad depth range [{}, {}]",
                  depth_min_m, depth_max_m);
    dmin = static_cast<float>(depth_min_m / (1 + o.depth_range_margin));
    dmax = static_cast<float>(depth_max_m * (1 + o.depth_range_margin));
    MakeColorWeightLut(o.sigma_color, kLut, lut.data());
  }
};

// Tiles, when given, for these sources: the pool is the source list, every mask non-empty.
void CheckTiles(const SourceTiles* t, size_t num_sources) {
  if (!t) return;
  OFFSITE_CHECK(t->pool == static_cast<int>(num_sources) && t->tile_px > 0 && t->cols > 0 &&
                    t->rows > 0 && t->masks.size() == static_cast<size_t>(t->cols) * t->rows,
                "source tiles for {} sources do not fit {} sources", t->pool, num_sources);
  const uint32_t all = num_sources >= 32 ? ~0u : (1u << num_sources) - 1;
  for (uint32_t m : t->masks)
    OFFSITE_CHECK(m != 0 && (m & ~all) == 0, "a source tile with no source or an unknown one");
}

}  // namespace

DepthNormalMap RunPatchMatch(const StereoView& ref, const std::vector<StereoView>& sources,
                             double depth_min_m, double depth_max_m, const PatchMatchOptions& o,
                             uint64_t image_key, PatchMatchStats* stats, int output_level,
                             const SourceTiles* tiles) {
  const Stopwatch t0;
  const double cpu0 = ProcessCpuSeconds();
  const PassSetup setup(sources, depth_min_m, depth_max_m, o);
  CheckTiles(tiles, sources.size());
  const int levels = static_cast<int>(ref.image->levels.size());
  OFFSITE_CHECK(output_level >= 0 && output_level < levels, "output level {} of {} levels",
                output_level, levels);
  for (const auto& s : sources)
    OFFSITE_CHECK(static_cast<int>(s.image->levels.size()) >= levels, "source pyramid too short");
  PatchMatchOptions opt = o;
  opt.seed = Random::Derive(o.seed, image_key);
  const WindowPattern pattern = MakeWindowPattern(o.window_samples, o.window_step_px, o.sigma_spatial_px);
  const WindowPattern finest_pattern =
      o.finest_window_samples > 0
          ? MakeWindowPattern(o.finest_window_samples, o.window_step_px, o.sigma_spatial_px)
          : pattern;

  std::atomic<size_t> evals{0};
  size_t textured_finest = 0;
  LevelState state, coarse;
  LevelCamera coarse_cam;
  for (int level = levels - 1; level >= output_level; --level) {
    const ImageF32& img = ref.image->levels[level];
    const LevelCamera cam = MakeLevelCamera(ref.camera, img.width, img.height);
    LevelSolver solver(cam, GreyView{img.data.data(), img.width, img.height},
                       MakeSourceLevels(ref, sources, cam, level),
                       level == 0 ? finest_pattern : pattern, setup.lut.data(),
                       PassSetup::kLut, opt, setup.dmin, setup.dmax, tiles,
                       static_cast<float>(ref.image->levels[0].width) / img.width);
    state.Resize(img.width, img.height);
    const bool coarsest = level == levels - 1;
    std::atomic<size_t> textured{0};
    if (coarsest)
      solver.RandomInit(&state, &evals, &textured);
    else
      solver.Upsample(coarse, coarse_cam, &state, &evals, &textured);
    if (level == output_level) textured_finest = textured;
    const int iterations = coarsest ? o.coarse_iterations : (level == 0 ? o.finest_iterations : o.fine_iterations);
    solver.Sweeps(&state, level, level, iterations, coarsest,
                  level > 0 || o.finest_far_propagation, &evals);
    coarse = std::move(state);
    coarse_cam = cam;
  }

  DepthNormalMap out = MakeOutput(coarse, textured_finest, o.max_cost, levels - output_level,
                                  evals, t0, cpu0, stats);
  return out;
}

DepthNormalMap RunPatchMatchGeometric(const StereoView& ref, const std::vector<StereoView>& sources,
                                      const std::vector<const ImageF32*>& source_depths,
                                      const std::vector<const ImageF32*>& source_normals,
                                      const ImageF32& initial_depth, const ImageF32& initial_normal,
                                      double depth_min_m, double depth_max_m,
                                      const PatchMatchOptions& o, uint64_t image_key,
                                      PatchMatchStats* stats, const SourceTiles* tiles,
                                      const ImageF32* initial_cost) {
  const Stopwatch t0;
  const double cpu0 = ProcessCpuSeconds();
  const PassSetup setup(sources, depth_min_m, depth_max_m, o);
  CheckTiles(tiles, sources.size());
  OFFSITE_CHECK(source_depths.size() == sources.size(), "{} source depth maps for {} sources",
                source_depths.size(), sources.size());
  OFFSITE_CHECK(source_normals.empty() || source_normals.size() == sources.size(),
                "{} source normal maps for {} sources", source_normals.size(), sources.size());
  const ImageF32& img = ref.image->levels.at(0);
  OFFSITE_CHECK(initial_depth.width == img.width && initial_depth.height == img.height &&
                    initial_normal.width == img.width && initial_normal.height == img.height &&
                    initial_normal.channels == 3,
                "initial maps differ in size from the image");
  OFFSITE_CHECK(!initial_cost || (initial_cost->width == img.width &&
                                  initial_cost->height == img.height && initial_cost->channels == 1),
                "initial cost map differs in size from the image");
  PatchMatchOptions opt = o;
  opt.seed = Random::Derive(o.seed, image_key ^ 0x9E0A);
  const WindowPattern pattern = MakeWindowPattern(
      o.finest_window_samples > 0 ? o.finest_window_samples : o.window_samples, o.window_step_px,
      o.sigma_spatial_px);

  const LevelCamera cam = MakeLevelCamera(ref.camera, img.width, img.height);
  LevelSolver solver(cam, GreyView{img.data.data(), img.width, img.height},
                     MakeSourceLevels(ref, sources, cam, 0), pattern, setup.lut.data(),
                     PassSetup::kLut, opt, setup.dmin, setup.dmax, tiles);
  solver.SetGeometric(MakeGeomSources(ref, sources, source_depths, source_normals));
  std::atomic<size_t> evals{0}, textured{0};
  LevelState state;
  state.Resize(img.width, img.height, true);
  // With the start's costs known, settled pixels are not evaluated again (the same
  // result while far propagation, which ranks by cost, is off).
  const bool settle = o.geometric_iterations > 0 && o.geometric_settled_views > 0;
  size_t settled = 0, from_views = 0;
  if (settle && initial_cost && !o.finest_far_propagation) {
    settled = solver.InitFromSettling(initial_depth, initial_normal, *initial_cost, &state,
                                      &evals, &textured);
  } else {
    solver.InitFrom(initial_depth, initial_normal, &state, &evals, &textured);
    if (settle) settled = solver.MarkSettled(&state);
  }
  if (o.geometric_iterations > 0 && o.geometric_view_hypotheses)
    from_views = solver.ViewHypotheses(&state, &evals);
  // Random draws keyed apart from the first pass's levels (16), perturbations as at level 0.
  solver.Sweeps(&state, 16, 0, o.geometric_iterations, false, o.finest_far_propagation, &evals);
  // The output's cost (and max_cost) is the photometric one, as in the first pass; geometric
  // disagreement is left to the consistency filter.
  state.cost.swap(state.photo);
  DepthNormalMap out = MakeOutput(state, textured, o.max_cost, 1, evals, t0, cpu0, stats);
  if (stats) {
    stats->settled = settled;
    stats->from_views = from_views;
  }
  return out;
}

}  // namespace offsite
