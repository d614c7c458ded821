// Completeness and Error per kind of surface: classes from the triangle labels and heights,
// per-class figures in metrics.json, labels inferred for a mesh without them, and the
// samples unchanged by carrying their triangles.
#include <gtest/gtest.h>

#include <cmath>

#include "core/atomic_file.h"
#include "core/json_io.h"
#include "core/ply_io.h"
#include "evaluate/evaluate.h"
#include "evaluate/evaluation_report.h"
#include "evaluate/ground_truth_samples.h"
#include "evaluate/surface_sampling.h"
#include "scenes/scene_loader.h"
#include "tests/evaluate/test_shapes.h"

namespace offsite {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

// Ground z = 0 over [0, 20]^2 around a 4 x 4 x 14 m tower at [8, 12]^2 (no floor): its
// walls are wall_low below 10 m and wall_high above, its top is a roof.
TriangleMesh Tower() {
  TriangleMesh m;
  const SurfaceLabel g = SurfaceLabel::kGround, w = SurfaceLabel::kWall;
  AddQuad(&m, {0, 0, 0}, {20, 0, 0}, {20, 8, 0}, {0, 8, 0}, g);
  AddQuad(&m, {0, 12, 0}, {20, 12, 0}, {20, 20, 0}, {0, 20, 0}, g);
  AddQuad(&m, {0, 8, 0}, {8, 8, 0}, {8, 12, 0}, {0, 12, 0}, g);
  AddQuad(&m, {12, 8, 0}, {20, 8, 0}, {20, 12, 0}, {12, 12, 0}, g);
  AddQuad(&m, {8, 8, 0}, {12, 8, 0}, {12, 8, 14}, {8, 8, 14}, w);
  AddQuad(&m, {12, 12, 0}, {8, 12, 0}, {8, 12, 14}, {12, 12, 14}, w);
  AddQuad(&m, {8, 12, 0}, {8, 8, 0}, {8, 8, 14}, {8, 12, 14}, w);
  AddQuad(&m, {12, 8, 0}, {12, 12, 0}, {12, 12, 14}, {12, 8, 14}, w);
  AddQuad(&m, {8, 8, 14}, {12, 8, 14}, {12, 12, 14}, {8, 12, 14}, SurfaceLabel::kRoof);
  return m;
}

TEST(Classes, TheRuleNamesEveryLabel) {
  EXPECT_EQ(ClassifySurface(SurfaceLabel::kGround, 3, 0, 10), SurfaceClass::kGround);
  EXPECT_EQ(ClassifySurface(SurfaceLabel::kRoof, 3, 0, 10), SurfaceClass::kRoof);
  EXPECT_EQ(ClassifySurface(SurfaceLabel::kRoofDetail, 30, 0, 10), SurfaceClass::kRoof);
  EXPECT_EQ(ClassifySurface(SurfaceLabel::kWall, 9.99, 0, 10), SurfaceClass::kWallLow);
  EXPECT_EQ(ClassifySurface(SurfaceLabel::kWindow, 10.0, 0, 10), SurfaceClass::kWallHigh);
  EXPECT_EQ(ClassifySurface(SurfaceLabel::kWall, 14, 5, 10), SurfaceClass::kWallLow);  // ground 5
  for (SurfaceLabel l : {SurfaceLabel::kBridge, SurfaceLabel::kVegetation, SurfaceLabel::kUnknown})
    EXPECT_EQ(ClassifySurface(l, 1, 0, 10), SurfaceClass::kOther);
  SurfaceClass c;
  EXPECT_TRUE(FindSurfaceClass("wall_high", &c));
  EXPECT_EQ(c, SurfaceClass::kWallHigh);
  EXPECT_FALSE(FindSurfaceClass("wall", &c));
}

TEST(Classes, CompletenessAndErrorPerClassOfARoofOnlyReconstruction) {
  const Scene scene = test::MakeScene(Tower(), test::MakeRoi(0, 0, 20, 20), "tower");
  // The roof, 3 cm above it, on a 2 cm grid that keeps 1 cm off its edges.
  std::vector<Vector3d> roof = test::Grid(8.01, 8.01, 11.99, 11.99, 14.03, 0.02);
  EvaluateOptions o;
  o.thresholds_m = {0.05, 0.1, 0.2};
  o.gt_spacing_m = 0.05;
  o.threads = 2;
  const EvaluationResult r = Evaluate(scene, test::Cloud(roof), o);
  const auto& c = r.classes;
  const ClassFigures& g = c[static_cast<int>(SurfaceClass::kGround)];
  const ClassFigures& top = c[static_cast<int>(SurfaceClass::kRoof)];
  const ClassFigures& low = c[static_cast<int>(SurfaceClass::kWallLow)];
  const ClassFigures& high = c[static_cast<int>(SurfaceClass::kWallHigh)];
  // Samples split by area (624 m^2): ground 400 - 16, roof 16, walls 16 x 10 and 16 x 4.
  const double n = static_cast<double>(r.gt_samples.size());
  EXPECT_EQ(g.gt_samples + top.gt_samples + low.gt_samples + high.gt_samples, r.gt_samples.size());
  EXPECT_EQ(c[static_cast<int>(SurfaceClass::kOther)].gt_samples, 0u);
  EXPECT_NEAR(top.gt_samples / n, 16.0 / 624, 0.002);
  EXPECT_NEAR(low.gt_samples / n, 160.0 / 624, 0.004);
  EXPECT_NEAR(high.gt_samples / n, 64.0 / 624, 0.003);
  EXPECT_DOUBLE_EQ(top.gt_area_m2, top.gt_samples * 0.05 * 0.05);
  // Completeness: the whole roof within 5 cm (the points are 3 cm above it, 2 cm apart);
  // nothing of the ground or the low walls; of the high walls only the top 20 cm at most.
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(top.completeness[k], 1.0) << k;
    EXPECT_EQ(g.completeness[k], 0.0) << k;
    EXPECT_EQ(low.completeness[k], 0.0) << k;
    EXPECT_LT(high.completeness[k], 0.2 / 4 + 0.01) << k;
  }
  EXPECT_GT(high.completeness[2], 0.0);
  EXPECT_LT(top.completeness_mean_m, 0.035);
  // Error: every point's closest triangle is the roof, 3 cm below it.
  EXPECT_EQ(top.error_points, roof.size());
  EXPECT_EQ(g.error_points + low.error_points + high.error_points, 0u);
  EXPECT_NEAR(top.error_90_m, 0.03, 1e-5);
  EXPECT_TRUE(std::isnan(g.error_90_m));
  EXPECT_EQ(r.error_points_unclassed, 0u);

  // metrics.json carries them.
  const std::string dir = test::TempDir("classes_metrics");
  WriteEvaluationOutputs(dir, r, o, {"tower (in code)", ""});
  const Json j = ReadJsonFile(dir + "/metrics.json");
  const Json& roof_j = j.at("classes").at("roof");
  EXPECT_EQ(roof_j.at("samples"), top.gt_samples);
  EXPECT_EQ(roof_j.at("completeness").size(), 3u);
  EXPECT_EQ(roof_j.at("completeness")[0], 1.0);
  EXPECT_NEAR(roof_j.at("error_90_m").get<double>(), 0.03, 1e-5);
  EXPECT_TRUE(j.at("classes").at("ground").at("error_90_m").is_null());
  EXPECT_TRUE(j.contains("class_rule"));
  EXPECT_EQ(j.at("options").at("wall_low_band_m"), 10.0);
}

TEST(Classes, AMeshWithoutLabelsIsLabelledOnLoading) {
  TriangleMesh m = Tower();
  m.triangle_labels.clear();
  const std::string dir = test::TempDir("classes_unlabelled");
  WriteMeshPly(dir + "/tower.ply", m);
  const Scene scene = LoadScene(dir + "/tower.ply");
  ASSERT_EQ(scene.mesh.triangle_labels.size(), scene.mesh.num_triangles());
  const TriangleMesh labelled = Tower();
  for (size_t t = 0; t < labelled.num_triangles(); ++t)
    EXPECT_EQ(scene.mesh.triangle_labels[t], labelled.triangle_labels[t]) << t;
}

TEST(Classes, SamplesKnowTheirTrianglesAndAreUnchanged) {
  // The points are drawn as before: the same seed gives the same points whatever the thread
  // count, each on the triangle it names.
  const TriangleMesh m = Tower();
  const Roi roi = test::MakeRoi(0, 0, 15, 20);
  const SurfaceSamples a = SampleSurface(m, 0.1, 5, &roi, 1), b = SampleSurface(m, 0.1, 5, &roi, 2);
  ASSERT_EQ(a.points, b.points);
  ASSERT_EQ(a.triangles, b.triangles);
  ASSERT_EQ(a.triangles.size(), a.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) {
    const auto& f = m.triangles[a.triangles[i]];
    const Vector3d p0 = m.vertices[f[0]].cast<double>();
    ASSERT_NEAR(m.TriangleNormal(a.triangles[i]).dot(a.points[i] - p0), 0, 1e-6);
  }
}

}  // namespace
}  // namespace offsite
