#include "core/flight_time.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/camera.h"

namespace offsite {
namespace {

FlightTimeOptions Simple() {
  FlightTimeOptions o;
  o.speed_mps = 5;
  o.accel_mps2 = 1;
  o.climb_mps = 2;
  o.descent_mps = 1;
  o.hover_s = 3;
  o.yaw_rate_dps = 30;
  o.gimbal_rate_dps = 10;
  return o;
}

TEST(FlightTime, TrapezoidMatchesHandComputedProfiles) {
  // 100 m at 5 m/s, 1 m/s^2: 5 s up (12.5 m), 75 m cruise (15 s), 5 s down: 25 s.
  EXPECT_NEAR(TrapezoidTime(100, 5, 1), 25.0, 1e-12);
  // 25 m is exactly the ramp distance: triangle to 5 m/s, 10 s either way.
  EXPECT_NEAR(TrapezoidTime(25, 5, 1), 10.0, 1e-12);
  // 9 m never reaches cruise: peak 3 m/s, 3 s up, 3 s down.
  EXPECT_NEAR(TrapezoidTime(9, 5, 1), 6.0, 1e-12);
  EXPECT_EQ(TrapezoidTime(0, 5, 1), 0.0);
}

TEST(FlightTime, CornersStopUnlessNearlyStraight) {
  const FlightTimeOptions o = Simple();
  int stops = 0;
  // An L: two 100 m runs, each rest to rest.
  const double l_shape = PolylineTime({{0, 0, 50}, {100, 0, 50}, {100, 100, 50}}, o, &stops);
  EXPECT_EQ(stops, 2);
  EXPECT_NEAR(l_shape, 50.0, 1e-9);
  // A 5 degree kink is flown through: one run of 200 m = 40 + 5 s.
  const double a = DegToRad(5);
  const double kinked =
      PolylineTime({{0, 0, 50}, {100, 0, 50}, {100 + 100 * std::cos(a), 100 * std::sin(a), 50}}, o,
                   &stops);
  EXPECT_EQ(stops, 1);
  EXPECT_NEAR(kinked, 45.0, 1e-9);
  // Repeated points neither stop nor add time.
  EXPECT_NEAR(PolylineTime({{0, 0, 50}, {50, 0, 50}, {50, 0, 50}, {100, 0, 50}}, o, &stops), 25.0,
              1e-9);
  EXPECT_EQ(stops, 1);
}

TEST(FlightTime, VerticalRatesLimitClimbAndDescent) {
  const FlightTimeOptions o = Simple();
  // Straight up 40 m at 2 m/s: 20 s + 2 s of ramps.
  EXPECT_NEAR(PolylineTime({{0, 0, 0}, {0, 0, 40}}, o), 40.0 / 2 + 2.0 / 1, 1e-9);
  // Straight down 40 m at 1 m/s: 40 s + 1 s.
  EXPECT_NEAR(PolylineTime({{0, 0, 40}, {0, 0, 0}}, o), 41.0, 1e-9);
  // A 45-degree climb: vertical rate 2 m/s caps the speed at 2 * sqrt(2).
  const double v = 2 * std::sqrt(2.0);
  EXPECT_NEAR(PolylineTime({{0, 0, 0}, {100, 0, 100}}, o), std::sqrt(2.0) * 100 / v + v / 1, 1e-9);
}

TEST(FlightTime, RotationTakesTheShorterWayAndTheSlowerAxis) {
  const FlightTimeOptions o = Simple();
  // 350 -> 10 deg is 20 deg of yaw (0.667 s); 30 deg of gimbal at 10 deg/s is 3 s.
  EXPECT_NEAR(RotationTime(DegToRad(350), DegToRad(-60), DegToRad(10), DegToRad(-30), o), 3.0, 1e-9);
  EXPECT_NEAR(RotationTime(DegToRad(350), 0, DegToRad(10), 0, o), 20.0 / 30, 1e-9);
  EXPECT_NEAR(RotationTime(0, 0, DegToRad(180), 0, o), 6.0, 1e-9);
}

TEST(FlightTime, PlanTotalsLegsAndHovers) {
  FlightTimeOptions o = Simple();
  std::vector<View> views(3);
  for (int i = 0; i < 3; ++i) views[i].id = 10 + i;
  views[0].position = {0, 0, 50};
  views[1].position = {100, 0, 50};
  views[2].position = {100, 100, 50};
  views[0].yaw_rad = 0;
  views[1].yaw_rad = DegToRad(90);   // 90 deg of yaw: 3 s, hidden by the 25 s leg
  views[2].pitch_rad = DegToRad(-90);  // and 90 deg of gimbal: 9 s
  FlightPath path;
  path.order = {10, 11, 12};
  path.legs.push_back({10, 11, {views[0].position, views[1].position}, 100});
  // The second leg goes over something: up 20 m, across, down.
  path.legs.push_back({11, 12,
                       {views[1].position, {100, 0, 70}, {100, 100, 70}, views[2].position},
                       140});
  FlightTimeResult r = EstimateFlightTime(views, path, o);
  ASSERT_EQ(r.legs.size(), 2u);
  EXPECT_NEAR(r.legs[0].time_s, 25.0, 1e-9);
  EXPECT_EQ(r.legs[1].stops, 3);
  const double up = 20.0 / 2 + 2.0, across = 25.0, down = 20.0 / 1 + 1.0;
  EXPECT_NEAR(r.legs[1].motion_s, up + across + down, 1e-9);
  EXPECT_NEAR(r.legs[1].length_m, 140, 1e-9);
  EXPECT_EQ(r.num_photos, 3);
  EXPECT_NEAR(r.total_s, 25.0 + up + across + down + 3 * 3.0, 1e-9);
  // Without overlap the rotations add up: 3 s and max(3 s yaw back, 9 s gimbal).
  o.rotate_while_moving = false;
  r = EstimateFlightTime(views, path, o);
  EXPECT_NEAR(r.total_s, 25.0 + 3.0 + up + across + down + 9.0 + 9.0, 1e-9);
}

TEST(FlightTime, RejectsBadOptionsAndUnknownViews) {
  FlightTimeOptions o;
  o.speed_mps = 0;
  EXPECT_FALSE(o.Check());
  EXPECT_THROW(FlightTimeOptions::FromJson(Json{{"speed_mps", 5}, {"sped", 1}}, "t"), Error);
  EXPECT_THROW(FlightTimeOptions::FromJson(Json{{"accel_mps2", -1}}, "t"), Error);
  const FlightTimeOptions p = FlightTimeOptions::FromJson(Json{{"hover_s", 1.5}}, "t");
  EXPECT_EQ(p.hover_s, 1.5);
  EXPECT_EQ(p.speed_mps, FlightTimeOptions().speed_mps);
  std::vector<View> views(1);
  FlightPath path;
  path.order = {0, 7};
  path.legs.push_back({0, 7, {{0, 0, 0}, {1, 0, 0}}, 1});
  EXPECT_THROW(EstimateFlightTime(views, path), Error);
}

}  // namespace
}  // namespace offsite
