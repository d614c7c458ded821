// A whole planning run: samples -> candidate views -> visibility and q -> MaxiMin -> tour,
// or a baseline's views -> tour; every view and leg re-checked by core's independent
// CheckFlightSafety (a violation is an error, never written).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/flight_safety.h"
#include "core/flight_time.h"
#include "core/json_io.h"
#include "core/plan_io.h"
#include "core/proxy.h"
#include "planner/candidate_views.h"
#include "planner/grid_planner.h"
#include "planner/maximin.h"
#include "planner/planner_options.h"
#include "planner/surface_sampling.h"
#include "planner/tour.h"
#include "planner/visibility.h"

namespace offsite {

struct PlanResult {
  PlannerMethod method = PlannerMethod::kOffsite;
  PlannerOptions options;
  CameraOptions camera;
  NoFlyOptions nofly;
  // Derived figures (METHOD.md "Samples and candidate views").
  double gsd_m = 0, d_prj_m = 0, disk_diameter_m = 0, d_max_m = 0, threshold = 0, hfov_deg = 0;
  SamplingResult sampling;
  CandidateResult candidates;      // empty for the grid baselines
  VisibilityModel::Stats visibility;
  size_t visibility_memory_bytes = 0, q_values = 0;
  bool ran_maximin = false;
  MaxiMinResult maximin;
  GridPlan grid;                   // for oblique / nadir
  std::vector<View> views;         // the plan, ids as in views.json
  std::vector<double> sample_h;    // h(s, U) of the plan, per sample
  std::vector<double> sample_floor;
  StepFigures final_figures;       // H, R, min/mean h of the plan's views on the samples
  TourResult tour;
  SafetyReport safety;
  FlightTimeOptions flight_time_options;  // core defaults
  FlightTimeResult flight_time;           // estimated time to fly the tour (core/flight_time.h)
  std::vector<std::pair<std::string, double>> timings_s;  // stage -> seconds, in order
  double total_time_s = 0;
  size_t peak_rss_bytes = 0;
  Json ToJson() const;  // the body of plan.json
};

PlanResult RunPlanner(const Proxy& proxy, const CameraOptions& camera, const NoFlyOptions& nofly,
                      PlannerMethod method, const PlannerOptions& options);

}  // namespace offsite
