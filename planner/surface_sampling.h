// Poisson-disk samples on the proxy surface (paper Sec. 3.2; Corsini et al. 2012): dense
// uniform-by-area Monte Carlo points pruned by dart throwing so that no two kept samples lie
// closer than the disk diameter D_disk. Seeded and deterministic.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/json_io.h"
#include "core/mesh.h"

namespace offsite {

struct SurfaceSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // metres, on the proxy surface
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // unit, out of the building / up
  SurfaceLabel label = SurfaceLabel::kUnknown;         // wall, roof or ground
  int32_t building_id = -1;                            // -1 for ground
  int32_t triangle = -1;                               // proxy surface triangle
};

struct SamplingOptions {
  double overlap_ratio = 0.85;  // unitless; D_disk = d_prj * (1 - overlap_ratio)
  double oversampling = 20.0;   // Monte Carlo points per disk area (pi D^2 / 4) before pruning
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("overlap_ratio", s.overlap_ratio);
    v("oversampling", s.oversampling);
  }
  bool Check() const;
  static SamplingOptions FromJson(const Json& j, const std::string& context,
                                  const SamplingOptions& defaults);
  Json ToJson() const;
};

struct SamplingResult {
  std::vector<SurfaceSample> samples;
  double disk_diameter_m = 0;  // D_disk used
  double surface_area_m2 = 0;  // of the sampled surface
  size_t monte_carlo_points = 0;
  size_t wall_samples = 0, roof_samples = 0, ground_samples = 0;
  Json ToJson() const;
};

// d_prj = 2 d_GSD tan(theta_FOV / 2): the horizontal image extent on a fronto-parallel
// surface at distance d_GSD.
double ProjectedFootprintM(double view_distance_m, double horizontal_fov_rad);

// Samples the surface of `mesh` (every non-degenerate triangle, weighted by area) with
// minimum spacing disk_diameter_m (3D Euclidean), from `seed`.
SamplingResult PoissonDiskSample(const TriangleMesh& mesh, double disk_diameter_m, uint64_t seed,
                                 const SamplingOptions& options = SamplingOptions());

}  // namespace offsite
