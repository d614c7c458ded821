// The evaluation outputs: metrics.json, coloured PLYs, pictures, Markdown row; determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "core/image.h"
#include "core/json_io.h"
#include "core/ply_io.h"
#include "evaluate/evaluate.h"
#include "evaluate/evaluation_pictures.h"
#include "evaluate/evaluation_report.h"
#include "evaluate/surface_sampling.h"
#include "tests/evaluate/test_shapes.h"

namespace offsite {
namespace {

// A 2 m block on a 6 x 4 m ground; the reconstruction covers the block and the west of the
// ground (x < 4.5) densely with 1 cm noise, plus 100 points outside the ROI.
EvaluationResult SmallEvaluation(EvaluateOptions* o) {
  TriangleMesh gt = test::Plane(0, 0, 6, 4, 0, 6);
  gt.Append(test::Box(Eigen::Vector3f(2, 1, 0), Eigen::Vector3f(4, 3, 1.2f)));
  Scene scene = test::MakeScene(gt, test::MakeRoi(0, 0, 6, 4), "block");
  const SurfaceSamples s = SampleSurface(gt, 0.015, 3, nullptr, 2);
  Random rng(4);
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : s.points)
    if (p.x() < 4.5) pts.push_back(p + Eigen::Vector3d(0, 0, rng.Normal(0, 0.01)));
  for (int i = 0; i < 100; ++i) pts.emplace_back(-0.5 - 0.01 * i, 0.5, 0);  // outside the ROI
  o->gt_spacing_m = 0.025;
  o->image_size_px = 400;
  return Evaluate(scene, test::Cloud(pts, "/data/fused.ply"), *o);
}

std::string Slurp(const std::string& path) { return ReadFileToString(path); }

TEST(Report, WritesEveryOutputDeterministically) {
  EvaluateOptions o;
  const EvaluationResult r = SmallEvaluation(&o);
  EvaluationSources src{"block (in code)", ""};
  const std::string a = test::TempDir("report_a"), b = test::TempDir("report_b");
  WriteEvaluationOutputs(a, r, o, src);
  EvaluateOptions o2;
  const EvaluationResult r2 = SmallEvaluation(&o2);
  WriteEvaluationOutputs(b, r2, o2, src);
  for (const char* f : {"metrics.json", "error.ply", "completeness.ply", "error.png",
                        "completeness.png", "cdf.png", "row.md"}) {
    ASSERT_TRUE(FileExists(a + "/" + f)) << f;
    EXPECT_EQ(Slurp(a + "/" + f), Slurp(b + "/" + f)) << f << " differs between identical runs";
  }
  EXPECT_TRUE(FileExists(a + "/timings.json"));
  // No temporary files left behind.
  for (const auto& e : std::filesystem::directory_iterator(a))
    EXPECT_EQ(e.path().filename().string().find("partial"), std::string::npos) << e.path();
}

TEST(Report, MetricsJsonCarriesFiguresCountsAndTheRoiTreatment) {
  EvaluateOptions o;
  const EvaluationResult r = SmallEvaluation(&o);
  const std::string dir = test::TempDir("report_metrics");
  WriteEvaluationOutputs(dir, r, o, {"block (in code)", ""});
  const Json j = ReadJsonFile(dir + "/metrics.json");
  EXPECT_EQ(j.at("format_version"), 1);
  EXPECT_TRUE(j.contains("offsite_revision"));
  EXPECT_EQ(j.at("roi_treatment").at("reconstruction_points_cropped"), 100);
  EXPECT_EQ(j.at("roi_treatment").at("reconstruction_points_evaluated"), r.error_points.size());
  EXPECT_FALSE(j.at("roi_treatment").at("description").get<std::string>().empty());
  for (const char* p : {"50", "90", "95", "99"})
    EXPECT_TRUE(j.at("error").at("percentiles_m").at(p).is_number()) << p;
  EXPECT_DOUBLE_EQ(j.at("error").at("percentiles_m").at("90").get<double>(), r.error.percentiles_m[6]);
  EXPECT_EQ(j.at("completeness").at("completeness").size(), 3u);
  EXPECT_DOUBLE_EQ(j.at("completeness").at("gt_spacing_m").get<double>(), 0.025);
  EXPECT_EQ(j.at("tanks_and_temples").size(), 3u);
  EXPECT_DOUBLE_EQ(j.at("tanks_and_temples")[1].at("fscore").get<double>(), r.fscore[1]);
  EXPECT_DOUBLE_EQ(j.at("average_distance_m").get<double>(), r.average_distance_m);
  EXPECT_EQ(j.at("color_scale").at("stops").size(), 11u);
  EXPECT_DOUBLE_EQ(j.at("color_scale").at("max_m").get<double>(), 0.075);
  // The resolved options load back strictly.
  const EvaluateOptions back = EvaluateOptionsFromJson(j.at("options"), "metrics.json: options");
  EXPECT_EQ(back.thresholds_m, o.thresholds_m);
  // The west part is covered, the east (x > 4.5) is not: completeness well below 100 %.
  EXPECT_GT(r.recall[2], 0.5);
  EXPECT_LT(r.recall[2], 0.95);
  EXPECT_GT(r.precision[2], 0.99);
}

TEST(Report, PlysCarryTheDistancesAndTheirColours) {
  EvaluateOptions o;
  const EvaluationResult r = SmallEvaluation(&o);
  const std::string dir = test::TempDir("report_ply");
  WriteEvaluationOutputs(dir, r, o, {"block", ""});
  const PlyData e = ReadPly(dir + "/error.ply");
  ASSERT_EQ(e.vertices.size(), r.error_points.size());
  ASSERT_EQ(e.vertices.scalars.count("error"), 1u);
  for (size_t i = 0; i < r.error_points.size(); i += 97) {
    EXPECT_FLOAT_EQ(e.vertices.scalars.at("error")[i], static_cast<float>(r.error_m[i]));
    uint8_t rgb[3];
    DistanceColor(r.error_m[i], o.ColorMax(), rgb);
    EXPECT_EQ(e.vertices.colors[i], (Eigen::Matrix<uint8_t, 3, 1>(rgb[0], rgb[1], rgb[2])));
  }
  const PlyData c = ReadPly(dir + "/completeness.ply");
  ASSERT_EQ(c.vertices.size(), r.gt_samples.size());
  ASSERT_EQ(c.vertices.scalars.count("distance"), 1u);
  EXPECT_FLOAT_EQ(c.vertices.scalars.at("distance")[5], static_cast<float>(r.completeness_m[5]));
}

TEST(Report, PicturesAndMarkdownRow) {
  EvaluateOptions o;
  const EvaluationResult r = SmallEvaluation(&o);
  const std::string dir = test::TempDir("report_png");
  WriteEvaluationOutputs(dir, r, o, {"block", ""});
  const ImageRgb8 err = ReadImageRgb8(dir + "/error.png");
  // The map keeps the ROI's 3:2 aspect at 400 px, plus the colour bar panel.
  EXPECT_GT(err.width, 400);
  EXPECT_GE(err.height, 400 * 40 / 60);
  const ImageRgb8 cdf = ReadImageRgb8(dir + "/cdf.png");
  EXPECT_EQ(cdf.width, 960);
  EXPECT_EQ(cdf.height, 600);
  // Inside the map, the covered west shows low-error colours, the uncovered east of the
  // completeness map shows the saturated top colour.
  const ImageRgb8 comp = ReadImageRgb8(dir + "/completeness.png");
  uint8_t top[3];
  Colormap(1.0, top);
  const int map_x0 = 20, map_y0 = 40;
  const uint8_t* east = comp.At(map_x0 + 390, map_y0 + 130);  // x ~ 5.85 m
  EXPECT_EQ(east[0], top[0]);
  EXPECT_EQ(east[1], top[1]);
  EXPECT_EQ(east[2], top[2]);
  const std::string row = Slurp(dir + "/row.md");
  EXPECT_EQ(std::count(row.begin(), row.end(), '\n'), 1);
  EXPECT_EQ(row.rfind("| block | fused.ply | ", 0), 0u) << row;
  const std::string header = MarkdownHeader(r);
  const std::string first = header.substr(0, header.find('\n'));
  EXPECT_EQ(std::count(row.begin(), row.end(), '|'), std::count(first.begin(), first.end(), '|'));
  EXPECT_NE(first.find("Comp@0.02"), std::string::npos);
}

}  // namespace
}  // namespace offsite
