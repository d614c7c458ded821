// The reconstructability heuristic of a sample seen by a view pair (paper Sec. 4, Eq. 1-2;
// Smith et al. 2018), and the threshold t_h of the three-camera configuration (Fig. 4b).
#pragma once

#include <Eigen/Core>

#include "core/camera.h"

namespace offsite {

// The paper's constants (Sec. 4, after Eq. 2), fixed as METHOD.md states them.
constexpr double kReconK1 = 32.0;            // w1 slope, 1/rad
constexpr double kReconAlpha1Rad = kPi / 16;  // w1 centre, rad
constexpr double kReconK3 = 8.0;             // w3 slope, 1/rad
constexpr double kReconAlpha3Rad = kPi / 4;   // w3 centre, rad
constexpr double kMaxParallaxRad = kPi / 3;   // q = 0 when alpha > 60 deg
constexpr double kMaxViewAngleRad = kPi / 4;  // q = 0 when theta_m > 45 deg
constexpr double kThresholdParallaxRad = kPi / 12;  // 15 deg between every pair (Fig. 4b)

// w1(alpha) = 1 / (1 + exp(-k1 (alpha - alpha1))): penalises small parallax.
double ReconW1(double alpha_rad);
// w2(d) = 1 - min(d / d_max, 1): penalises distance.
double ReconW2(double distance_m, double d_max_m);
// w3(alpha) = 1 - 1 / (1 + exp(-k3 (alpha - alpha3))): penalises large parallax.
double ReconW3(double alpha_rad);

// q for a pair already known to see the sample, from the pair's parallax alpha, the longer
// distance d_m and the larger view angle theta_m (to the normal). Zero beyond the cutoffs
// (alpha > 60 deg or theta_m > 45 deg).
double PairReconstructability(double alpha_rad, double d_m, double theta_m_rad, double d_max_m);

// q(s, v_i, v_j) from geometry: sample position and unit normal, two camera centres.
double PairReconstructability(const Eigen::Vector3d& sample, const Eigen::Vector3d& normal,
                              const Eigen::Vector3d& view_i, const Eigen::Vector3d& view_j,
                              double d_max_m);

// t_h: h(s, U) of the ideal minimal configuration (Fig. 4b): three cameras at distance
// d_GSD from s, placed symmetrically about n_s (the normal is orthogonal to the triangle of
// camera centres) with a parallax of 15 deg between every pair, and d_max = d_max_factor *
// d_GSD. Built geometrically and evaluated with PairReconstructability; 1.3006 for the
// defaults (d_max = 2 d_GSD).
double ReconstructabilityThreshold(double d_max_factor = 2.0);

}  // namespace offsite
