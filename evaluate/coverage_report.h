// What `offsite coverage` writes: coverage.json (deterministic: every figure, the resolved
// options, the sources), coverage.ply (per-sample figures), coverage.png (a top-down map
// coloured by the number of views seeing each sample) and timings.json (the only file with
// timings). Each file is written atomically, coverage.json last.
#pragma once

#include <string>

#include "core/json_io.h"
#include "evaluate/coverage.h"

namespace offsite {

// Where the figures come from (coverage.json "scene", "plan", "render_dir", "evaluation").
struct CoverageSources {
  std::string scene;         // scene argument as resolved
  std::string plan;          // plan folder
  std::string render_dir;    // "" when the cameras come from the plan
  std::string evaluation;    // "" without --evaluation
  std::string d_max_source;  // "plan.json" or "options"
};

Json CoverageJson(const CoverageResult& result, const CoverageViews& views,
                  const CoverageOptions& options, const CoverageSources& sources);

void WriteCoverageOutputs(const std::string& dir, const CoverageResult& result,
                          const CoverageViews& views, const CoverageOptions& options,
                          const CoverageSources& sources);

}  // namespace offsite
