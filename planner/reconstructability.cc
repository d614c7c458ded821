#include "planner/reconstructability.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace offsite {

double ReconW1(double alpha_rad) {
  return 1.0 / (1.0 + std::exp(-kReconK1 * (alpha_rad - kReconAlpha1Rad)));
}

double ReconW2(double distance_m, double d_max_m) {
  return 1.0 - std::min(distance_m / d_max_m, 1.0);
}

double ReconW3(double alpha_rad) {
  return 1.0 - 1.0 / (1.0 + std::exp(-kReconK3 * (alpha_rad - kReconAlpha3Rad)));
}

double PairReconstructability(double alpha_rad, double d_m, double theta_m_rad, double d_max_m) {
  if (alpha_rad > kMaxParallaxRad || theta_m_rad > kMaxViewAngleRad) return 0.0;
  return ReconW1(alpha_rad) * ReconW2(d_m, d_max_m) * ReconW3(alpha_rad) * std::cos(theta_m_rad);
}

namespace {
double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 of cross and dot is accurate for small and large angles alike.
  return std::atan2(a.cross(b).norm(), a.dot(b));
}
}  // namespace

double PairReconstructability(const Eigen::Vector3d& sample, const Eigen::Vector3d& normal,
                              const Eigen::Vector3d& view_i, const Eigen::Vector3d& view_j,
                              double d_max_m) {
  const Eigen::Vector3d ri = view_i - sample, rj = view_j - sample;
  const double alpha = AngleBetween(ri, rj);
  const double d_m = std::max(ri.norm(), rj.norm());
  const double theta_m = std::max(AngleBetween(ri, normal), AngleBetween(rj, normal));
  return PairReconstructability(alpha, d_m, theta_m, d_max_m);
}

double ReconstructabilityThreshold(double d_max_factor) {
  OFFSITE_REQUIRE(d_max_factor > 0 && std::isfinite(d_max_factor),
                  "d_max factor must be positive, got {}", d_max_factor);
  // Unit rays at polar angle theta about n = +z, 120 deg apart in azimuth. Their pairwise
  // angle satisfies cos(alpha) = cos^2(theta) + sin^2(theta) cos(120 deg)
  //                            = 1 - 1.5 sin^2(theta).
  const double alpha = kThresholdParallaxRad;
  const double theta = std::asin(std::sqrt((1.0 - std::cos(alpha)) / 1.5));
  const double d_gsd = 1.0;  // the value does not depend on the scale
  const Eigen::Vector3d s = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d cams[3];
  for (int k = 0; k < 3; ++k) {
    const double phi = 2.0 * kPi * k / 3.0;
    cams[k] = d_gsd * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                      std::sin(theta) * std::sin(phi), std::cos(theta));
  }
  double h = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      h += PairReconstructability(s, n, cams[i], cams[j], d_max_factor * d_gsd);
  return h;
}

}  // namespace offsite
