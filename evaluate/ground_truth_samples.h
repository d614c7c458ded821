// The ground-truth samples of an evaluation, shared by `offsite evaluate` (Completeness)
// and `offsite coverage` (view-set quality), so that sample i is the same point in both:
// the spacing rule, the region of interest, the seed stream and the sample budget live here
// once. Every sample also carries the class of the surface it was drawn on.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/scene.h"
#include "evaluate/surface_sampling.h"

namespace offsite {

// Kinds of surface the figures are broken down by. From the label of the triangle a point
// lies on: ground; roof (roof and roof-detail labels); wall_low and wall_high (wall and
// window labels, split at wall_low_band_m above the scene's ground height: a point lower
// than that is wall_low); other (bridge, vegetation, unknown). Meshes without labels are
// labelled on loading (scenes/mesh_analysis.h InferSurfaceLabels: from normals and the
// scene's ground_z_m).
enum class SurfaceClass : uint8_t { kGround = 0, kRoof, kWallLow, kWallHigh, kOther };
constexpr int kNumSurfaceClasses = 5;
// "ground", "roof", "wall_low", "wall_high", "other".
const char* SurfaceClassName(SurfaceClass c);
const std::array<SurfaceClass, kNumSurfaceClasses>& AllSurfaceClasses();
// The class named `name` into *out; false when there is none.
bool FindSurfaceClass(const std::string& name, SurfaceClass* out);
// "ground, roof, wall_low, wall_high, other".
std::string SurfaceClassNames();
// The class of a point at height z_m on a triangle labelled `label`.
SurfaceClass ClassifySurface(SurfaceLabel label, double z_m, double ground_z_m,
                             double wall_low_band_m);
// The rule above in one sentence, for the JSON outputs.
std::string SurfaceClassRule(double wall_low_band_m);

// What decides the samples (EvaluateOptions and CoverageOptions both carry these fields).
struct GtSamplingOptions {
  double gt_spacing_m = 0;      // requested mean spacing, metres; 0 = min_threshold_m / 4
  double min_threshold_m = 0;   // the smallest distance threshold, metres
  int64_t max_gt_samples = 0;   // upper bound on the samples inside the ROI (count)
  uint64_t seed = 1;            // the evaluation's seed (the samples use its stream 1)
  double wall_low_band_m = 10;  // metres above the scene's ground height (classes)
};

// The spacing the samples are drawn at: requested, then raised to respect the budget.
struct GtSpacing {
  double candidate_area_m2 = 0;  // triangles whose xy box meets the ROI, m^2
  double requested_m = 0;        // gt_spacing_m, or the smallest threshold / 4
  double spacing_m = 0;          // used
  bool capped = false;           // raised to respect max_gt_samples
};
GtSpacing ResolveGtSpacing(const Scene& scene, const GtSamplingOptions& options);

struct GtSamples {
  SurfaceSamples samples;             // points inside scene.roi, with their triangles
  std::vector<SurfaceClass> classes;  // per point
};
// Uniform samples of scene.mesh inside scene.roi at spacing.spacing_m (SampleSurface with
// the seed Random::Derive(options.seed, 1)), and their classes.
GtSamples SampleGroundTruth(const Scene& scene, const GtSpacing& spacing,
                            const GtSamplingOptions& options, int threads);

// Per class: the indices of `classes` of that class, in order.
std::array<std::vector<size_t>, kNumSurfaceClasses> IndicesByClass(
    const std::vector<SurfaceClass>& classes);

}  // namespace offsite
