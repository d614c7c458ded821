// Heights from shadows on synthetic satellite images of benchmark scenes (the paper's Table
// 2, in simulation): for each scene, render a nadir image with exact cast shadows, run the
// heights pipeline with the true sun and with the date + Hough azimuth, and print true vs
// estimated heights per building, the median absolute error, the share within the no-fly
// radius, and whether the "cut by another building" flag matches the geometry.
//
//   build/bench/bench_heights [SCENE ...] [--sun-azimuth-deg A --sun-elevation-deg E]
//                             [--gsd M] [--margin M] [--json FILE]
// Scenes default to NY-1 and UK-1; a scene that does not resolve is reported and skipped.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "app/cli.h"
#include "bench/bench_json.h"
#include "core/error.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "heights/satellite_image.h"
#include "heights/satellite_truth.h"
#include "heights/shadow_pipeline.h"
#include "proxy/proxy_builder.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

constexpr double kPi = 3.14159265358979323846;

// NaN when nothing was measured (printed as "nan", not as a 0 m error).
double MedianOrNan(const std::vector<double>& v) { return v.empty() ? std::nan("") : Median(v); }

// True when >= 25% of the rays from the building's sun-opposite walls meet another footprint
// within the true shadow length (the geometry's answer to "is this shadow cut?").
bool TrulyCut(const ShadowHeightsRun& run, int part, double true_len_px) {
  const Ring& ring = run.parts_px[part].outer;
  const Vec2 d = run.parts.shadow_dir_px;
  const int w = run.mask.width, h = run.mask.height;
  const double orient = SignedArea(ring) >= 0 ? 1.0 : -1.0;
  int rays = 0, cut = 0;
  for (size_t e = 0; e < ring.size(); ++e) {
    const Vec2 a = ring[e], c = ring[(e + 1) % ring.size()];
    const double len = (c - a).norm();
    if (len < 1e-9) continue;
    const Vec2 t = (c - a) / len;
    if ((orient * Vec2(t.y(), -t.x())).dot(d) < 0.25) continue;
    for (double s = 0.5; s < len; s += 1.0) {
      const Vec2 p = a + s * t;
      ++rays;
      for (double u = 1.0; u < true_len_px; u += 0.5) {
        const Vec2 q = p + u * d;
        const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y()));
        if (x < 0 || y < 0 || x >= w || y >= h) break;
        const int b = run.building_index[static_cast<size_t>(y) * w + x];
        if (b >= 0 && b != part) {
          ++cut;
          break;
        }
      }
    }
  }
  return rays > 0 && cut >= 0.25 * rays;
}

struct Args {
  std::vector<std::string> scenes;
  double sun_az = 150, sun_el = 50, gsd = 0.5, margin = 40;
};

const char* YesNo(bool b) { return b ? "yes" : "no"; }

// The scene's synthetic satellite image under the given sun, as the pipeline reads it, and
// its truth.
struct BenchImage {
  SatelliteImageOptions options;
  SatelliteImage sat;
  ImageF32 image;                        // the same pixels as floats
  Georef georef;                         // north up, no CRS
  std::vector<GeoFootprint> footprints;  // GroundFootprintsOf the truth proxy
  std::vector<double> truth_m;           // true height per footprint
};

// Stage 1: the truth proxy, the image and the footprints.
BenchImage RenderBenchImage(const Scene& scene, const Args& args) {
  BenchImage b;
  const ProxyBuildResult proxy = BuildProxyFromScene(scene, TruthProxyOptions(scene));
  b.options.sun_azimuth_deg = args.sun_az;
  b.options.sun_elevation_deg = args.sun_el;
  b.options.gsd_m = args.gsd;
  b.options.margin_m = args.margin;
  b.sat = RenderSatelliteImage(scene.mesh, scene.roi, scene.config.ground_z_m, b.options);
  b.image = ImageF32(b.sat.image.width, b.sat.image.height, 3);
  for (size_t i = 0; i < b.sat.image.data.size(); ++i) b.image.data[i] = b.sat.image.data[i];
  b.georef = Georef::NorthUp(b.sat.upper_left, b.options.gsd_m, b.options.gsd_m, "");
  GroundFootprints ground = GroundFootprintsOf(proxy.proxy);
  for (const ProxyBuilding* building : ground.buildings)
    b.truth_m.push_back(building->TopZ() - proxy.proxy.ground_z_m);
  b.footprints = std::move(ground.footprints);
  return b;
}

// Shadow mask against the renderer's exact shadow (ground pixels only).
struct MaskScore {
  int64_t tp = 0, fp = 0, fn = 0;
  double Precision() const { return tp + fp > 0 ? double(tp) / (tp + fp) : 0.0; }
  double Recall() const { return tp + fn > 0 ? double(tp) / (tp + fn) : 0.0; }
};

// Stage 3: the mask against the exact shadow.
MaskScore ScoreMask(const ShadowHeightsRun& run, const SatelliteImage& sat) {
  MaskScore m;
  for (size_t i = 0; i < run.mask.mask.size(); ++i) {
    if (run.building_index[i] >= 0) continue;
    const bool truth_shadow = sat.shadow_truth.data[i] >= 0.5f;
    if (run.mask.mask[i] && truth_shadow)
      ++m.tp;
    else if (run.mask.mask[i])
      ++m.fp;
    else if (truth_shadow)
      ++m.fn;
  }
  return m;
}

// What the per-building table adds up to.
struct HeightErrors {
  std::vector<double> abs_all, abs_clean;  // |error| of the measured; of those not flagged
  int within_scene = 0, within_default = 0, measured = 0;
  int flag_tp = 0, flag_fp = 0, flag_fn = 0;  // the "cut" flag against the geometry
};

// Stage 4: true against estimated height per building, printed and as a table.
HeightErrors CompareHeights(const Scene& scene, const BenchImage& b, const ShadowHeightsRun& run,
                            double rb_scene, double rb_default, BenchJson* bench) {
  const SatelliteImageOptions& so = b.options;
  const std::vector<double>& truth = b.truth_m;
  std::printf("\n| building | true H (m) | estimated H (m) | error (m) | confidence | flagged cut | "
              "truly cut | leaves image |\n|---|---|---|---|---|---|---|---|\n");
  BenchTable& per_building = bench->AddTable(
      fmt::format("{}: true and estimated height per building", scene.config.name),
      {"building", "true H (m)", "estimated H (m)", "error (m)", "confidence", "flagged cut",
       "truly cut", "leaves image"},
      fmt::format("{} buildings, image {} x {} px at {:.2f} m/px (ROI + {:.0f} m), sun azimuth "
                  "{:.1f} deg, elevation {:.1f} deg; render {:.2f} s",
                  b.footprints.size(), b.sat.image.width, b.sat.image.height, so.gsd_m, so.margin_m,
                  so.sun_azimuth_deg, so.sun_elevation_deg, b.sat.time_s));
  HeightErrors h;
  for (size_t f = 0; f < b.footprints.size(); ++f) {
    const FeatureHeight& fh = run.features[f];
    const double true_len_px = truth[f] / std::tan(so.sun_elevation_deg * kPi / 180.0) / so.gsd_m;
    const bool truly_cut = fh.part >= 0 && TrulyCut(run, fh.part, true_len_px);
    if (fh.cut_by_building && truly_cut) ++h.flag_tp;
    if (fh.cut_by_building && !truly_cut) ++h.flag_fp;
    if (!fh.cut_by_building && truly_cut) ++h.flag_fn;
    if (!fh.measured) {
      std::printf("| %zu | %.1f | - (%s) | - | - | %s | %s | %s |\n", f, truth[f], fh.status.c_str(),
                  fh.cut_by_building ? "yes" : "no", truly_cut ? "yes" : "no",
                  fh.leaves_image ? "yes" : "no");
      per_building.AddRow({f, Rounded(truth[f], 1), "- (" + fh.status + ")", "-", "-",
                           YesNo(fh.cut_by_building), YesNo(truly_cut), YesNo(fh.leaves_image)});
      continue;
    }
    ++h.measured;
    const double err = fh.height_m - truth[f];
    h.abs_all.push_back(std::abs(err));
    if (!fh.cut_by_building && !fh.leaves_image) h.abs_clean.push_back(std::abs(err));
    if (std::abs(err) <= rb_scene) ++h.within_scene;
    if (std::abs(err) <= rb_default) ++h.within_default;
    std::printf("| %zu | %.1f | %.1f | %+.1f | %.2f | %s | %s | %s |\n", f, truth[f], fh.height_m, err,
                fh.confidence, fh.cut_by_building ? "yes" : "no", truly_cut ? "yes" : "no",
                fh.leaves_image ? "yes" : "no");
    per_building.AddRow({f, Rounded(truth[f], 1), Rounded(fh.height_m, 1), Rounded(err, 1),
                         Rounded(fh.confidence, 2), YesNo(fh.cut_by_building), YesNo(truly_cut),
                         YesNo(fh.leaves_image)});
  }
  return h;
}

// Stage 5: the errors, the flag and the mask in the summary.
void SummariseErrors(const HeightErrors& h, int n, double rb_scene, double rb_default,
                     const MaskScore& mask, BenchTable* summary) {
  auto add = [&](const std::string& figure, Json value) { summary->AddRow({figure, value}); };
  std::printf(
      "\n- measured: %d of %d buildings; median |error| %.2f m (all measured), %.2f m "
      "(%zu not flagged)\n",
      h.measured, n, MedianOrNan(h.abs_all), MedianOrNan(h.abs_clean), h.abs_clean.size());
  std::printf(
      "- within the scene's no-fly radius r_b = %.0f m: %d of %d (%.0f%%); within the "
      "default r_b = %.0f m: %d of %d (%.0f%%)\n",
      rb_scene, h.within_scene, n, 100.0 * h.within_scene / n, rb_default, h.within_default, n,
      100.0 * h.within_default / n);
  std::printf(
      "- 'cut by another building' flag vs geometry: %d flagged and truly cut, %d flagged "
      "but not cut, %d cut but not flagged\n",
      h.flag_tp, h.flag_fp, h.flag_fn);
  std::printf("- shadow mask vs exact shadow (ground pixels): precision %.3f, recall %.3f\n",
              mask.Precision(), mask.Recall());
  add("buildings measured", fmt::format("{} of {}", h.measured, n));
  add("median |error|, all measured (m)", Rounded(MedianOrNan(h.abs_all), 2));
  add(fmt::format("median |error|, the {} not flagged (m)", h.abs_clean.size()),
      Rounded(MedianOrNan(h.abs_clean), 2));
  add(fmt::format("within the scene's r_b = {:.0f} m", rb_scene),
      fmt::format("{} of {} ({:.0f}%)", h.within_scene, n, 100.0 * h.within_scene / n));
  add(fmt::format("within the default r_b = {:.0f} m", rb_default),
      fmt::format("{} of {} ({:.0f}%)", h.within_default, n, 100.0 * h.within_default / n));
  add("flagged cut and truly cut", h.flag_tp);
  add("flagged cut but not cut", h.flag_fp);
  add("cut but not flagged", h.flag_fn);
  add("shadow mask precision (ground pixels)", Rounded(mask.Precision(), 3));
  add("shadow mask recall (ground pixels)", Rounded(mask.Recall(), 3));
}

// Stage 6: the automatic shadow azimuth (the best ranked direction) and the best Hough peak
// alone against the truth, or why there is none.
void SummariseAzimuth(const BenchImage& b, const ShadowHeightsRun& run,
                      const std::vector<DirectionCandidate>& ranked, BenchTable* summary) {
  auto add = [&](const std::string& figure, Json value) { summary->AddRow({figure, value}); };
  if (ranked.empty()) {
    std::printf("- Hough: %s\n", run.directions_error.c_str());
    add("Hough", run.directions_error);
    return;
  }
  const Vec2 centre(b.sat.image.width / 2.0, b.sat.image.height / 2.0);
  const double hough_shadow_az =
      PixelDirectionToAzimuth(b.georef, centre, ImageAngleToDirection(ranked[0].image_angle_deg));
  double best_hough = -1, best_hough_az = 0;
  for (const DirectionCandidate& c : ranked) {
    if (c.origin == "hough" && c.score > best_hough) {
      best_hough = c.score;
      best_hough_az =
          PixelDirectionToAzimuth(b.georef, centre, ImageAngleToDirection(c.image_angle_deg));
    }
  }
  const double truth_az = WrapDeg360(b.options.sun_azimuth_deg + 180.0);
  std::printf(
      "- automatic shadow azimuth: %.2f deg (truth %.2f deg, error %+.2f deg; from %s, "
      "score %.3f); best Hough peak alone: %.2f deg (error %+.2f deg); %zu dominant "
      "Hough orientations\n",
      hough_shadow_az, truth_az, WrapDeg180(hough_shadow_az - truth_az), ranked[0].origin.c_str(),
      ranked[0].score, best_hough_az, WrapDeg180(best_hough_az - truth_az),
      run.directions->dominant.size());
  add("automatic shadow azimuth (deg)",
      fmt::format("{:.2f} (truth {:.2f}, error {:+.2f}; from {}, score {:.3f})", hough_shadow_az,
                  truth_az, WrapDeg180(hough_shadow_az - truth_az), ranked[0].origin,
                  ranked[0].score));
  add("best Hough peak alone (deg)",
      fmt::format("{:.2f} (error {:+.2f})", best_hough_az, WrapDeg180(best_hough_az - truth_az)));
  add("dominant Hough orientations", run.directions->dominant.size());
}

int RunScene(const std::string& name, const Args& args, BenchJson* bench) {
  Scene scene;
  try {
    scene = LoadScene(name);
  } catch (const Error& e) {
    std::printf("\n## %s: skipped (%s)\n", name.c_str(), e.what());
    bench->AddTable(name, {}, fmt::format("skipped: {}", e.what()));
    return 0;
  }
  const BenchImage b = RenderBenchImage(scene, args);
  const SatelliteImageOptions& so = b.options;
  const double rb_scene = scene.config.nofly.radius_m, rb_default = NoFlyOptions().radius_m;
  std::printf("\n## %s\n\n", scene.config.name.c_str());
  std::printf(
      "%d buildings, image %d x %d px at %.2f m/px (ROI + %.0f m), sun azimuth %.1f deg, "
      "elevation %.1f deg; render %.2f s\n",
      static_cast<int>(b.footprints.size()), b.sat.image.width, b.sat.image.height, so.gsd_m,
      so.margin_m, so.sun_azimuth_deg, so.sun_elevation_deg, b.sat.time_s);

  // Stage 2: the true sun is given; the Hough candidates are ranked as `heights` does
  // without an azimuth, and the best one is compared with the truth.
  SunInput given;
  given.sun_azimuth_deg = so.sun_azimuth_deg;
  given.sun_elevation_deg = so.sun_elevation_deg;
  const Stopwatch watch;
  const ShadowHeightsRun run = RunShadowHeights(b.image, b.georef, b.footprints, GeoFrame(), given,
                                                HeightsOptions{}, scene.config.name);
  const double run_s = watch.ElapsedS();
  std::vector<DirectionCandidate> ranked;
  if (run.directions)
    ranked =
        RankShadowDirections(*run.directions, run.mask, run.parts_px, run.building_index,
                             HeightsOptions{}.heights, HeightsOptions{}.direction.scan_step_deg);
  const MaskScore mask = ScoreMask(run, b.sat);

  const HeightErrors errors = CompareHeights(scene, b, run, rb_scene, rb_default, bench);
  BenchTable& summary =
      bench->AddTable(fmt::format("{}: summary", scene.config.name), {"figure", "value"});
  SummariseErrors(errors, static_cast<int>(b.footprints.size()), rb_scene, rb_default, mask,
                  &summary);
  SummariseAzimuth(b, run, ranked, &summary);
  std::printf("- pipeline %.2f s (detect %.2f, Hough %.2f, measure %.2f)\n", run_s, run.detect_s,
              run.direction_s, run.measure_s);
  summary.AddRow({"pipeline (s)", Rounded(run_s, 2)});
  summary.AddRow({"detect (s)", Rounded(run.detect_s, 2)});
  summary.AddRow({"Hough (s)", Rounded(run.direction_s, 2)});
  summary.AddRow({"measure (s)", Rounded(run.measure_s, 2)});
  return 0;
}

}  // namespace
}  // namespace offsite

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  offsite::Args args;
  std::string json_path;
  CLI::App app{"Heights from shadows on synthetic satellite images: per scene, a nadir image "
               "with exact cast shadows, the heights pipeline with the true sun and the Hough "
               "azimuth, and true against estimated heights per building."};
  app.add_option("scenes", args.scenes, "scenes (default: NY-1 UK-1)");
  app.add_option("--sun-azimuth-deg", args.sun_az, "sun azimuth, degrees (default 150)");
  app.add_option("--sun-elevation-deg", args.sun_el, "sun elevation, degrees (default 50)");
  app.add_option("--gsd", args.gsd, "ground sample distance of the image, m/px (default 0.5)");
  app.add_option("--margin", args.margin, "image margin around the ROI, m (default 40)");
  offsite::AddJsonOption(app, &json_path);
  if (int rc = offsite::ParseCli(app, argc, argv); rc >= 0) return rc;
  if (args.scenes.empty()) args.scenes = {"NY-1", "UK-1"};
  std::printf("# Heights from shadows on synthetic satellite images\n");
  try {
    offsite::BenchJson bench("heights", argc, argv);
    for (const std::string& s : args.scenes) offsite::RunScene(s, args, &bench);
    bench.Write(json_path);
  } catch (const offsite::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
