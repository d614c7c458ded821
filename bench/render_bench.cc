// Render benchmark: seconds per image at 6000 x 4000 and 1500 x 1000 for a scene (default
// NY-1), split into render (GL drawing), readback (pixels to memory), PNG encode and depth
// write; medians over the views. Then the dataset writer's wall time per image with
// encoding pipelined behind rendering, as `offsite render` runs.
//
//   build/bench/bench_render [--scene NY-1] [--views 8] [--sizes 6000x4000,1500x1000]
//                            [--plan DIR] [--out DIR] [--msaa N (default: the renderer's, 1)]
//                            [--dataset 0|1 (default 1: also the dataset writer's run)]
//                            [--pipeline 0|1 (default: the dataset writer's, 1)]
//                            [--world-texture 0|1]
// Without --plan the views are synthetic (obliques at 45 deg and nadirs, 30-40 m above the
// tallest roof); with it, --views views spread evenly over the plan.
#include <spdlog/spdlog.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/plan_io.h"
#include "core/statistics.h"
#include "render/dataset.h"
#include "render/png_writer.h"
#include "render/renderer.h"
#include "scenes/scene_loader.h"

using namespace offsite;
using Clock = std::chrono::steady_clock;

// Process CPU seconds (all threads, llvmpipe's included): less disturbed than wall time by
// other work on the machine.
static double ProcessCpuS() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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
  int num_views = 8, msaa = RenderOptions{}.msaa_samples;  // as `offsite render`
  bool dataset = true, pipeline = DatasetOptions{}.pipeline;
  bool world_texture = RenderOptions{}.world_texture;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--scene")) scene_name = argv[i + 1];
    else if (!std::strcmp(argv[i], "--sizes")) sizes = argv[i + 1];
    else if (!std::strcmp(argv[i], "--views")) num_views = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--plan")) plan_dir = argv[i + 1];
    else if (!std::strcmp(argv[i], "--out")) out_dir = argv[i + 1];
    else if (!std::strcmp(argv[i], "--msaa")) msaa = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--dataset")) dataset = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--pipeline")) pipeline = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--world-texture")) world_texture = std::atoi(argv[i + 1]) != 0;
  }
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
  RenderOptions ro;
  ro.msaa_samples = msaa;
  ro.world_texture = world_texture;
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
    const auto t_warm = Clock::now();
    for (const View& v : views) renderer.Render(cam, v.WorldFromCam(), &im);
    std::printf("%s warm-up (first render of each view): %.3f s per view\n", size.c_str(),
                Since(t_warm) / views.size());
    std::vector<double> render_s, readback_s, png_s, depth_s, total_s, render_cpu_s;
    double png_bytes = 0;
    std::string png;  // storage reused, as the dataset writer does
    for (const View& v : views) {
      const double cpu0 = ProcessCpuS();
      renderer.Render(cam, v.WorldFromCam(), &im);
      render_cpu_s.push_back(ProcessCpuS() - cpu0);
      auto t0 = Clock::now();
      EncodePng(im.color, PngOptions(), &png);
      const double encode = Since(t0);
      t0 = Clock::now();
      // A new file each time, as the dataset writer makes (replacing one would add the
      // freeing of the old file's pages); removed after timing.
      const std::string depth_path = out_dir + "/bench_depth_" + std::to_string(v.id) + ".pfm";
      WritePfm(depth_path, im.depth);
      const double depth = Since(t0);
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

    if (!dataset) continue;
    // As `offsite render` runs it: encoding of image i behind rendering of image i + 1.
    DatasetOptions dopt;
    dopt.resume = false;
    dopt.pipeline = pipeline;
    const std::string dir = out_dir + "/dataset_" + size;
    const double cpu0 = ProcessCpuS();
    const DatasetResult r = RenderDataset(scene.mesh, views, co, ro, dopt, dir);
    const double cpu_s = ProcessCpuS() - cpu0;
    std::printf("%s dataset (%s, PNG + PFM): %.3f s wall per image (setup %.2f s); %.3f CPU s "
                "per image (setup included)\n",
                size.c_str(), pipeline ? "pipelined" : "not pipelined",
                (r.total_s - r.setup_s) / r.num_rendered, r.setup_s, cpu_s / r.num_rendered);
    std::fflush(stdout);
  }
  return 0;
}
