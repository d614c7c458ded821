// Every candidate view, with no selection: what the candidates could reconstruct together.
#include "planner/planner_registry.h"

namespace offsite {

PlannedViews PlanCandidates(const PlanInputs&, PlanContext& shared) {
  return shared.MeasureViews(shared.Candidates().views);
}

}  // namespace offsite
