// Writes a plan's files into a folder, each atomically: plan.json (summary, parameters,
// figures, timings), views.json, path.json, samples.ply (samples coloured by h) and
// views.ply (views coloured by redundancy), as in the paper's Fig. 5.
#pragma once

#include <string>

#include "core/json_io.h"
#include "planner/planner.h"

namespace offsite {

// `context` is merged into plan.json (scene, proxy source, command line...). Returns the
// list of files written.
std::vector<std::string> WritePlanOutputs(const std::string& dir, const PlanResult& result,
                                          const Json& context);

// Colour ramp position of a reconstructability value: h / (2 t_h), clamped to [0, 1], so that
// t_h sits in the middle of the ramp.
double ReconstructabilityColourT(double h, double threshold);

}  // namespace offsite
