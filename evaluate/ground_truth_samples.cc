#include "evaluate/ground_truth_samples.h"

#include <cmath>

#include "core/error.h"
#include "core/random.h"

namespace offsite {

const char* SurfaceClassName(SurfaceClass c) {
  switch (c) {
    case SurfaceClass::kGround:
      return "ground";
    case SurfaceClass::kRoof:
      return "roof";
    case SurfaceClass::kWallLow:
      return "wall_low";
    case SurfaceClass::kWallHigh:
      return "wall_high";
    case SurfaceClass::kOther:
      return "other";
  }
  return "other";
}

const std::array<SurfaceClass, kNumSurfaceClasses>& AllSurfaceClasses() {
  static const std::array<SurfaceClass, kNumSurfaceClasses> all = {
      SurfaceClass::kGround, SurfaceClass::kRoof, SurfaceClass::kWallLow, SurfaceClass::kWallHigh,
      SurfaceClass::kOther};
  return all;
}

bool FindSurfaceClass(const std::string& name, SurfaceClass* out) {
  for (SurfaceClass c : AllSurfaceClasses())
    if (name == SurfaceClassName(c)) {
      *out = c;
      return true;
    }
  return false;
}

std::string SurfaceClassNames() {
  std::string names;
  for (SurfaceClass c : AllSurfaceClasses())
    names += std::string(names.empty() ? "" : ", ") + SurfaceClassName(c);
  return names;
}

SurfaceClass ClassifySurface(SurfaceLabel label, double z_m, double ground_z_m,
                             double wall_low_band_m) {
  switch (label) {
    case SurfaceLabel::kGround:
      return SurfaceClass::kGround;
    case SurfaceLabel::kRoof:
    case SurfaceLabel::kRoofDetail:
      return SurfaceClass::kRoof;
    case SurfaceLabel::kWall:
    case SurfaceLabel::kWindow:
      return z_m - ground_z_m < wall_low_band_m ? SurfaceClass::kWallLow : SurfaceClass::kWallHigh;
    default:
      return SurfaceClass::kOther;
  }
}

std::string SurfaceClassRule(double wall_low_band_m) {
  return fmt::format(
      "the label of the ground-truth triangle a point lies on: ground; roof (roof and roof "
      "detail); wall_low / wall_high (wall and window, below / at or above {:g} m over the "
      "scene's ground_z_m); other (bridge, vegetation, unknown). Meshes without labels are "
      "labelled on loading from their normals and the ground height",
      wall_low_band_m);
}

GtSpacing ResolveGtSpacing(const Scene& scene, const GtSamplingOptions& o) {
  OFFSITE_REQUIRE(o.min_threshold_m > 0 || o.gt_spacing_m > 0,
                  "ground-truth sampling needs a spacing or a smallest threshold");
  GtSpacing s;
  s.candidate_area_m2 = CandidateArea(scene.mesh, &scene.roi);
  s.requested_m = o.gt_spacing_m > 0 ? o.gt_spacing_m : o.min_threshold_m / 4;
  s.spacing_m = ResolveSpacing(s.candidate_area_m2, s.requested_m, o.max_gt_samples, &s.capped);
  return s;
}

GtSamples SampleGroundTruth(const Scene& scene, const GtSpacing& spacing,
                            const GtSamplingOptions& o, int threads) {
  GtSamples out;
  out.samples =
      SampleSurface(scene.mesh, spacing.spacing_m, Random::Derive(o.seed, 1), &scene.roi, threads);
  const TriangleMesh& mesh = scene.mesh;
  const bool labelled = mesh.triangle_labels.size() == mesh.triangles.size();
  const SurfaceSamples& s = out.samples;
  out.classes.resize(s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i) {
    const SurfaceLabel label =
        labelled ? mesh.triangle_labels[s.triangles[i]] : SurfaceLabel::kUnknown;
    out.classes[i] =
        ClassifySurface(label, s.points[i].z(), scene.config.ground_z_m, o.wall_low_band_m);
  }
  return out;
}

std::array<std::vector<size_t>, kNumSurfaceClasses> IndicesByClass(
    const std::vector<SurfaceClass>& classes) {
  std::array<std::vector<size_t>, kNumSurfaceClasses> out;
  for (size_t i = 0; i < classes.size(); ++i) out[static_cast<int>(classes[i])].push_back(i);
  return out;
}

}  // namespace offsite
