// Uniform sampling of a triangle mesh's surface by area, deterministic for a seed.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "core/proxy.h"

namespace offsite {

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<uint32_t> triangles;  // per point: the index of the triangle it was drawn on
  double spacing_m = 0;           // mean spacing used: 1 / sqrt(density), metres
  double candidate_area_m2 = 0;   // area of the triangles whose xy box meets the ROI, m^2
  double total_area_m2 = 0;       // area of the whole mesh, m^2
  size_t outside_roi = 0;         // drawn on candidate triangles but outside the ROI: dropped
  size_t skipped_triangles = 0;   // triangles whose xy box misses the ROI (never sampled)
};

// Draws on average area * density points on each triangle (count rounded stochastically,
// so the expected total is exact), uniformly inside it; density = 1 / spacing_m^2. Only
// points whose (x, y) lies in `roi` are kept when `roi` is given. Triangle t's draws come
// from a stream derived from (seed, t): the same seed gives the same samples whatever the
// thread count.
SurfaceSamples SampleSurface(const TriangleMesh& mesh, double spacing_m, uint64_t seed,
                             const Roi* roi, int threads);

// Area of the triangles whose xy bounding box meets `roi` (all when roi is null), m^2.
double CandidateArea(const TriangleMesh& mesh, const Roi* roi);

// The spacing to sample `area_m2` with: `requested_m`, raised when needed so that the
// expected count stays within `max_samples` (then *capped is set).
double ResolveSpacing(double area_m2, double requested_m, int64_t max_samples, bool* capped);

}  // namespace offsite
