#include "planner/planner.h"

#include <cmath>

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/random.h"
#include "core/ray_caster.h"
#include "core/stopwatch.h"
#include "planner/reconstructability.h"
#include "planner/recon_state.h"
#include "planner/safe_zone.h"

namespace offsite {

namespace {

class StageTimer {
 public:
  explicit StageTimer(std::vector<std::pair<std::string, double>>* out) : out_(out) {}
  void Stage(const std::string& name) { out_->push_back({name, watch_.Lap()}); }
  void Add(const std::string& name, double s) { out_->push_back({name, s}); }

 private:
  std::vector<std::pair<std::string, double>>* out_;
  Stopwatch watch_;
};

// Plan quality of an arbitrary view set on the samples (for baselines and the candidates).
void MeasureAllSelected(const VisibilityModel& model, double threshold, PlanResult* r) {
  ReconstructabilityState state(model, true);
  r->sample_h = state.h();
  r->sample_floor = SampleFloors(state, threshold);
  r->final_figures = MeasureStep(state, threshold, r->sample_floor, 0.0);
  for (size_t v = 0; v < r->views.size(); ++v) {
    const double red = state.Redundancy(static_cast<uint32_t>(v));
    r->views[v].redundancy = std::isfinite(red) ? red : 0.0;
  }
}

}  // namespace

PlanResult RunPlanner(const Proxy& proxy, const CameraOptions& camera_options,
                      const NoFlyOptions& nofly, PlannerMethod method,
                      const PlannerOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "planner: invalid options");
  OFFSITE_REQUIRE(camera_options.Check(), "planner: invalid camera");
  OFFSITE_REQUIRE(nofly.Check(), "planner: invalid no-fly options");
  OFFSITE_REQUIRE(proxy.roi.valid(), "planner: the proxy has no valid region of interest");
  const bool grid = method == PlannerMethod::kOblique || method == PlannerMethod::kNadir;
  OFFSITE_REQUIRE(!(grid || method == PlannerMethod::kCandidates) || options.view_budget == 0,
                  "planner: a view budget (--views) applies to offsite and min-only, not {}",
                  PlannerMethodName(method));
  const Stopwatch start;
  PlanResult r;
  r.method = method;
  r.options = options;
  r.camera = camera_options;
  r.nofly = nofly;
  StageTimer timer(&r.timings_s);

  const PinholeCamera camera = PinholeCamera::FromOptions(camera_options);
  const double d = options.view_distance_m;
  r.hfov_deg = RadToDeg(camera.HorizontalFovRad());
  r.gsd_m = camera.GsdAt(d);
  r.d_prj_m = ProjectedFootprintM(d, camera.HorizontalFovRad());
  r.disk_diameter_m = r.d_prj_m * (1.0 - options.sampling.overlap_ratio);
  r.d_max_m = options.visibility.d_max_factor * d;
  r.threshold = ReconstructabilityThreshold(options.visibility.d_max_factor);

  const TriangleMesh surface = ProxySurfaceMesh(proxy);
  OFFSITE_REQUIRE(!surface.empty(), "planner: the proxy surface is empty");
  const RayCaster caster(surface);
  const SafeZone zone(proxy, nofly, options.tour.routing_margin_m);
  timer.Stage("setup");

  spdlog::info("plan: sampling the proxy ({:.0f} m2) with D_disk = {:.2f} m", surface.SurfaceArea(),
               r.disk_diameter_m);
  r.sampling = PoissonDiskSample(surface, r.disk_diameter_m, Random::Derive(options.seed, 1),
                                 options.sampling);
  timer.Stage("sampling");

  if (!grid) {
    r.candidates = GenerateCandidateViews(r.sampling.samples, d, zone, caster, options.candidates,
                                          options.threads);
    timer.Stage("candidates");
    spdlog::info("plan: {} samples, {} candidate views ({} rotated, {} dropped)",
                 r.sampling.samples.size(), r.candidates.views.size(), r.candidates.rotated,
                 r.candidates.dropped);
    OFFSITE_REQUIRE(!r.candidates.views.empty(),
                    "planner: every candidate view was dropped (view distance {:.1f} m against a "
                    "no-fly radius of {:.1f} m?)", d, nofly.radius_m);
    const VisibilityModel model =
        VisibilityModel::Build(r.sampling.samples, r.candidates.views, camera, caster, r.d_max_m,
                               options.visibility, options.threads);
    r.visibility = model.stats();
    r.visibility_memory_bytes = model.memory_bytes();
    r.q_values = model.q_values();
    timer.Stage("visibility");
    if (method == PlannerMethod::kCandidates) {
      r.views = r.candidates.views;
      MeasureAllSelected(model, r.threshold, &r);
    } else {
      r.ran_maximin = true;
      r.maximin = RunMaxiMin(model, r.candidates.views, r.threshold, d, options.view_budget,
                             method == PlannerMethod::kOffsite, options.maximin);
      timer.Add("maximin_step1", r.maximin.step1_time_s);
      timer.Add("maximin_budget", r.maximin.budget_time_s);
      timer.Add("maximin_step2", r.maximin.step2_time_s);
      timer.Stage("maximin");
      for (size_t k = 0; k < r.maximin.selected.size(); ++k) {
        View v = r.candidates.views[r.maximin.selected[k]];
        const double red = r.maximin.redundancy[k];
        v.redundancy = std::isfinite(red) ? red : 0.0;
        r.views.push_back(v);
      }
      r.sample_h = r.maximin.h;
      r.sample_floor = r.maximin.floors;
      r.final_figures = r.maximin.step2;
      spdlog::info("plan: MaxiMin kept {} of {} views (step 1: {}), H {:.1f} -> {:.1f}",
                   r.views.size(), r.candidates.views.size(), r.maximin.step1.views,
                   r.maximin.step1.H, r.maximin.step2.H);
    }
  } else {
    const GridOptions& g = method == PlannerMethod::kOblique ? options.oblique : options.nadir;
    r.grid = PlanGrid(proxy, camera_options, nofly, zone, g);
    r.views = r.grid.views;
    timer.Stage("grid");
    OFFSITE_REQUIRE(!r.views.empty(), "planner: the {} grid has no views", PlannerMethodName(method));
    const VisibilityModel model = VisibilityModel::Build(
        r.sampling.samples, r.views, camera, caster, r.d_max_m, options.visibility, options.threads);
    r.visibility = model.stats();
    r.visibility_memory_bytes = model.memory_bytes();
    r.q_values = model.q_values();
    MeasureAllSelected(model, r.threshold, &r);
    timer.Stage("visibility");
  }

  spdlog::info("plan: touring {} views", r.views.size());
  r.tour = PlanTour(r.views, zone, options.tour, Random::Derive(options.seed, 2), options.threads);
  timer.Add("tour_edges", r.tour.edges_time_s);
  timer.Add("tour_tsp", r.tour.tsp_time_s);
  timer.Add("tour_bound", r.tour.bound_time_s);
  timer.Add("tour_legs", r.tour.legs_time_s);
  timer.Stage("tour");

  r.safety = CheckFlightSafety(proxy, nofly, r.views, r.tour.path);
  timer.Stage("safety_check");
  if (!r.safety.ok()) {
    std::string what;
    for (size_t i = 0; i < r.safety.violations.size() && i < 5; ++i) {
      const SafetyViolation& v = r.safety.violations[i];
      what += fmt::format("\n  {} {} (leg {}) at ({:.2f}, {:.2f}, {:.2f}): {:.3f} m inside, {}",
                          v.what, v.view_id, v.leg_index, v.point.x(), v.point.y(), v.point.z(),
                          -v.clearance_m, v.reason);
    }
    throw Error(fmt::format("planner: the independent flight-safety check found {} violation(s); "
                            "nothing written:{}", r.safety.violations.size(), what));
  }
  r.flight_time = EstimateFlightTime(r.views, r.tour.path, r.flight_time_options);
  timer.Stage("flight_time");
  r.total_time_s =
      start.ElapsedS();
  r.peak_rss_bytes = PeakRssBytes();
  return r;
}

Json PlanResult::ToJson() const {
  Json j;
  j["planner"] = PlannerMethodName(method);
  j["seed"] = options.seed;
  j["parameters"] = {{"planner", options.ToJson()},
                     {"camera", camera.ToJson()},
                     {"nofly", nofly.ToJson()}};
  j["derived"] = {{"view_distance_m", options.view_distance_m},
                  {"gsd_m", gsd_m},
                  {"horizontal_fov_deg", hfov_deg},
                  {"d_prj_m", d_prj_m},
                  {"disk_diameter_m", disk_diameter_m},
                  {"d_max_m", d_max_m},
                  {"threshold_t_h", threshold}};
  const bool selects = ran_maximin;
  j["counts"] = {{"samples", sampling.samples.size()},
                 {"candidates", candidates.views.size()},
                 {"candidates_dropped", candidates.dropped},
                 {"selected_views", views.size()},
                 {"samples_below_threshold_with_all_candidates",
                  selects ? Json(maximin.weak_samples) : Json(nullptr)},
                 {"samples_unseen", visibility.unseen_samples},
                 {"legs", tour.path.legs.size()},
                 {"routed_legs", tour.routed_legs}};
  j["sampling"] = sampling.ToJson();
  if (!candidates.views.empty() || candidates.dropped) j["candidate_views"] = candidates.ToJson();
  j["visibility"] = visibility.ToJson();
  j["visibility"]["q_values"] = q_values;
  j["visibility"]["memory_bytes"] = visibility_memory_bytes;
  if (selects) j["maximin"] = maximin.ToJson();
  if (method == PlannerMethod::kOblique || method == PlannerMethod::kNadir) j["grid"] = grid.ToJson();
  // H(S, U) and R(U) after each step.
  Json steps = Json::array();
  if (selects) {
    steps.push_back({{"step", "all candidates"}, {"figures", maximin.all.ToJson()}});
    steps.push_back({{"step", "step 1: redundancy minimisation"}, {"figures", maximin.step1.ToJson()}});
    if (maximin.view_budget > 0)
      steps.push_back({{"step", "view budget"}, {"figures", maximin.budget.ToJson()}});
    if (maximin.step2_run)
      steps.push_back({{"step", "step 2: reconstructability maximisation"},
                       {"figures", maximin.step2.ToJson()}});
  } else {
    steps.push_back({{"step", PlannerMethodName(method)}, {"figures", final_figures.ToJson()}});
  }
  j["steps"] = steps;
  j["final"] = final_figures.ToJson();
  j["path"] = tour.ToJson();
  j["safety"] = safety.ToJson();
  j["safety"].erase("violations");
  j["flight_time"] = flight_time.ToJson(false);
  j["flight_time"]["options"] = flight_time_options.ToJson();
  Json t = Json::object();
  for (const auto& [name, s] : timings_s) t[name] = s;
  t["total"] = total_time_s;
  j["timings_s"] = t;
  j["peak_rss_bytes"] = peak_rss_bytes;
  return j;
}

}  // namespace offsite
