#include "planner/surface_sampling.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/random.h"
#include "test_scenes.h"

namespace offsite {
namespace {

TEST(Sampling, DiskDiameterFromTheCamera) {
  // 30 mm on 36 mm: tan(FOV / 2) = 0.6, so d_prj = 1.2 d and D_disk = 0.18 d at 85% overlap.
  EXPECT_NEAR(ProjectedFootprintM(50.0, 2 * std::atan(0.6)), 60.0, 1e-9);
}

TEST(Sampling, SpacingCoverageAndUniformity) {
  Proxy proxy = testing::EmptyProxy(60);
  proxy.buildings.push_back(testing::Building(1, {testing::BoxLayer(-20, -20, 20, 20, 0, 30)}));
  const TriangleMesh mesh = ProxySurfaceMesh(proxy);
  const double D = 4.0;
  const SamplingResult r = PoissonDiskSample(mesh, D, 7);
  ASSERT_GT(r.samples.size(), 300u);
  // No two samples closer than D (brute force).
  double min_d = 1e9;
  for (size_t i = 0; i < r.samples.size(); ++i)
    for (size_t j = i + 1; j < r.samples.size(); ++j)
      min_d = std::min(min_d, (r.samples[i].position - r.samples[j].position).norm());
  EXPECT_GE(min_d, D);
  // Near-maximal: random surface points lie within 1.5 D of a sample.
  Random rng(3);
  int far = 0, tested = 0;
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    for (int k = 0; k < 5; ++k) {
      const double a = std::sqrt(rng.Uniform()), b = rng.Uniform();
      const Eigen::Vector3i& tri = mesh.triangles[t];
      const Eigen::Vector3d p = (1 - a) * mesh.vertices[tri[0]].cast<double>() +
                                a * (1 - b) * mesh.vertices[tri[1]].cast<double>() +
                                a * b * mesh.vertices[tri[2]].cast<double>();
      double best = 1e9;
      for (const auto& s : r.samples) best = std::min(best, (s.position - p).norm());
      ++tested;
      far += best > 1.5 * D;
    }
  }
  EXPECT_LT(far, tested / 100);
  // Uniform by area: samples per class in proportion to its area (roof 1600, walls
  // 4 * 40 * 30 = 4800, ground 120^2 - 1600 = 12800 m2).
  const double total = 1600 + 4800 + 12800;
  const double n = static_cast<double>(r.samples.size());
  EXPECT_NEAR(r.roof_samples / n, 1600 / total, 0.03);
  EXPECT_NEAR(r.wall_samples / n, 4800 / total, 0.04);
  EXPECT_NEAR(r.ground_samples / n, 12800 / total, 0.04);
  // Ground samples lie in the ROI and outside the footprint; normals are unit and outward.
  for (const auto& s : r.samples) {
    EXPECT_NEAR(s.normal.norm(), 1.0, 1e-6);
    if (s.label == SurfaceLabel::kGround) {
      EXPECT_TRUE(proxy.roi.Contains(Vec2(s.position.x(), s.position.y())));
      EXPECT_FALSE(std::abs(s.position.x()) < 20 - 1e-6 && std::abs(s.position.y()) < 20 - 1e-6);
      EXPECT_NEAR(s.normal.z(), 1.0, 1e-9);
    }
    if (s.label == SurfaceLabel::kWall) {
      EXPECT_NEAR(s.normal.z(), 0.0, 1e-6);
      // Outward: the normal points away from the building's centre.
      EXPECT_GT(s.normal.x() * s.position.x() + s.normal.y() * s.position.y(), 0.0);
    }
  }
}

TEST(Sampling, DeterministicForASeed) {
  const Proxy proxy = testing::SmallTown();
  const TriangleMesh mesh = ProxySurfaceMesh(proxy);
  const SamplingResult a = PoissonDiskSample(mesh, 6.0, 11), b = PoissonDiskSample(mesh, 6.0, 11);
  const SamplingResult c = PoissonDiskSample(mesh, 6.0, 12);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i)
    EXPECT_EQ(a.samples[i].position, b.samples[i].position);
  bool differs = a.samples.size() != c.samples.size();
  for (size_t i = 0; !differs && i < a.samples.size(); ++i)
    differs = a.samples[i].position != c.samples[i].position;
  EXPECT_TRUE(differs);
}

TEST(Sampling, RejectsBadInput) {
  EXPECT_THROW(PoissonDiskSample(TriangleMesh(), 1.0, 1), Error);
  const TriangleMesh mesh = ProxySurfaceMesh(testing::SmallTown());
  EXPECT_THROW(PoissonDiskSample(mesh, 0.0, 1), Error);
  EXPECT_THROW(PoissonDiskSample(mesh, std::nan(""), 1), Error);
}

}  // namespace
}  // namespace offsite
