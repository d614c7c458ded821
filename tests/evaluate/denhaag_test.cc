// Real data: the DenHaag LoD2 city mesh as ground truth, and a noisy, partial sampling of
// it in the scene's input frame (EPSG:28992 metres, as a LiDAR scan would come) as the
// reconstruction (data/denhaag, kept in the repository).
#include <gtest/gtest.h>

#include <filesystem>

#include "core/random.h"
#include "evaluate/evaluate.h"
#include "evaluate/evaluation_report.h"
#include "evaluate/surface_sampling.h"
#include "scenes/scene_loader.h"
#include "tests/evaluate/test_shapes.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

std::string DataFile() { return testing_dirs::DataPath("denhaag/DenHaag_01.gltf"); }

Scene LoadDenHaag() {
  try {
    return LoadScene("DenHaag");
  } catch (const Error&) {
    // The benchmark scene is not there: the data as README.md describes it.
    SceneConfig c;
    c.name = "DenHaag";
    c.mesh_path = DataFile();
    c.unit_scale = 0.001;
    c.offset = Eigen::Vector3d(78248.66, 457604.591, 2.463);
    return LoadScene(c);
  }
}

TEST(DenHaag, NoisyPartialSamplingScoresAsItsNoiseAndCoverage) {
  ASSERT_TRUE(std::filesystem::exists(DataFile())) << "missing from the checkout: " << DataFile();
  Scene scene = LoadDenHaag();
  ASSERT_GT(scene.mesh.num_triangles(), 40000u);
  // A 150 m x 150 m window in the city centre keeps the test short.
  const Eigen::Vector2d c = 0.5 * (scene.roi.min + scene.roi.max);
  scene.roi = test::MakeRoi(c.x() - 75, c.y() - 75, c.x() + 75, c.y() + 75);
  // Reconstruction: the surface west of the window's centre line, 0.2 m apart, with
  // isotropic 2 cm Gaussian noise, written in the input frame (CRS).
  const double sigma = 0.02;
  Roi grown = scene.roi;
  grown.min -= Eigen::Vector2d(5, 5);
  grown.max += Eigen::Vector2d(5, 5);
  const SurfaceSamples s = SampleSurface(scene.mesh, 0.2, 21, &grown, 2);
  Random rng(22);
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : s.points) {
    if (p.x() >= c.x()) continue;
    const Eigen::Vector3d noise(rng.Normal(0, sigma), rng.Normal(0, sigma), rng.Normal(0, sigma));
    pts.push_back(scene.ToInputFrame(p + noise));
  }
  size_t outside = 0;
  for (const auto& p : pts) outside += !scene.roi.Contains(scene.ToLocal(p).head<2>());
  EvaluateOptions o;
  o.thresholds_m = {0.1, 0.25, 0.5};
  o.gt_spacing_m = 0.25;
  o.frame = "input";
  const EvaluationResult r = Evaluate(scene, test::Cloud(pts, "denhaag_west.ply"), o);
  EXPECT_EQ(r.cropped_outside_roi, outside);
  EXPECT_GT(outside, 0u);
  EXPECT_EQ(r.error_points.size(), pts.size() - outside);
  // Error: the normal component of isotropic noise, |N(0, sigma)| (a little less near
  // edges and corners, where another face can be closer).
  EXPECT_NEAR(PercentileValue(r.error, 50), 0.6745 * sigma, 0.1 * 0.6745 * sigma);
  EXPECT_NEAR(PercentileValue(r.error, 90), 1.6449 * sigma, 0.1 * 1.6449 * sigma);
  EXPECT_NEAR(PercentileValue(r.error, 95), 1.9600 * sigma, 0.1 * 1.9600 * sigma);
  EXPECT_GT(r.precision[0], 0.999);  // 5 sigma
  // Completeness at 0.5 m: the covered (west) share of the ground-truth samples, plus at
  // most the band within 0.5 m east of the cut.
  size_t west = 0, band = 0;
  for (const auto& g : r.gt_samples) {
    west += g.x() < c.x();
    band += g.x() >= c.x() && g.x() < c.x() + 0.5;
  }
  const double n = static_cast<double>(r.gt_samples.size());
  EXPECT_GT(r.recall[2], west / n - 0.005);
  EXPECT_LT(r.recall[2], (west + band) / n + 0.005);
  EXPECT_GT(west / n, 0.3);
  EXPECT_LT(west / n, 0.7);
  EXPECT_LT(r.recall[0], r.recall[2]);
  EXPECT_EQ(r.completeness.no_neighbour, 0u);
  // The outputs are written (the pictures of a real city).
  const std::string dir = test::TempDir("denhaag");
  WriteEvaluationOutputs(dir, r, o, {"DenHaag (window)", ""});
  EXPECT_TRUE(std::filesystem::exists(dir + "/metrics.json"));
}

}  // namespace
}  // namespace offsite
