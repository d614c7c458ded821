// `offsite export <plan-dir> --format qgc|dji-wpml|litchi|kml --out DIR`: a plan as missions a
// real drone can fly (georeferenced, battery-sized sorties, safety report).
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include "app/cli.h"
#include "app/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/plan_io.h"
#include "core/proxy.h"
#include "flight/export_mission.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

namespace fs = std::filesystem;

std::vector<double> ParseNumbers(const std::string& text, size_t want, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stod(item, &used));
      OFFSITE_REQUIRE(used == item.size() || item.find_first_not_of(" ", used) == std::string::npos,
                      "{}: \"{}\" is not a number", what, item);
    } catch (const std::logic_error&) {
      throw Error(fmt::format("{}: \"{}\" is not a number", what, item));
    }
    OFFSITE_REQUIRE(std::isfinite(out.back()), "{}: \"{}\" is not finite", what, item);
  }
  OFFSITE_REQUIRE(out.size() == want, "{}: expected {} comma-separated numbers, got \"{}\"", what, want,
                  text);
  return out;
}

// A string field of plan.json naming an input: "key": "x" or "key": {"path"|"dir"|"name": "x"}.
std::string PlanField(const Json& plan, const std::string& key) {
  if (!plan.is_object() || !plan.contains(key)) return "";
  const Json& v = plan[key];
  if (v.is_string()) return v.get<std::string>();
  if (v.is_object())
    for (const char* k : {"path", "dir", "name"})
      if (v.contains(k) && v[k].is_string()) return v[k].get<std::string>();
  return "";
}

std::string ProxyJsonPath(const std::string& arg) {
  if (fs::is_directory(arg)) return (fs::path(arg) / "proxy.json").string();
  return arg;
}

int Run(int argc, char** argv) {
  CLI::App app{"Export a plan as missions a drone can fly: georeferenced waypoints with heading, "
               "gimbal pitch and a photo per view, cut into battery-sized sorties from a home "
               "point, with a safety report (safety.json) and a summary (mission.json)."};
  std::string plan_dir, format, scene_arg, proxy_arg, origin_arg, home_arg, home_local_arg, out_dir,
      options_path;
  ExportOptions o;
  double speed = o.time.speed_mps, battery = o.sorties.battery_min, reserve = o.sorties.reserve_fraction,
         max_alt = o.safety.max_altitude_m, gt_clear = o.safety.min_ground_truth_clearance_m,
         hover = o.time.hover_s, nofly_radius = -1;
  int max_wp = o.max_waypoints;
  bool force = false;
  std::string qgc_firmware = o.files.qgc_firmware, qgc_gimbal = o.files.qgc_gimbal,
              qgc_camera = o.files.qgc_camera;
  app.add_option("plan-dir", plan_dir, "plan folder (views.json, path.json, plan.json)")->required();
  app.add_option("--format", format, "qgc | dji-wpml | litchi | kml")->required();
  app.add_option("--scene", scene_arg, "scene (for the ground-truth check and its georeference); "
                                       "default: the one plan.json names");
  app.add_option("--proxy", proxy_arg, "proxy folder or proxy.json the plan was made on; default: "
                                       "the one plan.json names, else <plan-dir>/proxy.json");
  app.add_option("--origin", origin_arg, "LAT,LON,ALT of the local origin (WGS84 degrees, metres); "
                                         "default: the scene's CRS or \"origin\"");
  app.add_option("--home", home_arg, "LAT,LON of take-off and landing; default: a safe point on the "
                                     "region's edge nearest the views");
  app.add_option("--home-local", home_local_arg, "X,Y of take-off and landing in the local frame");
  app.add_option("--speed-mps", speed, "cruise speed, m/s")->capture_default_str();
  app.add_option("--hover-s", hover, "hover per photo, s")->capture_default_str();
  app.add_option("--battery-min", battery, "flight time of one battery, minutes")->capture_default_str();
  app.add_option("--reserve", reserve, "share of each battery kept in reserve, [0, 1)")->capture_default_str();
  app.add_option("--max-altitude-m", max_alt, "ceiling above take-off, m; views above are refused")
      ->capture_default_str();
  app.add_option("--min-gt-clearance-m", gt_clear,
                 "closest a flown leg may come to the ground truth, m")->capture_default_str();
  app.add_option("--nofly-radius-m", nofly_radius, "no-fly radius r_b, m; default: the plan's");
  app.add_option("--max-waypoints", max_wp, "waypoints per file; -1 = the format's cap, 0 = none")
      ->capture_default_str();
  app.add_option("--qgc-firmware", qgc_firmware, "px4 | ardupilot")->capture_default_str();
  app.add_option("--qgc-gimbal", qgc_gimbal, "mount-control | gimbal-manager")->capture_default_str();
  app.add_option("--qgc-camera", qgc_camera, "image-capture | digicam")->capture_default_str();
  app.add_option("--options", options_path, "JSON file of export options (flags given override it)");
  app.add_flag("--force", force, "export despite safety violations; every file then says so");
  app.add_option("--out", out_dir, "output folder")->required();
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;

  if (!options_path.empty()) o = ExportOptions::FromJson(ReadJsonFile(options_path), options_path);
  auto given = [&](const char* name) { return app.count(name) > 0; };
  o.format = format;
  if (given("--speed-mps")) o.time.speed_mps = speed;
  if (given("--hover-s")) o.time.hover_s = hover;
  if (given("--battery-min")) o.sorties.battery_min = battery;
  if (given("--reserve")) o.sorties.reserve_fraction = reserve;
  if (given("--max-altitude-m")) o.safety.max_altitude_m = max_alt;
  if (given("--min-gt-clearance-m")) o.safety.min_ground_truth_clearance_m = gt_clear;
  if (given("--max-waypoints")) o.max_waypoints = max_wp;
  if (given("--qgc-firmware")) o.files.qgc_firmware = qgc_firmware;
  if (given("--qgc-gimbal")) o.files.qgc_gimbal = qgc_gimbal;
  if (given("--qgc-camera")) o.files.qgc_camera = qgc_camera;
  if (force) o.force = true;
  OFFSITE_REQUIRE(IsKnownFormat(o.format), "--format: unknown format \"{}\" (qgc, dji-wpml, litchi, kml)",
                  o.format);
  OFFSITE_REQUIRE(o.time.Check(), "--speed-mps and --hover-s must be > 0 and >= 0");
  OFFSITE_REQUIRE(o.sorties.Check(), "--battery-min must be > 0 and --reserve in [0, 1)");
  OFFSITE_REQUIRE(o.safety.Check(), "--max-altitude-m must be > 0 and --min-gt-clearance-m >= 0");
  OFFSITE_REQUIRE(o.Check(), "invalid export options {}", o.ToJson().dump());

  MissionInputs in;
  OFFSITE_REQUIRE(fs::is_directory(plan_dir), "{}: not a plan folder", plan_dir);
  in.views = ReadViewsJson(plan_dir + "/views.json");
  in.path = ReadPathJson(plan_dir + "/path.json");
  Json plan = Json::object();
  if (FileExists(plan_dir + "/plan.json")) plan = ReadJsonFile(plan_dir + "/plan.json");

  // The scene (optional): ground truth, CRS, origin, no-fly defaults.
  if (scene_arg.empty()) {
    const std::string path = PlanField(plan, "scene_path");
    scene_arg = !path.empty() && FileExists(path) ? path : PlanField(plan, "scene");
  }
  std::optional<Scene> scene;
  if (!scene_arg.empty()) {
    spdlog::info("export: loading scene {}", scene_arg);
    scene = LoadScene(scene_arg);
    if (!scene->mesh.empty()) in.ground_truth = &scene->mesh;
  }

  // The proxy the plan was made on.
  if (proxy_arg.empty()) proxy_arg = PlanField(plan, "proxy");
  if (proxy_arg.empty() && FileExists(plan_dir + "/proxy.json")) proxy_arg = plan_dir;
  OFFSITE_REQUIRE(!proxy_arg.empty(),
                  "export: no proxy: give --proxy DIR (the proxy the plan was made on); plan.json "
                  "names none and {}/proxy.json does not exist", plan_dir);
  const std::string proxy_path = ProxyJsonPath(proxy_arg);
  in.proxy = ReadProxyJson(proxy_path);

  // No-fly zone: the plan's parameters, else the scene's, else the default; --nofly-radius-m wins.
  in.nofly = scene ? scene->config.nofly : NoFlyOptions();
  std::string nofly_source = scene ? "scene" : "default";
  if (plan.contains("parameters") && plan["parameters"].is_object() &&
      plan["parameters"].contains("nofly")) {
    in.nofly = NoFlyOptions::FromJson(plan["parameters"]["nofly"],
                                      plan_dir + "/plan.json: parameters.nofly", in.nofly);
    nofly_source = "plan.json";
  }
  if (nofly_radius >= 0) {
    in.nofly.radius_m = nofly_radius;
    nofly_source = "--nofly-radius-m";
  }
  OFFSITE_REQUIRE(in.nofly.Check(), "export: {}", in.nofly.Problem());

  // Georeference: --origin, else the scene's CRS, else its geodetic origin.
  std::string georef_source;
  if (!origin_arg.empty()) {
    const auto v = ParseNumbers(origin_arg, 3, "--origin LAT,LON,ALT");
    in.georef = Georeference::FromGeodeticOrigin(Geodetic{v[0], v[1], v[2]});
    georef_source = "--origin";
  } else if (scene && !scene->config.crs.empty()) {
    in.georef = Georeference::FromCrs(scene->config.crs, scene->origin);
    georef_source = "scene CRS " + scene->config.crs;
  } else if (scene && scene->config.origin_lat_lon_alt) {
    const Eigen::Vector3d g = *scene->config.origin_lat_lon_alt;
    in.georef = Georeference::FromGeodeticOrigin(Geodetic{g.x(), g.y(), g.z()});
    georef_source = "scene origin";
  } else {
    throw Error(
        "export: no georeference: give --origin LAT,LON,ALT, or a scene whose scene.json has an "
        "\"origin\" or a mesh \"crs\"");
  }

  if (!home_arg.empty() && !home_local_arg.empty())
    throw Error("export: give --home or --home-local, not both");
  if (!home_arg.empty()) {
    const auto v = ParseNumbers(home_arg, 2, "--home LAT,LON");
    Geodetic g = in.georef.ToGeodetic(Eigen::Vector3d(0, 0, in.proxy.ground_z_m));
    g.lat_deg = v[0];
    g.lon_deg = v[1];
    Eigen::Vector3d local = in.georef.ToLocal(g);
    local.z() = in.proxy.ground_z_m;
    in.home = local;
    in.home_source = "--home " + home_arg;
  } else if (!home_local_arg.empty()) {
    const auto v = ParseNumbers(home_local_arg, 2, "--home-local X,Y");
    in.home = Eigen::Vector3d(v[0], v[1], in.proxy.ground_z_m);
    in.home_source = "--home-local " + home_local_arg;
  }
  in.sources = {{"plan_dir", fs::absolute(plan_dir).lexically_normal().string()},
                {"proxy", fs::absolute(proxy_path).lexically_normal().string()},
                {"scene", scene ? scene->config.name : ""},
                {"ground_truth", in.ground_truth != nullptr},
                {"georeference", georef_source},
                {"nofly", nofly_source}};
  if (plan.contains("planner")) in.sources["planner"] = plan["planner"];

  const ExportResult r = ExportMission(in, o, out_dir);
  std::fprintf(stderr, "%s\n", r.safety.OneLine(o.safety).c_str());
  if (!r.exported) throw Error(r.refusal);
  for (const auto& n : r.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  std::fprintf(stderr,
               "mission: %zu sorties, %.1f min in all (each <= %.1f min: %.0f min battery less %.0f%% "
               "reserve), %zu views, %zu %s files in %s%s\n",
               r.plan.sorties.size(), r.plan.total_s / 60.0, r.plan.budget_s / 60.0,
               o.sorties.battery_min, 100 * o.sorties.reserve_fraction, in.views.size(),
               static_cast<size_t>(r.summary.at("counts").at("files").get<int>()), o.format.c_str(),
               out_dir.c_str(),
               r.warning.empty() ? "" : " (FORCED: files marked UNSAFE)");
  return 0;
}

}  // namespace

OFFSITE_REGISTER_COMMAND(export_cmd, "export", "plan -> drone missions (QGC, DJI WPML, Litchi, KML)", Run);

}  // namespace offsite
