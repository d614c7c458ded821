// On the NY-1 benchmark scene (generated procedurally by scenes/): every view and every leg
// of the offsite plan outside the no-fly zone by core's independent checker (segment
// sampling against the dilated prisms, not the planner's geometry).
#include <gtest/gtest.h>

#include "core/flight_safety.h"
#include "planner/planner.h"
#include "scenes/proxy_builder.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

TEST(NY1, EveryViewAndLegOutsideTheNoFlyZone) {
  SceneConfig config;
  try {
    config = ResolveScene("NY-1");
  } catch (const Error& e) {
    GTEST_SKIP() << "NY-1 is not available: " << e.what();
  }
  const Scene scene = LoadScene(config);
  const ProxyBuildResult built = BuildProxyFromScene(scene, SceneProxyOptions(scene));
  const PlannerOptions options = PlannerOptions::FromJson(config.planner, config.path + ": planner");
  const PlanResult r = RunPlanner(built.proxy, config.camera, config.nofly, PlannerMethod::kOffsite, options);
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

}  // namespace
}  // namespace offsite
