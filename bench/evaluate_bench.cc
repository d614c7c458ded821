// The evaluator at scale: 10 million reconstructed points against a 1-million-triangle
// ground truth, end to end through `offsite evaluate` (read, evaluate, write every output),
// and the same job through Open3D (bench/evaluate_open3d.py) side by side.
//
//   build/bench/bench_evaluate [--points 10000000] [--triangles 1000000] [--runs 3]
//                              [--open3d-runs 3] [--offsite build/offsite]
//                              [--python /usr/bin/python3] [--no-open3d] [--work DIR]
//                              [--threads 0] [--json FILE]
//
// The ground truth is a procedural city (a subdivided ground and 100 subdivided blocks,
// 10 to 40 m tall); the reconstruction samples its surface uniformly with 1 cm isotropic
// Gaussian noise, leaving the eastern eighth uncovered. Each job runs as a child process:
// wall time from the parent, peak memory from wait4's rusage of that child (ru_maxrss).
// Figures are medians over the runs; peak memory is the largest of the runs.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "app/cli.h"
#include "bench/bench_json.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/mesh.h"
#include "core/ply_io.h"
#include "core/random.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "evaluate/surface_sampling.h"

extern char** environ;

namespace offsite {
namespace {

namespace fs = std::filesystem;


// An n x n grid of quads over the rectangle spanned by origin + [0,1] u + [0,1] v.
void AddGrid(TriangleMesh* m, const Eigen::Vector3f& origin, const Eigen::Vector3f& u,
             const Eigen::Vector3f& v, int nu, int nv) {
  const int base = static_cast<int>(m->vertices.size());
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i)
      m->vertices.push_back(origin + u * (static_cast<float>(i) / nu) + v * (static_cast<float>(j) / nv));
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = base + j * (nu + 1) + i, b = a + 1, c = a + nu + 2, d = a + nu + 1;
      m->triangles.emplace_back(a, b, c);
      m->triangles.emplace_back(a, c, d);
    }
}

// A 400 m x 400 m city: the ground as a grid and 10 x 10 blocks of 25 m x 25 m, 10-40 m
// tall, walls and roofs subdivided so that the total is about `triangles`.
TriangleMesh BenchCity(size_t triangles) {
  TriangleMesh m;
  const int per_face = 21;  // quads along each side of a building face
  const size_t building_tris = 100 * 5 * 2 * per_face * per_face;
  const size_t ground_tris = triangles > building_tris ? triangles - building_tris : 2;
  const int g = std::max(1, static_cast<int>(std::ceil(std::sqrt(ground_tris / 2.0))));
  AddGrid(&m, Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(400, 0, 0), Eigen::Vector3f(0, 400, 0), g, g);
  Random rng(7);
  for (int by = 0; by < 10; ++by)
    for (int bx = 0; bx < 10; ++bx) {
      const float x0 = 40.0f * bx + 7.5f, y0 = 40.0f * by + 7.5f, s = 25.0f;
      const float h = static_cast<float>(rng.Uniform(10, 40));
      const Eigen::Vector3f up(0, 0, h), ex(s, 0, 0), ey(0, s, 0);
      const Eigen::Vector3f p0(x0, y0, 0), p1(x0 + s, y0, 0), p2(x0 + s, y0 + s, 0), p3(x0, y0 + s, 0);
      AddGrid(&m, p0, ex, up, per_face, per_face);   // south wall
      AddGrid(&m, p1, ey, up, per_face, per_face);   // east wall
      AddGrid(&m, p2, -ex, up, per_face, per_face);  // north wall
      AddGrid(&m, p3, -ey, up, per_face, per_face);  // west wall
      AddGrid(&m, p0 + up, ex, ey, per_face, per_face);  // roof
    }
  return m;
}

struct ChildRun {
  double wall_s = 0;
  double cpu_s = 0;  // user + system time of the child
  double peak_rss_gb = 0;
  int exit_code = -1;
};

// Runs argv with stdout and stderr to `log`; wall time and the child's own peak memory.
ChildRun RunChild(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  const Stopwatch watch;
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  OFFSITE_REQUIRE(rc == 0, "bench: cannot start {}: {}", args[0], std::strerror(rc));
  int status = 0;
  struct rusage usage;
  OFFSITE_REQUIRE(wait4(pid, &status, 0, &usage) == pid, "bench: wait4 failed");
  ChildRun r;
  r.wall_s = watch.ElapsedS();
  r.peak_rss_gb = PeakRssBytes(usage) / (1024.0 * 1024.0 * 1024.0);
  r.cpu_s = CpuSeconds(usage);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

// The command line as given.
struct EvaluateBenchArgs {
  size_t num_points = 10000000, num_triangles = 1000000;
  int runs = 3, o3d_runs = 3;
  std::string threads = "0";
  std::string offsite, python = "/usr/bin/python3", work, json_path;
  bool no_open3d = false;
};

// Returns -1 to go on, or the exit code (--help, a usage error).
int ParseEvaluateBenchArgs(int argc, char** argv, EvaluateBenchArgs* a) {
  const fs::path exe_dir = fs::absolute(fs::path(argv[0])).parent_path();
  a->offsite = (exe_dir.parent_path() / "offsite").string();
  a->work = (fs::temp_directory_path() / "offsite_bench_evaluate").string();
  CLI::App app{"Evaluate benchmark: `offsite evaluate` end to end on a procedural city (a "
               "reconstruction of --points noisy surface samples against a ground truth of "
               "--triangles triangles), and the same job through Open3D; wall time, CPU time "
               "and peak memory of each job as a child process."};
  app.add_option("--points", a->num_points, "points of the reconstruction (default 10000000)");
  app.add_option("--triangles", a->num_triangles,
                 "triangles of the ground truth (default 1000000)");
  app.add_option("--runs", a->runs, "runs of offsite evaluate (default 3)");
  app.add_option("--open3d-runs", a->o3d_runs, "runs of the Open3D job (default 3)");
  app.add_option("--threads", a->threads, "--threads of offsite evaluate (default 0: every core)");
  app.add_option("--offsite", a->offsite, "the offsite binary (default: offsite beside bench/)");
  app.add_option("--python", a->python, "the Python with Open3D (default /usr/bin/python3)");
  app.add_flag("--no-open3d", a->no_open3d, "skip the Open3D job");
  app.add_option("--work", a->work,
                 "scratch folder (default: offsite_bench_evaluate in the "
                 "temporary folder)");
  AddJsonOption(app, &a->json_path);
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  a->work = fs::absolute(a->work).string();  // scene.json names gt.ply by this path
  return -1;
}

// The job's files in the work folder.
struct BenchJob {
  std::string gt_path, scene_path, rec_path;
  size_t gt_samples = 0;  // of the completeness, as offsite evaluate took them
};

// Stage 1: the ground truth (gt.ply and its scene.json) and exactly num_points noisy
// samples of it west of x = 350 m (recon.ply); the job's table.
BenchJob WriteJob(const EvaluateBenchArgs& a, BenchTable* job_table) {
  BenchJob job;
  const TriangleMesh gt = BenchCity(a.num_triangles);
  job.gt_path = (fs::path(a.work) / "gt.ply").string();
  WriteMeshPly(job.gt_path, gt);
  Json scene = {{"name", "bench-city"},
                {"mesh", {{"path", job.gt_path}}},
                {"roi", {{"min", {0.0, 0.0}}, {"max", {400.0, 400.0}}}}};
  job.scene_path = (fs::path(a.work) / "scene.json").string();
  WriteJsonFile(job.scene_path, scene);
  const double area = gt.SurfaceArea();
  const double covered = 0.875;  // share of the area kept (roughly: x < 350 of 400)
  const double spacing = std::sqrt(area * covered / (a.num_points * 1.02));
  SurfaceSamples s = SampleSurface(gt, spacing, 31, nullptr, 0);
  Random rng(32);
  PointCloud cloud;
  cloud.points.reserve(a.num_points);
  for (const auto& p : s.points) {
    if (p.x() >= 350) continue;
    cloud.points.push_back(p + Eigen::Vector3d(rng.Normal(0, 0.01), rng.Normal(0, 0.01), rng.Normal(0, 0.01)));
    if (cloud.points.size() == a.num_points) break;
  }
  s.points.clear();
  s.points.shrink_to_fit();
  job.rec_path = (fs::path(a.work) / "recon.ply").string();
  WritePointCloudPly(job.rec_path, cloud);
  std::printf(
      "ground truth: %zu triangles, %.0f m^2; reconstruction: %zu points (float PLY, %.0f MB)\n",
      gt.num_triangles(), area, cloud.size(), fs::file_size(job.rec_path) / 1e6);
  job_table->AddRow({"ground-truth triangles", gt.num_triangles()});
  job_table->AddRow({"ground-truth area (m^2)", Rounded(area, 0)});
  job_table->AddRow({"reconstructed points", cloud.size()});
  job_table->AddRow({"reconstruction PLY (MB)", Rounded(fs::file_size(job.rec_path) / 1e6, 0)});
  return job;
}

// One run of a job: printed with the load average and added to the per-run table.
void RecordRun(const char* tool, int r, const ChildRun& c, BenchTable* per_run) {
  double load[1] = {0};
  getloadavg(load, 1);
  std::printf("  %s run %d: %.2f s wall, %.2f s cpu, peak %.2f GB (load average %.1f)\n", tool,
              r + 1, c.wall_s, c.cpu_s, c.peak_rss_gb, load[0]);
  per_run->AddRow({tool, r + 1, Rounded(c.wall_s, 2), Rounded(c.cpu_s, 2),
                   Rounded(c.peak_rss_gb, 2), Rounded(load[0], 1)});
}

// offsite evaluate's runs: wall and CPU seconds, its own step timings, the peak memory.
struct OffsiteRuns {
  std::vector<double> walls, cpus, evaluate_s, read_s, error_s, index_s, comp_s;
  double peak = 0;
};

// Stage 2: offsite evaluate, end to end, `runs` times.
OffsiteRuns RunOffsite(const EvaluateBenchArgs& a, const BenchJob& job, const std::string& out,
                       BenchTable* per_run) {
  OffsiteRuns o;
  for (int r = 0; r < a.runs; ++r) {
    const ChildRun c = RunChild(
        {a.offsite, "evaluate", job.rec_path, job.scene_path, "--out", out, "--threads", a.threads},
        (fs::path(a.work) / "offsite.log").string());
    OFFSITE_REQUIRE(c.exit_code == 0,
                    "bench: offsite evaluate failed (exit {}); see {}/offsite.log", c.exit_code,
                    a.work);
    const Json t = ReadJsonFile(out + "/timings.json").at("timings_s");
    o.walls.push_back(c.wall_s);
    o.read_s.push_back(t.at("read"));
    o.evaluate_s.push_back(t.at("total_after_read"));
    o.error_s.push_back(t.at("error"));
    o.index_s.push_back(t.at("index"));
    o.comp_s.push_back(t.at("completeness"));
    o.peak = std::max(o.peak, c.peak_rss_gb);
    RecordRun("offsite", r, c, per_run);
    o.cpus.push_back(c.cpu_s);
  }
  return o;
}

// The figures of offsite's metrics.json the bench reports.
struct OffsiteFigures {
  size_t points_scored = 0, gt_samples = 0;
  double gt_spacing_m = 0;
  bool spacing_capped = false;
  double err90_m = 0, err95_m = 0, comp_002 = 0, comp_0075 = 0, avgd_m = 0;
};

OffsiteFigures ReadOffsiteFigures(const Json& metrics) {
  OffsiteFigures f;
  f.points_scored = metrics.at("roi_treatment").at("reconstruction_points_evaluated").get<size_t>();
  f.gt_samples = metrics.at("completeness").at("count");
  f.gt_spacing_m = metrics.at("completeness").at("gt_spacing_m").get<double>();
  f.spacing_capped = metrics.at("completeness").at("gt_spacing_capped").get<bool>();
  f.err90_m = metrics.at("error").at("percentiles_m").at("90").get<double>();
  f.err95_m = metrics.at("error").at("percentiles_m").at("95").get<double>();
  f.comp_002 = metrics.at("completeness").at("completeness")[0].get<double>();
  f.comp_0075 = metrics.at("completeness").at("completeness")[2].get<double>();
  f.avgd_m = metrics.at("average_distance_m").get<double>();
  return f;
}

// Stage 3: offsite's medians and figures, printed and in the tables; returns the versus
// table with offsite's row.
BenchTable& ReportOffsite(const EvaluateBenchArgs& a, const OffsiteRuns& o, const OffsiteFigures& f,
                          BenchTable* job_table, BenchJson* bench) {
  const bool met = Median(o.walls) < 15 && o.peak < 6;
  std::printf(
      "\noffsite evaluate (%d runs, medians): %.2f s wall end to end (read %.2f, "
      "evaluate %.2f [error %.2f, kd-tree %.2f, completeness %.2f], the rest: scene "
      "load and outputs); %.2f s cpu; peak memory %.2f GB\n",
      a.runs, Median(o.walls), Median(o.read_s), Median(o.evaluate_s), Median(o.error_s),
      Median(o.index_s), Median(o.comp_s), Median(o.cpus), o.peak);
  std::printf("  %zu points scored, %zu GT samples at %.3f m spacing (capped: %s)\n",
              f.points_scored, f.gt_samples, f.gt_spacing_m, f.spacing_capped ? "yes" : "no");
  std::printf("  Err90 %.5f m, Err95 %.5f m, Comp@0.02 %.2f%%, Comp@0.075 %.2f%%, AvgD %.5f m\n",
              f.err90_m, f.err95_m, 100 * f.comp_002, 100 * f.comp_0075, f.avgd_m);
  std::printf("  target: < 15 s and < 6 GB: %s\n", met ? "met" : "NOT met");
  job_table->AddRow({"points scored", f.points_scored});
  job_table->AddRow({"ground-truth samples", f.gt_samples});
  job_table->AddRow({"ground-truth sample spacing (m)", Rounded(f.gt_spacing_m, 3)});
  job_table->AddRow({"spacing capped", f.spacing_capped ? "yes" : "no"});
  bench
      ->AddTable(fmt::format("offsite evaluate by step, medians of {} runs", a.runs),
                 {"wall, end to end (s)", "read (s)", "evaluate (s)", "error (s)", "kd-tree (s)",
                  "completeness (s)", "CPU (s)", "peak memory (GB)"},
                 fmt::format("the wall time's rest: scene load and outputs; peak memory: the "
                             "largest of the runs; target < 15 s and < 6 GB: {}",
                             met ? "met" : "NOT met"))
      .AddRow({Rounded(Median(o.walls), 2), Rounded(Median(o.read_s), 2),
               Rounded(Median(o.evaluate_s), 2), Rounded(Median(o.error_s), 2),
               Rounded(Median(o.index_s), 2), Rounded(Median(o.comp_s), 2),
               Rounded(Median(o.cpus), 2), Rounded(o.peak, 2)});
  BenchTable& versus = bench->AddTable("offsite and Open3D on the same job, medians of their runs",
                                       {"tool", "runs", "wall (s)", "peak memory (GB)", "Err90 (m)",
                                        "Err95 (m)", "Comp@0.02 (%)", "Comp@0.075 (%)", "AvgD (m)"},
                                       "peak memory: the largest of the runs");
  versus.AddRow({"offsite", a.runs, Rounded(Median(o.walls), 2), Rounded(o.peak, 2),
                 Rounded(f.err90_m, 5), Rounded(f.err95_m, 5), Rounded(100 * f.comp_002, 2),
                 Rounded(100 * f.comp_0075, 2), Rounded(f.avgd_m, 5)});
  return versus;
}

// Stage 4: the same job through Open3D (bench/evaluate_open3d.py), `o3d_runs` times, into
// `o3d_json`; false when its Python cannot import Open3D (said in the versus notes).
bool RunOpen3d(const EvaluateBenchArgs& a, const BenchJob& job, const std::string& o3d_json,
               BenchTable* per_run, BenchTable* versus, std::vector<double>* walls, double* peak) {
  const std::string script = (fs::path(OFFSITE_SOURCE_DIR) / "bench" / "evaluate_open3d.py").string();
  for (int r = 0; r < a.o3d_runs; ++r) {
    const ChildRun c =
        RunChild({a.python, script, "--gt", job.gt_path, "--recon", job.rec_path, "--roi",
                  "0,0,400,400", "--gt-samples", std::to_string(job.gt_samples), "--thresholds",
                  "0.02,0.05,0.075", "--out", o3d_json},
                 (fs::path(a.work) / "open3d.log").string());
    if (c.exit_code == 77) {
      std::printf("\nOpen3D: not importable by %s; skipped\n", a.python.c_str());
      versus->notes += fmt::format("; Open3D: not importable by {}; skipped", a.python);
      return false;
    }
    OFFSITE_REQUIRE(c.exit_code == 0, "bench: the Open3D job failed (exit {}); see {}/open3d.log",
                    c.exit_code, a.work);
    walls->push_back(c.wall_s);
    *peak = std::max(*peak, c.peak_rss_gb);
    RecordRun("Open3D", r, c, per_run);
  }
  return true;
}

// Stage 5: Open3D's figures (from its JSON) beside offsite's.
void ReportOpen3d(const EvaluateBenchArgs& a, const Json& o, const std::vector<double>& o3d_walls,
                  double o3d_peak, const std::vector<double>& offsite_walls, BenchTable* versus) {
  std::printf(
      "\nOpen3D %s, same job (%d runs, medians): %.2f s wall (read %.2f, point-to-mesh "
      "%.2f, sampling %.2f, point-to-point %.2f); peak memory %.2f GB\n",
      o.at("open3d_version").get<std::string>().c_str(), a.o3d_runs, Median(o3d_walls),
      o.at("timings_s").at("read").get<double>(), o.at("timings_s").at("error").get<double>(),
      o.at("timings_s").at("sampling").get<double>(),
      o.at("timings_s").at("completeness").get<double>(), o3d_peak);
  std::printf("  Err90 %.5f m, Err95 %.5f m, Comp@0.02 %.2f%%, Comp@0.075 %.2f%%, AvgD %.5f m\n",
              o.at("err90_m").get<double>(), o.at("err95_m").get<double>(),
              100 * o.at("completeness")[0].get<double>(), 100 * o.at("completeness")[2].get<double>(),
              o.at("average_distance_m").get<double>());
  std::printf(
      "\nratio Open3D / offsite wall time: %.2f (offsite writes its PLYs and pictures too; "
      "Open3D writes only figures)\n",
      Median(o3d_walls) / Median(offsite_walls));
  versus->AddRow({"Open3D " + o.at("open3d_version").get<std::string>(), a.o3d_runs,
                  Rounded(Median(o3d_walls), 2), Rounded(o3d_peak, 2),
                  Rounded(o.at("err90_m").get<double>(), 5),
                  Rounded(o.at("err95_m").get<double>(), 5),
                  Rounded(100 * o.at("completeness")[0].get<double>(), 2),
                  Rounded(100 * o.at("completeness")[2].get<double>(), 2),
                  Rounded(o.at("average_distance_m").get<double>(), 5)});
  versus->notes += fmt::format(
      "; Open3D's steps (s): read {:.2f}, point-to-mesh {:.2f}, sampling {:.2f}, point-to-point "
      "{:.2f}; ratio Open3D / offsite wall time {:.2f} (offsite writes its PLYs and pictures "
      "too; Open3D writes only figures)",
      o.at("timings_s").at("read").get<double>(), o.at("timings_s").at("error").get<double>(),
      o.at("timings_s").at("sampling").get<double>(),
      o.at("timings_s").at("completeness").get<double>(),
      Median(o3d_walls) / Median(offsite_walls));
}

int Main(int argc, char** argv) {
  EvaluateBenchArgs a;
  if (int rc = ParseEvaluateBenchArgs(argc, argv, &a); rc >= 0) return rc;
  BenchJson bench("evaluate", argc, argv);
  OFFSITE_REQUIRE(fs::exists(a.offsite),
                  "bench: no offsite binary at {} (build target offsite, or "
                  "pass --offsite)",
                  a.offsite);
  MakeDirectories(a.work);

  BenchTable& job_table = bench.AddTable(
      "The job", {"figure", "value"},
      "a procedural city (a subdivided ground and 100 subdivided blocks, 10 to 40 m tall); the "
      "reconstruction samples its surface with 1 cm Gaussian noise, the eastern eighth left out");
  BenchJob job = WriteJob(a, &job_table);
  BenchTable& per_run =
      bench.AddTable("Every run, as a child process",
                     {"job", "run", "wall (s)", "CPU (s)", "peak memory (GB)", "load average"});
  const std::string out = (fs::path(a.work) / "offsite_out").string();
  const OffsiteRuns runs = RunOffsite(a, job, out, &per_run);
  const OffsiteFigures figures = ReadOffsiteFigures(ReadJsonFile(out + "/metrics.json"));
  job.gt_samples = figures.gt_samples;
  BenchTable& versus = ReportOffsite(a, runs, figures, &job_table, &bench);

  if (a.no_open3d) {
    versus.notes += "; Open3D: not run (--no-open3d)";
  } else {
    const std::string o3d_json = (fs::path(a.work) / "open3d.json").string();
    std::vector<double> o3d_walls;
    double o3d_peak = 0;
    if (RunOpen3d(a, job, o3d_json, &per_run, &versus, &o3d_walls, &o3d_peak))
      ReportOpen3d(a, ReadJsonFile(o3d_json), o3d_walls, o3d_peak, runs.walls, &versus);
  }
  bench.Write(a.json_path);
  return 0;
}

}  // namespace
}  // namespace offsite

int main(int argc, char** argv) {
  try {
    return offsite::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
