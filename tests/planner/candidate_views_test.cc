#include "planner/candidate_views.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/camera.h"
#include "test_scenes.h"

namespace offsite {
namespace {

NoFlyOptions SmallNoFly() {
  NoFlyOptions o;
  o.radius_m = 2.0;
  o.min_altitude_m = 2.0;
  return o;
}

TEST(CandidateViews, UnobstructedViewSitsAlongTheNormal) {
  Proxy p = testing::EmptyProxy(100);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 10, 10, 0, 10)}));
  const SafeZone zone(p, SmallNoFly());
  const RayCaster caster(ProxySurfaceMesh(p));
  SurfaceSample s;
  s.position = {10, 5, 5};
  s.normal = {1, 0, 0};
  const CandidateResult r = GenerateCandidateViews({s}, 30.0, zone, caster, CandidateOptions());
  ASSERT_EQ(r.views.size(), 1u);
  EXPECT_EQ(r.unrotated, 1u);
  EXPECT_NEAR((r.views[0].position - Eigen::Vector3d(40, 5, 5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(RadToDeg(r.views[0].pitch_rad), 0.0, 1e-9);   // level
  EXPECT_NEAR(RadToDeg(r.views[0].yaw_rad), -90.0, 1e-9);   // looking west, at the wall
  EXPECT_EQ(r.views[0].sample_id, 0);
}

TEST(CandidateViews, RotationTowardsZenithFreesAnOccludedCandidate) {
  Proxy p = testing::EmptyProxy(100);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 10, 10, 0, 10)}));
  p.buildings.push_back(testing::Building(2, {testing::BoxLayer(25, 0, 35, 10, 0, 40)}));
  const SafeZone zone(p, SmallNoFly());
  const RayCaster caster(ProxySurfaceMesh(p));
  SurfaceSample s;
  s.position = {10, 5, 5};
  s.normal = {1, 0, 0};
  // The straight-out position (40, 5, 5) is hidden behind building 2.
  const CandidateCheck first = CheckCandidatePosition(s, {40, 5, 5}, zone, caster, CandidateOptions());
  EXPECT_TRUE(first.occluded);
  const CandidateResult r = GenerateCandidateViews({s}, 30.0, zone, caster, CandidateOptions());
  ASSERT_EQ(r.views.size(), 1u);
  EXPECT_EQ(r.rotated, 1u);
  EXPECT_EQ(r.first_occluded, 1u);
  // Below 60 deg the sight line meets building 2; at 60 deg the view touches its no-fly zone
  // (x >= 23); 65 deg (13 steps of 5) is the first free position.
  EXPECT_EQ(r.rotation_steps[0], 13);
  const View& v = r.views[0];
  EXPECT_NEAR((v.position - s.position).norm(), 30.0, 1e-9);
  EXPECT_NEAR(v.position.y(), 5.0, 1e-9);  // stays in the vertical plane through the normal
  EXPECT_NEAR(RadToDeg(std::atan2(v.position.z() - 5, v.position.x() - 10)), 65.0, 1e-9);
  // The camera still looks at the sample.
  EXPECT_NEAR((v.Direction() - (s.position - v.position).normalized()).norm(), 0.0, 1e-9);
  EXPECT_TRUE(CheckCandidatePosition(s, v.position, zone, caster, CandidateOptions()).ok());
}

TEST(CandidateViews, DroppedWhenEvenStraightAboveFails) {
  Proxy p = testing::EmptyProxy(100);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 10, 10, 0, 50)}));
  p.buildings.push_back(testing::Building(2, {testing::BoxLayer(14, 0, 24, 10, 0, 50)}));
  const SafeZone zone(p, SmallNoFly());
  const RayCaster caster(ProxySurfaceMesh(p));
  SurfaceSample gap, open;
  gap.position = {12, 5, 0};  // ground in a 4 m gap: straight above is in both no-fly zones
  open.position = {60, 60, 0};
  const CandidateResult r = GenerateCandidateViews({gap, open}, 30.0, zone, caster, CandidateOptions());
  EXPECT_EQ(r.dropped, 1u);
  ASSERT_EQ(r.views.size(), 1u);
  EXPECT_EQ(r.views[0].sample_id, 1);
  EXPECT_NEAR(RadToDeg(r.views[0].pitch_rad), -90.0, 1e-9);  // nadir above a ground sample
}

TEST(CandidateViews, MinimumAltitudeLiftsLowWallViews) {
  Proxy p = testing::EmptyProxy(100);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 10, 10, 0, 10)}));
  NoFlyOptions nf;
  nf.radius_m = 2;
  nf.min_altitude_m = 20;
  const SafeZone zone(p, nf);
  const RayCaster caster(ProxySurfaceMesh(p));
  SurfaceSample s;
  s.position = {10, 5, 1};
  s.normal = {1, 0, 0};
  const CandidateResult r = GenerateCandidateViews({s}, 30.0, zone, caster, CandidateOptions());
  ASSERT_EQ(r.views.size(), 1u);
  EXPECT_EQ(r.first_below_altitude, 1u);
  EXPECT_GE(r.views[0].position.z(), 20.0);
  // asin(19 / 30) = 39.3 deg: the first 5-degree step at or above it is 40 deg.
  EXPECT_EQ(r.rotation_steps[0], 8);
}

TEST(CandidateViews, CeilingPullsViewsDownTheirSightLine) {
  Proxy p = testing::EmptyProxy(200);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 20, 20, 0, 60)}));
  NoFlyOptions nf = SmallNoFly();
  nf.max_altitude_m = 80;
  const SafeZone zone(p, nf);
  const RayCaster caster(ProxySurfaceMesh(p));
  SurfaceSample roof, wall, ground;
  roof.position = {10, 10, 60};  // straight above at 30 m would be at 90 m
  roof.normal = {0, 0, 1};
  wall.position = {20, 10, 58};  // level at 30 m: fine, under the ceiling
  wall.normal = {1, 0, 0};
  ground.position = {100, 100, 0};
  ground.normal = {0, 0, 1};
  const CandidateResult r = GenerateCandidateViews({roof, wall, ground}, 30.0, zone, caster,
                                                   CandidateOptions());
  ASSERT_EQ(r.views.size(), 3u);
  EXPECT_EQ(r.under_ceiling, 1u);
  // The roof's view: straight above the sample, at the ceiling, 20 m away instead of 30.
  EXPECT_NEAR((r.views[0].position - Eigen::Vector3d(10, 10, 80)).norm(), 0.0, 1e-5);
  EXPECT_LE(r.views[0].position.z(), 80.0);
  EXPECT_NEAR(RadToDeg(r.views[0].pitch_rad), -90.0, 1e-6);
  EXPECT_NEAR((r.views[1].position - Eigen::Vector3d(50, 10, 58)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.views[2].position.z(), 30.0, 1e-9);
  // Under a ceiling below the roof's own no-fly top (60 + 2), the roof has no view at all.
  nf.max_altitude_m = 61;
  const SafeZone low(p, nf);
  const CandidateResult none = GenerateCandidateViews({roof}, 30.0, low, caster, CandidateOptions());
  EXPECT_EQ(none.dropped, 1u);
  // And a sample above the ceiling fails as such.
  SurfaceSample top = roof;
  top.position.z() = 90;
  const CandidateCheck c = CheckCandidatePosition(top, {10, 10, 120}, zone, caster, CandidateOptions());
  EXPECT_TRUE(c.above_ceiling);
  EXPECT_FALSE(c.ok());
}

}  // namespace
}  // namespace offsite
