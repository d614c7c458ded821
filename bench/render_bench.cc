// Render benchmark: seconds per image at 6000 x 4000 and 1500 x 1000 for a scene (default
// NY-1), split into render (GL drawing), readback (pixels to memory), PNG encode and depth
// write; medians over the views. Then the dataset writer's wall time per image with
// encoding pipelined behind rendering, as `offsite render` runs.
//
//   build/bench/bench_render [--scene NY-1] [--views 8] [--sizes 6000x4000,1500x1000]
//                            [--plan DIR] [--out DIR] [--msaa N (default: the renderer's, 1)]
//                            [--dataset 0|1 (default 1: also the dataset writer's run)]
//                            [--pipeline 0|1 (default: the dataset writer's, 1)]
//                            [--world-texture 0|1] [--json FILE]
// Without --plan the views are synthetic (obliques at 45 deg and nadirs, 30-40 m above the
// tallest roof); with it, --views views spread evenly over the plan.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "app/cli.h"
#include "bench/bench_json.h"
#include "core/camera.h"
#include "core/image.h"
#include "core/plan_io.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "render/dataset.h"
#include "render/png_writer.h"
#include "render/renderer.h"
#include "scenes/scene_loader.h"

using namespace offsite;

// Views like a plan's: obliques from eight headings at a typical distance, and nadirs.
static std::vector<View> SyntheticViews(const Scene& scene, int n) {
  const Eigen::AlignedBox3d box = scene.mesh.Bounds();
  const Eigen::Vector3d c = box.center();
  const double half = 0.35 * std::max(box.sizes().x(), box.sizes().y());
  std::vector<View> views;
  for (int i = 0; i < n; ++i) {
    View v;
    v.id = i;
    const double a = 2.0 * kPi * i / n;
    if (i % 2 == 0) {  // oblique, 45 deg down, looking at the centre from outside
      v.position = Eigen::Vector3d(c.x() + half * std::sin(a), c.y() + half * std::cos(a),
                                   box.max().z() + 30.0);
      YawPitchFromDirection(Eigen::Vector3d(c.x(), c.y(), box.min().z()) - v.position, &v.yaw_rad,
                            &v.pitch_rad);
    } else {  // nadir
      v.position = Eigen::Vector3d(c.x() + 0.5 * half * std::sin(a), c.y() + 0.5 * half * std::cos(a),
                                   box.max().z() + 40.0);
      v.yaw_rad = a;
      v.pitch_rad = -0.5 * kPi;
    }
    views.push_back(v);
  }
  return views;
}

int main(int argc, char** argv) {
  std::string scene_name = "NY-1", sizes = "6000x4000,1500x1000", plan_dir, out_dir = "/tmp/offsite_render_bench";
  std::string json_path;
  int num_views = 8, msaa = RenderOptions{}.msaa_samples;  // as `offsite render`
  int dataset = 1, pipeline = DatasetOptions{}.pipeline ? 1 : 0;
  int world_texture = RenderOptions{}.world_texture ? 1 : 0;
  CLI::App app{"Render benchmark: seconds per image by step (GL drawing, readback, PNG encode, "
               "depth write; medians over the views) at each size, then the dataset writer's "
               "wall time per image as `offsite render` runs it."};
  app.add_option("--scene", scene_name, "scene name or path (default NY-1)");
  app.add_option("--views", num_views, "number of views (default 8)");
  app.add_option("--sizes", sizes, "image sizes, WxH,WxH,... (default 6000x4000,1500x1000)");
  app.add_option("--plan", plan_dir, "a plan folder: --views of its views spread evenly over "
                 "views.json (default: synthetic obliques and nadirs)");
  app.add_option("--out", out_dir, "scratch folder (default /tmp/offsite_render_bench)");
  app.add_option("--msaa", msaa, "MSAA samples (default: the renderer's)");
  app.add_option("--dataset", dataset,
                 "1: also time the dataset writer's run, 0: do not (default 1)");
  app.add_option("--pipeline", pipeline, "1: the dataset writer encodes behind rendering, 0: in "
                 "turn (default: the dataset writer's)");
  app.add_option("--world-texture", world_texture, "1: the procedural world-space texture, 0: "
                 "without (default: the renderer's)");
  AddJsonOption(app, &json_path);
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  BenchJson bench("render", argc, argv);
  spdlog::set_level(spdlog::level::warn);
  const Scene scene = LoadScene(scene_name);
  std::vector<View> views;
  if (!plan_dir.empty()) {
    // --views of them spread evenly over the plan (views.json order), so that the sample
    // covers every part of the flight, not only where it starts.
    const std::vector<View> all = ReadViewsJson(plan_dir + "/views.json");
    const size_t n = std::min(all.size(), static_cast<size_t>(std::max(num_views, 1)));
    for (size_t i = 0; i < n; ++i) views.push_back(all[i * all.size() / n]);
  } else {
    views = SyntheticViews(scene, num_views);
  }
  std::printf("scene %s: %zu triangles; %zu views; msaa %d\n", scene_name.c_str(),
              scene.mesh.num_triangles(), views.size(), msaa);
  const std::string setting =
      fmt::format("scene {}: {} triangles; {} views ({}); msaa {}", scene_name,
                  scene.mesh.num_triangles(), views.size(),
                  plan_dir.empty() ? "synthetic obliques and nadirs" : "spread over the plan",
                  msaa);
  BenchTable& steps = bench.AddTable(
      fmt::format("Seconds per image by step, median over {} views", views.size()),
      {"size", "tiles", "warm-up (s per view)", "render (s)", "readback (s)", "PNG encode (s)",
       "PNG (MB)", "PNG (bytes/px)", "depth write (s)", "sum (s)", "render + readback (CPU s)"},
      setting + "; warm-up: the first render of each view (buffers, llvmpipe's shader code)");
  BenchTable* writer = nullptr;
  if (dataset)
    writer = &bench.AddTable("The dataset writer, as `offsite render` runs it (PNG + PFM)",
                             {"size", "encoding", "wall (s per image)", "setup (s)",
                              "CPU (s per image, setup included)"},
                             setting);
  RenderOptions ro;
  ro.msaa_samples = msaa;
  ro.world_texture = world_texture != 0;
  std::filesystem::create_directories(out_dir);

  size_t pos = 0;
  while (pos < sizes.size()) {
    size_t comma = sizes.find(',', pos);
    if (comma == std::string::npos) comma = sizes.size();
    const std::string size = sizes.substr(pos, comma - pos);
    pos = comma + 1;
    CameraOptions co = scene.config.camera;
    if (std::sscanf(size.c_str(), "%dx%d", &co.width_px, &co.height_px) != 2) continue;
    const PinholeCamera cam = PinholeCamera::FromOptions(co);

    Renderer renderer(ro);
    renderer.SetMesh(scene.mesh);
    RenderedImage im;
    // Warm-up: buffers, and llvmpipe's machine code of every program these views use (the
    // renderer compiles a program per noise octave count at its first draw); a plan's
    // hundreds of views pay that once.
    const Stopwatch warm;
    for (const View& v : views) renderer.Render(cam, v.WorldFromCam(), &im);
    const double warm_s = warm.ElapsedS() / views.size();
    std::printf("%s warm-up (first render of each view): %.3f s per view\n", size.c_str(), warm_s);
    std::vector<double> render_s, readback_s, png_s, depth_s, total_s, render_cpu_s;
    double png_bytes = 0;
    std::string png;  // storage reused, as the dataset writer does
    for (const View& v : views) {
      const double cpu0 = ProcessCpuSeconds();
      renderer.Render(cam, v.WorldFromCam(), &im);
      render_cpu_s.push_back(ProcessCpuSeconds() - cpu0);
      Stopwatch watch;
      EncodePng(im.color, PngOptions(), &png);
      const double encode = watch.Lap();
      // A new file each time, as the dataset writer makes (replacing one would add the
      // freeing of the old file's pages); removed after timing.
      const std::string depth_path = out_dir + "/bench_depth_" + std::to_string(v.id) + ".pfm";
      WritePfm(depth_path, im.depth);
      const double depth = watch.Lap();
      std::filesystem::remove(depth_path);
      png_bytes += static_cast<double>(png.size());
      render_s.push_back(im.timings.render_s);
      readback_s.push_back(im.timings.readback_s);
      png_s.push_back(encode);
      depth_s.push_back(depth);
      total_s.push_back(im.timings.render_s + im.timings.readback_s + encode + depth);
    }
    std::printf(
        "%s (%d tile%s): median render %.3f s, readback %.3f s, PNG encode %.3f s "
        "(%.1f MB, %.2f bytes/px), depth write %.3f s; sum %.3f s per image; render + "
        "readback %.3f CPU s\n",
        size.c_str(), im.timings.tiles, im.timings.tiles > 1 ? "s" : "", Median(render_s),
        Median(readback_s), Median(png_s), png_bytes / views.size() / 1e6,
        png_bytes / views.size() / (static_cast<double>(cam.width) * cam.height), Median(depth_s),
        Median(total_s), Median(render_cpu_s));
    steps.AddRow({size, im.timings.tiles, Rounded(warm_s, 3), Rounded(Median(render_s), 3),
                  Rounded(Median(readback_s), 3), Rounded(Median(png_s), 3),
                  Rounded(png_bytes / views.size() / 1e6, 1),
                  Rounded(png_bytes / views.size() /
                              (static_cast<double>(cam.width) * cam.height), 2),
                  Rounded(Median(depth_s), 3), Rounded(Median(total_s), 3),
                  Rounded(Median(render_cpu_s), 3)});

    if (!dataset) continue;
    // As `offsite render` runs it: encoding of image i behind rendering of image i + 1.
    DatasetOptions dopt;
    dopt.resume = false;
    dopt.pipeline = pipeline != 0;
    const std::string dir = out_dir + "/dataset_" + size;
    const double cpu0 = ProcessCpuSeconds();
    const DatasetResult r = RenderDataset(scene.mesh, views, co, ro, dopt, dir);
    const double cpu_s = ProcessCpuSeconds() - cpu0;
    std::printf("%s dataset (%s, PNG + PFM): %.3f s wall per image (setup %.2f s); %.3f CPU s "
                "per image (setup included)\n",
                size.c_str(), pipeline ? "pipelined" : "not pipelined",
                (r.total_s - r.setup_s) / r.num_rendered, r.setup_s, cpu_s / r.num_rendered);
    std::fflush(stdout);
    writer->AddRow({size, pipeline ? "pipelined" : "not pipelined",
                    Rounded((r.total_s - r.setup_s) / r.num_rendered, 3), Rounded(r.setup_s, 2),
                    Rounded(cpu_s / r.num_rendered, 3)});
  }
  bench.Write(json_path);
  return 0;
}
