// Source-view selection and depth ranges from the poses, and the strict options.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/image.h"
#include "mvs/mvs_dataset.h"
#include "mvs/mvs_options.h"
#include "mvs/synthetic_render.h"
#include "mvs/view_selection.h"

namespace offsite {
namespace {

std::string TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("offsite_mvs_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

TEST(ViewSelection, ParallaxWeightIsTheReconstructabilityWeighting) {
  // w1 * w3 with k1 = 32, a1 = pi/16, k3 = 8, a3 = pi/4.
  const double a = DegToRad(20);
  const double w1 = 1 / (1 + std::exp(-32 * (a - kPi / 16)));
  const double w3 = 1 - 1 / (1 + std::exp(-8 * (a - kPi / 4)));
  EXPECT_NEAR(ParallaxWeight(a), w1 * w3, 1e-12);
  EXPECT_LT(ParallaxWeight(DegToRad(2)), 0.01);
  EXPECT_LT(ParallaxWeight(DegToRad(80)), 0.05);
  EXPECT_GT(ParallaxWeight(DegToRad(20)), 0.8);
}

TEST(ViewSelection, SourcesAndDepthRangesOnTheSyntheticGrid) {
  const std::string dir = TempDir("viewsel");
  SyntheticRenderOptions ro;
  ro.width_px = 64;  // geometry only: tiny images
  ro.height_px = 48;
  ro.supersampling = 1;
  WriteSyntheticRender(dir, ro);
  const MvsDataset d = ReadMvsDataset(dir, 0);
  ASSERT_EQ(d.views.size(), 8u);
  ASSERT_TRUE(d.scene_bounds.has_value());
  ViewSelectionOptions o;
  o.num_sources = 3;
  const ViewSelection sel = SelectViews(d, o, 0, 0, 6);
  EXPECT_EQ(sel.depth_range_source, "render.json bounds");
  EXPECT_EQ(sel.views_without_sources, 0);
  for (size_t i = 0; i < d.views.size(); ++i) {
    ASSERT_EQ(sel.sources[i].size(), 6u) << "keep_at_least = 6";
    for (size_t k = 0; k + 1 < sel.sources[i].size(); ++k)
      EXPECT_GE(sel.sources[i][k].score, sel.sources[i][k + 1].score);
    for (const auto& s : sel.sources[i]) {
      EXPECT_NE(s.view, static_cast<int>(i));
      EXPECT_GT(s.shared_fraction, 0.3);
    }
    // The exact depths lie inside the range.
    const ImageF32 gt = ReadPfm(dir + "/depth/" + d.views[i].stem + ".pfm");
    float lo = 1e30f, hi = 0;
    for (float v : gt.data)
      if (v > 0) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    EXPECT_LE(sel.depth_min_m[i], lo * (1 + 1e-5));
    EXPECT_GE(sel.depth_max_m[i], hi * (1 - 1e-5));
    EXPECT_LT(sel.depth_max_m[i] / sel.depth_min_m[i], 20.0);
  }
  // The best source of a grid camera is not its mirror image across the scene (that one
  // sees the scene from the other side at a large angle) but one nearby with parallax.
  const Eigen::Vector3d c0 = d.views[0].Center();
  const Eigen::Vector3d c_best = d.views[sel.sources[0][0].view].Center();
  EXPECT_LT((c_best - c0).norm(), 20.0);
  EXPECT_GT(sel.sources[0][0].median_parallax_deg, 5.0);

  // Without bounds, the depths where the optical axes meet stand in for them.
  std::filesystem::remove(dir + "/render.json");
  const MvsDataset d2 = ReadMvsDataset(dir, 0);
  const ViewSelection sel2 = SelectViews(d2, o);
  EXPECT_EQ(sel2.depth_range_source, "poses");
  EXPECT_EQ(sel2.views_without_sources, 0);
  // A given range wins.
  const ViewSelection sel3 = SelectViews(d2, o, 10, 100);
  EXPECT_EQ(sel3.depth_range_source, "options");
  EXPECT_DOUBLE_EQ(sel3.depth_min_m[0], 10);
}

TEST(MvsOptions, StrictJsonAndRoundTrip) {
  MvsOptions o;
  o.max_image_size_px = 800;
  o.patch_match.top_k = 3;
  o.fusion.min_views = 4;
  o.patch_match.geometric_iterations = 3;
  o.patch_match.geometric_weight = 0.5;
  o.patch_match.geometric_max_error_px = 2;
  const MvsOptions back = MvsOptions::FromJson(o.ToJson(), "x.json", MvsOptions());
  EXPECT_EQ(back.ToJson(), o.ToJson());
  EXPECT_THROW(MvsOptions::FromJson(Json::parse(R"({"patch_match": {"top_kk": 2}})"), "x.json",
                                    MvsOptions()),
               Error);
  try {
    MvsOptions::FromJson(Json::parse(R"({"fusion": {"min_view": 2}})"), "opts.json", MvsOptions());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_view"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("opts.json"), std::string::npos);
  }
  EXPECT_THROW(MvsOptions::FromJson(Json::parse(R"({"depth_min_m": 5})"), "x", MvsOptions()), Error);
  EXPECT_THROW(MvsOptions::FromJson(Json::parse(R"({"patch_match": {"max_cost": 3}})"), "x", MvsOptions()),
               Error);
  EXPECT_THROW(MvsOptions::FromJson(Json::parse(R"({"threads": "two"})"), "x", MvsOptions()), Error);
  EXPECT_THROW(MvsOptions::FromJson(Json::parse(R"({"patch_match": {"geometric_iterations": -1}})"),
                                    "x", MvsOptions()),
               Error);
  EXPECT_THROW(MvsOptions::FromJson(Json::parse(R"({"patch_match": {"geometric_max_error_px": 0}})"),
                                    "x", MvsOptions()),
               Error);
}

TEST(MvsDataset, ScaledCameraKeepsTheFieldOfView) {
  PinholeCamera c;
  c.width = 1500;
  c.height = 1000;
  c.fx = c.fy = 1250;
  c.cx = 750;
  c.cy = 500;
  const PinholeCamera s = ScaledCamera(c, 600);
  EXPECT_EQ(s.width, 600);
  EXPECT_EQ(s.height, 400);
  EXPECT_DOUBLE_EQ(s.fx, 500);
  EXPECT_DOUBLE_EQ(s.cx, 300);
  EXPECT_NEAR(s.HorizontalFovRad(), c.HorizontalFovRad(), 1e-12);
  EXPECT_EQ(ScaledCamera(c, 0).width, 1500);
  EXPECT_EQ(ScaledCamera(c, 2000).width, 1500);
}

}  // namespace
}  // namespace offsite
