#include "flight/sorties.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/flight_safety.h"
#include "tests/flight/flight_fixture.h"

namespace offsite {
namespace {

using namespace testing_flight;

TEST(Sorties, TransitClimbsOverEveryPrismItPasses) {
  const Proxy city = City();
  const NoFlyOptions nofly = CityNoFly();
  // From the east edge to the west side of building 1, passing building 2 (60 m prism top)
  // within 7 m and building 1 (40 m) head on.
  double z = 0;
  const Eigen::Vector3d home(100, -50, 0), target(-45, 0, 25);
  const auto route = TransitRoute(home, target, city, nofly, 5.0, &z);
  EXPECT_NEAR(z, 50 + 10 + 5, 1e-9);
  ASSERT_EQ(route.size(), 4u);
  EXPECT_EQ(route[1], Eigen::Vector3d(100, -50, 65));
  EXPECT_EQ(route[2], Eigen::Vector3d(-45, 0, 65));
  // Clear of the zone from the minimum altitude up (the take-off column is below it).
  PathLeg leg;
  leg.waypoints = {Eigen::Vector3d(100, -50, 10), route[1], route[2], route[3]};
  FlightPath fp;
  fp.legs = {leg};
  const SafetyReport r = CheckFlightSafety(city, nofly, {}, fp);
  EXPECT_TRUE(r.ok());
  EXPECT_GE(r.min_clearance_m, 0);
  // A crossing that passes nothing stays at the view's height (or the floor).
  const auto low = TransitRoute(Eigen::Vector3d(-100, 100, 0), Eigen::Vector3d(-80, 80, 25), city, nofly, 5.0, &z);
  EXPECT_NEAR(z, 25, 1e-9);
  EXPECT_EQ(low.size(), 3u);  // up, across, and the view itself is the end of the crossing
}

TEST(Sorties, DefaultHomeIsOnTheEdgeAndOutsideTheZone) {
  const Proxy city = City();
  const Plan plan = RingPlan();
  SortieOptions o;
  const Eigen::Vector3d home = DefaultHome(city, CityNoFly(), plan.views, o);
  const bool on_edge = std::abs(std::abs(home.x()) - 100) < 1e-9 || std::abs(std::abs(home.y()) - 100) < 1e-9;
  EXPECT_TRUE(on_edge) << home.transpose();
  EXPECT_GE(PrismClearance(city, CityNoFly(), home), o.home_clearance_m);
  EXPECT_EQ(home.z(), 0);
}

// Brute force over every way to cut n views into consecutive sorties (each piece feasible
// as one sortie on its own).
int FewestSorties(const std::vector<View>& ordered, const std::vector<PathLeg>& legs,
                  const Eigen::Vector3d& home, const Proxy& city, const NoFlyOptions& nofly,
                  const FlightTimeOptions& t, const SortieOptions& o) {
  const size_t n = ordered.size();
  std::vector<std::vector<int>> fits(n, std::vector<int>(n, 0));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i; j < n; ++j) {
      std::vector<View> sub(ordered.begin() + i, ordered.begin() + j + 1);
      std::vector<PathLeg> sub_legs(legs.begin() + i, legs.begin() + j);
      try {
        fits[i][j] = PlanSorties(sub, sub_legs, home, city, nofly, t, o).sorties.size() == 1;
      } catch (const Error&) {
      }
    }
  int best = 1 << 30;
  for (uint32_t mask = 0; mask < (1u << (n - 1)); ++mask) {
    bool ok = true;
    int count = 0;
    size_t start = 0;
    for (size_t k = 0; k < n && ok; ++k) {
      if (k + 1 == n || ((mask >> k) & 1u)) {
        ok = fits[start][k];
        ++count;
        start = k + 1;
      }
    }
    if (ok) best = std::min(best, count);
  }
  return best;
}

TEST(Sorties, EachSortieFitsTheBatteryAndEveryLegIsClear) {
  const Proxy city = City();
  const NoFlyOptions nofly = CityNoFly();
  const Plan plan = RingPlan(12, /*closed=*/true);
  FlightTimeOptions t;
  t.speed_mps = 3;
  t.hover_s = 20;
  SortieOptions o;
  o.battery_min = 4;
  o.reserve_fraction = 0.2;  // 192 s per sortie
  std::vector<View> ordered;
  std::vector<PathLeg> legs;
  int rotated = -1;
  OpenTour(plan.views, plan.path, t, &ordered, &legs, &rotated);
  ASSERT_EQ(ordered.size(), plan.views.size());
  ASSERT_EQ(legs.size(), ordered.size() - 1);
  EXPECT_GE(rotated, 0);  // a closed tour is opened
  const Eigen::Vector3d home(100, 0, 0);
  const SortiePlan p = PlanSorties(ordered, legs, home, city, nofly, t, o);
  ASSERT_GT(p.sorties.size(), 1u);
  size_t views = 0;
  for (const Sortie& s : p.sorties) {
    EXPECT_LE(s.time_s, o.BudgetS() + 1e-9) << "sortie " << s.index;
    EXPECT_NEAR(s.time_s, s.out_s + s.tour_s + s.back_s, 1e-9);
    EXPECT_EQ(s.points.front().kind, MissionPoint::Kind::kTakeoff);
    EXPECT_EQ(s.points.back().kind, MissionPoint::Kind::kLand);
    EXPECT_EQ(s.points.front().position, home);
    EXPECT_EQ(s.points.back().position, home);
    views += s.view_ids.size();
    // The independent check over the whole flown route.
    const FlightPath air = s.AirRoute();
    std::vector<View> sv;
    for (int id : s.view_ids)
      for (const auto& v : plan.views)
        if (v.id == id) sv.push_back(v);
    const SafetyReport r = CheckFlightSafety(city, nofly, sv, air);
    EXPECT_TRUE(r.ok()) << "sortie " << s.index << ": " << r.ToJson().dump();
    EXPECT_EQ(air.legs.size(), s.view_ids.size() + 1);
  }
  EXPECT_EQ(views, plan.views.size());
  // Consecutive and in order.
  std::vector<int> flown;
  for (const Sortie& s : p.sorties) flown.insert(flown.end(), s.view_ids.begin(), s.view_ids.end());
  for (size_t k = 0; k < ordered.size(); ++k) EXPECT_EQ(flown[k], ordered[k].id);
  // The fewest possible (brute force over all 2^13 cuts).
  EXPECT_EQ(static_cast<int>(p.sorties.size()), FewestSorties(ordered, legs, home, city, nofly, t, o));
  EXPECT_NEAR(p.total_s, [&] {
    double s = 0;
    for (const auto& x : p.sorties) s += x.time_s;
    return s;
  }(), 1e-9);
}

TEST(Sorties, RefusesABudgetNoViewFits) {
  const Plan plan = RingPlan();
  FlightTimeOptions t;
  SortieOptions o;
  o.battery_min = 0.1;  // 4.8 s
  std::vector<View> ordered;
  std::vector<PathLeg> legs;
  int rotated;
  OpenTour(plan.views, plan.path, t, &ordered, &legs, &rotated);
  EXPECT_THROW(PlanSorties(ordered, legs, Eigen::Vector3d(100, 0, 0), City(), CityNoFly(), t, o), Error);
}

TEST(Sorties, OpenTourRejectsLegsThatDoNotJoinTheirViews) {
  Plan plan = RingPlan();
  plan.path.legs[3].waypoints.front() += Eigen::Vector3d(5, 0, 0);
  std::vector<View> ordered;
  std::vector<PathLeg> legs;
  int rotated;
  EXPECT_THROW(OpenTour(plan.views, plan.path, FlightTimeOptions(), &ordered, &legs, &rotated), Error);
  plan = RingPlan();
  plan.path.legs.erase(plan.path.legs.begin() + 2);
  EXPECT_THROW(OpenTour(plan.views, plan.path, FlightTimeOptions(), &ordered, &legs, &rotated), Error);
}

}  // namespace
}  // namespace offsite
