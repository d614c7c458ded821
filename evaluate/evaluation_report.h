// What `offsite evaluate` writes: metrics.json, error.ply, completeness.ply, error.png,
// completeness.png, cdf.png, row.md, and timings.json (the only file with timings).
#pragma once

#include <string>

#include "core/json_io.h"
#include "evaluate/evaluate.h"
#include "evaluate/evaluate_options.h"

namespace offsite {

// Where the report names its inputs (metrics.json "scene" / "reconstruction").
struct EvaluationSources {
  std::string scene;           // scene argument as resolved (scene.json, mesh or generator)
  std::string transform_file;  // "" when none
};

// The colour scale of the PLYs and pictures: colormap, range and sampled stops.
Json ColorScaleJson(double color_max_m);

// metrics.json: every figure, counts, the ROI treatment, resolved options, provenance.
// Deterministic: no timings (they go to timings.json).
Json EvaluationMetricsJson(const EvaluationResult& result, const EvaluateOptions& options,
                           const EvaluationSources& sources);

// The Markdown table header (two lines) and one row: scene, reconstruction, points, Err90,
// Err95, completeness per threshold (percent), AvgD, F-score per threshold (percent).
std::string MarkdownHeader(const EvaluationResult& result);
std::string MarkdownRow(const EvaluationResult& result);

// The distance range of cdf.png: at least twice the largest threshold, out to the 90th
// percentile of either direction, at most ten times the largest threshold.
double CdfRange(const EvaluationResult& result);

// Writes every output into `dir` (created), each file atomically.
void WriteEvaluationOutputs(const std::string& dir, const EvaluationResult& result,
                            const EvaluateOptions& options, const EvaluationSources& sources);

}  // namespace offsite
