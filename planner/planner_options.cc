#include "planner/planner_options.h"

#include <cmath>

#include "core/error.h"

namespace offsite {

PlannerMethod ParsePlannerMethod(const std::string& name) {
  if (name == "offsite") return PlannerMethod::kOffsite;
  if (name == "min-only") return PlannerMethod::kMinOnly;
  if (name == "oblique") return PlannerMethod::kOblique;
  if (name == "nadir") return PlannerMethod::kNadir;
  if (name == "candidates") return PlannerMethod::kCandidates;
  throw Error(fmt::format("unknown planner \"{}\" (offsite, min-only, oblique, nadir, candidates)", name));
}

const char* PlannerMethodName(PlannerMethod m) {
  switch (m) {
    case PlannerMethod::kOffsite: return "offsite";
    case PlannerMethod::kMinOnly: return "min-only";
    case PlannerMethod::kOblique: return "oblique";
    case PlannerMethod::kNadir: return "nadir";
    case PlannerMethod::kCandidates: return "candidates";
  }
  return "?";
}

GridOptions NadirGridDefaults() {
  GridOptions g;
  g.forward_overlap = 0.8;
  g.side_overlap = 0.8;
  g.oblique = false;
  return g;
}

bool PlannerOptions::Check() const {
  return view_distance_m > 0 && std::isfinite(view_distance_m) && view_budget >= 0 && threads >= 0 &&
         sampling.Check() && candidates.Check() && visibility.Check() && maximin.Check() &&
         tour.Check() && oblique.Check() && nadir.Check();
}

PlannerOptions PlannerOptions::FromJson(const Json& j, const std::string& ctx,
                                        const PlannerOptions& d) {
  PlannerOptions o = d;
  StrictJson r(j, ctx);
  r.Get("view_distance_m", &o.view_distance_m);
  r.Get("views", &o.view_budget);
  r.Get("seed", &o.seed);
  r.Get("threads", &o.threads);
  if (r.Has("sampling")) o.sampling = SamplingOptions::FromJson(r.Raw("sampling"), ctx + ": sampling", o.sampling);
  if (r.Has("candidates"))
    o.candidates = CandidateOptions::FromJson(r.Raw("candidates"), ctx + ": candidates", o.candidates);
  if (r.Has("visibility")) {
    StrictJson v = r.Child("visibility");
    v.Get("d_max_factor", &o.visibility.d_max_factor);
    v.Get("surface_offset_m", &o.visibility.surface_offset_m);
    v.Finish();
  }
  if (r.Has("maximin")) o.maximin = MaxiMinOptions::FromJson(r.Raw("maximin"), ctx + ": maximin", o.maximin);
  if (r.Has("tour")) o.tour = TourOptions::FromJson(r.Raw("tour"), ctx + ": tour", o.tour);
  if (r.Has("oblique")) o.oblique = GridOptions::FromJson(r.Raw("oblique"), ctx + ": oblique", o.oblique);
  if (r.Has("nadir")) o.nadir = GridOptions::FromJson(r.Raw("nadir"), ctx + ": nadir", o.nadir);
  r.Finish();
  OFFSITE_REQUIRE(o.view_distance_m > 0 && std::isfinite(o.view_distance_m),
                  "{}: view_distance_m must be positive", ctx);
  OFFSITE_REQUIRE(o.view_budget >= 0, "{}: views must be >= 0", ctx);
  OFFSITE_REQUIRE(o.threads >= 0, "{}: threads must be >= 0", ctx);
  OFFSITE_REQUIRE(o.visibility.Check(), "{}: visibility needs d_max_factor > 0", ctx);
  return o;
}

PlannerOptions PlannerOptions::FromJson(const Json& j, const std::string& ctx) {
  return FromJson(j, ctx, PlannerOptions());
}

Json PlannerOptions::ToJson() const {
  return Json{{"view_distance_m", view_distance_m},
              {"views", view_budget},
              {"seed", seed},
              {"threads", threads},
              {"sampling", sampling.ToJson()},
              {"candidates", candidates.ToJson()},
              {"visibility", {{"d_max_factor", visibility.d_max_factor},
                              {"surface_offset_m", visibility.surface_offset_m}}},
              {"maximin", maximin.ToJson()},
              {"tour", tour.ToJson()},
              {"oblique", oblique.ToJson()},
              {"nadir", nadir.ToJson()}};
}

}  // namespace offsite
