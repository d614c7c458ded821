// Planner benchmark: prints the figures issue 3 asks for, measured on this machine.
//   bench_planner [--runs N] [--scene NY-1] [--large UK-1] [--no-large] [--no-scaling]
//                 [--json FILE]
// 1. NY-1 full plan (samples to tour) time by stage, median of N runs (default 5);
// 2. step 2's gain in H over step 1 at the same view count;
// 3. tour cost against its Held-Karp lower bound;
// 4. height noise 15% with 4 seeds: the view count change;
// 5. view counts and path lengths of every planner side by side;
// 6. the large scene (UK-1) time and peak memory (in a child process, wait4's rusage);
// 7. time against the number of samples at 3 sizes (view distance scaled).
// The proxy is built once per scene (not part of the plan time). Ends with a JSON summary;
// --json FILE writes the same figures as tables (bench/bench_json.h).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "app/cli.h"
#include "bench/bench_json.h"
#include "core/json_io.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "planner/planner.h"
#include "proxy/height_noise.h"
#include "proxy/proxy_builder.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {


struct LoadedScene {
  SceneConfig config;
  Proxy proxy;
  PlannerOptions options;
  double proxy_time_s = 0;
};

LoadedScene Load(const std::string& name) {
  LoadedScene s;
  s.config = ResolveScene(name);
  const Stopwatch watch;
  const Scene scene = LoadScene(s.config);
  s.proxy = BuildProxyFromScene(scene, SceneProxyOptions(scene)).proxy;
  s.proxy_time_s = watch.ElapsedS();
  s.options = PlannerOptions::FromJson(s.config.planner, s.config.path + ": planner");
  return s;
}

double Stage(const PlanResult& r, const std::string& name) {
  for (const auto& [n, t] : r.timings_s)
    if (n == name) return t;
  return 0;
}

// The full plan of `runs` runs: each stage's times and the totals; the last run's result.
struct FullPlanRuns {
  std::map<std::string, std::vector<double>> stage_times;
  std::vector<double> totals;
  PlanResult last;
};

// 1: the full plan (samples to tour), median of the runs, by stage.
FullPlanRuns BenchFullPlan(const LoadedScene& ny, const std::string& scene_name, int runs,
                           BenchJson* bench, Json* stages) {
  FullPlanRuns f;
  for (int k = 0; k < runs; ++k) {
    f.last = RunPlanner(ny.proxy, ny.config.camera, ny.config.nofly, "offsite", ny.options);
    f.totals.push_back(f.last.total_time_s);
    for (const auto& [n, t] : f.last.timings_s) f.stage_times[n].push_back(t);
  }
  const double min_total = *std::min_element(f.totals.begin(), f.totals.end());
  const double max_total = *std::max_element(f.totals.begin(), f.totals.end());
  std::printf(
      "\n[1] full plan (samples to tour), median of %d runs: %.2f s (min %.2f, max %.2f); target < "
      "10 s\n",
      runs, Median(f.totals), min_total, max_total);
  BenchTable& stage_table = bench->AddTable(
      fmt::format("{}: full plan (samples to tour), time by stage, median of {} runs", scene_name,
                  runs),
      {"stage", "median (s)"},
      fmt::format("{} buildings, {} layers; the proxy (built in {:.2f} s) is not counted; "
                  "total min {:.2f} s, max {:.2f} s; target < 10 s",
                  ny.proxy.buildings.size(), ny.proxy.NumLayers(), ny.proxy_time_s, min_total,
                  max_total));
  for (const auto& [n, t] : f.last.timings_s) {
    std::printf("    %-16s %8.3f s\n", n.c_str(), Median(f.stage_times[n]));
    (*stages)[n] = Median(f.stage_times[n]);
    stage_table.AddRow({n, Rounded(Median(f.stage_times[n]), 3)});
  }
  stage_table.AddRow({"total", Rounded(Median(f.totals), 3)});
  return f;
}

// 2: step 2's gain in H and the last plan's figures.
void PrintPlanFigures(const LoadedScene& ny, const std::string& scene_name, int runs,
                      const PlanResult& last, BenchJson* bench) {
  const MaxiMinResult& maximin = last.Own<MaxiMinResult>();
  std::printf(
      "    samples %zu, candidates %zu (dropped %zu), views %zu (step 1: %zu), q values %zu\n",
      last.sampling.samples.size(), last.candidates.views.size(), last.candidates.dropped,
      last.views.size(), maximin.step1.views, last.q_values);
  const double gain = maximin.step2.H / maximin.step1.H - 1.0;
  std::printf(
      "[2] step 2 raises H from %.2f to %.2f at %zu views: %+.1f%% (target >= 20%%; paper 34%%); "
      "%d sweeps, %zu swaps, stop: %s, k = %d\n",
      maximin.step1.H, maximin.step2.H, last.views.size(), 100 * gain, maximin.step2_sweeps,
      maximin.step2_swaps, maximin.step2_stop.c_str(), ny.options.maximin.support_set_size);
  std::printf(
      "    %zu of %zu views see a weak sample (h(s, V) < t_h; its floor h(s, V) pins every view "
      "seeing it), %zu of %zu positive-gain swaps refused by a floor (%zu by a weak sample's)\n",
      maximin.step2_frozen_views, last.views.size(), maximin.step2_blocked_by_floor,
      maximin.step2_positive, maximin.step2_blocked_by_weak_floor);
  BenchTable& figures = bench->AddTable(
      fmt::format("{}: the plan (the last of the {} runs)", scene_name, runs), {"figure", "value"},
      "step 2's gain: target >= 20%, paper 34%; tour gap: target < 5%");
  const std::vector<std::pair<std::string, Json>> plan_figures = {
      {"samples", last.sampling.samples.size()},
      {"candidates", last.candidates.views.size()},
      {"candidates dropped", last.candidates.dropped},
      {"views", last.views.size()},
      {"views after step 1", maximin.step1.views},
      {"q values", last.q_values},
      {"H after step 1", Rounded(maximin.step1.H, 2)},
      {"H after step 2", Rounded(maximin.step2.H, 2)},
      {"step 2's gain in H (%)", Rounded(100 * gain, 1)},
      {"step 2 sweeps", maximin.step2_sweeps},
      {"step 2 swaps", maximin.step2_swaps},
      {"step 2 stop", maximin.step2_stop},
      {"support set size k", ny.options.maximin.support_set_size},
      {"views seeing a weak sample", maximin.step2_frozen_views},
      {"positive-gain swaps", maximin.step2_positive},
      {"swaps refused by a floor", maximin.step2_blocked_by_floor},
      {"swaps refused by a weak sample's floor", maximin.step2_blocked_by_weak_floor},
      {"tour cost", Rounded(last.tour.tour_cost, 1)},
      {"Held-Karp lower bound", Rounded(last.tour.lower_bound, 1)},
      {"tour gap (%)", Rounded(100 * last.tour.gap, 2)},
      {"path (m)", Rounded(last.tour.length_m, 1)},
      {"legs routed around or over buildings", last.tour.routed_legs},
      {"legs", last.tour.path.legs.size()}};
  for (const auto& [name, value] : plan_figures) figures.AddRow({name, value});
}

// 2, continued: step 2's gain over sampling seeds, with METHOD.md's swap (out: the seed
// view) and the neighbourhood swap (out: any selected view sharing a sample with the
// incoming one).
Json BenchGainBySeed(const LoadedScene& ny, const std::string& scene_name, BenchJson* bench) {
  Json gains = Json::array();
  BenchTable& gain_table = bench->AddTable(
      fmt::format("{}: step 2's gain in H by sampling seed", scene_name),
      {"seed", "H after step 1", "gain, seed swap (%)", "gain, neighbourhood swap (%)"},
      "seed swap: out goes the seed view (METHOD.md); neighbourhood swap: out goes any "
      "selected view sharing a sample with the incoming one");
  std::printf("    seed  step1_H   +%% (seed swap)  +%% (neighbourhood swap)\n");
  for (uint64_t seed = 0; seed <= 3; ++seed) {
    Json row{{"seed", seed}};
    Json table_row = Json::array({seed});
    std::printf("    %4llu", static_cast<unsigned long long>(seed));
    for (const char* search : {"seed", "neighbourhood"}) {
      PlannerOptions o = ny.options;
      o.seed = seed;
      o.maximin.step2_search = search;
      const PlanResult plan = RunPlanner(ny.proxy, ny.config.camera, ny.config.nofly, "offsite", o);
      const MaxiMinResult& p = plan.Own<MaxiMinResult>();
      const double g = p.step2.H / p.step1.H - 1.0;
      if (std::string(search) == "seed") {
        std::printf(" %8.1f", p.step1.H);
        table_row.push_back(Rounded(p.step1.H, 1));
      }
      std::printf(" %14.1f%%", 100 * g);
      row[std::string("gain_") + search] = g;
      table_row.push_back(Rounded(100 * g, 1));
    }
    std::printf("\n");
    gains.push_back(row);
    gain_table.AddRow(table_row);
  }
  return gains;
}

// 3: the tour against its Held-Karp bound; the plan's part of the summary.
Json PlanSummary(const std::string& scene_name, int runs, const FullPlanRuns& f,
                 const Json& stages) {
  const PlanResult& last = f.last;
  const MaxiMinResult& maximin = last.Own<MaxiMinResult>();
  std::printf(
      "[3] tour cost %.1f vs Held-Karp bound %.1f: %.2f%% above (target < 5%%); path %.1f m, "
      "%zu of %zu legs routed around/over buildings\n",
      last.tour.tour_cost, last.tour.lower_bound, 100 * last.tour.gap, last.tour.length_m,
      last.tour.routed_legs, last.tour.path.legs.size());
  return {{"scene", scene_name},
          {"runs", runs},
          {"median_total_s", Median(f.totals)},
          {"stages_median_s", stages},
          {"samples", last.sampling.samples.size()},
          {"candidates", last.candidates.views.size()},
          {"views", last.views.size()},
          {"step1_views", maximin.step1.views},
          {"H_step1", maximin.step1.H},
          {"H_step2", maximin.step2.H},
          {"step2_gain", maximin.step2.H / maximin.step1.H - 1.0},
          {"tour_cost", last.tour.tour_cost},
          {"lower_bound", last.tour.lower_bound},
          {"gap", last.tour.gap},
          {"path_length_m", last.tour.length_m},
          {"flight_time_s", last.flight_time.total_s}};
}

// 4: height noise E_r = 0.15 with 4 seeds: the view count against the plan without noise.
Json BenchHeightNoise(const LoadedScene& ny, const std::string& scene_name, size_t views,
                      BenchJson* bench) {
  std::printf("\n[4] height noise E_r = 0.15, 4 seeds (views without noise: %zu)\n", views);
  Json noise = Json::array();
  BenchTable& noise_table =
      bench->AddTable(fmt::format("{}: height noise E_r = 0.15, 4 seeds", scene_name),
                      {"seed", "views", "change (%)", "path (m)"});
  double mean_change = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    Proxy noisy = ny.proxy;
    ApplyHeightNoise(&noisy, 0.15, seed);
    const PlanResult r =
        RunPlanner(noisy, ny.config.camera, ny.config.nofly, "offsite", ny.options);
    const double change = static_cast<double>(r.views.size()) / views - 1.0;
    mean_change += change / 4;
    std::printf("    seed %llu: %zu views (%+.1f%%), path %.0f m\n",
                static_cast<unsigned long long>(seed), r.views.size(), 100 * change,
                r.tour.length_m);
    noise.push_back({{"seed", seed},
                     {"views", r.views.size()},
                     {"change", change},
                     {"path_length_m", r.tour.length_m}});
    noise_table.AddRow(
        {seed, r.views.size(), Rounded(100 * change, 1), Rounded(r.tour.length_m, 0)});
  }
  std::printf("    mean change %+.1f%% (target |change| < 10%%; paper +4%%)\n", 100 * mean_change);
  noise_table.notes = fmt::format(
      "views without noise: {}; mean change {:+.1f}% (target "
      "|change| < 10%; paper +4%)",
      views, 100 * mean_change);
  return {{"e_r", 0.15}, {"runs", noise}, {"mean_change", mean_change}};
}

// 5: every planner side by side.
Json BenchEveryPlanner(const LoadedScene& ny, const std::string& scene_name, BenchJson* bench) {
  std::printf("\n[5] every planner on %s\n    %-11s %7s %10s %10s %9s %8s\n", scene_name.c_str(),
              "planner", "views", "path (m)", "H", "flight(s)", "time(s)");
  Json planners = Json::array();
  BenchTable& planner_table =
      bench->AddTable(fmt::format("{}: every planner", scene_name),
                      {"planner", "views", "path (m)", "H", "flight (s)", "time (s)"});
  for (const char* m : {"offsite", "min-only", "oblique", "nadir", "candidates"}) {
    const PlanResult r = RunPlanner(ny.proxy, ny.config.camera, ny.config.nofly, m, ny.options);
    std::printf("    %-11s %7zu %10.1f %10.1f %9.0f %8.2f\n", m, r.views.size(), r.tour.length_m,
                r.final_figures.H, r.flight_time.total_s, r.total_time_s);
    planners.push_back({{"planner", m},
                        {"views", r.views.size()},
                        {"path_length_m", r.tour.length_m},
                        {"H", r.final_figures.H},
                        {"flight_time_s", r.flight_time.total_s},
                        {"time_s", r.total_time_s},
                        {"gap", r.tour.gap}});
    planner_table.AddRow({m, r.views.size(), Rounded(r.tour.length_m, 1),
                          Rounded(r.final_figures.H, 1), Rounded(r.flight_time.total_s, 0),
                          Rounded(r.total_time_s, 2)});
  }
  return planners;
}

// 7: time against the number of samples (the view distance scaled).
Json BenchScaling(const LoadedScene& ny, const std::string& scene_name, BenchJson* bench) {
  std::printf("\n[7] time against the number of samples (view distance scaled)\n");
  Json scale = Json::array();
  BenchTable& scale_table = bench->AddTable(
      fmt::format("{}: time against the number of samples (view distance scaled)", scene_name),
      {"d_GSD (m)", "samples", "candidates", "views", "total (s)", "visibility (s)", "MaxiMin (s)",
       "tour (s)"});
  std::vector<std::pair<double, double>> pts;
  for (double f : {1.25, 1.0, 0.75}) {
    PlannerOptions o = ny.options;
    o.view_distance_m *= f;
    const PlanResult r = RunPlanner(ny.proxy, ny.config.camera, ny.config.nofly, "offsite", o);
    const double pre = Stage(r, "sampling") + Stage(r, "candidates") + Stage(r, "visibility");
    std::printf(
        "    d_GSD %.1f m: %zu samples, %zu candidates, %zu views: total %.2f s "
        "(visibility %.2f, MaxiMin %.2f, tour %.2f)\n",
        o.view_distance_m, r.sampling.samples.size(), r.candidates.views.size(), r.views.size(),
        r.total_time_s, pre, Stage(r, "maximin"), Stage(r, "tour"));
    pts.push_back(
        {std::log(static_cast<double>(r.sampling.samples.size())), std::log(r.total_time_s)});
    scale.push_back({{"view_distance_m", o.view_distance_m},
                     {"samples", r.sampling.samples.size()},
                     {"candidates", r.candidates.views.size()},
                     {"views", r.views.size()},
                     {"total_s", r.total_time_s},
                     {"visibility_s", pre},
                     {"maximin_s", Stage(r, "maximin")},
                     {"tour_s", Stage(r, "tour")}});
    scale_table.AddRow({Rounded(o.view_distance_m, 1), r.sampling.samples.size(),
                        r.candidates.views.size(), r.views.size(), Rounded(r.total_time_s, 2),
                        Rounded(pre, 2), Rounded(Stage(r, "maximin"), 2),
                        Rounded(Stage(r, "tour"), 2)});
  }
  const double slope =
      (pts.back().second - pts.front().second) / (pts.back().first - pts.front().first);
  std::printf("    time grows like samples^%.2f over this range\n", slope);
  scale_table.notes = fmt::format("time grows like samples^{:.2f} over this range", slope);
  return {{"points", scale}, {"exponent", slope}};
}

// 1 to 5 and 7 on `scene_name` into `summary` (a scene that cannot be loaded is skipped).
void BenchScene(const std::string& scene_name, int runs, bool scaling, BenchJson* bench,
                Json* summary) {
  try {
    const LoadedScene ny = Load(scene_name);
    std::printf("== %s: %zu buildings, %zu layers (proxy built in %.2f s, not counted)\n",
                scene_name.c_str(), ny.proxy.buildings.size(), ny.proxy.NumLayers(),
                ny.proxy_time_s);
    Json stages;
    const FullPlanRuns full = BenchFullPlan(ny, scene_name, runs, bench, &stages);
    PrintPlanFigures(ny, scene_name, runs, full.last, bench);
    (*summary)["step2_gain_by_seed"] = BenchGainBySeed(ny, scene_name, bench);
    (*summary)["plan"] = PlanSummary(scene_name, runs, full, stages);
    (*summary)["height_noise"] = BenchHeightNoise(ny, scene_name, full.last.views.size(), bench);
    (*summary)["planners"] = BenchEveryPlanner(ny, scene_name, bench);
    if (scaling) (*summary)["scaling"] = BenchScaling(ny, scene_name, bench);
  } catch (const Error& e) {
    std::printf("skipped %s: %s\n", scene_name.c_str(), e.what());
    (*summary)["plan"] = {{"skipped", e.what()}};
    bench->AddTable(scene_name, {}, fmt::format("skipped: {}", e.what()));
  }
}

// 6, in the child: the large scene's full plan as JSON (or why it was skipped).
Json PlanLargeScene(const std::string& large_name) {
  try {
    const LoadedScene uk = Load(large_name);
    const PlanResult r =
        RunPlanner(uk.proxy, uk.config.camera, uk.config.nofly, "offsite", uk.options);
    const MaxiMinResult& maximin = r.Own<MaxiMinResult>();
    return {{"buildings", uk.proxy.buildings.size()},
            {"proxy_s", uk.proxy_time_s},
            {"samples", r.sampling.samples.size()},
            {"candidates", r.candidates.views.size()},
            {"views", r.views.size()},
            {"path_length_m", r.tour.length_m},
            {"gap", r.tour.gap},
            {"total_s", r.total_time_s},
            {"step2_gain", maximin.step2.H / maximin.step1.H - 1}};
  } catch (const Error& e) {
    return {{"skipped", e.what()}};
  }
}

// 6: the large scene planned in a child process, for its own peak memory (wait4's rusage);
// false when no pipe could be made.
bool PlanInChild(const std::string& large_name, Json* out) {
  std::fflush(stdout);
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const std::string s = PlanLargeScene(large_name).dump();
    if (write(fds[1], s.data(), s.size()) < 0) _exit(1);
    close(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, n);
  close(fds[0]);
  int status = 0;
  struct rusage usage;
  wait4(pid, &status, 0, &usage);
  *out = text.empty() ? Json{{"skipped", "child failed"}} : Json::parse(text);
  (*out)["peak_rss_bytes"] = static_cast<double>(PeakRssBytes(usage));
  return true;
}

// 6, continued: the large scene's figures printed and as a table.
void ReportLargeScene(const std::string& large_name, const Json& out, BenchJson* bench) {
  if (out.contains("skipped")) {
    std::printf("\n[6] %s skipped: %s\n", large_name.c_str(),
                out["skipped"].get<std::string>().c_str());
    bench->AddTable(fmt::format("{}: full plan in a child process", large_name), {},
                    "skipped: " + out["skipped"].get<std::string>());
    return;
  }
  std::printf(
      "\n[6] %s: %d buildings, %d samples, %d candidates, %d views, path %.0f m: plan %.1f s "
      "(target < 60 s), peak memory %.2f GB (target < 4 GB), tour gap %.2f%%\n",
      large_name.c_str(), out["buildings"].get<int>(), out["samples"].get<int>(),
      out["candidates"].get<int>(), out["views"].get<int>(), out["path_length_m"].get<double>(),
      out["total_s"].get<double>(), out["peak_rss_bytes"].get<double>() / 1e9,
      100 * out["gap"].get<double>());
  bench
      ->AddTable(fmt::format("{}: full plan in a child process", large_name),
                 {"buildings", "samples", "candidates", "views", "path (m)", "plan (s)",
                  "peak memory (GB)", "tour gap (%)"},
                 "targets: plan < 60 s, peak memory < 4 GB")
      .AddRow({out["buildings"].get<int>(), out["samples"].get<int>(), out["candidates"].get<int>(),
               out["views"].get<int>(), Rounded(out["path_length_m"].get<double>(), 0),
               Rounded(out["total_s"].get<double>(), 1),
               Rounded(out["peak_rss_bytes"].get<double>() / 1e9, 2),
               Rounded(100 * out["gap"].get<double>(), 2)});
}

}  // namespace
}  // namespace offsite

int main(int argc, char** argv) {
  using namespace offsite;
  spdlog::set_level(spdlog::level::warn);
  int runs = 5;
  std::string scene_name = "NY-1", large_name = "UK-1", json_path;
  bool no_large = false, no_scaling = false;
  CLI::App app{"Planner benchmark: the full plan's time by stage (median of --runs), step 2's "
               "gain, the tour's gap to its Held-Karp bound, height noise, every planner side "
               "by side, time against the number of samples, and the large scene's time and "
               "peak memory in a child process."};
  app.add_option("--runs", runs,
                 "runs of the full plan; its figures are their medians (default 5)");
  app.add_option("--scene", scene_name,
                 "the scene of every figure but the large scene's (default NY-1)");
  app.add_option("--large", large_name,
                 "the large scene, planned in a child process (default UK-1)");
  app.add_flag("--no-large", no_large, "skip the large scene");
  app.add_flag("--no-scaling", no_scaling, "skip time against the number of samples");
  AddJsonOption(app, &json_path);
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  BenchJson bench("planner", argc, argv);
  Json summary;
  BenchScene(scene_name, runs, !no_scaling, &bench, &summary);
  if (!no_large) {
    Json out;
    if (!PlanInChild(large_name, &out)) return 1;
    ReportLargeScene(large_name, out, &bench);
    summary["large"] = out;
    summary["large"]["scene"] = large_name;
  }
  std::printf("\n%s\n", summary.dump(2).c_str());
  bench.Write(json_path);
  return 0;
}
