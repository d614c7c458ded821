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
  PlannerOptions o = ReadFields(j, ctx, d);
  OFFSITE_REQUIRE(o.view_distance_m > 0 && std::isfinite(o.view_distance_m),
                  "{}: view_distance_m must be positive", ctx);
  OFFSITE_REQUIRE(o.view_budget >= 0, "{}: views must be >= 0", ctx);
  OFFSITE_REQUIRE(o.threads >= 0, "{}: threads must be >= 0", ctx);
  return o;
}

PlannerOptions PlannerOptions::FromJson(const Json& j, const std::string& ctx) {
  return FromJson(j, ctx, PlannerOptions());
}

Json PlannerOptions::ToJson() const { return WriteFields(*this); }

}  // namespace offsite
