#include "planner/reconstructability.h"

#include <gtest/gtest.h>

#include <cmath>

namespace offsite {
namespace {

// Hand-computed from the paper's formulas (k1 = 32, a1 = pi/16, k3 = 8, a3 = pi/4).
TEST(Reconstructability, WeightsMatchHandComputedValues) {
  EXPECT_NEAR(ReconW1(DegToRad(15)), 0.890357218, 1e-9);
  EXPECT_NEAR(ReconW1(DegToRad(30)), 0.999971682, 1e-9);
  EXPECT_NEAR(ReconW1(DegToRad(5)), 0.029579196, 1e-9);
  EXPECT_NEAR(ReconW1(kPi / 16), 0.5, 1e-12);  // the centre of the sigmoid
  EXPECT_NEAR(ReconW3(DegToRad(15)), 0.985061911, 1e-9);
  EXPECT_NEAR(ReconW3(DegToRad(30)), 0.890357218, 1e-9);
  EXPECT_NEAR(ReconW3(DegToRad(50)), 0.332226584, 1e-9);
  EXPECT_NEAR(ReconW3(kPi / 4), 0.5, 1e-12);
  EXPECT_NEAR(ReconW2(0.0, 80.0), 1.0, 1e-12);
  EXPECT_NEAR(ReconW2(20.0, 80.0), 0.75, 1e-12);
  EXPECT_NEAR(ReconW2(80.0, 80.0), 0.0, 1e-12);
  EXPECT_NEAR(ReconW2(120.0, 80.0), 0.0, 1e-12);  // min(d / d_max, 1)
}

TEST(Reconstructability, PairValueAndCutoffs) {
  // alpha = 30 deg, d_m = d_max / 4, theta_m = 20 deg.
  EXPECT_NEAR(PairReconstructability(DegToRad(30), 20.0, DegToRad(20), 80.0), 0.627478811, 1e-9);
  EXPECT_GT(PairReconstructability(DegToRad(59.9), 20.0, DegToRad(10), 80.0), 0.0);
  EXPECT_EQ(PairReconstructability(DegToRad(60.1), 20.0, DegToRad(10), 80.0), 0.0);
  EXPECT_GT(PairReconstructability(DegToRad(20), 20.0, DegToRad(44.9), 80.0), 0.0);
  EXPECT_EQ(PairReconstructability(DegToRad(20), 20.0, DegToRad(45.1), 80.0), 0.0);
}

TEST(Reconstructability, GeometricFormAgreesWithTheAngles) {
  const Eigen::Vector3d s(1, 2, 3), n(0, 0, 1);
  // Two views at distances 10 and 15, 20 and 10 deg off the normal on opposite sides:
  // alpha = 30, theta_m = 20, d_m = 15.
  const Eigen::Vector3d vi = s + 10 * Eigen::Vector3d(std::sin(DegToRad(20)), 0, std::cos(DegToRad(20)));
  const Eigen::Vector3d vj = s + 15 * Eigen::Vector3d(-std::sin(DegToRad(10)), 0, std::cos(DegToRad(10)));
  const double expect = ReconW1(DegToRad(30)) * ReconW2(15, 40) * ReconW3(DegToRad(30)) *
                        std::cos(DegToRad(20));
  EXPECT_NEAR(PairReconstructability(s, n, vi, vj, 40.0), expect, 1e-12);
  EXPECT_NEAR(PairReconstructability(s, n, vj, vi, 40.0), expect, 1e-12);
}

TEST(Reconstructability, ThresholdOfTheThreeCameraConfiguration) {
  // Computed from the geometry, not hard-coded: 1.3006 to four places (METHOD.md).
  const double t = ReconstructabilityThreshold(2.0);
  EXPECT_NEAR(t, 1.3006, 5e-5);
  EXPECT_NEAR(t, 1.300557, 1e-6);
  // With d_max = 4 d_GSD, w2 goes from 0.5 to 0.75: t_h scales by 1.5.
  EXPECT_NEAR(ReconstructabilityThreshold(4.0), 1.5 * t, 1e-9);
}

}  // namespace
}  // namespace offsite
