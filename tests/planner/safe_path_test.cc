#include "planner/safe_path.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/camera.h"
#include "core/flight_safety.h"
#include "core/random.h"
#include "planner/tour.h"
#include "test_scenes.h"

namespace offsite {
namespace {

NoFlyOptions Nofly(double r) {
  NoFlyOptions o;
  o.radius_m = r;
  return o;
}

TEST(SafeZone, CircumscribedOffsetContainsTheRoundOffset) {
  const Ring square = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 10), Vec2(0, 10)};
  const Ring out = CircumscribedOffset(square, 5.0);
  EXPECT_EQ(out.size(), 8u);  // two tangents per 90-degree corner
  Polygon poly{out, {}};
  for (int k = 0; k < 360; ++k) {
    const double a = DegToRad(k);
    EXPECT_TRUE(Contains(poly, Vec2(10, 10) + 4.999 * Vec2(std::cos(a), std::sin(a))) ||
                (std::cos(a) < 0 || std::sin(a) < 0));
  }
  // Every vertex is at least d from the square and every edge stays outside the round offset.
  Polygon sq{square, {}};
  for (size_t i = 0; i < out.size(); ++i) {
    const Vec2 a = out[i], b = out[(i + 1) % out.size()];
    for (int s = 0; s <= 20; ++s) EXPECT_GE(SignedDistance(sq, a + (b - a) * (s / 20.0)), 5.0 - 1e-9);
  }
}

TEST(SafeZone, PointAndSegmentQueries) {
  Proxy p = testing::EmptyProxy(200);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 10, 10, 0, 30)}));
  const SafeZone z(p, Nofly(5));
  EXPECT_TRUE(z.Contains({5, 5, 20}));
  EXPECT_TRUE(z.Contains({-4, 5, 34}));     // inside the dilation and below 30 + 5
  EXPECT_FALSE(z.Contains({-6, 5, 20}));
  EXPECT_FALSE(z.Contains({5, 5, 36}));
  EXPECT_TRUE(z.Contains({100, 100, 4}));   // below the minimum altitude (= r_b)
  EXPECT_FALSE(z.SegmentClear({-20, 5, 20}, {30, 5, 20}));
  EXPECT_TRUE(z.SegmentClear({-20, 5, 40}, {30, 5, 40}));
  EXPECT_TRUE(z.SegmentClear({-20, -20, 20}, {-20, 30, 20}));
  EXPECT_FALSE(z.SegmentClear({-20, 5, 25}, {5, 5, 40}));  // climbs into the top of the zone
  EXPECT_TRUE(z.SegmentClear({-20, 5, 20}, {5, 5, 50}));   // climbs past its edge
}

TEST(LegPlanner, GoesAroundOrOverAndStaysClear) {
  Proxy p = testing::EmptyProxy(300);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 10, 100, 0, 30)}));   // a long wall
  p.buildings.push_back(testing::Building(2, {testing::BoxLayer(40, 40, 60, 60, 0, 200)})); // a tall tower
  const NoFlyOptions nf = Nofly(5);
  const SafeZone z(p, nf);
  const LegPlanner planner(z);
  // Across the long low wall: over it is shorter than around.
  const SafeLeg over = planner.Plan({-20, 50, 20}, {30, 50, 20});
  EXPECT_FALSE(over.straight);
  EXPECT_GT(over.waypoints.size(), 2u);
  EXPECT_LT(over.length_m, 50 + 2 * 16 + 5);
  for (const auto& w : over.waypoints) EXPECT_FALSE(z.Contains(w));
  // Past the tall tower: around it.
  const SafeLeg around = planner.Plan({20, 50, 40}, {80, 50, 40});
  EXPECT_FALSE(around.straight);
  double top = 0;
  for (const auto& w : around.waypoints) top = std::max(top, w.z());
  EXPECT_LT(top, 100);
  EXPECT_LT(around.length_m, 100);
  // Independent check of both legs and random ones.
  std::vector<View> views;
  FlightPath path;
  Random rng(4);
  for (int i = 0; i < 60; ++i) {
    Eigen::Vector3d a;
    do {
      a = Eigen::Vector3d(rng.Uniform(-60, 120), rng.Uniform(-60, 160), rng.Uniform(6, 60));
    } while (z.Contains(a));
    View v;
    v.id = i;
    v.position = a;
    views.push_back(v);
  }
  for (int i = 0; i + 1 < 60; ++i) {
    const SafeLeg leg = planner.Plan(views[i].position, views[i + 1].position);
    double len = 0;
    for (size_t k = 0; k + 1 < leg.waypoints.size(); ++k) {
      EXPECT_TRUE(z.SegmentClear(leg.waypoints[k], leg.waypoints[k + 1]));
      len += (leg.waypoints[k + 1] - leg.waypoints[k]).norm();
    }
    EXPECT_NEAR(len, leg.length_m, 1e-9);
    EXPECT_GE(leg.length_m, (views[i].position - views[i + 1].position).norm() - 1e-9);
    path.legs.push_back({i, i + 1, leg.waypoints, leg.length_m});
    path.order.push_back(i);
  }
  path.legs.push_back({0, 1, over.waypoints, over.length_m});
  path.legs.push_back({0, 1, around.waypoints, around.length_m});
  const SafetyReport rep = CheckFlightSafety(p, nf, views, path);
  EXPECT_TRUE(rep.ok()) << rep.ToJson().dump();
}

TEST(LegPlanner, UnderACeilingGoesAroundWhatItWouldHaveCrossed) {
  Proxy p = testing::EmptyProxy(300);
  p.buildings.push_back(testing::Building(1, {testing::BoxLayer(0, 0, 10, 100, 0, 30)}));  // a long wall
  NoFlyOptions nf = Nofly(5);
  const SafeZone free_zone(p, nf);
  const SafeLeg over = LegPlanner(free_zone).Plan({-20, 50, 20}, {30, 50, 20});
  double top = 0;
  for (const auto& w : over.waypoints) top = std::max(top, w.z());
  EXPECT_GT(top, 35.0);  // without a ceiling the shortest way is over the wall
  nf.max_altitude_m = 34;  // under the zone's top (30 + 5): over is closed
  const SafeZone z(p, nf);
  EXPECT_TRUE(z.Contains({200, 200, 35}));
  EXPECT_FALSE(z.SegmentClear({-20, -20, 20}, {-20, 30, 40}));
  EXPECT_TRUE(z.SegmentClear({-20, -20, 20}, {-20, 30, 30}));
  const SafeLeg around = LegPlanner(z).Plan({-20, 50, 20}, {30, 50, 20});
  EXPECT_FALSE(around.straight);
  for (const auto& w : around.waypoints) EXPECT_LE(w.z(), 34.0);
  EXPECT_GT(around.length_m, over.length_m);
  std::vector<View> views(2);
  views[0].id = 0;
  views[0].position = {-20, 50, 20};
  views[1].id = 1;
  views[1].position = {30, 50, 20};
  FlightPath path;
  path.legs.push_back({0, 1, around.waypoints, around.length_m});
  EXPECT_TRUE(CheckFlightSafety(p, nf, views, path).ok());
  path.legs[0].waypoints = over.waypoints;  // the free route breaks the ceiling
  EXPECT_FALSE(CheckFlightSafety(p, nf, views, path).ok());
}

TEST(Tour, ClosedTourThroughViewsIsSafeAndBounded) {
  const Proxy p = testing::SmallTown();
  const NoFlyOptions nf = Nofly(5);
  const SafeZone z(p, nf);
  Random rng(8);
  std::vector<View> views;
  while (views.size() < 60) {
    View v;
    v.position = Eigen::Vector3d(rng.Uniform(-80, 80), rng.Uniform(-80, 80), rng.Uniform(6, 50));
    if (z.Contains(v.position)) continue;
    v.id = 100 + static_cast<int>(views.size());
    YawPitchFromDirection(Eigen::Vector3d(rng.Normal(), rng.Normal(), -1), &v.yaw_rad, &v.pitch_rad);
    views.push_back(v);
  }
  const TourResult t = PlanTour(views, z, TourOptions(), 3, 2);
  ASSERT_EQ(t.path.order.size(), views.size());
  ASSERT_EQ(t.path.legs.size(), views.size());
  EXPECT_TRUE(t.path.closed);
  EXPECT_GT(t.routed_legs + t.routed_edges, 0u);
  EXPECT_TRUE(t.bound_computed);
  EXPECT_LE(t.lower_bound, t.tour_cost + 1e-6);
  EXPECT_LT(t.gap, 0.10);
  double len = 0;
  for (const auto& leg : t.path.legs) len += leg.length_m;
  EXPECT_NEAR(len, t.length_m, 1e-6);
  EXPECT_TRUE(CheckFlightSafety(p, nf, views, t.path).ok());
  // Legs chain through the order and return to the start.
  for (size_t i = 0; i < t.path.legs.size(); ++i) {
    EXPECT_EQ(t.path.legs[i].from_view, t.path.order[i]);
    EXPECT_EQ(t.path.legs[i].to_view, t.path.order[(i + 1) % t.path.order.size()]);
  }
}

}  // namespace
}  // namespace offsite
