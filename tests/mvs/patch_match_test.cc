// PatchMatch on a slanted textured plane seen by five cameras: depths within 1% of the
// exact ones, normals along the plane's, through the multi-scale path, and the same result
// whatever the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>

#include "core/mesh.h"
#include "mvs/depth_metrics.h"
#include "mvs/mvs_dataset.h"
#include "mvs/patch_match.h"
#include "mvs/synthetic_render.h"
#include "mvs/view_selection.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

std::string TempDir(const std::string& name) { return testing_dirs::FreshTestDir("mvs_" + name); }

// A textured plane through the origin tilted `tilt_deg` about the x axis (normal up and
// towards -y), rendered by a row of `cols` cameras 5 m apart into a fresh folder; its dataset.
MvsDataset TiltedPlaneDataset(double tilt_deg, int width, int height, int cols,
                              const std::string& name, Eigen::Vector3d* normal_out) {
  const double tilt = DegToRad(tilt_deg);
  const Eigen::Vector3d normal(0, -std::sin(tilt), std::cos(tilt));
  const Eigen::Vector3d u(1, 0, 0), v = normal.cross(u);
  TriangleMesh plane;
  auto P = [&](double a, double b) { return Eigen::Vector3f((a * u + b * v).cast<float>()); };
  AddQuad(&plane, P(-60, -60), P(60, -60), P(60, 60), P(-60, 60), SurfaceLabel::kGround);
  SyntheticRenderOptions ro;
  ro.width_px = width;
  ro.height_px = height;
  ro.grid_cols = cols;
  ro.grid_rows = 1;
  ro.spacing_m = 5;
  ro.texture_cell_m = 0.5;
  const std::string dir = TempDir(name);
  WriteSyntheticRender(dir, ro, &plane);
  if (normal_out) *normal_out = normal;
  return ReadMvsDataset(dir, 0);
}

TEST(PatchMatch, SlantedPlaneDepthAndNormal) {
  Eigen::Vector3d normal;
  const MvsDataset d = TiltedPlaneDataset(25, 240, 180, 5, "pm_plane", &normal);
  const ViewSelection sel = SelectViews(d, ViewSelectionOptions());
  PatchMatchOptions po;
  po.min_level_px = 100;  // two levels: exercise the plane-exact upsampling
  const int levels = PatchMatchLevels(d.camera.width, d.camera.height, po);
  ASSERT_EQ(levels, 2);
  std::vector<GreyPyramid> pyr;
  std::vector<ImageRgb8> rgb;
  for (const auto& view : d.views) {
    rgb.push_back(LoadViewImage(d, view));
    pyr.push_back(MakeGreyPyramid(rgb.back(), levels));
  }
  ASSERT_EQ(pyr[0].levels[1].width, 120);
  const int i = 2;  // the middle camera, sources on both sides
  StereoView ref{&pyr[i], d.camera, d.views[i].cam_from_world};
  std::vector<StereoView> src;
  for (const auto& s : sel.sources[i]) src.push_back({&pyr[s.view], d.camera, d.views[s.view].cam_from_world});
  ASSERT_EQ(src.size(), 4u);
  PatchMatchStats st;
  const DepthNormalMap m = RunPatchMatch(ref, src, sel.depth_min_m[i], sel.depth_max_m[i], po, 7, &st);
  EXPECT_EQ(st.levels, 2);
  EXPECT_EQ(st.pixels, 240u * 180u);
  EXPECT_GT(st.hypotheses, st.pixels * 5);
  const DepthAccuracy a = CompareDepth(m.depth, *LoadGroundTruthDepth(d, d.views[i]), rgb[i], DepthAccuracyOptions());
  std::printf("plane: %.1f%% estimated, %.1f%% within 1%%, %.1f hypotheses per pixel\n", 100 * a.EstimatedShare(),
              100 * a.WithinShare(), double(st.hypotheses) / st.pixels);
  EXPECT_GT(a.EstimatedShare(), 0.85);
  EXPECT_GT(a.WithinShare(), 0.95);
  // Normals: the plane's normal in the camera frame, facing the camera.
  Eigen::Vector3d n_cam = d.views[i].cam_from_world.linear() * normal;
  if (n_cam.z() > 0) n_cam = -n_cam;  // facing the camera
  std::vector<double> ang;
  for (int p = 0; p < m.depth.width * m.depth.height; ++p) {
    if (m.depth.data[p] <= 0) continue;
    const Eigen::Vector3d n(m.normal.data[3 * p], m.normal.data[3 * p + 1], m.normal.data[3 * p + 2]);
    ang.push_back(RadToDeg(std::acos(std::clamp(n.dot(n_cam), -1.0, 1.0))));
  }
  std::sort(ang.begin(), ang.end());
  ASSERT_FALSE(ang.empty());
  EXPECT_LT(ang[ang.size() / 2], 5.0) << "median normal error (deg)";
  // Determinism across thread counts.
  DepthNormalMap one;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = RunPatchMatch(ref, src, sel.depth_min_m[i], sel.depth_max_m[i], po, 7);
  }
  EXPECT_EQ(one.depth.data, m.depth.data);
  EXPECT_EQ(one.normal.data, m.normal.data);
}

// The 160 x 120 tilted plane of the geometric-pass tests, seen by 3 cameras: per view its
// image, single-level pyramid, exact depth and exact normal map (camera frame, facing it);
// view 1 is the reference, its selected sources around it.
struct PlaneViews {
  static constexpr int kWidth = 160, kHeight = 120, kRef = 1;
  MvsDataset d;
  ViewSelection sel;
  std::vector<GreyPyramid> pyr;
  std::vector<ImageRgb8> rgb;
  std::vector<ImageF32> depth, normal;
  explicit PlaneViews(const std::string& name) {
    Eigen::Vector3d n_world;
    d = TiltedPlaneDataset(15, kWidth, kHeight, 3, name, &n_world);
    sel = SelectViews(d, ViewSelectionOptions());
    pyr.reserve(d.views.size());
    for (const auto& view : d.views) {
      rgb.push_back(LoadViewImage(d, view));
      pyr.push_back(MakeGreyPyramid(rgb.back(), 1));
      depth.push_back(*LoadGroundTruthDepth(d, view));
      Eigen::Vector3d n_cam = view.cam_from_world.linear() * n_world;
      if (n_cam.z() > 0) n_cam = -n_cam;
      ImageF32 nm(kWidth, kHeight, 3, 0.f);
      for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
          for (int c = 0; c < 3; ++c) nm.At(x, y, c) = static_cast<float>(n_cam[c]);
      normal.push_back(std::move(nm));
    }
  }
  StereoView Ref() const { return {&pyr[kRef], d.camera, d.views[kRef].cam_from_world}; }
  std::vector<StereoView> Sources() const {
    std::vector<StereoView> src;
    for (const auto& s : sel.sources[kRef])
      src.push_back({&pyr[s.view], d.camera, d.views[s.view].cam_from_world});
    return src;
  }
  double DepthMin() const { return sel.depth_min_m[kRef]; }
  double DepthMax() const { return sel.depth_max_m[kRef]; }
};

// The geometric pass from no start at all (every pixel random, a single level): against the
// sources' exact depth maps its reprojection term must steer the search to the plane better
// than the same sweeps with nothing to agree with (every source's error maximal, the term a
// constant); with the source maps moved 5% away along their rays it must follow them off the
// exact depth (a wrong transform or a term without effect would not).
TEST(PatchMatch, GeometricPassPullsTowardsTheSourcesDepth) {
  const PlaneViews pv("pm_geometric");
  constexpr int kWidth = PlaneViews::kWidth, kHeight = PlaneViews::kHeight, i = PlaneViews::kRef;
  const auto& gt = pv.depth;
  const auto& rgb = pv.rgb;
  const StereoView ref = pv.Ref();
  const std::vector<StereoView> src = pv.Sources();
  std::vector<const ImageF32*> exact, none;
  std::vector<ImageF32> moved;
  for (const auto& s : pv.sel.sources[i]) {
    exact.push_back(&gt[s.view]);
    none.push_back(nullptr);
    moved.push_back(gt[s.view]);
    for (float& z : moved.back().data) z *= 1.05f;
  }
  ASSERT_EQ(src.size(), 2u);
  std::vector<const ImageF32*> moved_ptr;
  for (const auto& m : moved) moved_ptr.push_back(&m);
  PatchMatchOptions po;
  po.geometric_iterations = 2;
  po.geometric_weight = 0.5;
  po.geometric_settled_views = 0;  // every pixel swept: the term alone is under test
  po.geometric_view_hypotheses = false;
  const ImageF32 no_depth(kWidth, kHeight, 1, 0.f), no_normal(kWidth, kHeight, 3, 0.f);
  auto within = [&](const std::vector<const ImageF32*>& depths, double* est) {
    PatchMatchStats st;
    const DepthNormalMap m = RunPatchMatchGeometric(ref, src, depths, {}, no_depth, no_normal,
                                                    pv.DepthMin(), pv.DepthMax(), po, 3, &st);
    EXPECT_EQ(st.levels, 1);
    EXPECT_EQ(st.pixels, static_cast<size_t>(kWidth) * kHeight);
    const DepthAccuracy a = CompareDepth(m.depth, gt[i], rgb[i], DepthAccuracyOptions());
    if (est) *est = a.EstimatedShare();
    return a.textured ? double(a.within) / a.textured : 0.0;
  };
  double est_exact = 0;
  const double w_exact = within(exact, &est_exact), w_none = within(none, nullptr),
               w_moved = within(moved_ptr, nullptr);
  std::printf("geometric pass from random: within 1%% of textured %.1f%% (exact sources), %.1f%% "
              "(none), %.1f%% (moved 5%%)\n", 100 * w_exact, 100 * w_none, 100 * w_moved);
  // (measured: 63.7% exact, 56.4% none, 2.0% moved)
  EXPECT_GT(w_exact, 0.55);
  EXPECT_GT(est_exact, 0.6);
  EXPECT_GT(w_exact, w_none + 0.03);
  EXPECT_GT(w_none, 0.4);
  EXPECT_LT(w_moved, 0.2);  // pulled off the photometric optimum onto the moved maps
  // Zero iterations: the start itself (here the exact map) comes back where it is photo-
  // consistent, untouched.
  po.geometric_iterations = 0;
  const DepthNormalMap same = RunPatchMatchGeometric(ref, src, exact, {}, gt[i], pv.normal[i],
                                                     pv.DepthMin(), pv.DepthMax(), po, 3);
  size_t kept = 0, changed = 0;
  for (size_t p = 0; p < same.depth.data.size(); ++p) {
    if (same.depth.data[p] <= 0) continue;
    ++kept;
    changed += same.depth.data[p] != gt[i].data[p];
  }
  EXPECT_GT(kept, same.depth.data.size() / 2);
  EXPECT_EQ(changed, 0u);
}

// View hypotheses: from a random start, one geometric iteration with the sources' exact
// depth and normal maps splatted in must land within 1% nearly every pixel that the exact
// map itself keeps; with the normals turned the wrong way round (as a rotation applied in
// the wrong direction would leave them) no plane can be taken and one sweep from random
// gets far less. Settled pixels are left as they are: from the exact map, nothing changes.
TEST(PatchMatch, GeometricPassTakesTheSourcesPlanes) {
  const PlaneViews pv("pm_view_hypotheses");
  constexpr int i = PlaneViews::kRef;
  const auto& gt = pv.depth;
  const auto& rgb = pv.rgb;
  const StereoView ref = pv.Ref();
  const std::vector<StereoView> src = pv.Sources();
  std::vector<ImageF32> flipped;
  for (const auto& s : pv.sel.sources[i]) {
    flipped.push_back(pv.normal[s.view]);
    for (float& c : flipped.back().data) c = -c;
  }
  std::vector<const ImageF32*> depths, normals, wrong;
  for (size_t k = 0; k < src.size(); ++k) {
    const int v = pv.sel.sources[i][k].view;
    depths.push_back(&gt[v]);
    normals.push_back(&pv.normal[v]);
    wrong.push_back(&flipped[k]);
  }
  PatchMatchOptions po;
  po.geometric_iterations = 1;
  po.geometric_view_hypotheses = true;  // (off by default)
  const ImageF32 no_depth(PlaneViews::kWidth, PlaneViews::kHeight, 1, 0.f),
      no_normal(PlaneViews::kWidth, PlaneViews::kHeight, 3, 0.f);
  auto within = [&](const std::vector<const ImageF32*>& n, PatchMatchStats* st) {
    const DepthNormalMap m = RunPatchMatchGeometric(ref, src, depths, n, no_depth, no_normal,
                                                    pv.DepthMin(), pv.DepthMax(), po, 3, st);
    const DepthAccuracy a = CompareDepth(m.depth, gt[i], rgb[i], DepthAccuracyOptions());
    return a.textured ? double(a.within) / a.textured : 0.0;
  };
  PatchMatchStats with, flip;
  const double w_with = within(normals, &with), w_flip = within(wrong, &flip);
  // The ceiling: from the exact map itself, where (nearly) every pixel the sources see is
  // settled and kept as it is (the rest have no photo-consistent source pair).
  PatchMatchStats st;
  const DepthNormalMap same = RunPatchMatchGeometric(ref, src, depths, normals, gt[i], pv.normal[i],
                                                     pv.DepthMin(), pv.DepthMax(), po, 3, &st);
  const DepthAccuracy a = CompareDepth(same.depth, gt[i], rgb[i], DepthAccuracyOptions());
  const double ceiling = double(a.within) / a.textured;
  size_t changed = 0, kept = 0;
  for (size_t p = 0; p < same.depth.data.size(); ++p)
    if (same.depth.data[p] > 0) {
      ++kept;
      changed += std::abs(same.depth.data[p] - gt[i].data[p]) > 1e-3f * gt[i].data[p];
    }
  std::printf("view hypotheses: within 1%% of textured %.1f%% (%zu px took one), flipped normals "
              "%.1f%% (%zu); from the exact map %.1f%%, %zu of %zu px settled, %zu changed\n",
              100 * w_with, with.from_views, 100 * w_flip, flip.from_views, 100 * ceiling,
              st.settled, st.textured, changed);
  // (measured: 67.4% (19887), 13.5% (0); 72.2%, 13849 of 19200, 32)
  EXPECT_GT(ceiling, 0.6);
  EXPECT_GT(w_with, 0.9 * ceiling);
  EXPECT_GT(with.from_views, with.pixels / 2);
  EXPECT_EQ(flip.from_views, 0u);
  EXPECT_LT(w_flip, 0.5 * ceiling);
  EXPECT_GT(st.settled, a.within * 95 / 100);
  EXPECT_GT(kept, same.depth.data.size() / 2);
  EXPECT_LT(changed, kept / 100);
}

// The geometric pass given the photometric pass's costs (settled pixels not evaluated
// again) gives exactly the maps it gives without them, with fewer evaluations.
TEST(PatchMatch, GeometricPassWithCarriedCostsIsTheSame) {
  const PlaneViews pv("pm_carried_costs");
  constexpr int i = PlaneViews::kRef;
  const StereoView ref = pv.Ref();
  const std::vector<StereoView> src = pv.Sources();
  PatchMatchOptions po;
  const DepthNormalMap photo = RunPatchMatch(ref, src, pv.DepthMin(), pv.DepthMax(), po, 3);
  std::vector<const ImageF32*> depths;
  for (const auto& s : pv.sel.sources[i]) depths.push_back(&pv.depth[s.view]);
  PatchMatchStats plain, carried;
  const DepthNormalMap a = RunPatchMatchGeometric(ref, src, depths, {}, photo.depth, photo.normal,
                                                  pv.DepthMin(), pv.DepthMax(), po, 3, &plain);
  const DepthNormalMap b =
      RunPatchMatchGeometric(ref, src, depths, {}, photo.depth, photo.normal, pv.DepthMin(),
                             pv.DepthMax(), po, 3, &carried, nullptr, &photo.cost);
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_EQ(a.normal.data, b.normal.data);
  EXPECT_EQ(a.cost.data, b.cost.data);
  EXPECT_EQ(plain.settled, carried.settled);
  EXPECT_GT(carried.settled, plain.pixels / 4);
  EXPECT_EQ(plain.textured, carried.textured);
  EXPECT_EQ(plain.estimated, carried.estimated);
  // One evaluation saved per settled pixel (but the few settled from a random start).
  EXPECT_LE(carried.hypotheses + carried.settled, plain.hypotheses + plain.settled / 100);
  EXPECT_LT(carried.hypotheses, plain.hypotheses);
  // A cost map of another size is refused.
  const ImageF32 small(8, 8, 1, 0.f);
  EXPECT_THROW(RunPatchMatchGeometric(ref, src, depths, {}, photo.depth, photo.normal,
                                      pv.DepthMin(), pv.DepthMax(), po, 3, nullptr, nullptr, &small),
               std::exception);
}

// Sources per tile: with every tile's mask naming one source, PatchMatch (two levels) gives
// exactly the map it gives with that source alone (every random draw is keyed by pixel, so
// only the sources can differ); a mask naming no source, or one the pool does not have, is
// refused.
TEST(PatchMatch, TilesMatchWithTheirSourcesOnly) {
  const PlaneViews pv("pm_tiles");
  std::vector<GreyPyramid> pyr;
  for (const auto& rgb : pv.rgb) pyr.push_back(MakeGreyPyramid(rgb, 2));
  const int i = PlaneViews::kRef;
  const StereoView ref{&pyr[i], pv.d.camera, pv.d.views[i].cam_from_world};
  std::vector<StereoView> src;
  for (const auto& s : pv.sel.sources[i])
    src.push_back({&pyr[s.view], pv.d.camera, pv.d.views[s.view].cam_from_world});
  ASSERT_EQ(src.size(), 2u);
  PatchMatchOptions po;
  po.num_levels = 2;
  SourceTiles tiles;
  tiles.pool = 2;
  tiles.tile_px = 16;
  tiles.cols = 10;
  tiles.rows = 8;
  for (int k = 0; k < 2; ++k) {
    tiles.masks.assign(80, 1u << k);
    const DepthNormalMap tiled =
        RunPatchMatch(ref, src, pv.DepthMin(), pv.DepthMax(), po, 7, nullptr, 0, &tiles);
    const DepthNormalMap alone =
        RunPatchMatch(ref, {src[k]}, pv.DepthMin(), pv.DepthMax(), po, 7);
    size_t estimated = 0;
    for (float z : alone.depth.data) estimated += z > 0;
    EXPECT_GT(estimated, alone.depth.data.size() / 3) << k;
    EXPECT_EQ(tiled.depth.data, alone.depth.data) << "source " << k;
    EXPECT_EQ(tiled.normal.data, alone.normal.data) << "source " << k;
  }
  // Both sources everywhere: as without tiles.
  tiles.masks.assign(80, 3u);
  EXPECT_EQ(RunPatchMatch(ref, src, pv.DepthMin(), pv.DepthMax(), po, 7, nullptr, 0, &tiles).depth.data,
            RunPatchMatch(ref, src, pv.DepthMin(), pv.DepthMax(), po, 7).depth.data);
  tiles.masks[5] = 0;
  EXPECT_THROW(RunPatchMatch(ref, src, pv.DepthMin(), pv.DepthMax(), po, 7, nullptr, 0, &tiles), Error);
  tiles.masks[5] = 4u;
  EXPECT_THROW(RunPatchMatch(ref, src, pv.DepthMin(), pv.DepthMax(), po, 7, nullptr, 0, &tiles), Error);
}

TEST(PatchMatch, LevelsAndPyramid) {
  PatchMatchOptions o;
  EXPECT_EQ(PatchMatchLevels(1500, 1000, o), 4);  // 1500, 750, 375, 187
  EXPECT_EQ(PatchMatchLevels(320, 240, o), 2);    // 320, 160
  EXPECT_EQ(PatchMatchLevels(300, 200, o), 1);
  o.num_levels = 3;
  EXPECT_EQ(PatchMatchLevels(320, 240, o), 3);
  ImageRgb8 img(101, 51);
  for (size_t k = 0; k < img.data.size(); ++k) img.data[k] = static_cast<uint8_t>(k * 37 % 251);
  const GreyPyramid p = MakeGreyPyramid(img, 3);
  ASSERT_EQ(p.levels.size(), 3u);
  EXPECT_EQ(p.levels[1].width, 51);
  EXPECT_EQ(p.levels[1].height, 26);
  EXPECT_EQ(p.levels[2].width, 26);
  EXPECT_EQ(p.quads.size(), 3u);
  EXPECT_EQ(p.quads[2].size(), 26u * 13u);
  for (float g : p.levels[0].data) ASSERT_TRUE(g >= 0 && g <= 1);
}

}  // namespace
}  // namespace offsite
