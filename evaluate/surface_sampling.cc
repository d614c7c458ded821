#include "evaluate/surface_sampling.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/random.h"
#include "core/parallel.h"

namespace offsite {
namespace {

bool BoxMeetsRoi(const TriangleMesh& mesh, size_t t, const Roi& roi, bool* fully_inside) {
  const auto& f = mesh.triangles[t];
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3f& v = mesh.vertices[f[k]];
    x0 = std::min(x0, double(v.x()));
    x1 = std::max(x1, double(v.x()));
    y0 = std::min(y0, double(v.y()));
    y1 = std::max(y1, double(v.y()));
  }
  *fully_inside = x0 >= roi.min.x() && x1 <= roi.max.x() && y0 >= roi.min.y() && y1 <= roi.max.y();
  return !(x1 < roi.min.x() || x0 > roi.max.x() || y1 < roi.min.y() || y0 > roi.max.y());
}

}  // namespace

double CandidateArea(const TriangleMesh& mesh, const Roi* roi) {
  double area = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    bool inside = true;
    if (roi && !BoxMeetsRoi(mesh, t, *roi, &inside)) continue;
    area += mesh.TriangleArea(t);
  }
  return area;
}

double ResolveSpacing(double area_m2, double requested_m, int64_t max_samples, bool* capped) {
  OFFSITE_CHECK(requested_m > 0 && max_samples > 0, "bad sampling request");
  *capped = false;
  if (area_m2 <= 0) return requested_m;
  const double expected = area_m2 / (requested_m * requested_m);
  if (expected <= static_cast<double>(max_samples)) return requested_m;
  *capped = true;
  return std::sqrt(area_m2 / static_cast<double>(max_samples));
}

SurfaceSamples SampleSurface(const TriangleMesh& mesh, double spacing_m, uint64_t seed,
                             const Roi* roi, int threads) {
  OFFSITE_CHECK(spacing_m > 0 && std::isfinite(spacing_m), "sampling spacing must be > 0");
  const double density = 1.0 / (spacing_m * spacing_m);
  const size_t nt = mesh.triangles.size();
  OFFSITE_CHECK(nt < UINT32_MAX, "too many triangles to sample ({})", nt);
  SurfaceSamples out;
  out.spacing_m = spacing_m;
  // Pass 1: per-triangle counts (0 for triangles missing the ROI); 2 = fully inside.
  std::vector<uint32_t> counts(nt, 0);
  std::vector<uint8_t> inside_flag(nt, 0);
  std::vector<double> areas(nt, 0.0);
  ParallelFor(nt, threads, 4096, [&](size_t b, size_t e) {
    for (size_t t = b; t < e; ++t) {
      areas[t] = mesh.TriangleArea(t);
      bool fully_inside = true;
      if (roi && !BoxMeetsRoi(mesh, t, *roi, &fully_inside)) continue;
      inside_flag[t] = fully_inside ? 2 : 1;
      Random rng(Random::Derive(seed, t));
      const double expected = areas[t] * density;
      OFFSITE_CHECK(expected < 4e9, "triangle {} would get {:.3g} samples", t, expected);
      counts[t] = static_cast<uint32_t>(std::floor(expected + rng.Uniform()));
    }
  });
  std::vector<size_t> offsets(nt + 1, 0);
  for (size_t t = 0; t < nt; ++t) {
    offsets[t + 1] = offsets[t] + counts[t];
    out.total_area_m2 += areas[t];
    if (inside_flag[t]) out.candidate_area_m2 += areas[t];
    else ++out.skipped_triangles;
  }
  // Pass 2: positions (the same stream continues after the count draw).
  std::vector<Eigen::Vector3d> drawn(offsets[nt]);
  std::vector<uint32_t> drawn_on(offsets[nt]);
  std::vector<uint8_t> keep(roi ? drawn.size() : 0, 1);
  ParallelFor(nt, threads, 1024, [&](size_t b, size_t e) {
    for (size_t t = b; t < e; ++t) {
      if (!counts[t]) continue;
      Random rng(Random::Derive(seed, t));
      rng.Uniform();  // the count draw
      const auto& f = mesh.triangles[t];
      const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>();
      const Eigen::Vector3d ab = mesh.vertices[f[1]].cast<double>() - a;
      const Eigen::Vector3d ac = mesh.vertices[f[2]].cast<double>() - a;
      for (size_t i = offsets[t]; i < offsets[t + 1]; ++i) {
        // Uniform in the triangle: fold the unit square onto it.
        double u = rng.Uniform(), v = rng.Uniform();
        if (u + v > 1) {
          u = 1 - u;
          v = 1 - v;
        }
        drawn[i] = a + u * ab + v * ac;
        drawn_on[i] = static_cast<uint32_t>(t);
        if (roi && inside_flag[t] == 1) keep[i] = roi->Contains(drawn[i].head<2>());
      }
    }
  });
  if (!roi) {
    out.points = std::move(drawn);
    out.triangles = std::move(drawn_on);
    return out;
  }
  size_t kept = 0;
  for (size_t i = 0; i < drawn.size(); ++i)
    if (keep[i]) {
      drawn[kept] = drawn[i];
      drawn_on[kept++] = drawn_on[i];
    }
  out.outside_roi = drawn.size() - kept;
  drawn.resize(kept);
  drawn_on.resize(kept);
  out.points = std::move(drawn);
  out.triangles = std::move(drawn_on);
  return out;
}

}  // namespace offsite
