// Poses are right for a real client: COLMAP (CPU) extracts and matches features on a
// rendered dataset of the `tiny` scene and triangulates them with our sparse model as the
// known poses; the points must lie on the ground truth (median distance < 2 GSD) and
// reproject well (mean error < 1 px). Skips when colmap is not installed.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

#include "core/atomic_file.h"
#include "core/colmap_io.h"
#include "core/ray_caster.h"
#include "core/statistics.h"
#include "render/dataset.h"
#include "scenes/scene_loader.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

namespace fs = std::filesystem;

bool HaveColmap() { return std::system("command -v colmap > /dev/null 2>&1") == 0; }

// Runs a shell command, its output into `log`; fails the test with the log's tail.
bool RunCommand(const std::string& cmd, const std::string& log) {
  const int rc = std::system((cmd + " > '" + log + "' 2>&1").c_str());
  if (rc == 0) return true;
  std::string text = ReadFileToString(log);
  if (text.size() > 3000) text = text.substr(text.size() - 3000);
  ADD_FAILURE() << "command failed (" << rc << "): " << cmd << "\n" << text;
  return false;
}

// COLMAP numbers images in the order feature extraction finishes them: read its ids by name.
std::map<std::string, std::pair<int, int>> DatabaseImages(const std::string& db_path) {
  std::map<std::string, std::pair<int, int>> out;  // name -> (image_id, camera_id)
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << "cannot open " << db_path;
    return out;
  }
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, "SELECT image_id, name, camera_id FROM images", -1, &st, nullptr) ==
      SQLITE_OK) {
    while (sqlite3_step(st) == SQLITE_ROW) {
      out[reinterpret_cast<const char*>(sqlite3_column_text(st, 1))] = {sqlite3_column_int(st, 0),
                                                                         sqlite3_column_int(st, 2)};
    }
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

TEST(ColmapEndToEnd, TriangulatesOnTheGroundTruthWithKnownPoses) {
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed (scripts/setup installs it)";
  setenv("QT_QPA_PLATFORM", "offscreen", 1);
  const std::string dir = testing_dirs::FreshTestDir("render_colmap");

  const Scene scene = LoadScene("tiny");
  const Eigen::AlignedBox3d box = scene.mesh.Bounds();
  const Eigen::Vector3d target(box.center().x(), box.center().y(), 5.0);
  // 12 views: a ring of 8 oblique views and 4 steeper ones, all looking at the centre.
  std::vector<View> views;
  for (int i = 0; i < 12; ++i) {
    const bool ring = i < 8;
    const double a = DegToRad(ring ? 45.0 * i : 90.0 * (i - 8) + 20.0);
    const double radius = ring ? 70.0 : 30.0;
    View v;
    v.id = i;
    v.position = target + Eigen::Vector3d(radius * std::sin(a), radius * std::cos(a), ring ? 45.0 : 75.0);
    YawPitchFromDirection(target - v.position, &v.yaw_rad, &v.pitch_rad);
    views.push_back(v);
  }
  CameraOptions camera;
  camera.width_px = 640;
  camera.height_px = 480;
  DatasetOptions options;
  const DatasetResult rendered =
      RenderDataset(scene.mesh, views, camera, RenderOptions(), options, dir, {{"scene", "tiny"}});
  ASSERT_EQ(rendered.num_rendered, 12);
  const PinholeCamera& cam = rendered.camera;

  const std::string db = dir + "/database.db";
  const std::string images = dir + "/images";
  ASSERT_TRUE(RunCommand(fmt::format("colmap feature_extractor --database_path '{}' --image_path '{}' "
                              "--ImageReader.camera_model PINHOLE --ImageReader.single_camera 1 "
                              "--ImageReader.camera_params '{},{},{},{}' "
                              "--SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2",
                              db, images, cam.fx, cam.fy, cam.cx, cam.cy),
                  dir + "/feature_extractor.log"));
  ASSERT_TRUE(RunCommand(fmt::format("colmap exhaustive_matcher --database_path '{}' "
                              "--SiftMatching.use_gpu 0 --SiftMatching.num_threads 2",
                              db),
                  dir + "/exhaustive_matcher.log"));

  // Our model, with COLMAP's image and camera ids.
  const auto ids = DatabaseImages(db);
  ASSERT_EQ(ids.size(), 12u);
  ColmapModel model = ReadColmapTextModel(dir + "/sparse");
  for (ColmapImage& im : model.images) {
    auto it = ids.find(im.name);
    ASSERT_NE(it, ids.end()) << im.name;
    im.image_id = it->second.first;
    ASSERT_EQ(it->second.second, 1) << "single_camera should give camera id 1";
  }
  std::map<int, int> dataset_index;  // COLMAP image id -> index into views
  for (size_t i = 0; i < model.images.size(); ++i) dataset_index[model.images[i].image_id] = static_cast<int>(i);
  WriteColmapTextModel(dir + "/known", model);
  fs::create_directories(dir + "/triangulated");
  fs::create_directories(dir + "/triangulated_txt");
  ASSERT_TRUE(RunCommand(fmt::format("colmap point_triangulator --database_path '{}' --image_path '{}' "
                              "--input_path '{}/known' --output_path '{}/triangulated'",
                              db, images, dir, dir),
                  dir + "/point_triangulator.log"));
  ASSERT_TRUE(RunCommand(fmt::format("colmap model_converter --input_path '{}/triangulated' "
                              "--output_path '{}/triangulated_txt' --output_type TXT",
                              dir, dir),
                  dir + "/model_converter.log"));

  const std::vector<ColmapPoint3D> points =
      ReadColmapPoints3D(dir + "/triangulated_txt/points3D.txt");
  ASSERT_GT(points.size(), 300u) << "too few triangulated points";
  RayCaster caster(scene.mesh);
  std::vector<double> distance_m, gsd_m;
  double error_sum = 0;
  for (const ColmapPoint3D& p : points) {
    distance_m.push_back(caster.Closest(p.position).distance);
    error_sum += p.error_px;
    double depth_sum = 0;
    for (const auto& [id, point2d] : p.track) {
      const int i = dataset_index.at(id);
      depth_sum += (views[i].WorldFromCam().inverse() * p.position).z();
    }
    gsd_m.push_back(cam.GsdAt(depth_sum / p.track.size()));
  }
  const double median_distance = Median(distance_m);
  const double median_gsd = Median(gsd_m);
  const double mean_error = error_sum / points.size();
  std::printf("%zu points: median distance to ground truth %.4f m = %.2f GSD (GSD %.4f m), "
              "mean reprojection error %.3f px\n",
              points.size(), median_distance, median_distance / median_gsd, median_gsd, mean_error);
  EXPECT_LT(median_distance, 2.0 * median_gsd);
  EXPECT_LT(mean_error, 1.0);
}

}  // namespace
}  // namespace offsite
