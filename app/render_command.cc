// offsite render <scene> <plan-dir> --out DIR: the simulated flight. Renders the planned
// views in tour order (OSMesa, offscreen) into images, exact depth maps and a COLMAP model of
// the known poses; --views and --every render a subset of them. An interrupted render
// resumes where it stopped.
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>

#include "app/cli.h"
#include "app/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/plan_io.h"
#include "render/dataset.h"
#include "render/view_subset.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

// The camera the plan was made with (plan.json "parameters": "camera"), else the scene's;
// `source` says which.
CameraOptions PlannedCamera(const std::string& plan_dir, const CameraOptions& scene_camera,
                            std::string* source) {
  const std::string plan_json = plan_dir + "/plan.json";
  *source = "the scene's camera";
  if (!FileExists(plan_json)) return scene_camera;
  const Json plan = ReadJsonFile(plan_json);
  if (!plan.is_object() || !plan.contains("parameters") || !plan["parameters"].is_object() ||
      !plan["parameters"].contains("camera"))
    return scene_camera;
  *source = plan_json;
  return CameraOptions::FromJson(plan["parameters"]["camera"], plan_json + ": parameters.camera",
                                 scene_camera);
}

// A warning (stderr and render.json) when the rendered images' aspect ratio is not the
// planned camera's: the views then cover another field of view than the planner assumed.
std::string AspectWarning(const CameraOptions& render, const CameraOptions& planned,
                          const std::string& planned_source) {
  const double r = static_cast<double>(render.width_px) / render.height_px;
  const double p = static_cast<double>(planned.width_px) / planned.height_px;
  if (std::abs(r / p - 1.0) <= 1e-3) return "";
  return fmt::format(
      "the render's aspect ratio {:.4g} ({} x {} px) differs from the planned camera's {:.4g} "
      "({} x {} px, {}): the images cover another field of view than the plan assumed",
      r, render.width_px, render.height_px, p, planned.width_px, planned.height_px,
      planned_source);
}

int Run(int argc, char** argv) {
  CLI::App app("Render a plan's views of a scene: images/, depth/, sparse/ (COLMAP), render.json");
  std::string scene_arg, plan_dir, out_dir, options_path;
  KeyFlags flags(app);
  DatasetOptions dataset;
  bool no_resume = false, no_pipeline = false, no_texture = false;
  ViewSubset subset;
  app.add_option("scene", scene_arg, "scene name, scene.json, or mesh file")->required();
  app.add_option("plan_dir", plan_dir, "plan folder with views.json (and path.json)")->required();
  AddOutOption(app, &out_dir, "output folder");
  flags.Number("--width", "width_px", "image width, px, > 0 (default: the scene's camera, else 6000)",
               "camera");
  flags.Number("--height", "height_px",
               "image height, px, > 0 (default: the scene's camera, else 4000)", "camera");
  flags.Number("--focal-mm", "focal_mm",
               "lens focal length, mm, > 0 (default: the scene's camera, else 30)", "camera");
  flags.Number("--sensor-mm", "sensor_width_mm",
               "sensor width, mm, > 0 (default: the scene's camera, else 36)", "camera");
  app.add_option("--format", dataset.image_format, "image format: png | jpg")
      ->capture_default_str();
  app.add_option("--depth-format", dataset.depth_format,
                 "depth format: pfm | colmap (COLMAP dense .bin) | none")
      ->capture_default_str();
  app.add_option("--png-strategy", dataset.png.strategy,
                 "PNG coder: fast (own Huffman-only, parallel) | default | filtered | rle | huffman "
                 "(zlib at --png-level)")
      ->capture_default_str();
  app.add_option("--png-level", dataset.png.compression_level,
                 "PNG zlib level 0..9 (zlib strategies only)")
      ->capture_default_str()
      ->check(CLI::Range(0, 9));
  app.add_option("--jpeg-quality", dataset.jpeg_quality, "JPEG quality 1..100")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  flags.Number("--msaa", "msaa_samples",
               "colour samples per pixel, 1..16 (default 1 with depth-edge smoothing; 4 = MSAA, "
               "slower)",
               "render");
  app.add_option("--render-options", options_path,
                 "JSON file of render options (over the scene's \"render\" defaults)");
  app.add_flag("--no-texture", no_texture, "plain albedo, no procedural world texture");
  app.add_option("--views", subset.views,
                 "render only these views: indices in render order, 0-based, e.g. 0-9,40");
  app.add_option("--every", subset.every,
                 "render every K-th view, K >= 1 (of the --views selection, else of all), from "
                 "the first");
  app.add_flag("--no-resume", no_resume, "render every image again, overwriting the folder");
  app.add_flag("--no-pipeline", no_pipeline, "encode each image before rendering the next");
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  subset.CheckEvery();  // before the scene loads
  dataset.resume = !no_resume;
  dataset.pipeline = !no_pipeline;

  const Scene scene = LoadScene(scene_arg);
  const CameraOptions camera = flags.Apply("camera", scene.config.camera);
  OFFSITE_REQUIRE(camera.Check(), "render: invalid camera {}", camera.ToJson().dump());
  RenderOptions render = RenderOptions::FromJson(
      scene.config.render, (scene.config.path.empty() ? scene.config.name : scene.config.path) +
                               ": render");
  if (!options_path.empty()) render = RenderOptions::FromJson(ReadJsonFile(options_path), options_path, render);
  render = flags.Apply("render", render);
  if (no_texture) render.world_texture = false;
  OFFSITE_REQUIRE(render.Check(), "render: {}", OptionsProblem(render, "see docs/render.md"));

  const std::string views_path = plan_dir + "/views.json";
  const std::string path_path = plan_dir + "/path.json";
  OFFSITE_REQUIRE(FileExists(views_path), "{}: no such file (is {} a plan folder?)", views_path,
                  plan_dir);
  const std::vector<View> views = ReadViewsJson(views_path);
  FlightPath path;
  if (FileExists(path_path)) path = ReadPathJson(path_path);
  int not_in_path = 0;
  const std::vector<View> ordered = TourOrder(views, path, &not_in_path);
  if (not_in_path > 0)
    spdlog::warn("render: {} of {} views are not on the tour in {}; rendered after it",
                 not_in_path, views.size(), path_path);
  if (path.order.empty())
    spdlog::info("render: no path.json in {}; rendering in views.json order", plan_dir);

  // The subset (checked before anything is written).
  const std::vector<int> indices = SelectViewIndices(subset, static_cast<int>(ordered.size()));
  std::vector<View> selected;
  std::vector<int> selected_ids;
  for (int i : indices) {
    selected.push_back(ordered[i]);
    selected_ids.push_back(ordered[i].id);
  }

  Json record = {{"scene", scene.config.name},
                 {"plan_dir", std::filesystem::weakly_canonical(plan_dir).string()},
                 {"tour_order", path.order.empty() ? "views.json" : "path.json"},
                 {"views_not_in_path", not_in_path}};
  if (!subset.All()) {
    record["subset"] = SubsetToJson(subset, static_cast<int>(ordered.size()), indices, selected_ids);
    spdlog::info("render: {}: {} of the plan's {} views", subset.Describe(), selected.size(),
                 ordered.size());
  }

  std::string planned_source;
  const CameraOptions planned = PlannedCamera(plan_dir, scene.config.camera, &planned_source);
  Json summary = {{"planned_camera",
                   {{"width_px", planned.width_px},
                    {"height_px", planned.height_px},
                    {"source", planned_source}}},
                  {"warnings", Json::array()}};
  const std::string aspect = AspectWarning(camera, planned, planned_source);
  if (!aspect.empty()) {
    spdlog::warn("render: {}", aspect);
    summary["warnings"].push_back(aspect);
  }
  RenderDataset(scene.mesh, selected, camera, render, dataset, out_dir, record, summary);
  return 0;
}

}  // namespace
}  // namespace offsite

OFFSITE_REGISTER_COMMAND(render, "render",
                         "render a plan's views: images, exact depth, COLMAP poses", offsite::Run);
