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
  EXPECT_EQ(who, kBelowFloor);
}

TEST(FlightSafety, TheCeilingIsPartOfTheZoneAndThePrismsStandAlone) {
  const Proxy p = OneBox();
  NoFlyOptions o;
  o.radius_m = 5;
  o.max_altitude_m = 50;
  int who;
  EXPECT_NEAR(NoFlyClearance(p, o, {60, 60, 56}, &who), -6, 1e-9);  // 6 m above the ceiling
  EXPECT_EQ(who, kAboveCeiling);
  EXPECT_NEAR(NoFlyClearance(p, o, {60, 60, 47}, &who), 3, 1e-9);  // 3 m under it
  EXPECT_EQ(who, kAboveCeiling);
  EXPECT_NEAR(NoFlyClearance(p, o, {5, 5, 33}, &who), 8, 1e-9);  // 8 m over the zone's top, 17 under the ceiling
  EXPECT_EQ(who, 3);
  // Prisms alone: no floor, no ceiling.
  EXPECT_NEAR(PrismClearance(p, o, {20, 5, 0}, &who), 5, 1e-9);
  EXPECT_EQ(who, 3);
  EXPECT_NEAR(PrismClearance(p, o, {20, 5, 500}), std::hypot(5, 475), 1e-9);
  // A view above the ceiling and a leg climbing through it are violations, with the reason.
  View v;
  v.id = 7;
  v.position = {60, 60, 40};
  View high = v;
  high.id = 8;
  high.position = {60, -60, 70};
  FlightPath path;
  path.legs.push_back({7, 8, {v.position, Eigen::Vector3d(60, 0, 70), high.position}, 0});
  const SafetyReport r = CheckFlightSafety(p, o, {v, high}, path);
  ASSERT_EQ(r.violations.size(), 2u);
  EXPECT_EQ(r.violations[0].what, "view");
  EXPECT_EQ(r.violations[0].view_id, 8);
  EXPECT_EQ(r.violations[0].reason, "above altitude ceiling");
  EXPECT_NEAR(r.violations[0].clearance_m, -20, 1e-9);
  EXPECT_EQ(r.violations[1].what, "leg");
  EXPECT_EQ(r.violations[1].reason, "above altitude ceiling");
}

TEST(NoFlyOptions, ReadsTheCeilingAndRefusesImpossibleOnes) {
  const NoFlyOptions o = NoFlyOptions::FromJson(Json{{"radius_m", 10}, {"max_altitude_m", 120}}, "t",
                                                NoFlyOptions());
  EXPECT_TRUE(o.HasCeiling());
  EXPECT_EQ(o.ToJson()["max_altitude_m"].get<double>(), 120);
  EXPECT_EQ(o.ToJson()["min_altitude_m"].get<double>(), 10);  // follows the radius
  EXPECT_FALSE(NoFlyOptions().HasCeiling());
  EXPECT_THROW(NoFlyOptions::FromJson(Json{{"max_altitude_m", 15}}, "t", NoFlyOptions()), Error);  // < floor 20
  EXPECT_THROW(NoFlyOptions::FromJson(Json{{"max_altitude_m", -5}}, "t", NoFlyOptions()), Error);
  EXPECT_THROW(NoFlyOptions::FromJson(Json{{"ceiling", 100}}, "t", NoFlyOptions()), Error);  // unknown key
  try {
    NoFlyOptions::FromJson(Json{{"max_altitude_m", 15}}, "scene.json: nofly", NoFlyOptions());
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene.json: nofly"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ceiling"), std::string::npos) << e.what();
  }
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
