// Analytic checks of the evaluator: distances, completeness, percentiles, crop counts.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

#include "evaluate/distance_stats.h"
#include "evaluate/distances.h"
#include "evaluate/evaluate.h"
#include "evaluate/surface_sampling.h"
#include "tests/evaluate/test_shapes.h"

namespace offsite {
namespace {

using test::Cloud;
using test::Grid;
using test::MakeRoi;
using test::MakeScene;
using test::Plane;

double Percentile(const DistanceSummary& s, double p) {
  const double v = PercentileValue(s, p);
  if (std::isnan(v)) ADD_FAILURE() << "percentile " << p << " not reported";
  return v;
}

TEST(DistanceStats, PercentilesInterpolateLikeNumpy) {
  // numpy.percentile([4, 1, 3, 2], [50, 90, 25]) = [2.5, 3.7, 1.75]
  const DistanceSummary s = SummarizeDistances({4, 1, 3, 2}, {25, 50, 90, 100}, {1.5, 3.0, 10.0});
  EXPECT_DOUBLE_EQ(s.percentiles_m[0], 1.75);
  EXPECT_DOUBLE_EQ(s.percentiles_m[1], 2.5);
  EXPECT_DOUBLE_EQ(s.percentiles_m[2], 3.7);
  EXPECT_DOUBLE_EQ(s.percentiles_m[3], 4.0);
  EXPECT_DOUBLE_EQ(s.mean_m, 2.5);
  EXPECT_DOUBLE_EQ(s.max_m, 4.0);
  // Strictly below the threshold: 3.0 is not within 3.0.
  EXPECT_EQ(s.within, (std::vector<size_t>{1, 2, 4}));
  EXPECT_DOUBLE_EQ(s.share[1], 0.5);
}

TEST(DistanceStats, NoNeighbourSitsAtTheTopAndFailsEveryThreshold) {
  const double inf = std::numeric_limits<double>::infinity();
  const DistanceSummary s = SummarizeDistances({0.0, 0.0, 0.0, inf}, {50, 66, 75, 99}, {1.0});
  EXPECT_EQ(s.no_neighbour, 1u);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.percentiles_m[0], 0.0);
  EXPECT_DOUBLE_EQ(s.percentiles_m[1], 0.0);  // rank 1.98: between two zeros
  EXPECT_TRUE(std::isinf(s.percentiles_m[2]));  // rank 2.25: reaches into the inf tail
  EXPECT_TRUE(std::isinf(s.percentiles_m[3]));
  EXPECT_DOUBLE_EQ(s.share[0], 0.75);
  EXPECT_DOUBLE_EQ(s.mean_m, 0.0);  // over the finite ones, and said so
  const DistanceSummary empty = SummarizeDistances({}, {50}, {1.0});
  EXPECT_TRUE(std::isnan(empty.percentiles_m[0]));
  EXPECT_TRUE(std::isnan(empty.share[0]));
}

TEST(DistanceStats, CumulativeSharesCountStrictlyBelowEachEdge) {
  const std::vector<double> c = CumulativeShares({0.0, 0.5, 1.0, 1.5, 10.0}, 2.0, 4);
  // edges 0, 0.5, 1, 1.5, 2
  EXPECT_EQ(c, (std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8}));
}

TEST(SurfaceSampling, UniformByAreaDeterministicAndInsideTheRoi) {
  // Two planes of areas 4 and 1 m^2: samples split 4:1.
  TriangleMesh m = Plane(0, 0, 2, 2, 0, 3);
  m.Append(Plane(5, 5, 6, 6, 1, 1));
  const double spacing = 0.01;  // 10000 per m^2
  const SurfaceSamples s = SampleSurface(m, spacing, 7, nullptr, 2);
  const double expected = 5.0 / (spacing * spacing);
  EXPECT_NEAR(s.points.size(), expected, 4 * std::sqrt(expected));
  EXPECT_NEAR(s.total_area_m2, 5.0, 1e-9);
  size_t on_big = 0;
  for (const auto& p : s.points) on_big += p.z() == 0;
  EXPECT_NEAR(static_cast<double>(on_big) / s.points.size(), 0.8, 0.01);
  // Same seed, other thread count: identical samples.
  const SurfaceSamples again = SampleSurface(m, spacing, 7, nullptr, 1);
  ASSERT_EQ(again.points.size(), s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i) ASSERT_EQ(again.points[i], s.points[i]);
  // Uniform over the big square: each quadrant holds a quarter.
  size_t quadrant = 0;
  for (const auto& p : s.points) quadrant += p.z() == 0 && p.x() < 1 && p.y() < 1;
  EXPECT_NEAR(static_cast<double>(quadrant) / on_big, 0.25, 0.01);
  // ROI: only [0, 1] x [0, 2] of the big plane; the small plane is never sampled.
  const Roi roi = MakeRoi(0, 0, 1, 2);
  const SurfaceSamples in = SampleSurface(m, spacing, 7, &roi, 2);
  for (const auto& p : in.points) ASSERT_TRUE(roi.Contains(p.head<2>()));
  EXPECT_NEAR(in.points.size(), 2.0 / (spacing * spacing), 4 * std::sqrt(2e4));
  // Cells of the 3 x 3 big plane are 2/3 m wide: two columns meet x <= 1, the third and
  // the small plane are never sampled.
  EXPECT_EQ(in.skipped_triangles, 3u * 2 + 2);
  EXPECT_NEAR(in.candidate_area_m2, 6 * 4.0 / 9, 1e-6);  // float vertices
  EXPECT_GT(in.outside_roi, 0u);
}

TEST(SurfaceSampling, SpacingIsRaisedToTheSampleBudget) {
  bool capped = false;
  EXPECT_DOUBLE_EQ(ResolveSpacing(100.0, 0.1, 1'000'000, &capped), 0.1);
  EXPECT_FALSE(capped);
  EXPECT_DOUBLE_EQ(ResolveSpacing(100.0, 0.001, 10'000, &capped), 0.1);
  EXPECT_TRUE(capped);
}

TEST(Distances, PointToSurfaceIsToTrianglesNotVertices) {
  // A single large square: a point above its centre is far from every vertex.
  const TriangleMesh m = Plane(-50, -50, 50, 50, 0, 1);
  RayCaster caster(m);
  const std::vector<Eigen::Vector3d> q = {{0, 0, 0.25}, {60, 0, 0}, {0.3, -0.2, -1.5}};
  const std::vector<double> d = SurfaceDistances(caster, q, 0, 0.01, 2, "test");
  EXPECT_DOUBLE_EQ(d[0], 0.25);
  EXPECT_DOUBLE_EQ(d[1], 10.0);  // beyond the edge: to the edge
  EXPECT_DOUBLE_EQ(d[2], 1.5);
  // With a search limit, the far one has no neighbour.
  const std::vector<double> lim = SurfaceDistances(caster, q, 5.0, 0.01, 2, "test");
  EXPECT_DOUBLE_EQ(lim[0], 0.25);
  EXPECT_TRUE(std::isinf(lim[1]));
}

TEST(Distances, KdTreeMatchesBruteForce) {
  Random rng(3);
  std::vector<Eigen::Vector3d> pts(3000), q(500);
  for (auto& p : pts) p = Eigen::Vector3d(rng.Uniform(0, 10), rng.Uniform(0, 10), rng.Uniform(0, 1));
  for (auto& p : q) p = Eigen::Vector3d(rng.Uniform(-2, 12), rng.Uniform(-2, 12), rng.Uniform(-1, 2));
  PointIndex index(pts);
  const std::vector<double> d = index.NearestDistances(q, 0, 2, "test");
  for (size_t i = 0; i < q.size(); ++i) {
    double best = 1e300;
    for (const auto& p : pts) best = std::min(best, (p - q[i]).norm());
    ASSERT_DOUBLE_EQ(d[i], best);
    const double lim = index.NearestDistance(q[i], 0.5);
    if (best < 0.5) ASSERT_DOUBLE_EQ(lim, best);
    else ASSERT_TRUE(std::isinf(lim));
  }
  PointIndex empty(std::vector<Eigen::Vector3d>{});
  EXPECT_TRUE(std::isinf(empty.NearestDistance(Eigen::Vector3d::Zero())));
}

TEST(Evaluate, PlaneOffsetByDGivesEveryErrorExactlyD) {
  const double d = 0.037;
  Scene scene = MakeScene(Plane(0, 0, 10, 10, 0, 4), MakeRoi(0, 0, 10, 10));
  EvaluateOptions o;
  o.gt_spacing_m = 0.05;
  const EvaluationResult r = Evaluate(scene, Cloud(Grid(0, 0, 10, 10, d, 0.02)), o);
  ASSERT_EQ(r.error_points.size(), 501u * 501u);
  EXPECT_EQ(r.cropped_outside_roi, 0u);
  for (double e : r.error_m) ASSERT_NEAR(e, d, 1e-12);
  for (double p : r.error.percentiles_m) EXPECT_NEAR(p, d, 1e-12);
  EXPECT_NEAR(r.error.mean_m, d, 1e-12);
  // Thresholds 0.02 / 0.05 / 0.075: the error d = 0.037 is within the last two only.
  EXPECT_DOUBLE_EQ(r.precision[0], 0.0);
  EXPECT_DOUBLE_EQ(r.precision[1], 1.0);
  EXPECT_DOUBLE_EQ(r.precision[2], 1.0);
  // Completeness: each GT sample is at least d and at most sqrt(d^2 + half-diagonal^2) away.
  const double worst = std::sqrt(d * d + 2 * 0.01 * 0.01);
  for (double c : r.completeness_m) {
    ASSERT_GE(c, d - 1e-12);
    ASSERT_LE(c, worst + 1e-12);
  }
  EXPECT_DOUBLE_EQ(r.recall[0], 0.0);
  EXPECT_DOUBLE_EQ(r.recall[1], 1.0);
  EXPECT_DOUBLE_EQ(r.fscore[1], 1.0);
  EXPECT_DOUBLE_EQ(r.fscore[0], 0.0);
  EXPECT_NEAR(r.average_distance_m, 0.5 * (d + r.completeness.mean_m), 1e-12);
  EXPECT_NEAR(r.gt_samples.size(), 100 / (0.05 * 0.05), 4 * std::sqrt(4e4));
}

TEST(Evaluate, MeshReconstructionOffsetByDMeasuresSurfaceToSurface) {
  const double d = 0.012;
  Scene scene = MakeScene(Plane(0, 0, 4, 4, 0, 2), MakeRoi(0, 0, 4, 4));
  EvaluateOptions o;
  o.gt_spacing_m = 0.02;
  o.mesh_spacing_m = 0.03;
  const EvaluationResult r = Evaluate(scene, test::MeshReconstruction(Plane(0, 0, 4, 4, d, 3)), o);
  EXPECT_TRUE(r.reconstruction_is_mesh);
  EXPECT_NEAR(r.mesh_samples, 16 / (0.03 * 0.03), 4 * std::sqrt(16 / (0.03 * 0.03)));
  EXPECT_EQ(r.error_points.size(), r.mesh_samples);
  for (double e : r.error_m) ASSERT_NEAR(e, d, 1e-6);  // float vertices of the GT: exact d
  for (double c : r.completeness_m) ASSERT_NEAR(c, d, 1e-6);  // to the surface, not samples
  EXPECT_DOUBLE_EQ(r.recall[0], 1.0);
}

TEST(Evaluate, CloudCoveringHalfABoxGivesHalfCompleteness) {
  const TriangleMesh box = test::Box(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(2, 2, 2));
  Scene scene = MakeScene(box, MakeRoi(-1, -1, 3, 3));
  // The box's surface where x < 1 is half its area (the x = 0 face and half of four faces).
  const SurfaceSamples dense = SampleSurface(box, 0.004, 11, nullptr, 2);
  std::vector<Eigen::Vector3d> half;
  for (const auto& p : dense.points)
    if (p.x() < 1) half.push_back(p);
  EvaluateOptions o;
  o.gt_spacing_m = 0.01;
  const EvaluationResult r = Evaluate(scene, Cloud(half), o);
  // The covered half plus a band of at most threshold width along the 8 m cut line.
  for (size_t k = 0; k < o.thresholds_m.size(); ++k) {
    EXPECT_GT(r.recall[k], 0.49) << k;
    EXPECT_LT(r.recall[k], 0.5 + 8 * o.thresholds_m[k] / 24 + 0.01) << k;
    EXPECT_DOUBLE_EQ(r.precision[k], 1.0);  // every point lies on the ground truth
  }
  EXPECT_NEAR(r.recall[0], 0.5, 0.012);
  for (double e : r.error_m) ASSERT_LT(e, 1e-6);
}

TEST(Evaluate, SphereWithGaussianNoiseGivesTheNoisePercentiles) {
  const double radius = 1.0, sigma = 0.01;
  Scene scene = MakeScene(test::Icosphere(radius, 6, Eigen::Vector3d(0, 0, 5)), MakeRoi(-2, -2, 2, 2));
  Random rng(5);
  std::vector<Eigen::Vector3d> pts(200000);
  for (auto& p : pts) {
    Eigen::Vector3d dir(rng.Normal(), rng.Normal(), rng.Normal());
    p = Eigen::Vector3d(0, 0, 5) + (radius + rng.Normal(0, sigma)) * dir.normalized();
  }
  EvaluateOptions o;
  o.gt_spacing_m = 0.02;
  const EvaluationResult r = Evaluate(scene, Cloud(pts), o);
  // |N(0, sigma)| has percentiles sigma * Phi^-1((1 + p) / 2) and mean sigma * sqrt(2 / pi).
  EXPECT_NEAR(Percentile(r.error, 50), 0.6745 * sigma, 0.02 * 0.6745 * sigma);
  EXPECT_NEAR(Percentile(r.error, 90), 1.6449 * sigma, 0.02 * 1.6449 * sigma);
  EXPECT_NEAR(Percentile(r.error, 95), 1.9600 * sigma, 0.02 * 1.9600 * sigma);
  EXPECT_NEAR(Percentile(r.error, 99), 2.5758 * sigma, 0.03 * 2.5758 * sigma);
  EXPECT_NEAR(r.error.mean_m, std::sqrt(2 / M_PI) * sigma, 0.02 * sigma);
  // Share within 0.02 m = P(|N| < 2 sigma) = 95.45 %.
  EXPECT_NEAR(r.precision[0], 0.9545, 0.003);
}

TEST(Evaluate, FarPointsLandInTheHighPercentilesNotDropped) {
  Scene scene = MakeScene(Plane(0, 0, 10, 10, 0, 1), MakeRoi(0, 0, 10, 10));
  std::vector<Eigen::Vector3d> pts = Grid(0, 0, 10, 10, 0, 0.1);  // 10201 on the surface
  const size_t on_surface = pts.size();
  for (int i = 0; i < 400; ++i) pts.emplace_back(0.5 + i * 0.02, 5, 7.0);  // 7 m above
  EvaluateOptions o;
  o.gt_spacing_m = 0.1;
  const EvaluationResult r = Evaluate(scene, Cloud(pts), o);
  EXPECT_EQ(r.error.count, on_surface + 400);
  EXPECT_EQ(r.error.no_neighbour, 0u);
  // 400 of 10601 = 3.8 %: the 97th percentile and above are 7 m, the 95th is 0.
  EXPECT_NEAR(Percentile(r.error, 95), 0.0, 1e-12);
  EXPECT_NEAR(Percentile(r.error, 98), 7.0, 1e-9);
  EXPECT_NEAR(Percentile(r.error, 99), 7.0, 1e-9);
  EXPECT_NEAR(r.error.max_m, 7.0, 1e-9);
  EXPECT_NEAR(r.error.mean_m, 7.0 * 400 / (on_surface + 400), 1e-9);
  EXPECT_NEAR(r.precision[0], static_cast<double>(on_surface) / (on_surface + 400), 1e-12);
}

TEST(Evaluate, SearchLimitCountsPointsWithoutNeighbourNeverAsZero) {
  Scene scene = MakeScene(Plane(0, 0, 10, 10, 0, 1), MakeRoi(0, 0, 10, 10));
  std::vector<Eigen::Vector3d> pts = Grid(0, 0, 5, 10, 0, 0.05);  // covers the west half
  pts.emplace_back(5, 5, 3.0);                                    // 3 m above the plane
  EvaluateOptions o;
  o.gt_spacing_m = 0.05;
  o.max_distance_m = 1.0;
  const EvaluationResult r = Evaluate(scene, Cloud(pts), o);
  EXPECT_EQ(r.error.no_neighbour, 1u);
  EXPECT_EQ(r.error.count, pts.size());
  EXPECT_TRUE(std::isinf(r.error_m.back()));
  EXPECT_FALSE(std::isinf(Percentile(r.error, 99)));  // 1 of 20302: below p99
  EXPECT_NEAR(r.error.mean_m, 0.0, 1e-12);
  EXPECT_NEAR(r.precision[2], 1.0 - 1.0 / pts.size(), 1e-12);
  // GT samples east of x = 6 are more than 1 m from every point: no neighbour.
  size_t far = 0;
  for (const auto& s : r.gt_samples) far += s.x() > 6.0 + 1e-9;
  EXPECT_GE(r.completeness.no_neighbour, far);
  EXPECT_GT(r.completeness.no_neighbour, r.gt_samples.size() * 0.35);
  EXPECT_TRUE(std::isinf(Percentile(r.completeness, 90)));
  EXPECT_NEAR(r.recall[2], 0.5, 0.02);
}

TEST(Evaluate, CropsPointsOutsideTheRoiAndCountsThem) {
  Scene scene = MakeScene(Plane(-10, -10, 20, 20, 0, 3), MakeRoi(0, 0, 10, 10));
  std::vector<Eigen::Vector3d> pts = Grid(-5, -5, 15, 15, 0.01, 0.25);  // 81 x 81
  size_t inside = 0;
  for (const auto& p : pts) inside += p.x() >= 0 && p.x() <= 10 && p.y() >= 0 && p.y() <= 10;
  EvaluateOptions o;
  o.gt_spacing_m = 0.05;
  const EvaluationResult r = Evaluate(scene, Cloud(pts), o);
  EXPECT_EQ(inside, 41u * 41u);
  EXPECT_EQ(r.error_points.size(), inside);
  EXPECT_EQ(r.cropped_outside_roi, pts.size() - inside);
  for (const auto& s : r.gt_samples) ASSERT_TRUE(scene.roi.Contains(s.head<2>()));
  // Only the ROI's 100 m^2 of the 900 m^2 plane is sampled.
  EXPECT_NEAR(r.gt_samples.size(), 100 / (0.05 * 0.05), 4 * std::sqrt(4e4));
  EXPECT_GT(r.gt_samples_outside_roi, 0u);
  // Completeness uses every reconstructed point: samples on the ROI border are not
  // penalised for their nearest point lying just outside.
  const double half_diag = std::sqrt(2.0) * 0.125;
  for (double c : r.completeness_m) ASSERT_LE(c, std::sqrt(0.01 * 0.01 + half_diag * half_diag) + 1e-9);
}

TEST(Evaluate, TransformAndInputFrameMapTheReconstructionFirst) {
  Scene scene = MakeScene(Plane(0, 0, 10, 10, 0, 2), MakeRoi(0, 0, 10, 10));
  scene.origin = Eigen::Vector3d(457000.25, 78000.5, 3.0);
  const std::vector<Eigen::Vector3d> local = Grid(1, 1, 9, 9, 0.03, 0.1);
  // A rigid motion T; the file holds T^-1 applied to input-frame (CRS) coordinates.
  Eigen::Affine3d t = Eigen::Translation3d(12.5, -3.0, 1.0) *
                      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.1, 1).normalized());
  std::vector<Eigen::Vector3d> file;
  for (const auto& p : local) file.push_back(t.inverse() * (p + scene.origin));
  EvaluateOptions o;
  o.gt_spacing_m = 0.1;
  o.frame = "input";
  o.transform = t.matrix();
  const EvaluationResult r = Evaluate(scene, Cloud(file), o);
  ASSERT_EQ(r.error_points.size(), local.size());
  for (double e : r.error_m) ASSERT_NEAR(e, 0.03, 1e-6);
  EXPECT_NEAR(r.transform_scale, 1.0, 1e-12);
  // Without the transform everything lies far outside the ROI: all cropped, counted.
  o.transform.reset();
  const EvaluationResult off = Evaluate(scene, Cloud(file), o);
  EXPECT_EQ(off.error_points.size(), 0u);
  EXPECT_EQ(off.cropped_outside_roi, local.size());
  EXPECT_TRUE(std::isnan(off.precision[0]));
  EXPECT_TRUE(std::isnan(off.fscore[0]));
}

TEST(Evaluate, SameInputsSameFiguresWhateverTheThreadCount) {
  Scene scene = MakeScene(test::Icosphere(2.0, 4, Eigen::Vector3d(0, 0, 2)), MakeRoi(-3, -3, 3, 3));
  Random rng(9);
  std::vector<Eigen::Vector3d> pts(30000);
  for (auto& p : pts) p = Eigen::Vector3d(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(0, 4));
  EvaluateOptions o;
  o.gt_spacing_m = 0.05;
  o.threads = 1;
  const EvaluationResult a = Evaluate(scene, Cloud(pts), o);
  o.threads = 2;
  const EvaluationResult b = Evaluate(scene, Cloud(pts), o);
  EXPECT_EQ(a.error_m, b.error_m);
  EXPECT_EQ(a.completeness_m, b.completeness_m);
  EXPECT_EQ(a.error.percentiles_m, b.error.percentiles_m);
  EXPECT_EQ(a.average_distance_m, b.average_distance_m);
  o.seed = 2;
  const EvaluationResult c = Evaluate(scene, Cloud(pts), o);
  EXPECT_FALSE(a.gt_samples == c.gt_samples);
}

TEST(Evaluate, BadInputsAreErrors) {
  Scene scene = MakeScene(Plane(0, 0, 1, 1, 0), MakeRoi(0, 0, 1, 1));
  EvaluateOptions o;
  const std::vector<Eigen::Vector3d> one(1, Eigen::Vector3d(0.5, 0.5, 0));
  EXPECT_THROW(Evaluate(scene, Cloud(std::vector<Eigen::Vector3d>()), o), Error);
  Scene no_mesh = MakeScene(TriangleMesh(), MakeRoi(0, 0, 1, 1));
  EXPECT_THROW(Evaluate(no_mesh, Cloud(one), o), Error);
  Scene no_roi = MakeScene(Plane(0, 0, 1, 1, 0), Roi());
  EXPECT_THROW(Evaluate(no_roi, Cloud(one), o), Error);
  o.thresholds_m = {0.05, 0.02};  // not ascending
  EXPECT_THROW(Evaluate(scene, Cloud(one), o), Error);
}

}  // namespace
}  // namespace offsite
