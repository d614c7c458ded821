#include "planner/visibility.h"

#include <gtest/gtest.h>

#include <cmath>

#include "planner/reconstructability.h"
#include "test_scenes.h"

namespace offsite {
namespace {

View LookingAt(int id, const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
  View v;
  v.id = id;
  v.position = position;
  YawPitchFromDirection(target - position, &v.yaw_rad, &v.pitch_rad);
  return v;
}

TEST(Visibility, BoxOccludesASampleAndEq4DropsLonelyViews) {
  Proxy p = testing::EmptyProxy(100);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(-5, 5, 5, 15, 0, 25)}));
  const RayCaster caster(ProxySurfaceMesh(p));
  const PinholeCamera cam = PinholeCamera::FromOptions(CameraOptions());
  SurfaceSample s;
  s.position = {0, 0, 0};
  s.normal = {0, 0, 1};
  s.label = SurfaceLabel::kGround;
  const Eigen::Vector3d o = s.position;
  std::vector<View> views = {
      LookingAt(0, {0, -20, 30}, o),   // visible
      LookingAt(1, {0, 12, 30}, o),    // behind the box: occluded
      LookingAt(2, {8, -18, 30}, o),   // visible, pairs with view 0
      LookingAt(3, {0, 0, 100}, o),    // beyond d_max = 60
      LookingAt(4, {0, -20, 30}, {0, -60, 30}),  // looking away: outside the image
  };
  const VisibilityModel m = VisibilityModel::Build({s}, views, cam, caster, 60.0, VisibilityOptions(), 1);
  ASSERT_EQ(m.num_samples(), 1u);
  ASSERT_EQ(m.SampleSize(0), 2u);
  EXPECT_EQ(m.EntryView(m.SampleBegin(0)), 0u);
  EXPECT_EQ(m.EntryView(m.SampleBegin(0) + 1), 2u);
  EXPECT_EQ(m.stats().occluded, 1u);
  EXPECT_EQ(m.stats().outside_image, 1u);
  EXPECT_EQ(m.ViewSize(1), 0u);
  EXPECT_EQ(m.ViewSize(0), 1u);
  // The stored q is the pair's value from the formula.
  const double q = PairReconstructability(s.position, s.normal, views[0].position, views[2].position, 60.0);
  EXPECT_GT(q, 0.0);
  EXPECT_NEAR(m.QRow(m.SampleBegin(0))[1], q, 1e-6);
  EXPECT_EQ(m.QRow(m.SampleBegin(0))[0], 0.0f);

  // Without the box, view 1 sees the sample too.
  const RayCaster open(ProxySurfaceMesh(testing::EmptyProxy(100)));
  const VisibilityModel m2 = VisibilityModel::Build({s}, views, cam, open, 60.0, VisibilityOptions(), 1);
  EXPECT_EQ(m2.stats().occluded, 0u);
  EXPECT_EQ(m2.SampleSize(0), 3u);

  // Two views 40 deg off the normal on opposite sides: 80 deg parallax, q = 0 for the only
  // pair, so Eq. 4 sets delta = 0 for both.
  std::vector<View> wide = {
      LookingAt(0, 30 * Eigen::Vector3d(std::sin(DegToRad(40)), 0, std::cos(DegToRad(40))), o),
      LookingAt(1, 30 * Eigen::Vector3d(-std::sin(DegToRad(40)), 0, std::cos(DegToRad(40))), o)};
  const VisibilityModel m3 = VisibilityModel::Build({s}, wide, cam, open, 60.0, VisibilityOptions(), 1);
  EXPECT_EQ(m3.stats().visible, 2u);
  EXPECT_EQ(m3.stats().removed_eq4, 2u);
  EXPECT_EQ(m3.SampleSize(0), 0u);
  EXPECT_EQ(m3.stats().unseen_samples, 1u);
}

TEST(Visibility, SameModelWhateverTheThreadCount) {
  const Proxy p = testing::SmallTown();
  const TriangleMesh mesh = ProxySurfaceMesh(p);
  const RayCaster caster(mesh);
  const PinholeCamera cam = PinholeCamera::FromOptions(CameraOptions());
  std::vector<SurfaceSample> samples;
  for (int i = 0; i < 200; ++i) {
    SurfaceSample s;
    s.position = {-70.0 + i * 0.7, 60.0 - i * 0.2, 0.0};
    samples.push_back(s);
  }
  std::vector<View> views;
  for (int i = 0; i < 80; ++i)
    views.push_back(LookingAt(i, {-70.0 + i * 1.8, 55.0 - i * 0.5, 30.0 + (i % 5)}, {-70.0 + i * 1.8, 50 - i * 0.5, 0}));
  const VisibilityModel a = VisibilityModel::Build(samples, views, cam, caster, 60.0, VisibilityOptions(), 1);
  const VisibilityModel b = VisibilityModel::Build(samples, views, cam, caster, 60.0, VisibilityOptions(), 2);
  ASSERT_EQ(a.num_entries(), b.num_entries());
  ASSERT_GT(a.num_entries(), 100u);
  for (uint32_t e = 0; e < a.num_entries(); ++e) {
    ASSERT_EQ(a.EntryView(e), b.EntryView(e));
    const uint32_t s = a.EntrySample(e);
    for (uint32_t j = 0; j < a.SampleSize(s); ++j) ASSERT_EQ(a.QRow(e)[j], b.QRow(e)[j]);
  }
}

}  // namespace
}  // namespace offsite
