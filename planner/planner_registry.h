// The planners `offsite plan --planner NAME` knows, by name. A planner is a function that
// chooses views from what the shared context offers (planner/plan_context.h: samples,
// candidate views, visibility, measuring a view set); RunPlanner does everything around it.
//
// A new planner is one file, planner/<name>_planner.cc, defining
//   PlannedViews PlanName(const PlanInputs& inputs, PlanContext& shared);
// and one entry in the table of planner/planner_registry.cc (an explicit table: static
// registration would be dropped from a static library). A named configuration of an
// existing planner (offsite+) is one entry with the same function and an options preset.
#pragma once

#include <string>
#include <vector>

#include "planner/plan_context.h"

namespace offsite {

using PlannerFn = PlannedViews (*)(const PlanInputs& inputs, PlanContext& shared);

struct PlannerEntry {
  const char* name;        // --planner NAME; plan.json, views.json and path.json "planner"
  PlannerFn plan;
  bool takes_view_budget;  // accepts --views N (PlannerOptions::view_budget)
  const char* summary;     // one line
  // Planner options this entry sets (a JSON object in the shape of scene.json "planner"),
  // read over the scene's and under --options; "" for none.
  const char* options_preset = "";
};

// Every planner, in the order of the table.
const std::vector<PlannerEntry>& Planners();
// The planner called `name`; throws listing the registered names on an unknown one.
const PlannerEntry& FindPlanner(const std::string& name);
// The registered names joined by `separator` ("offsite, min-only, ...").
std::string PlannerNames(const std::string& separator = ", ");
// `options` with the planner's options preset read over it (unchanged when it has none).
PlannerOptions ApplyPlannerPreset(const PlannerEntry& planner, const PlannerOptions& options);
// The table as JSON: [{name, takes_view_budget, summary, options_preset}] (`offsite planners`).
Json PlannersToJson();
// The names of the planners that take a view budget, joined by `separator` but the last two
// by `last_separator` ("offsite and min-only").
std::string ViewBudgetPlannerNames(const std::string& separator = ", ",
                                   const std::string& last_separator = ", ");

}  // namespace offsite
