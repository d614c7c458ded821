#include "core/flight_safety.h"

#include <gtest/gtest.h>

namespace offsite {
namespace {

Proxy OneBox() {
  Proxy p;
  p.roi.min = Vec2(-100, -100);
  p.roi.max = Vec2(100, 100);
  ProxyBuilding b;
  b.id = 3;
  b.layers.push_back({Polygon{{Vec2(0, 0), Vec2(10, 0), Vec2(10, 10), Vec2(0, 10)}, {}}, 0, 20});
  p.buildings.push_back(b);
  return p;
}

TEST(FlightSafety, ClearanceIsTheDistanceToTheDilatedPrism) {
  const Proxy p = OneBox();
  NoFlyOptions o;
  o.radius_m = 5;
  int who;
  EXPECT_NEAR(NoFlyClearance(p, o, {20, 5, 12}, &who), 5, 1e-9);  // 10 m from wall, r = 5
  EXPECT_EQ(who, 3);
  EXPECT_NEAR(NoFlyClearance(p, o, {5, 5, 30}), 5, 1e-9);   // 10 m above roof
  EXPECT_NEAR(NoFlyClearance(p, o, {5, 5, 22}), -3, 1e-9);  // inside, 3 m below the top
  EXPECT_NEAR(NoFlyClearance(p, o, {18, 18, 28}), std::hypot(std::hypot(8, 8) - 5, 3), 1e-9);
  EXPECT_NEAR(NoFlyClearance(p, o, {60, 60, 3}, &who), -2, 1e-9);  // below the altitude floor
  EXPECT_EQ(who, -1);
}

TEST(FlightSafety, FindsALegThroughABuildingAndPassesOneOverIt) {
  const Proxy p = OneBox();
  NoFlyOptions o;
  o.radius_m = 5;
  std::vector<View> views(2);
  views[0].id = 0;
  views[0].position = {-20, 5, 10};
  views[1].id = 1;
  views[1].position = {30, 5, 10};
  FlightPath straight;
  straight.order = {0, 1};
  straight.legs.push_back({0, 1, {views[0].position, views[1].position}, 50});
  SafetyReport r = CheckFlightSafety(p, o, views, straight);
  ASSERT_EQ(r.violations.size(), 1u);
  EXPECT_EQ(r.violations[0].what, "leg");
  EXPECT_LT(r.min_clearance_m, -4.9);
  FlightPath over;
  over.order = {0, 1};
  over.legs.push_back({0, 1, {views[0].position, {-20, 5, 26}, {30, 5, 26}, views[1].position}, 82});
  r = CheckFlightSafety(p, o, views, over);
  EXPECT_TRUE(r.ok());
  EXPECT_NEAR(r.min_clearance_m, 1.0, 1e-6);
}

}  // namespace
}  // namespace offsite
