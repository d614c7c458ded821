// The built-in MVS against rendered ground-truth depth: per image and overall, the share
// of visible, textured pixels with an estimate and the share of those within 1% relative
// depth error, seconds (wall and CPU) per reference image, and memory.
//
//   build/bench/bench_mvs <render-dir> [--out DIR] [--options FILE.json] [--images N]
//                         [--patch-match-only] [--threads N]
//   build/bench/bench_mvs --synthetic DIR [--width 1500] [--height 1000]
//                         [--texture-cell M] [...]   (writes the synthetic scene first)
//   build/bench/bench_mvs <render-dir> --out DIR --covisibility-only
//                         (the diagnostic below on the filtered maps already in DIR)
//   build/bench/bench_mvs <render-dir> --geometric-from RUN [--every K] [--options F]
//                         (the geometric pass alone, see GeometricFrom)
//   ... [--json FILE]     (the printed figures also as tables, bench/bench_json.h)
//
// After a full run (and with --covisibility-only) a diagnostic restricts the figures to
// the surface points another view sees at all (from the other views' rendered depth, every
// 4th pixel in x and y): the share of textured pixels no method could match from two views
// is left out. Measurement only, as everything rendered here.
//
// Full mode runs `RunMvs` (as `offsite mvs` does) into --out (default: a temporary folder)
// and reports the filtered maps; --patch-match-only estimates the first --images maps only
// (raw, before filtering), for quick tuning. The rendered depth is read for measuring only.
// CPU seconds are the process's CPU time per image: on a machine shared with other jobs
// wall time stretches, CPU time does not; with both cores free, wall ~ CPU / 2.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "app/cli.h"
#include "bench/bench_json.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/statistics.h"
#include "mvs/colmap_workspace.h"
#include "mvs/consistency_filter.h"
#include "mvs/depth_metrics.h"
#include "mvs/mvs_dataset.h"
#include "mvs/mvs_options.h"
#include "mvs/mvs_pipeline.h"
#include "mvs/patch_match.h"
#include "mvs/synthetic_render.h"
#include "mvs/view_selection.h"

namespace offsite {
namespace {

// The columns of a per-image table, `last` the one after the seconds.
std::vector<std::string> RowColumns(const std::string& last) {
  return {"image", "estimated (%)", "within 1% (%)", "textured (px)", "wall (s)", "CPU (s)", last};
}

// Prints a row of the per-image table and adds it to `table`, `last` in its last column.
void PrintRow(const std::string& name, const DepthAccuracy& a, double wall_s, double cpu_s,
              double mem_mb, BenchTable* table, Json last) {
  std::printf("%-12s %9.1f%% %9.1f%% %10zu %8.2f %8.2f %9.0f\n", name.c_str(),
              100 * a.EstimatedShare(), 100 * a.WithinShare(), a.textured, wall_s, cpu_s, mem_mb);
  table->AddRow({name, Rounded(100 * a.EstimatedShare(), 1), Rounded(100 * a.WithinShare(), 1),
                 a.textured, Rounded(wall_s, 2), Rounded(cpu_s, 2), std::move(last)});
}

void PrintHeader() {
  std::printf("%-12s %10s %10s %10s %8s %8s %9s\n", "image", "estimated", "within1%", "textured",
              "wall_s", "cpu_s", "mem_MB");
}

// The filtered maps in `out_dir`/depth against the rendered depth at every 4th pixel in x
// and y: over all those pixels (*all) and over those whose surface point (from the rendered
// depth) another view sees too (*covisible): in its image, in front of it and within 2% of
// its rendered depth there (read at a quarter of the resolution).
void CovisibilityDiagnostic(const MvsDataset& d, const std::string& out_dir, int threads,
                            DepthAccuracy* all, DepthAccuracy* covisible) {
  constexpr int kStep = 4;
  const int n = static_cast<int>(d.views.size());
  std::vector<ImageF32> coarse(n);
  std::vector<PinholeCamera> coarse_cam(n);
  auto parallel = [&](auto&& fn) {
    ParallelFor(n, threads, 1, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) fn(static_cast<int>(i));
    });
  };
  parallel([&](int i) {
    const auto gt = LoadGroundTruthDepth(d, d.views[i]);
    if (!gt) return;
    const int w = (gt->width + kStep - 1) / kStep, h = (gt->height + kStep - 1) / kStep;
    ImageF32 c(w, h, 1, 0.f);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        c.At(x, y) = gt->At(std::min(x * kStep + kStep / 2, gt->width - 1),
                            std::min(y * kStep + kStep / 2, gt->height - 1));
    PinholeCamera cam = d.native_camera;
    const double sx = static_cast<double>(w) / cam.width, sy = static_cast<double>(h) / cam.height;
    cam.width = w;
    cam.height = h;
    cam.fx *= sx;
    cam.cx *= sx;
    cam.fy *= sy;
    cam.cy *= sy;
    coarse[i] = std::move(c);
    coarse_cam[i] = cam;
  });
  std::vector<DepthAccuracy> a(n), b(n);
  parallel([&](int i) {
    const MvsView& v = d.views[i];
    const std::string path = out_dir + "/depth/" + v.stem + ".pfm";
    auto gt = LoadGroundTruthDepth(d, v);
    if (!gt || !std::filesystem::exists(path)) return;
    const ImageF32 est = ReadPfm(path);
    const ImageRgb8 rgb = LoadViewImage(d, v);
    // Other views nearest first: most points are seen by a neighbour.
    std::vector<std::pair<double, int>> order;
    for (int j = 0; j < n; ++j)
      if (j != i && !coarse[j].data.empty())
        order.push_back({(d.views[j].Center() - v.Center()).squaredNorm(), j});
    std::sort(order.begin(), order.end());
    ImageF32 gt_all(gt->width, gt->height, 1, 0.f), gt_cov = gt_all;
    const Eigen::Isometry3d world_from_cam = v.cam_from_world.inverse();
    for (int y = kStep / 2; y < gt->height; y += kStep)
      for (int x = kStep / 2; x < gt->width; x += kStep) {
        const float z = gt->At(x, y);
        if (!(std::isfinite(z) && z > 0)) continue;
        gt_all.At(x, y) = z;
        const Eigen::Vector3d p =
            world_from_cam * (d.native_camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * z);
        for (const auto& [dist, j] : order) {
          const Eigen::Vector3d q = d.views[j].cam_from_world * p;
          if (!(q.z() > 0)) continue;
          const Eigen::Vector2d uv = coarse_cam[j].Project(q);
          if (!coarse_cam[j].InImage(uv)) continue;
          const float zj = coarse[j].At(static_cast<int>(uv.x()), static_cast<int>(uv.y()));
          if (zj > 0 && std::abs(q.z() - zj) <= 0.02 * zj) {
            gt_cov.At(x, y) = z;
            break;
          }
        }
      }
    a[i] = CompareDepth(est, gt_all, rgb, DepthAccuracyOptions());
    b[i] = CompareDepth(est, gt_cov, rgb, DepthAccuracyOptions());
  });
  *all = DepthAccuracy();
  *covisible = DepthAccuracy();
  for (int i = 0; i < n; ++i) {
    all->Add(a[i]);
    covisible->Add(b[i]);
  }
}

void PrintCovisibility(const MvsDataset& d, const std::string& out_dir, int threads,
                       BenchJson* bench) {
  DepthAccuracy all, cov;
  CovisibilityDiagnostic(d, out_dir, threads, &all, &cov);
  std::printf("diagnostic, every 4th pixel: all textured %zu px: %.1f%% estimated, %.1f%% within "
              "1%%; seen by another view %zu px (%.1f%%): %.1f%% estimated, %.1f%% within 1%%\n",
              all.textured, 100 * all.EstimatedShare(), 100 * all.WithinShare(), cov.textured,
              all.textured ? 100.0 * cov.textured / all.textured : 0.0,
              100 * cov.EstimatedShare(), 100 * cov.WithinShare());
  BenchTable& t = bench->AddTable(
      "Filtered maps on the surface other views see, every 4th pixel in x and y",
      {"pixels", "textured (px)", "of all textured (%)", "estimated (%)", "within 1% (%)"},
      "seen by another view: in its image, in front of it and within 2% of its rendered depth "
      "there");
  t.AddRow({"all textured", all.textured, 100.0, Rounded(100 * all.EstimatedShare(), 1),
            Rounded(100 * all.WithinShare(), 1)});
  t.AddRow({"seen by another view", cov.textured,
            Rounded(all.textured ? 100.0 * cov.textured / all.textured : 0.0, 1),
            Rounded(100 * cov.EstimatedShare(), 1), Rounded(100 * cov.WithinShare(), 1)});
}

// The geometric pass alone, for tuning it: RUN is a finished full run made with
// "keep_photometric": true. For every k-th view, its sources and depth range as RUN chose
// them (RUN/mvs.json), the pass under `o` from RUN's photometric maps; the result and RUN's
// own refined map are both measured before filtering and after the filter against the
// refined maps of its sources in RUN (its sources only, not the pipeline's 12 check views:
// the same others for both, so a comparison, not the pipeline's kept share). mvs.json does
// not hold a run's source tiles: every pixel matches with all of a view's listed sources,
// so compare runs made with "reselection": {"source_pool": 0}.
void GeometricFrom(const MvsDataset& d, const std::string& run, const MvsOptions& o, int every,
                   BenchJson* bench) {
  const Json j = ReadJsonFile(run + "/mvs.json");
  std::map<std::string, int> index;
  for (size_t i = 0; i < d.views.size(); ++i) index[d.views[i].name] = static_cast<int>(i);
  const int levels = PatchMatchLevels(d.camera.width, d.camera.height, o.patch_match);
  std::map<int, GreyPyramid> pyr;
  auto pyramid = [&](int v) -> const GreyPyramid& {
    auto it = pyr.find(v);
    if (it == pyr.end()) it = pyr.emplace(v, MakeGreyPyramid(LoadViewImage(d, d.views[v]), levels)).first;
    return it->second;
  };
  auto read = [&](int v, const char* kind, bool normal) {
    return ReadColmapArray(normal ? WorkspaceNormalMapPath(run, d.views[v], kind)
                                  : WorkspaceDepthMapPath(run, d.views[v], kind));
  };
  std::printf("%-12s %21s %21s %21s %21s %7s %7s %7s\n", "", "run: geometric pass", "run: filtered",
              "new: geometric pass", "new: filtered", "wall_s", "settled", "views");
  BenchTable& table = bench->AddTable(
      fmt::format("The geometric pass alone against {}'s, every {}-th view", run, every),
      {"view", "run: geometric, estimated (%)", "run: geometric, within 1% (%)",
       "run: filtered, estimated (%)", "run: filtered, within 1% (%)",
       "new: geometric, estimated (%)", "new: geometric, within 1% (%)",
       "new: filtered, estimated (%)", "new: filtered, within 1% (%)", "wall (s)", "settled (%)",
       "from views (%)"});
  DepthAccuracy run_g, run_f, new_g, new_f;
  std::vector<double> wall;
  size_t settled = 0, from_views = 0, pixels = 0;
  const Json& ims = j.at("images");
  for (size_t k = 0; k < ims.size(); k += every) {
    const Json& im = ims[k];
    const int i = index.at(im.at("name").get<std::string>());
    std::vector<int> srcs;
    for (const auto& s : im.at("sources")) srcs.push_back(index.at(s.get<std::string>()));
    if (srcs.empty()) continue;
    if (static_cast<int>(srcs.size()) > o.view_selection.num_sources && k == 0)
      std::fprintf(stderr, "warning: %s lists %zu sources per view (a source pool): its tiles are "
                   "not in mvs.json, every pixel here matches with all of them\n",
                   run.c_str(), srcs.size());
    pyr.clear();  // only this view's images held
    std::vector<StereoView> sv;
    std::vector<ImageF32> sdepth, snormal, rdepth, rnormal;
    sdepth.reserve(srcs.size());
    snormal.reserve(srcs.size());
    rdepth.reserve(srcs.size());
    rnormal.reserve(srcs.size());
    std::vector<const ImageF32*> sd, sn;
    for (int v : srcs) {
      sv.push_back({&pyramid(v), d.camera, d.views[v].cam_from_world});
      sdepth.push_back(read(v, "photometric", false));
      snormal.push_back(read(v, "photometric", true));
      sd.push_back(&sdepth.back());
      sn.push_back(&snormal.back());
      rdepth.push_back(read(v, "refined", false));
      rnormal.push_back(read(v, "refined", true));
    }
    const ImageF32 depth0 = read(i, "photometric", false), normal0 = read(i, "photometric", true);
    const auto range = im.at("depth_range_m");
    PatchMatchStats st;
    const DepthNormalMap m = RunPatchMatchGeometric(
        {&pyramid(i), d.camera, d.views[i].cam_from_world}, sv, sd, sn, depth0, normal0,
        range[0].get<double>(), range[1].get<double>(), o.patch_match,
        static_cast<uint64_t>(d.views[i].image_id), &st);
    std::vector<DepthView> others;
    for (size_t s = 0; s < srcs.size(); ++s)
      others.push_back({&rdepth[s], &rnormal[s], d.camera, d.views[srcs[s]].cam_from_world});
    const ImageF32 run_depth = read(i, "refined", false), run_normal = read(i, "refined", true);
    const auto gt = LoadGroundTruthDepth(d, d.views[i]);
    OFFSITE_REQUIRE(gt.has_value(), "no ground-truth depth for {}", d.views[i].name);
    const ImageRgb8 rgb = LoadViewImage(d, d.views[i]);
    Json row = Json::array({d.views[i].name});
    auto measure = [&](const ImageF32& depth, const ImageF32& normal, DepthAccuracy* g,
                       DepthAccuracy* f) {
      const DepthAccuracy ag = CompareDepth(depth, *gt, rgb, DepthAccuracyOptions());
      ImageF32 fd, fn;
      FilterStats fs;
      FilterDepthMap({&depth, &normal, d.camera, d.views[i].cam_from_world}, others, o.filter,
                     &fd, &fn, &fs);
      const DepthAccuracy af = CompareDepth(fd, *gt, rgb, DepthAccuracyOptions());
      g->Add(ag);
      f->Add(af);
      std::printf("  %9.1f%% %9.1f%%  %9.1f%% %9.1f%%", 100 * ag.EstimatedShare(),
                  100 * ag.WithinShare(), 100 * af.EstimatedShare(), 100 * af.WithinShare());
      for (double v :
           {ag.EstimatedShare(), ag.WithinShare(), af.EstimatedShare(), af.WithinShare()})
        row.push_back(Rounded(100 * v, 1));
    };
    std::printf("%-12s", d.views[i].name.c_str());
    measure(run_depth, run_normal, &run_g, &run_f);
    measure(m.depth, m.normal, &new_g, &new_f);
    std::printf(" %7.2f %6.1f%% %6.1f%%\n", st.time_s, 100.0 * st.settled / st.pixels,
                100.0 * st.from_views / st.pixels);
    std::fflush(stdout);
    row.push_back(Rounded(st.time_s, 2));
    row.push_back(Rounded(100.0 * st.settled / st.pixels, 1));
    row.push_back(Rounded(100.0 * st.from_views / st.pixels, 1));
    table.AddRow(row);
    wall.push_back(st.time_s);
    settled += st.settled;
    from_views += st.from_views;
    pixels += st.pixels;
  }
  auto pct = [](const DepthAccuracy& a) { return 100 * a.EstimatedShare(); };
  auto within = [](const DepthAccuracy& a) { return 100 * a.WithinShare(); };
  auto correct = [](const DepthAccuracy& a) { return a.textured ? 100.0 * a.within / a.textured : 0.0; };
  std::printf("%-12s  %9.1f%% %9.1f%%  %9.1f%% %9.1f%%  %9.1f%% %9.1f%%  %9.1f%% %9.1f%% %7.2f %6.1f%% %6.1f%%\n",
              "all", pct(run_g), within(run_g), pct(run_f), within(run_f), pct(new_g),
              within(new_g), pct(new_f), within(new_f), Median(wall),
              pixels ? 100.0 * settled / pixels : 0.0, pixels ? 100.0 * from_views / pixels : 0.0);
  std::printf("correct (within 1%% of textured): run %.1f%% / %.1f%% filtered, new %.1f%% / %.1f%% "
              "filtered; %zu views, median %.2f s per geometric pass\n",
              correct(run_g), correct(run_f), correct(new_g), correct(new_f), wall.size(), Median(wall));
  Json all = Json::array({"all"});
  for (const DepthAccuracy* a : {&run_g, &run_f, &new_g, &new_f}) {
    all.push_back(Rounded(pct(*a), 1));
    all.push_back(Rounded(within(*a), 1));
  }
  all.push_back(Rounded(Median(wall), 2));
  all.push_back(Rounded(pixels ? 100.0 * settled / pixels : 0.0, 1));
  all.push_back(Rounded(pixels ? 100.0 * from_views / pixels : 0.0, 1));
  table.AddRow(all);
  table.notes = fmt::format(
      "all: pooled shares and the median wall seconds of a geometric pass; correct (within 1% "
      "of textured): run {:.1f}% / {:.1f}% filtered, new {:.1f}% / {:.1f}% filtered; {} views",
      correct(run_g), correct(run_f), correct(new_g), correct(new_f), wall.size());
}

// The command line as given.
struct MvsBenchArgs {
  std::string render_dir, out_dir, options_file, synthetic_dir, geometric_from, json_path;
  int images = 0, threads = 0, every = 1;
  bool pm_only = false, covisibility_only = false, reselect = false;
  SyntheticRenderOptions so;
  MvsBenchArgs() {
    so.width_px = 1500;
    so.height_px = 1000;
    so.texture_cell_m = 0.08;
    so.supersampling = 2;
  }
};

// Returns -1 to go on, or the exit code (--help, a usage error).
int ParseMvsBenchArgs(int argc, char** argv, MvsBenchArgs* a) {
  CLI::App app{"MVS benchmark: the built-in MVS against rendered ground-truth depth (the share "
               "of textured pixels with an estimate and of those within 1% relative depth "
               "error), seconds per reference image, and memory. Give a render folder or "
               "--synthetic DIR."};
  app.add_option("render-dir", a->render_dir, "a render folder (from `offsite render`)");
  app.add_option("--out", a->out_dir, "output folder of the run (default: a temporary folder)");
  app.add_option("--options", a->options_file, "a JSON file of MVS options");
  app.add_option("--images", a->images,
                 "with --patch-match-only: the first N images (default: all)");
  app.add_option("--threads", a->threads, "worker threads (default: the options', every core)");
  app.add_flag("--patch-match-only", a->pm_only,
               "raw depth maps only, before filtering, for tuning");
  app.add_flag("--reselect", a->reselect,
               "with --patch-match-only: the first pass and the sources "
               "chosen again, as RunMvs does (needs --out)");
  app.add_option("--every", a->every,
                 "every K-th view (--patch-match-only, --geometric-from; "
                 "default 1)");
  app.add_flag("--covisibility-only", a->covisibility_only,
               "the covisibility diagnostic on the "
               "filtered maps of a finished run in --out");
  app.add_option("--geometric-from", a->geometric_from,
                 "the geometric pass alone, from RUN (a full "
                 "run made with \"keep_photometric\": true)")
      ->type_name("RUN");
  app.add_option("--synthetic", a->synthetic_dir,
                 "write the synthetic scene into DIR first and use it")
      ->type_name("DIR");
  app.add_option("--width", a->so.width_px, "synthetic image width, px (default 1500)");
  app.add_option("--height", a->so.height_px, "synthetic image height, px (default 1000)");
  app.add_option("--texture-cell", a->so.texture_cell_m,
                 "synthetic finest texture cell, m (default 0.08)");
  AddJsonOption(app, &a->json_path);
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  a->every = std::max(1, a->every);
  return -1;
}

// Full mode, per image: the filtered maps against the rendered depth, then all of them
// pooled (and the median seconds); then the pooled shares after each step.
void PrintFullRunImages(const MvsResult& r, BenchJson* bench) {
  BenchTable& per_image = bench->AddTable(
      "Filtered depth maps against the rendered depth, per image", RowColumns("memory (MB)"),
      fmt::format("{} views at {}x{}, {} threads, AVX2 {}; seconds: the first, photometric "
                  "and geometric passes; all: the pooled shares and the median seconds{}",
                  r.num_views, r.width, r.height, r.threads, r.uses_avx2 ? "yes" : "no",
                  r.views_in_flight > 1
                      ? fmt::format("; {} views side by side: an image's seconds overlap the "
                                    "others', the stage totals are the throughput",
                                    r.views_in_flight)
                      : std::string()));
  PrintHeader();
  std::vector<double> wall, cpu;
  for (const auto& im : r.images) {
    if (!im.filtered_accuracy) continue;
    // Depth map seconds: the first pass, the photometric and the geometric pass (those
    // that ran).
    const double wall_s = im.first_pass.time_s + im.patch_match.time_s + im.geometric.time_s;
    const double cpu_s = im.first_pass.cpu_s + im.patch_match.cpu_s + im.geometric.cpu_s;
    PrintRow(im.name, *im.filtered_accuracy, wall_s, cpu_s, im.working_set_bytes / 1048576.0,
             &per_image, Rounded(im.working_set_bytes / 1048576.0, 0));
    wall.push_back(wall_s);
    cpu.push_back(cpu_s);
  }
  if (!r.filtered_accuracy) return;
  PrintRow("all", *r.filtered_accuracy, Median(wall), Median(cpu), 0, &per_image, nullptr);
  std::printf("raw (before filtering): %.1f%% estimated, %.1f%% within 1%%\n",
              100 * r.raw_accuracy->EstimatedShare(), 100 * r.raw_accuracy->WithinShare());
  if (r.geometric_accuracy)
    std::printf(
        "after the geometric pass (before filtering): %.1f%% estimated, %.1f%% within 1%%\n",
        100 * r.geometric_accuracy->EstimatedShare(), 100 * r.geometric_accuracy->WithinShare());
  BenchTable& steps = bench->AddTable("Depth maps of every image, pooled, after each step",
                                      {"maps", "estimated (%)", "within 1% (%)"});
  auto add = [&](const char* name, const DepthAccuracy& a) {
    steps.AddRow({name, Rounded(100 * a.EstimatedShare(), 1), Rounded(100 * a.WithinShare(), 1)});
  };
  add("raw (before filtering)", *r.raw_accuracy);
  if (r.geometric_accuracy)
    add("after the geometric pass (before filtering)", *r.geometric_accuracy);
  add("filtered", *r.filtered_accuracy);
}

// Full mode: the stages' wall seconds and the run's totals.
void PrintFullRunStages(const MvsResult& r, const std::string& out_dir, BenchJson* bench) {
  std::printf(
      "stages (wall s): view selection %.2f, first pass %.1f, reselection %.2f, "
      "patch match %.1f, geometric pass %.1f, "
      "filter %.1f, fusion %.1f, "
      "workspace %.1f, total %.1f (%.2f per image); CPU %.1f s (%.2f per image)\n",
      r.view_selection_s, r.first_pass_s, r.reselection_s, r.patch_match_s, r.geometric_s,
      r.filter_s, r.fusion_s, r.write_s, r.total_s, r.total_s / std::max(1, r.num_views), r.cpu_s,
      r.cpu_s / std::max(1, r.num_views));
  std::printf("fused points %zu; peak RSS %.0f MB; outputs in %s\n", r.fused_points, r.peak_rss_mb,
              out_dir.c_str());
  BenchTable& stages =
      bench->AddTable("Stages, wall seconds, and the run's totals", {"figure", "value"});
  const std::vector<std::pair<std::string, Json>> stage_figures = {
      {"view selection (s)", Rounded(r.view_selection_s, 2)},
      {"first pass (s)", Rounded(r.first_pass_s, 1)},
      {"reselection (s)", Rounded(r.reselection_s, 2)},
      {"patch match (s)", Rounded(r.patch_match_s, 1)},
      {"geometric pass (s)", Rounded(r.geometric_s, 1)},
      {"filter (s)", Rounded(r.filter_s, 1)},
      {"fusion (s)", Rounded(r.fusion_s, 1)},
      {"workspace (s)", Rounded(r.write_s, 1)},
      {"total (s)", Rounded(r.total_s, 1)},
      {"total per image (s)", Rounded(r.total_s / std::max(1, r.num_views), 2)},
      {"CPU (s)", Rounded(r.cpu_s, 1)},
      {"CPU per image (s)", Rounded(r.cpu_s / std::max(1, r.num_views), 2)},
      {"fused points", r.fused_points},
      {"peak RSS (MB)", Rounded(r.peak_rss_mb, 0)}};
  for (const auto& [name, value] : stage_figures) stages.AddRow({name, value});
}

// Full mode: RunMvs (as `offsite mvs` does) into out_dir, its filtered maps measured, and
// the covisibility diagnostic.
void BenchFullRun(const std::string& render_dir, const std::string& out_dir, const MvsOptions& o,
                  int diag_threads, BenchJson* bench) {
  const MvsResult r = RunMvs(render_dir, out_dir, o, true);
  std::printf("\n%s: %d views at %dx%d, %d threads, AVX2 %s; filtered maps vs rendered depth\n",
              render_dir.c_str(), r.num_views, r.width, r.height, r.threads,
              r.uses_avx2 ? "yes" : "no");
  if (r.views_in_flight > 1)
    std::printf(
        "(%d views side by side: an image's wall and CPU seconds overlap the others'; "
        "the stage totals below are the throughput)\n",
        r.views_in_flight);
  PrintFullRunImages(r, bench);
  PrintFullRunStages(r, out_dir, bench);
  if (r.filtered_accuracy)
    PrintCovisibility(ReadMvsDataset(render_dir, o.max_image_size_px), out_dir, diag_threads,
                      bench);
}

// The views' grey pyramids and colours, loaded when first asked for.
struct ViewImages {
  ViewImages(const MvsDataset& d, int levels)
      : d(d), levels(levels), pyr(d.views.size()), rgb(d.views.size()) {}
  void Load(int v) {
    if (pyr[v].levels.empty()) {
      rgb[v] = LoadViewImage(d, d.views[v]);
      pyr[v] = MakeGreyPyramid(rgb[v], levels);
    }
  }
  // The PatchMatch sources of view i under `sel`, loaded.
  std::vector<StereoView> SourcesOf(const ViewSelection& sel, int i, int num_sources) {
    std::vector<StereoView> src;
    const int count = PatchMatchSourceCount(sel, i, num_sources);
    for (int s = 0; s < count; ++s) {
      const int v = sel.sources[i][s].view;
      Load(v);
      src.push_back({&pyr[v], d.camera, d.views[v].cam_from_world});
    }
    return src;
  }
  const MvsDataset& d;
  int levels;
  std::vector<GreyPyramid> pyr;
  std::vector<ImageRgb8> rgb;
};

// --reselect: the pipeline's first pass over every view (its maps kept in
// out_dir/first_pass and reused by the next run with the same dataset, options aside from
// reselection's scoring), then the sources chosen again, as RunMvs does. Returns what the
// table's notes say of it.
std::string FirstPassAndReselect(const MvsDataset& d, const MvsOptions& o,
                                 const std::string& out_dir, ViewImages* images,
                                 ViewSelection* sel) {
  OFFSITE_REQUIRE(!out_dir.empty(), "--reselect needs --out DIR (the first-pass maps)");
  const std::filesystem::path fp_dir = std::filesystem::path(out_dir) / "first_pass";
  std::filesystem::create_directories(fp_dir);
  const int first_level = std::min(o.reselection.first_pass_level, images->levels - 1);
  std::vector<ImageF32> first(d.views.size());
  for (size_t i = 0; i < d.views.size(); ++i) {
    const std::filesystem::path f = fp_dir / (d.views[i].name + ".pfm");
    if (std::filesystem::exists(f)) {
      first[i] = ReadPfm(f.string());
      continue;
    }
    if (sel->sources[i].empty() || sel->depth_max_m[i] <= 0) continue;
    images->Load(static_cast<int>(i));
    first[i] =
        RunPatchMatch({&images->pyr[i], d.camera, d.views[i].cam_from_world},
                      images->SourcesOf(*sel, static_cast<int>(i), o.view_selection.num_sources),
                      sel->depth_min_m[i], sel->depth_max_m[i], o.patch_match, d.views[i].image_id,
                      nullptr, first_level)
            .depth;
    WritePfm(f.string() + ".tmp", first[i]);
    std::filesystem::rename(f.string() + ".tmp", f);
    if ((i + 1) % 50 == 0) std::fprintf(stderr, "first pass %zu/%zu\n", i + 1, d.views.size());
  }
  ReselectionStats rs;
  *sel = ReselectViews(d, *sel, first, o.reselection, o.view_selection.num_sources,
                       o.filter.num_check_views, &rs);
  std::printf("reselected: %d views, %zu sources changed\n", rs.views_reselected,
              rs.sources_changed);
  return fmt::format("; reselected: {} views, {} sources changed", rs.views_reselected,
                     rs.sources_changed);
}

// Depth maps only, for tuning: the raw maps of every `every`-th of the first `images` views
// against the rendered depth.
void BenchPatchMatchOnly(const MvsBenchArgs& a, const MvsOptions& o, BenchJson* bench) {
  const MvsDataset d = ReadMvsDataset(a.render_dir, o.max_image_size_px);
  // As RunMvs does: with --reselect the pose ranking keeps the candidates it rescores.
  ViewSelection sel = SelectViews(
      d, o.view_selection, o.depth_min_m, o.depth_max_m,
      a.reselect ? std::max(o.filter.num_check_views, o.reselection.num_candidates) : 0);
  const int levels = PatchMatchLevels(d.camera.width, d.camera.height, o.patch_match);
  const int n =
      a.images > 0 ? std::min<int>(a.images, d.views.size()) : static_cast<int>(d.views.size());
  ViewImages images(d, levels);
  const std::string reselected =
      a.reselect ? FirstPassAndReselect(d, o, a.out_dir, &images, &sel) : "";
  std::printf("%s: %zu views at %dx%d, %d levels; raw depth maps of every %d-th of the first %d\n",
              a.render_dir.c_str(), d.views.size(), d.camera.width, d.camera.height, levels,
              a.every, n);
  BenchTable& per_image = bench->AddTable(
      fmt::format("Raw depth maps (patch match only) against the rendered depth, every {}-th of "
                  "the first {}",
                  a.every, n),
      RowColumns("hypotheses per pixel"),
      fmt::format("{} views at {}x{}, {} levels; all: the pooled shares and the median "
                  "seconds{}",
                  d.views.size(), d.camera.width, d.camera.height, levels, reselected));
  PrintHeader();
  DepthAccuracy total;
  std::vector<double> wall, cpu;
  for (int i = 0; i < n; i += a.every) {
    if (sel.sources[i].empty()) continue;
    images.Load(i);
    const std::vector<StereoView> src = images.SourcesOf(sel, i, o.view_selection.num_sources);
    PatchMatchStats st;
    const DepthNormalMap m = RunPatchMatch(
        {&images.pyr[i], d.camera, d.views[i].cam_from_world}, src, sel.depth_min_m[i],
        sel.depth_max_m[i], o.patch_match, d.views[i].image_id, &st, 0, TilesOf(sel, i));
    const auto gt = LoadGroundTruthDepth(d, d.views[i]);
    OFFSITE_REQUIRE(gt.has_value(), "{}: no ground-truth depth for {}", a.render_dir,
                    d.views[i].name);
    const DepthAccuracy acc = CompareDepth(m.depth, *gt, images.rgb[i], DepthAccuracyOptions());
    PrintRow(d.views[i].name, acc, st.time_s, st.cpu_s, 0, &per_image,
             Rounded(double(st.hypotheses) / st.pixels, 1));
    std::printf("             %.1f hypotheses per pixel\n", double(st.hypotheses) / st.pixels);
    total.Add(acc);
    wall.push_back(st.time_s);
    cpu.push_back(st.cpu_s);
  }
  PrintRow("all", total, Median(wall), Median(cpu), 0, &per_image, nullptr);
}

int Main(int argc, char** argv) {
  MvsBenchArgs a;
  if (int rc = ParseMvsBenchArgs(argc, argv, &a); rc >= 0) return rc;
  BenchJson bench("mvs", argc, argv);
  if (!a.synthetic_dir.empty()) {
    std::printf("writing the synthetic scene at %dx%d into %s\n", a.so.width_px, a.so.height_px,
                a.synthetic_dir.c_str());
    WriteSyntheticRender(a.synthetic_dir, a.so);
    a.render_dir = a.synthetic_dir;
  }
  OFFSITE_REQUIRE(!a.render_dir.empty(), "give a render folder or --synthetic DIR");
  MvsOptions o;
  if (!a.options_file.empty())
    o = MvsOptions::FromJson(ReadJsonFile(a.options_file), a.options_file, o);
  if (a.threads > 0) o.threads = a.threads;

  const int diag_threads = ResolveThreads(o.threads);
  if (!a.geometric_from.empty()) {
    GeometricFrom(ReadMvsDataset(a.render_dir, o.max_image_size_px), a.geometric_from, o, a.every,
                  &bench);
  } else if (a.covisibility_only) {
    OFFSITE_REQUIRE(!a.out_dir.empty(), "--covisibility-only needs --out DIR (a finished run)");
    PrintCovisibility(ReadMvsDataset(a.render_dir, o.max_image_size_px), a.out_dir, diag_threads,
                      &bench);
  } else if (!a.pm_only) {
    const std::string out_dir =
        a.out_dir.empty() ? (std::filesystem::temp_directory_path() / "offsite_bench_mvs").string()
                          : a.out_dir;
    BenchFullRun(a.render_dir, out_dir, o, diag_threads, &bench);
  } else {
    BenchPatchMatchOnly(a, o, &bench);
  }
  bench.Write(a.json_path);
  return 0;
}

}  // namespace
}  // namespace offsite

int main(int argc, char** argv) {
  try {
    return offsite::Main(argc, argv);
  } catch (const offsite::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
