// A whole planning run: the shared set-up (camera, proxy surface, safe zone, Poisson-disk
// samples), then the named planner's choice of views (planner/planner_registry.h), then the
// tour, core's independent CheckFlightSafety of every view and leg (a violation is an
// error, never written) and the flight time, for every planner alike.
#pragma once

#include <any>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/error.h"
#include "core/flight_safety.h"
#include "core/flight_time.h"
#include "core/json_io.h"
#include "core/plan_io.h"
#include "core/proxy.h"
#include "planner/candidate_views.h"
#include "planner/grid_planner.h"
#include "planner/maximin.h"
#include "planner/plan_context.h"
#include "planner/planner_options.h"
#include "planner/surface_sampling.h"
#include "planner/tour.h"
#include "planner/visibility.h"

namespace offsite {

struct PlanResult {
  std::string planner;  // the registered name
  PlannerOptions options;
  CameraOptions camera;
  NoFlyOptions nofly;
  // Derived figures (METHOD.md "Samples and candidate views").
  double gsd_m = 0, d_prj_m = 0, disk_diameter_m = 0, d_max_m = 0, threshold = 0, hfov_deg = 0;
  SamplingResult sampling;
  CandidateResult candidates;      // empty unless the planner asked for candidates
  VisibilityModel::Stats visibility;
  size_t visibility_memory_bytes = 0, q_values = 0;
  std::vector<View> views;         // the plan, ids as in views.json
  std::vector<double> sample_h;    // h(s, U) of the plan, per sample
  std::vector<double> sample_floor;
  StepFigures final_figures;       // H, R, min/mean h of the plan's views on the samples
  PlannerPart own;                 // the planner's own figures and plan.json sections
  TourResult tour;
  SafetyReport safety;
  FlightTimeOptions flight_time_options;  // core defaults
  FlightTimeResult flight_time;           // estimated time to fly the tour (core/flight_time.h)
  std::vector<std::pair<std::string, double>> timings_s;  // stage -> seconds, in order
  double total_time_s = 0;
  size_t peak_rss_bytes = 0;
  Json ToJson() const;  // the body of plan.json

  // The planner's typed figures (MaxiMinResult for offsite and min-only, GridPlan for
  // oblique and nadir); throws when the planner left none of type T.
  template <class T>
  const T& Own() const {
    const T* figures = std::any_cast<T>(&own.figures);
    OFFSITE_REQUIRE(figures != nullptr, "planner {}: no such figures", planner);
    return *figures;
  }
};

// Runs the registered planner `planner` (FindPlanner: an unknown name is an error listing
// the known ones).
PlanResult RunPlanner(const Proxy& proxy, const CameraOptions& camera, const NoFlyOptions& nofly,
                      const std::string& planner, const PlannerOptions& options);

}  // namespace offsite
