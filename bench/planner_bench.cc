// Planner benchmark: prints the figures issue 3 asks for, measured on this machine.
//   bench_planner [--runs N] [--scene NY-1] [--large UK-1] [--no-large] [--no-scaling]
// 1. NY-1 full plan (samples to tour) time by stage, median of N runs (default 5);
// 2. step 2's gain in H over step 1 at the same view count;
// 3. tour cost against its Held-Karp lower bound;
// 4. height noise 15% with 4 seeds: the view count change;
// 5. view counts and path lengths of every planner side by side;
// 6. the large scene (UK-1) time and peak memory (in a child process, getrusage);
// 7. time against the number of samples at 3 sizes (view distance scaled).
// The proxy is built once per scene (not part of the plan time). Ends with a JSON summary.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "core/json_io.h"
#include "core/statistics.h"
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
  const auto t0 = std::chrono::steady_clock::now();
  const Scene scene = LoadScene(s.config);
  s.proxy = BuildProxyFromScene(scene, SceneProxyOptions(scene)).proxy;
  s.proxy_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.options = PlannerOptions::FromJson(s.config.planner, s.config.path + ": planner");
  return s;
}

double Stage(const PlanResult& r, const std::string& name) {
  for (const auto& [n, t] : r.timings_s)
    if (n == name) return t;
  return 0;
}

}  // namespace
}  // namespace offsite

int main(int argc, char** argv) {
  using namespace offsite;
  spdlog::set_level(spdlog::level::warn);
  int runs = 5;
  std::string scene_name = "NY-1", large_name = "UK-1";
  bool large = true, scaling = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) scene_name = argv[++i];
    else if (!std::strcmp(argv[i], "--large") && i + 1 < argc) large_name = argv[++i];
    else if (!std::strcmp(argv[i], "--no-large")) large = false;
    else if (!std::strcmp(argv[i], "--no-scaling")) scaling = false;
    else {
      std::fprintf(stderr, "usage: bench_planner [--runs N] [--scene NAME] [--large NAME] [--no-large] [--no-scaling]\n");
      return 2;
    }
  }
  Json summary;
  try {
    const LoadedScene ny = Load(scene_name);
    std::printf("== %s: %zu buildings, %zu layers (proxy built in %.2f s, not counted)\n",
                scene_name.c_str(), ny.proxy.buildings.size(), ny.proxy.NumLayers(), ny.proxy_time_s);
    const NoFlyOptions nofly = ny.config.nofly;

    // 1-3: the full plan, median of runs.
    std::map<std::string, std::vector<double>> stage_times;
    std::vector<double> totals;
    PlanResult last;
    for (int k = 0; k < runs; ++k) {
      last = RunPlanner(ny.proxy, ny.config.camera, nofly, PlannerMethod::kOffsite, ny.options);
      totals.push_back(last.total_time_s);
      for (const auto& [n, t] : last.timings_s) stage_times[n].push_back(t);
    }
    std::printf("\n[1] full plan (samples to tour), median of %d runs: %.2f s (min %.2f, max %.2f); target < 10 s\n",
                runs, Median(totals), *std::min_element(totals.begin(), totals.end()),
                *std::max_element(totals.begin(), totals.end()));
    Json stages;
    for (const auto& [n, t] : last.timings_s) {
      std::printf("    %-16s %8.3f s\n", n.c_str(), Median(stage_times[n]));
      stages[n] = Median(stage_times[n]);
    }
    std::printf("    samples %zu, candidates %zu (dropped %zu), views %zu (step 1: %zu), q values %zu\n",
                last.sampling.samples.size(), last.candidates.views.size(), last.candidates.dropped,
                last.views.size(), last.maximin.step1.views, last.q_values);
    const double gain = last.maximin.step2.H / last.maximin.step1.H - 1.0;
    std::printf("[2] step 2 raises H from %.2f to %.2f at %zu views: %+.1f%% (target >= 20%%; paper 34%%); "
                "%d sweeps, %zu swaps, stop: %s, k = %d\n",
                last.maximin.step1.H, last.maximin.step2.H, last.views.size(), 100 * gain,
                last.maximin.step2_sweeps, last.maximin.step2_swaps, last.maximin.step2_stop.c_str(),
                ny.options.maximin.support_set_size);
    std::printf("    %zu of %zu views see a weak sample (h(s, V) < t_h; its floor h(s, V) pins every view "
                "seeing it), %zu of %zu positive-gain swaps refused by a floor (%zu by a weak sample's)\n",
                last.maximin.step2_frozen_views, last.views.size(), last.maximin.step2_blocked_by_floor,
                last.maximin.step2_positive, last.maximin.step2_blocked_by_weak_floor);
    // Step 2's gain over sampling seeds, with METHOD.md's swap (out: the seed view) and the
    // neighbourhood swap (out: any selected view sharing a sample with the incoming one).
    Json gains = Json::array();
    std::printf("    seed  step1_H   +%% (seed swap)  +%% (neighbourhood swap)\n");
    for (uint64_t seed = 0; seed <= 3; ++seed) {
      Json row{{"seed", seed}};
      std::printf("    %4llu", static_cast<unsigned long long>(seed));
      for (const char* search : {"seed", "neighbourhood"}) {
        PlannerOptions o = ny.options;
        o.seed = seed;
        o.maximin.step2_search = search;
        const PlanResult p = RunPlanner(ny.proxy, ny.config.camera, nofly, PlannerMethod::kOffsite, o);
        const double g = p.maximin.step2.H / p.maximin.step1.H - 1.0;
        if (std::string(search) == "seed") std::printf(" %8.1f", p.maximin.step1.H);
        std::printf(" %14.1f%%", 100 * g);
        row[std::string("gain_") + search] = g;
      }
      std::printf("\n");
      gains.push_back(row);
    }
    summary["step2_gain_by_seed"] = gains;
    std::printf("[3] tour cost %.1f vs Held-Karp bound %.1f: %.2f%% above (target < 5%%); path %.1f m, "
                "%zu of %zu legs routed around/over buildings\n",
                last.tour.tour_cost, last.tour.lower_bound, 100 * last.tour.gap, last.tour.length_m,
                last.tour.routed_legs, last.tour.path.legs.size());
    summary["plan"] = {{"scene", scene_name},
                       {"runs", runs},
                       {"median_total_s", Median(totals)},
                       {"stages_median_s", stages},
                       {"samples", last.sampling.samples.size()},
                       {"candidates", last.candidates.views.size()},
                       {"views", last.views.size()},
                       {"step1_views", last.maximin.step1.views},
                       {"H_step1", last.maximin.step1.H},
                       {"H_step2", last.maximin.step2.H},
                       {"step2_gain", gain},
                       {"tour_cost", last.tour.tour_cost},
                       {"lower_bound", last.tour.lower_bound},
                       {"gap", last.tour.gap},
                       {"path_length_m", last.tour.length_m},
                       {"flight_time_s", last.flight_time.total_s}};

    // 4: height noise.
    std::printf("\n[4] height noise E_r = 0.15, 4 seeds (views without noise: %zu)\n", last.views.size());
    Json noise = Json::array();
    double mean_change = 0;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      Proxy noisy = ny.proxy;
      ApplyHeightNoise(&noisy, 0.15, seed);
      const PlanResult r = RunPlanner(noisy, ny.config.camera, nofly, PlannerMethod::kOffsite, ny.options);
      const double change = static_cast<double>(r.views.size()) / last.views.size() - 1.0;
      mean_change += change / 4;
      std::printf("    seed %llu: %zu views (%+.1f%%), path %.0f m\n", static_cast<unsigned long long>(seed),
                  r.views.size(), 100 * change, r.tour.length_m);
      noise.push_back({{"seed", seed}, {"views", r.views.size()}, {"change", change}, {"path_length_m", r.tour.length_m}});
    }
    std::printf("    mean change %+.1f%% (target |change| < 10%%; paper +4%%)\n", 100 * mean_change);
    summary["height_noise"] = {{"e_r", 0.15}, {"runs", noise}, {"mean_change", mean_change}};

    // 5: every planner.
    std::printf("\n[5] every planner on %s\n    %-11s %7s %10s %10s %9s %8s\n", scene_name.c_str(), "planner",
                "views", "path (m)", "H", "flight(s)", "time(s)");
    Json planners = Json::array();
    for (PlannerMethod m : {PlannerMethod::kOffsite, PlannerMethod::kMinOnly, PlannerMethod::kOblique,
                            PlannerMethod::kNadir, PlannerMethod::kCandidates}) {
      const PlanResult r = RunPlanner(ny.proxy, ny.config.camera, nofly, m, ny.options);
      std::printf("    %-11s %7zu %10.1f %10.1f %9.0f %8.2f\n", PlannerMethodName(m), r.views.size(),
                  r.tour.length_m, r.final_figures.H, r.flight_time.total_s, r.total_time_s);
      planners.push_back({{"planner", PlannerMethodName(m)}, {"views", r.views.size()},
                          {"path_length_m", r.tour.length_m}, {"H", r.final_figures.H},
                          {"flight_time_s", r.flight_time.total_s}, {"time_s", r.total_time_s},
                          {"gap", r.tour.gap}});
    }
    summary["planners"] = planners;

    // 7: scaling with the number of samples.
    if (scaling) {
      std::printf("\n[7] time against the number of samples (view distance scaled)\n");
      Json scale = Json::array();
      std::vector<std::pair<double, double>> pts;
      for (double f : {1.25, 1.0, 0.75}) {
        PlannerOptions o = ny.options;
        o.view_distance_m *= f;
        const PlanResult r = RunPlanner(ny.proxy, ny.config.camera, nofly, PlannerMethod::kOffsite, o);
        const double pre = Stage(r, "sampling") + Stage(r, "candidates") + Stage(r, "visibility");
        std::printf("    d_GSD %.1f m: %zu samples, %zu candidates, %zu views: total %.2f s "
                    "(visibility %.2f, MaxiMin %.2f, tour %.2f)\n",
                    o.view_distance_m, r.sampling.samples.size(), r.candidates.views.size(),
                    r.views.size(), r.total_time_s, pre, Stage(r, "maximin"), Stage(r, "tour"));
        pts.push_back({std::log(static_cast<double>(r.sampling.samples.size())), std::log(r.total_time_s)});
        scale.push_back({{"view_distance_m", o.view_distance_m}, {"samples", r.sampling.samples.size()},
                         {"candidates", r.candidates.views.size()}, {"views", r.views.size()},
                         {"total_s", r.total_time_s}, {"visibility_s", pre},
                         {"maximin_s", Stage(r, "maximin")}, {"tour_s", Stage(r, "tour")}});
      }
      const double slope = (pts.back().second - pts.front().second) / (pts.back().first - pts.front().first);
      std::printf("    time grows like samples^%.2f over this range\n", slope);
      summary["scaling"] = {{"points", scale}, {"exponent", slope}};
    }
  } catch (const Error& e) {
    std::printf("skipped %s: %s\n", scene_name.c_str(), e.what());
    summary["plan"] = {{"skipped", e.what()}};
  }

  // 6: the large scene in a child process, for its own peak memory.
  if (large) {
    std::fflush(stdout);
    int fds[2];
    if (pipe(fds) != 0) return 1;
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      Json out;
      try {
        const LoadedScene uk = Load(large_name);
        const PlanResult r = RunPlanner(uk.proxy, uk.config.camera, uk.config.nofly, PlannerMethod::kOffsite, uk.options);
        out = {{"buildings", uk.proxy.buildings.size()}, {"proxy_s", uk.proxy_time_s},
               {"samples", r.sampling.samples.size()}, {"candidates", r.candidates.views.size()},
               {"views", r.views.size()}, {"path_length_m", r.tour.length_m}, {"gap", r.tour.gap},
               {"total_s", r.total_time_s}, {"step2_gain", r.maximin.step2.H / r.maximin.step1.H - 1}};
      } catch (const Error& e) {
        out = {{"skipped", e.what()}};
      }
      const std::string s = out.dump();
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
    Json out = text.empty() ? Json{{"skipped", "child failed"}} : Json::parse(text);
    out["peak_rss_bytes"] = static_cast<double>(usage.ru_maxrss) * 1024;
    if (out.contains("skipped")) {
      std::printf("\n[6] %s skipped: %s\n", large_name.c_str(), out["skipped"].get<std::string>().c_str());
    } else {
      std::printf("\n[6] %s: %d buildings, %d samples, %d candidates, %d views, path %.0f m: plan %.1f s "
                  "(target < 60 s), peak memory %.2f GB (target < 4 GB), tour gap %.2f%%\n",
                  large_name.c_str(), out["buildings"].get<int>(), out["samples"].get<int>(),
                  out["candidates"].get<int>(), out["views"].get<int>(), out["path_length_m"].get<double>(),
                  out["total_s"].get<double>(), out["peak_rss_bytes"].get<double>() / 1e9,
                  100 * out["gap"].get<double>());
    }
    summary["large"] = out;
    summary["large"]["scene"] = large_name;
  }
  std::printf("\n%s\n", summary.dump(2).c_str());
  return 0;
}
