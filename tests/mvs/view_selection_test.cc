// Source-view selection and depth ranges from the poses and again from first-pass depth
// maps, and the strict options.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "core/image.h"
#include "mvs/mvs_dataset.h"
#include "mvs/mvs_options.h"
#include "mvs/synthetic_render.h"
#include "mvs/view_selection.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

std::string TempDir(const std::string& name) { return testing_dirs::FreshTestDir("mvs_" + name); }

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

TEST(ViewSelection, NadirGridFromThePosesAloneFindsItsNeighbours) {
  // A nadir lawnmower grid 47 m above the ground at 70% overlap (spacing 0.3 times the
  // footprint), as `offsite plan --planner nadir` flies it, with neither bounds nor points:
  // the axes are parallel, so the range comes from the ground plane alone. Every view must
  // find its neighbours along and across the line (probe points spread over the depth span,
  // not crowded near the camera, where no neighbour sees).
  MvsDataset d;
  d.camera = PinholeCamera::FromOptions(CameraOptions{30, 36, 600, 400});
  d.native_camera = d.camera;
  const double alt = 47, w = alt * 36 / 30, h = w * 400 / 600;  // footprint on the ground (m)
  Eigen::Matrix3d down;                                         // camera x = east, z = down
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      MvsView v;
      v.index = static_cast<int>(d.views.size());
      v.image_id = v.index + 1;
      v.name = v.stem = std::to_string(v.index);
      const Eigen::Vector3d centre(c * 0.3 * w, r * 0.3 * h, alt);
      v.cam_from_world.linear() = down.transpose();
      v.cam_from_world.translation() = -(down.transpose() * centre);
      d.views.push_back(v);
    }
  const ViewSelection sel = SelectViews(d, ViewSelectionOptions(), 0, 0, 0);
  EXPECT_EQ(sel.depth_range_source, "poses");
  EXPECT_EQ(sel.views_without_sources, 0);
  for (size_t i = 0; i < d.views.size(); ++i) {
    ASSERT_GE(sel.sources[i].size(), 2u) << "view " << i;
    // The best source is a direct neighbour (one spacing away), not a far corner.
    const double dist = (d.views[sel.sources[i][0].view].Center() - d.views[i].Center()).norm();
    EXPECT_LT(dist, 0.3 * w + 1e-6) << "view " << i;
    EXPECT_GE(sel.depth_max_m[i], alt) << "the range reaches the ground";
  }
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

// Three oblique views (pitch -60 deg, facing north) 10 m apart over the ground z = 0: the
// reference R (view 0) in the middle, the other two east and west of it, mirroring each
// other about R, so that the poses score them alike.
MvsDataset ThreeViewDataset() {
  MvsDataset d;
  d.dir = "three-views";
  d.camera.width = d.native_camera.width = 64;
  d.camera.height = d.native_camera.height = 48;
  d.camera.fx = d.camera.fy = 50;
  d.camera.cx = 32;
  d.camera.cy = 24;
  d.native_camera = d.camera;
  const double xs[3] = {0, 10, -10};
  for (int i = 0; i < 3; ++i) {
    MvsView v;
    v.index = i;
    v.image_id = i + 1;
    v.name = "0000" + std::to_string(i) + ".png";
    v.stem = "0000" + std::to_string(i);
    v.cam_from_world = WorldFromCam(Eigen::Vector3d(xs[i], -29, 50), 0, DegToRad(-60)).inverse();
    d.views.push_back(v);
  }
  return d;
}

// Depth along the optical axis of the ground z = 0 at every pixel of view v, times `scale`
// (scale < 1: something nearer hides the ground).
ImageF32 GroundDepth(const MvsDataset& d, const MvsView& v, float scale) {
  ImageF32 m(d.camera.width, d.camera.height, 1, 0.f);
  const Eigen::Vector3d c = v.Center();
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const Eigen::Vector3d r = d.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5));
      const double dz = (v.WorldFromCamRotation() * r).z();
      if (dz < -1e-6) m.At(x, y) = scale * static_cast<float>(-c.z() / dz);
    }
  return m;
}

TEST(ViewSelection, ReselectionDropsAnOccludedSourceAndTightensTheRange) {
  const MvsDataset d = ThreeViewDataset();
  ViewSelectionOptions vo;
  vo.num_sources = 1;
  const ViewSelection pose = SelectViews(d, vo, 5, 500, 2);
  ASSERT_EQ(pose.sources[0].size(), 2u);
  // The poses alone cannot tell the two apart; the one they rank first, A, is the one that
  // sees an occluder (at half the ground's distance) everywhere, B sees the ground.
  EXPECT_NEAR(pose.sources[0][0].score, pose.sources[0][1].score, 1e-9);
  const int a = pose.sources[0][0].view, b = pose.sources[0][1].view;
  ASSERT_EQ(a + b, 3);
  std::vector<ImageF32> maps(3);
  maps[0] = GroundDepth(d, d.views[0], 1);
  maps[a] = GroundDepth(d, d.views[a], 0.5f);
  maps[b] = GroundDepth(d, d.views[b], 1);
  // R's map has gross outliers at every 7th pixel (3 m and 400 m), which agree with no one.
  float lo = 1e30f, hi = 0;
  for (size_t k = 0; k < maps[0].data.size(); ++k) {
    float& z = maps[0].data[k];
    if (!(z > 0)) continue;
    lo = std::min(lo, z);
    hi = std::max(hi, z);
    if (k % 7 == 0) z = (k % 14 == 0) ? 3.f : 400.f;
  }
  SourceReselectionOptions ro;
  ro.depth_percentile = 0;
  ro.depth_range_margin = 0.05;
  ro.cover_own_estimates = false;  // the range from the confirmed depths alone
  ReselectionStats st;
  const ViewSelection sel = ReselectViews(d, pose, maps, ro, 1, 2, &st);
  ASSERT_FALSE(sel.sources[0].empty());
  EXPECT_EQ(sel.sources[0][0].view, b) << "B, which sees the ground R sees";
  for (const SourceView& s : sel.sources[0]) EXPECT_NE(s.view, a) << "A is occluded";
  EXPECT_GT(sel.sources[0][0].shared_fraction, 0.5);
  EXPECT_GT(sel.sources[0][0].median_parallax_deg, 5.0);
  // The range holds the true ground depths of R and is far tighter than the outliers'.
  EXPECT_LE(sel.depth_min_m[0], lo);
  EXPECT_GE(sel.depth_max_m[0], hi);
  EXPECT_GT(sel.depth_min_m[0], 0.9 * lo);
  EXPECT_LT(sel.depth_max_m[0], 1.1 * hi);
  EXPECT_LT(sel.depth_max_m[0] / sel.depth_min_m[0], pose.depth_max_m[0] / pose.depth_min_m[0] / 10);
  // B keeps R (it agrees; A is occluded); A's points agree with no one: it keeps its pose
  // choice and range. Only R's source changed.
  EXPECT_EQ(sel.sources[b][0].view, 0);
  for (const SourceView& s : sel.sources[b]) EXPECT_NE(s.view, a);
  EXPECT_EQ(st.sources_changed, 1u);
  EXPECT_EQ(st.views_reselected, 2);
  EXPECT_EQ(st.views_kept, 1);
  EXPECT_EQ(sel.depth_min_m[a], pose.depth_min_m[a]);
  EXPECT_EQ(sel.sources[a][0].view, pose.sources[a][0].view);

  // A view without a first-pass map keeps its pose choice and range, and is no candidate.
  maps[b] = ImageF32();
  const ViewSelection sel2 = ReselectViews(d, pose, maps, ro, 1, 2, &st);
  EXPECT_EQ(sel2.depth_min_m[b], pose.depth_min_m[b]);
  ASSERT_EQ(sel2.sources[b].size(), pose.sources[b].size());
  EXPECT_EQ(sel2.sources[b][0].view, pose.sources[b][0].view);
  EXPECT_EQ(st.views_kept, 3) << "R now has no agreeing candidate either";
  EXPECT_EQ(sel2.depth_min_m[0], pose.depth_min_m[0]);
}

// R's map holds, in its lower quarter, a nearer surface (0.6 times the ground's depth) that
// no candidate confirms (they see the ground there): the range from the confirmed depths
// alone leaves it out; cover_own_estimates keeps it reachable, still bounded by R's own
// estimates.
TEST(ViewSelection, ReselectionRangeCanCoverUnconfirmedEstimates) {
  const MvsDataset d = ThreeViewDataset();
  ViewSelectionOptions vo;
  vo.num_sources = 1;
  const ViewSelection pose = SelectViews(d, vo, 5, 500, 2);
  std::vector<ImageF32> maps(3);
  for (int i = 0; i < 3; ++i) maps[i] = GroundDepth(d, d.views[i], 1);
  std::vector<float> near;
  float own_lo = 1e30f, own_hi = 0;
  for (int y = 0; y < maps[0].height; ++y)
    for (int x = 0; x < maps[0].width; ++x) {
      float& z = maps[0].At(x, y);
      if (!(z > 0)) continue;
      if (y >= maps[0].height * 3 / 4) {
        z *= 0.6f;
        near.push_back(z);
      }
      own_lo = std::min(own_lo, z);
      own_hi = std::max(own_hi, z);
    }
  ASSERT_FALSE(near.empty());
  auto share_inside = [&](const ViewSelection& s) {
    size_t in = 0;
    for (float z : near) in += z >= s.depth_min_m[0] && z <= s.depth_max_m[0];
    return static_cast<double>(in) / near.size();
  };
  SourceReselectionOptions ro;
  ro.depth_percentile = 0;
  ro.depth_range_margin = 0.05;
  ro.cover_own_estimates = false;
  const ViewSelection confirmed = ReselectViews(d, pose, maps, ro, 1, 2);
  EXPECT_LT(share_inside(confirmed), 0.1) << "the near surface is confirmed by no candidate";
  ro.cover_own_estimates = true;
  const ViewSelection covered = ReselectViews(d, pose, maps, ro, 1, 2);
  EXPECT_EQ(share_inside(covered), 1.0);
  EXPECT_LE(covered.depth_min_m[0], own_lo);
  EXPECT_GT(covered.depth_min_m[0], 0.9 * own_lo);
  EXPECT_LT(covered.depth_max_m[0], 1.1 * own_hi);
  EXPECT_EQ(covered.sources[0][0].view, confirmed.sources[0][0].view) << "same sources";
}

// The set-up of the two tests below: five oblique views in a row (R in the middle, four
// candidates 10 and 12 m east and west); three candidates see R's ground only left of its
// right quarter (x < 48 of 64 px), the fourth, B (returned), only in that quarter
// (elsewhere their maps show something nearer).
struct QuarterViews {
  MvsDataset d;
  ViewSelection pose;
  std::vector<ImageF32> maps;
  int b = 4;  // the view 12 m west
  QuarterViews() {
    d = ThreeViewDataset();
    for (double x : {12.0, -12.0}) {
      MvsView v = d.views[1];
      v.index = static_cast<int>(d.views.size());
      v.image_id = v.index + 1;
      v.name = "0000" + std::to_string(v.index) + ".png";
      v.stem = "0000" + std::to_string(v.index);
      v.cam_from_world = WorldFromCam(Eigen::Vector3d(x, -29, 50), 0, DegToRad(-60)).inverse();
      d.views.push_back(v);
    }
    ViewSelectionOptions vo;
    vo.num_sources = 3;
    pose = SelectViews(d, vo, 5, 500, 4);
    maps.resize(d.views.size());
    for (size_t i = 0; i < d.views.size(); ++i) maps[i] = GroundDepth(d, d.views[i], 1);
    const MvsView& r = d.views[0];
    for (int j = 1; j < 5; ++j)
      for (int y = 0; y < maps[j].height; ++y)
        for (int x = 0; x < maps[j].width; ++x) {
          float& z = maps[j].At(x, y);
          if (!(z > 0)) continue;
          const Eigen::Vector3d ray = d.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * z;
          const Eigen::Vector3d q = r.cam_from_world * (d.views[j].cam_from_world.inverse() * ray);
          const Eigen::Vector2d uv = d.camera.Project(q);
          const bool right_quarter = q.z() > 0 && d.camera.InImage(uv) && uv.x() >= 48;
          if (right_quarter == (j == b))
            b_kept += j == b;
          else
            z *= 0.5f;
        }
  }
  size_t b_kept = 0;  // pixels of B's map left showing R's right quarter
};

// QuarterViews: ranked by total score, the three sources are the three that see most, and
// R's right quarter has none; the greedy cover with coverage_target 2 takes the two best
// and then B, whose quarter adds more than a third view of ground already seen twice.
TEST(ViewSelection, CoverageTargetPicksTheSourceOfAnUncoveredPart) {
  const QuarterViews qv;
  const MvsDataset& d = qv.d;
  const ViewSelection& pose = qv.pose;
  const std::vector<ImageF32>& maps = qv.maps;
  const int b = qv.b;
  ASSERT_EQ(pose.sources[0].size(), 4u);
  ASSERT_GT(qv.b_kept, 50u);
  SourceReselectionOptions ro;
  ro.probe_step_px = 1;
  EXPECT_EQ(ro.coverage_target, 2) << "the default";
  ro.coverage_target = 0;
  const ViewSelection by_score = ReselectViews(d, pose, maps, ro, 3, 4);
  ASSERT_GE(by_score.sources[0].size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_NE(by_score.sources[0][k].view, b) << k;
  ro.coverage_target = 2;
  const ViewSelection covered = ReselectViews(d, pose, maps, ro, 3, 4);
  ASSERT_GE(covered.sources[0].size(), 4u);
  EXPECT_EQ(covered.sources[0][2].view, b) << "B is the third pick";
  std::set<int> first_two = {covered.sources[0][0].view, covered.sources[0][1].view};
  EXPECT_EQ(first_two.count(b), 0u);
  EXPECT_EQ(covered.sources[0][0].view, by_score.sources[0][0].view);
  EXPECT_EQ(covered.sources[0][1].view, by_score.sources[0][1].view);
  EXPECT_EQ(covered.sources[0][3].view, by_score.sources[0][2].view)
      << "the rest stay ranked by score";
  // A target of 1: after the best pick the other two add only their excess weight, B's
  // quarter more than that, so B is the second pick.
  ro.coverage_target = 1;
  const ViewSelection once = ReselectViews(d, pose, maps, ro, 3, 4);
  ASSERT_GE(once.sources[0].size(), 2u);
  EXPECT_EQ(once.sources[0][0].view, by_score.sources[0][0].view);
  EXPECT_EQ(once.sources[0][1].view, b);
}

// Sources per tile (QuarterViews, 8 px tiles, two sources per tile from a pool of all
// four): the tiles of R's last 8 columns, seen (with their half-tile margin) by B alone,
// match with B; tiles more than half a tile left of the quarter do not (their ground is
// seen by the three others, B adds nothing there). Without a pool there are no tiles.
TEST(ViewSelection, TilesTakeTheSourcesThatSeeThem) {
  const QuarterViews qv;
  SourceReselectionOptions ro;
  ro.probe_step_px = 1;
  ro.source_pool = 4;
  ro.tile_px = 8;
  const ViewSelection sel = ReselectViews(qv.d, qv.pose, qv.maps, ro, 2, 4);
  const SourceTiles* t = TilesOf(sel, 0);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->pool, 4);
  EXPECT_EQ(PatchMatchSourceCount(sel, 0, 2), 4);
  EXPECT_EQ(t->cols, 8);
  EXPECT_EQ(t->rows, 6);
  int b_slot = -1;
  for (int k = 0; k < 4; ++k)
    if (sel.sources[0][k].view == qv.b) b_slot = k;
  ASSERT_GE(b_slot, 0);
  const uint32_t b_bit = 1u << b_slot;
  for (int ty = 0; ty < t->rows; ++ty)
    for (int tx = 0; tx < t->cols; ++tx) {
      const uint32_t m = t->masks[ty * t->cols + tx];
      EXPECT_EQ(__builtin_popcount(m), 2) << tx << "," << ty;
      if (tx == 7 && ty < 5) {  // (B does not see the bottom corner)
        EXPECT_TRUE(m & b_bit) << "right quarter, row " << ty;
      } else if (tx <= 4) {
        EXPECT_FALSE(m & b_bit) << "left half, tile " << tx << "," << ty;
      }
    }

  EXPECT_EQ(t->At(63, 47), t->masks.back());
  EXPECT_EQ(t->At(-5, 100), t->masks[(t->rows - 1) * t->cols]);  // clamped into the image
  ro.source_pool = 0;
  const ViewSelection plain = ReselectViews(qv.d, qv.pose, qv.maps, ro, 2, 4);
  EXPECT_EQ(TilesOf(plain, 0), nullptr);
  EXPECT_EQ(PatchMatchSourceCount(plain, 0, 2), 2);
}

// From the poses alone the range's near end is axis_near_fraction times the 5th percentile
// of the depths where the optical axes meet.
TEST(ViewSelection, PoseRangeNearEndScalesWithAxisNearFraction) {
  const std::string dir = TempDir("viewsel_near");
  SyntheticRenderOptions ro;
  ro.width_px = 64;
  ro.height_px = 48;
  ro.supersampling = 1;
  WriteSyntheticRender(dir, ro);
  MvsDataset d = ReadMvsDataset(dir, 0);
  d.scene_bounds.reset();
  d.sparse_points.clear();
  ViewSelectionOptions o;
  o.axis_near_fraction = 0.5;
  const ViewSelection half = SelectViews(d, o, 0, 0);
  ASSERT_EQ(half.depth_range_source, "poses");
  o.axis_near_fraction = 0.25;
  const ViewSelection quarter = SelectViews(d, o, 0, 0);
  int halved = 0;
  for (size_t i = 0; i < d.views.size(); ++i) {
    ASSERT_GT(half.depth_min_m[i], 0);
    EXPECT_EQ(quarter.depth_max_m[i], half.depth_max_m[i]);
    const double r = quarter.depth_min_m[i] / half.depth_min_m[i];
    EXPECT_GE(r, 0.5 - 1e-9);
    EXPECT_LE(r, 1.0 + 1e-9);
    halved += std::abs(r - 0.5) < 1e-9;
  }
  EXPECT_GT(halved, 0);
  EXPECT_THROW(ViewSelectionOptions::FromJson(Json::parse(R"({"axis_near_fraction": 0})"), "x",
                                              ViewSelectionOptions()),
               Error);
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
  // The reselection's options.
  MvsOptions r;
  r.reselection.enabled = false;
  r.reselection.first_pass_level = 1;
  r.reselection.num_candidates = 17;
  r.reselection.depth_percentile = 0.05;
  r.reselection.cover_own_estimates = !r.reselection.cover_own_estimates;
  r.view_selection.axis_near_fraction = 0.3;
  EXPECT_EQ(MvsOptions::FromJson(r.ToJson(), "x", MvsOptions()).ToJson(), r.ToJson());
  for (const char* bad : {R"({"reselection": {"first_pass_level": -1}})",
                          R"({"reselection": {"num_candidates": 0}})",
                          R"({"reselection": {"depth_percentile": 0.5}})",
                          R"({"reselection": {"max_relative_depth_error": 0}})",
                          R"({"reselection": {"probe_step_px": 0}})",
                          R"({"reselection": {"candidates": 3}})"})
    EXPECT_THROW(MvsOptions::FromJson(Json::parse(bad), "x", MvsOptions()), Error) << bad;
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
