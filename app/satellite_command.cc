// `offsite satellite`: a synthetic satellite image of a ground-truth scene (orthographic,
// from straight above, with exact cast shadows), its footprints without heights, and its
// georeferencing: the input of `offsite heights` with a known answer.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/cli.h"
#include "app/command.h"
#include "core/atomic_file.h"
#include "core/image.h"
#include "core/json_io.h"
#include "core/stopwatch.h"
#include "heights/georef_image.h"
#include "heights/satellite_image.h"
#include "heights/satellite_truth.h"
#include "heights/solar_position.h"
#include "proxy/geojson_footprints.h"
#include "proxy/proxy_builder.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

// Default geodetic origin of scenes without one (the image needs a place for sun positions
// and lon/lat footprints): midtown Manhattan.
constexpr double kNominalLat = 40.7484, kNominalLon = -73.9857;

// The command line as given.
struct SatelliteArgs {
  std::string scene_arg, out_dir, date_text, time_text, options_path;
  double lat = kNominalLat, lon = kNominalLon;
  GivenOptions given;
  std::unique_ptr<CLI::App> app;  // owns what `flags` declared
  std::unique_ptr<KeyFlags> flags;  // the image options' keys
};

// Returns -1 to go on, or the exit code (--help, a usage error).
int ParseSatelliteArgs(int argc, char** argv, SatelliteArgs* a) {
  a->app = std::make_unique<CLI::App>(
      "Renders a synthetic satellite image of a scene from straight above (CPU ray casting, "
      "vertex-colour albedo, Lambert shading, exact cast shadows) and writes satellite.png, "
      "satellite.pgw and georef.json, footprints.geojson (the scene's detailed proxy "
      "footprints without heights, lon/lat), truth.json (true heights) and "
      "satellite_summary.json into --out.");
  CLI::App& app = *a->app;
  a->flags = std::make_unique<KeyFlags>(app);
  KeyFlags& flags = *a->flags;
  app.add_option("scene", a->scene_arg, "scene name, scene.json (or its folder), or a mesh file")
      ->required();
  flags.Number("--sun-azimuth-deg", "sun_azimuth_deg",
               "direction towards the sun, deg clockwise from north (default 135)");
  flags.Number("--sun-elevation-deg", "sun_elevation_deg",
               "sun elevation, deg, in (0, 90] (default 45)");
  app.add_option("--date", a->date_text,
                 "date YYYY-MM-DD (UTC): with --time-utc, the sun from NOAA's "
                 "solar position at --lat/--lon instead of the angles");
  app.add_option("--time-utc", a->time_text, "time HH:MM[:SS] UTC (with --date)");
  app.add_option("--lat", a->lat,
                 "latitude of the scene's origin, deg, [-90, 90] (default: the scene's "
                 "origin, else 40.7484)")
      ->check(FiniteIn(-90, 90));
  app.add_option("--lon", a->lon,
                 "longitude of the scene's origin, deg, [-180, 180] (default: the scene's "
                 "origin, else -73.9857)")
      ->check(FiniteIn(-180, 180));
  flags.Number("--gsd", "gsd_m", "ground sample distance, metres per pixel, > 0 (default 0.5)");
  flags.Number("--margin", "margin_m",
               "metres of ground shown around the region of interest, >= 0, so that shadows "
               "stay in the image (default 40)");
  flags.Number("--seed", "seed", "sensor-noise seed, a whole number >= 0 (default 1)");
  app.add_option("--options", a->options_path,
                 "satellite image options JSON (strict; command-line values win)");
  AddOutOption(app, &a->out_dir, "output directory");
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  a->given = GivenOptions(app);
  return -1;
}

// Stage 1: the image options: defaults < --options < flags (the margin and, below, the
// sun's angles from their defaults unless an options file gives them).
SatelliteImageOptions ResolveImageOptions(const SatelliteArgs& a) {
  SatelliteImageOptions options;
  if (a.given("--options"))
    options =
        SatelliteImageOptions::FromJson(ReadJsonFile(a.options_path), a.options_path, options);
  if (!a.given("--options")) {  // the command's defaults of what the flags set
    options.margin_m = 40;
    options.sun_azimuth_deg = 135;
    options.sun_elevation_deg = 45;
  }
  return a.flags->Apply("", options);
}

// Stage 2: the sun: from the date and time at (lat, lon), or the angles given; its
// record for the summary.
Json ResolveSun(const SatelliteArgs& a, double lat, double lon, SatelliteImageOptions* options) {
  Json sun_json;
  if (a.given("--date") || a.given("--time-utc")) {
    OFFSITE_REQUIRE(a.given("--date") && a.given("--time-utc"),
                    "satellite: --date and --time-utc go together");
    OFFSITE_REQUIRE(!a.given("--sun-azimuth-deg") && !a.given("--sun-elevation-deg"),
                    "satellite: give the sun's angles or a date and time, not both");
    const UtcDateTime t = WithUtcTime(ParseUtcDate(a.date_text), a.time_text);
    const SolarPosition s = ComputeSolarPosition(t, lat, lon);
    OFFSITE_REQUIRE(s.elevation_deg > 1.0,
                    "satellite: at {} the sun stands {:.2f} deg high at lat {:.4f}, lon {:.4f}: "
                    "no daylight image",
                    t.ToString(), s.elevation_deg, lat, lon);
    options->sun_azimuth_deg = s.azimuth_deg;
    options->sun_elevation_deg = s.elevation_deg;
    sun_json = {{"source", "date_time"}, {"time_utc", t.ToString()}, {"lat_deg", lat},
                {"lon_deg", lon}, {"declination_deg", s.declination_deg},
                {"equation_of_time_min", s.equation_of_time_min}};
  } else {
    sun_json = {{"source", "given"}};
  }
  sun_json["sun_azimuth_deg"] = options->sun_azimuth_deg;
  sun_json["sun_elevation_deg"] = options->sun_elevation_deg;
  return sun_json;
}

// Stage 3: frames: a scene with a CRS keeps it; otherwise its local frame becomes a
// transverse Mercator centred on (lat, lon), and the footprints are written in lon/lat.
void ImageFrames(const Scene& scene, const SatelliteImage& sat, double gsd_m, double lat,
                 double lon, GeoFrame* frame, Georef* georef) {
  if (!scene.config.crs.empty()) {
    try {
      *frame = GeoFrame::Make(scene.config.crs, Vec2(scene.origin.x(), scene.origin.y()));
    } catch (const Error& e) {  // the CRS comes from scene.json: name it
      throw Error(fmt::format("{}: crs: {}", scene.config.path, e.what()));
    }
    *georef = Georef::NorthUp(Vec2(scene.origin.x(), scene.origin.y()) + sat.upper_left, gsd_m,
                              gsd_m, scene.config.crs);
  } else {
    *frame = GeoFrame::Make("OGC:CRS84", Vec2(lon, lat));
    *georef = Georef::NorthUp(sat.upper_left, gsd_m, gsd_m, frame->local_definition());
  }
}

// truth.json's buildings: per footprint its building's id, true height, layers and area.
Json TruthBuildings(const GroundFootprints& ground, const Proxy& proxy) {
  Json truth = Json::array();
  for (size_t k = 0; k < ground.footprints.size(); ++k) {
    const GeoFootprint& f = ground.footprints[k];
    const ProxyBuilding& b = *ground.buildings[k];
    truth.push_back({{"feature", f.feature_index},
                     {"id", b.id},
                     {"height_m", b.TopZ() - proxy.ground_z_m},
                     {"layers", b.layers.size()},
                     {"footprint_area_m2", Area(f.polygons[0])}});
  }
  return truth;
}

// Stage 4: the image, its georeferencing, the footprints, the exact shadow and truth.json.
void WriteSatelliteFiles(const std::filesystem::path& out, const SatelliteImage& sat,
                         const Georef& georef, const GeoFrame& frame,
                         const GroundFootprints& ground, const Scene& scene, const Proxy& proxy) {
  WriteImage((out / "satellite.png").string(), sat.image);
  WriteWorldFile((out / "satellite.pgw").string(), georef);
  // The world file's CRS beside it (GIS tools and `offsite heights --world-file` read it).
  WriteFileAtomically((out / "satellite.prj").string(),
                      [&](std::ostream& o) { o << CrsAsEsriWkt(georef.crs) << "\n"; });
  WriteGeorefJson((out / "georef.json").string(), georef);
  WriteFootprintsGeoJson((out / "footprints.geojson").string(), ground.footprints, frame);
  ImageRgb8 shadow(sat.shadow_truth.width, sat.shadow_truth.height);
  for (size_t i = 0; i < sat.shadow_truth.data.size(); ++i)
    shadow.data[3 * i] = shadow.data[3 * i + 1] = shadow.data[3 * i + 2] =
        static_cast<uint8_t>(std::lround(255.0 * sat.shadow_truth.data[i]));
  WriteImage((out / "shadow_truth.png").string(), shadow);
  Json truth_json = Provenance(1);
  truth_json["scene"] = scene.config.name;
  truth_json["ground_z_m"] = proxy.ground_z_m;
  truth_json["buildings"] = TruthBuildings(ground, proxy);
  WriteJsonFile((out / "truth.json").string(), truth_json);
}

int Run(int argc, char** argv) {
  SatelliteArgs a;
  if (int rc = ParseSatelliteArgs(argc, argv, &a); rc >= 0) return rc;
  const Stopwatch start;

  SatelliteImageOptions options = ResolveImageOptions(a);
  const Scene scene = LoadScene(a.scene_arg);
  double lat = a.lat, lon = a.lon;
  if (!a.given("--lat") && !a.given("--lon") && scene.config.origin_lat_lon_alt) {
    lat = scene.config.origin_lat_lon_alt->x();
    lon = scene.config.origin_lat_lon_alt->y();
  }
  OFFSITE_REQUIRE(a.given("--lat") == a.given("--lon"), "satellite: give both --lat and --lon");
  const Json sun_json = ResolveSun(a, lat, lon, &options);
  OFFSITE_REQUIRE(options.Check(), "satellite: {}", OptionsProblem(options, "see --help"));

  // The truth: the scene's detailed proxy (its buildings' footprints and heights).
  const ProxyOptions proxy_options = TruthProxyOptions(scene);
  const ProxyBuildResult proxy = BuildProxyFromScene(scene, proxy_options);
  OFFSITE_REQUIRE(proxy.num_buildings() > 0, "satellite: scene {} has no buildings",
                  scene.config.name);

  spdlog::info(
      "satellite: {} ({} triangles, {} buildings), sun azimuth {:.2f} deg, elevation "
      "{:.2f} deg, {} m/px",
      scene.config.name, scene.mesh.num_triangles(), proxy.num_buildings(), options.sun_azimuth_deg,
      options.sun_elevation_deg, options.gsd_m);
  const SatelliteImage sat =
      RenderSatelliteImage(scene.mesh, scene.roi, scene.config.ground_z_m, options);
  GeoFrame frame;
  Georef georef;
  ImageFrames(scene, sat, options.gsd_m, lat, lon, &frame, &georef);
  const GroundFootprints ground = GroundFootprintsOf(proxy.proxy);

  const Stopwatch t_write;
  MakeDirectories(a.out_dir);
  const std::filesystem::path out(a.out_dir);
  WriteSatelliteFiles(out, sat, georef, frame, ground, scene, proxy.proxy);
  Json summary = Provenance(1);
  summary["command"] = "satellite";
  summary["git_revision"] = GitRevision();
  summary["scene"] = {{"name", scene.config.name},
                      {"scene_json", scene.config.path},
                      {"triangles", scene.mesh.num_triangles()},
                      {"crs", scene.config.crs}};
  summary["sun"] = sun_json;
  summary["geodetic_origin"] = {{"lat_deg", lat}, {"lon_deg", lon}};
  summary["options"] = options.ToJson();
  summary["seed"] = options.seed;
  summary["proxy_options"] = proxy_options.ToJson();
  summary["image"] = sat.SummaryJson();
  summary["georef"] = GeorefToJson(georef);
  summary["buildings"] = ground.footprints.size();
  summary["timings_s"] = {{"render", sat.time_s}, {"proxy", proxy.total_s},
                          {"write", t_write.ElapsedS()}, {"command", start.ElapsedS()}};
  summary["outputs"] = {"satellite.png", "satellite.pgw", "satellite.prj", "georef.json",
                        "footprints.geojson",
                        "shadow_truth.png", "truth.json", "satellite_summary.json"};
  WriteJsonFile((out / "satellite_summary.json").string(), summary);

  Json brief{{"out", a.out_dir},
             {"scene", scene.config.name},
             {"width_px", sat.image.width},
             {"height_px", sat.image.height},
             {"buildings", ground.footprints.size()},
             {"sun_azimuth_deg", options.sun_azimuth_deg},
             {"sun_elevation_deg", options.sun_elevation_deg},
             {"shadow_fraction", sat.shadow_fraction},
             {"time_s", start.ElapsedS()}};
  std::printf("%s\n", brief.dump(2).c_str());
  return 0;
}

}  // namespace

OFFSITE_REGISTER_COMMAND(satellite, "satellite",
                         "synthetic satellite image of a scene, with footprints and georef", Run);

}  // namespace offsite
