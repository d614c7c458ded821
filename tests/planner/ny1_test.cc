// On the NY-1 benchmark scene (generated procedurally by scenes/): every view and every leg
// of the offsite plan outside the no-fly zone by core's independent checker (segment
// sampling against the dilated prisms, not the planner's geometry).
#include <gtest/gtest.h>

#include "core/flight_safety.h"
#include "planner/planner.h"
#include "proxy/proxy_builder.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

// NY-1's scene config, its proxy (built as `offsite plan` does) and its planner options.
struct NY1 {
  SceneConfig config;
  ProxyBuildResult built;
  PlannerOptions options;
};
bool LoadNY1(NY1* out, std::string* why) {
  try {
    out->config = ResolveScene("NY-1");
  } catch (const Error& e) {
    *why = e.what();
    return false;
  }
  const Scene scene = LoadScene(out->config);
  out->built = BuildProxyFromScene(scene, SceneProxyOptions(scene));
  out->options = PlannerOptions::FromJson(out->config.planner, out->config.path + ": planner");
  return true;
}

TEST(NY1, EveryViewAndLegOutsideTheNoFlyZone) {
  NY1 ny;
  std::string why;
  if (!LoadNY1(&ny, &why)) GTEST_SKIP() << "NY-1 is not available: " << why;
  const auto& [config, built, options] = ny;
  const PlanResult r = RunPlanner(built.proxy, config.camera, config.nofly, "offsite", options);
  ASSERT_GT(r.views.size(), 50u);
  SafetyOptions fine;
  fine.sample_step_m = 0.1;
  const SafetyReport rep = CheckFlightSafety(built.proxy, config.nofly, r.views, r.tour.path, fine);
  EXPECT_TRUE(rep.ok()) << rep.ToJson().dump(1);
  EXPECT_EQ(rep.views_checked, r.views.size());
  EXPECT_EQ(rep.legs_checked, r.views.size());
  EXPECT_GT(rep.min_clearance_m, 0.0);
  // Some legs must go around or over a building, and those have more than two waypoints.
  size_t routed = 0;
  for (const auto& leg : r.tour.path.legs) routed += leg.waypoints.size() > 2;
  EXPECT_EQ(routed, r.tour.routed_legs);
}

// With the usual legal ceiling of 120 m the plan stays under it (views pulled down their
// sight lines, legs around what they went over), by the same independent check.
TEST(NY1, UnderA120MetreCeilingEveryViewAndLegStaysBelowIt) {
  NY1 ny;
  std::string why;
  if (!LoadNY1(&ny, &why)) GTEST_SKIP() << "NY-1 is not available: " << why;
  const auto& [config, built, options] = ny;
  const PlanResult free = RunPlanner(built.proxy, config.camera, config.nofly, "offsite", options);
  double free_top = -1e300;
  for (const auto& v : free.views) free_top = std::max(free_top, v.position.z() - built.proxy.ground_z_m);
  ASSERT_GT(free_top, 120.0) << "NY-1's plan no longer exceeds 120 m: this test checks nothing";
  NoFlyOptions nofly = config.nofly;
  nofly.max_altitude_m = 120;
  const PlanResult r = RunPlanner(built.proxy, config.camera, nofly, "offsite", options);
  ASSERT_GT(r.views.size(), 50u);
  for (const auto& v : r.views) EXPECT_LE(v.position.z() - built.proxy.ground_z_m, 120.0) << v.id;
  for (const auto& leg : r.tour.path.legs)
    for (const auto& w : leg.waypoints) EXPECT_LE(w.z() - built.proxy.ground_z_m, 120.0);
  SafetyOptions fine;
  fine.sample_step_m = 0.1;
  const SafetyReport rep = CheckFlightSafety(built.proxy, nofly, r.views, r.tour.path, fine);
  EXPECT_TRUE(rep.ok()) << rep.ToJson().dump(1);
  EXPECT_EQ(rep.legs_checked, r.views.size());
}

}  // namespace
}  // namespace offsite
