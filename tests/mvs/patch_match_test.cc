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

// The geometric pass from no start at all (every pixel random, a single level): against the
// sources' exact depth maps its reprojection term must steer the search to the plane better
// than the same sweeps with nothing to agree with (every source's error maximal, the term a
// constant); with the source maps moved 5% away along their rays it must follow them off the
// exact depth (a wrong transform or a term without effect would not).
TEST(PatchMatch, GeometricPassPullsTowardsTheSourcesDepth) {
  Eigen::Vector3d normal;
  constexpr int kWidth = 160, kHeight = 120;
  const MvsDataset d = TiltedPlaneDataset(15, kWidth, kHeight, 3, "pm_geometric", &normal);
  const ViewSelection sel = SelectViews(d, ViewSelectionOptions());
  std::vector<GreyPyramid> pyr;
  std::vector<ImageRgb8> rgb;
  std::vector<ImageF32> gt;
  for (const auto& view : d.views) {
    rgb.push_back(LoadViewImage(d, view));
    pyr.push_back(MakeGreyPyramid(rgb.back(), 1));
    gt.push_back(*LoadGroundTruthDepth(d, view));
    ASSERT_EQ(gt.back().width, kWidth);
  }
  const int i = 1;
  StereoView ref{&pyr[i], d.camera, d.views[i].cam_from_world};
  std::vector<StereoView> src;
  std::vector<const ImageF32*> exact, none;
  std::vector<ImageF32> moved;
  moved.reserve(sel.sources[i].size());
  for (const auto& s : sel.sources[i]) {
    src.push_back({&pyr[s.view], d.camera, d.views[s.view].cam_from_world});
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
  const ImageF32 no_depth(kWidth, kHeight, 1, 0.f), no_normal(kWidth, kHeight, 3, 0.f);
  auto within = [&](const std::vector<const ImageF32*>& depths, double* est) {
    PatchMatchStats st;
    const DepthNormalMap m = RunPatchMatchGeometric(ref, src, depths, no_depth, no_normal,
                                                    sel.depth_min_m[i], sel.depth_max_m[i], po, 3, &st);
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
  ImageF32 start_normal(kWidth, kHeight, 3, 0.f);
  Eigen::Vector3d n_cam = d.views[i].cam_from_world.linear() * normal;
  if (n_cam.z() > 0) n_cam = -n_cam;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      for (int c = 0; c < 3; ++c) start_normal.At(x, y, c) = static_cast<float>(n_cam[c]);
  const DepthNormalMap same = RunPatchMatchGeometric(ref, src, exact, gt[i], start_normal,
                                                     sel.depth_min_m[i], sel.depth_max_m[i], po, 3);
  size_t kept = 0, changed = 0;
  for (size_t p = 0; p < same.depth.data.size(); ++p) {
    if (same.depth.data[p] <= 0) continue;
    ++kept;
    changed += same.depth.data[p] != gt[i].data[p];
  }
  EXPECT_GT(kept, same.depth.data.size() / 2);
  EXPECT_EQ(changed, 0u);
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
