// `offsite satellite`: a synthetic satellite image of a ground-truth scene (orthographic,
// from straight above, with exact cast shadows), its footprints without heights, and its
// georeferencing: the input of `offsite heights` with a known answer.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "app/cli.h"
#include "app/command.h"
#include "core/atomic_file.h"
#include "core/image.h"
#include "core/json_io.h"
#include "core/stopwatch.h"
#include "heights/satellite_image.h"
#include "proxy/geojson_footprints.h"
#include "heights/georef_image.h"
#include "proxy/proxy_builder.h"
#include "scenes/scene_loader.h"
#include "heights/solar_position.h"

namespace offsite {
namespace {

// Default geodetic origin of scenes without one (the image needs a place for sun positions
// and lon/lat footprints): midtown Manhattan.
constexpr double kNominalLat = 40.7484, kNominalLon = -73.9857;

int Run(int argc, char** argv) {
  CLI::App app{
      "Renders a synthetic satellite image of a scene from straight above (CPU ray casting, "
      "vertex-colour albedo, Lambert shading, exact cast shadows) and writes satellite.png, "
      "satellite.pgw and georef.json, footprints.geojson (the scene's detailed proxy "
      "footprints without heights, lon/lat), truth.json (true heights) and "
      "satellite_summary.json into --out."};
  std::string scene_arg, out_dir, date_text, time_text, options_path;
  double sun_az = 135, sun_el = 45, gsd = 0.5, margin = 40, lat = kNominalLat, lon = kNominalLon;
  uint64_t seed = 1;
  app.add_option("scene", scene_arg, "scene name, scene.json (or its folder), or a mesh file")
      ->required();
  auto* o_az = app.add_option("--sun-azimuth-deg", sun_az,
                              "direction towards the sun, deg clockwise from north (default 135)");
  auto* o_el = app.add_option("--sun-elevation-deg", sun_el, "sun elevation, deg (default 45)");
  auto* o_date = app.add_option("--date", date_text,
                                "date YYYY-MM-DD (UTC): with --time-utc, the sun from NOAA's "
                                "solar position at --lat/--lon instead of the angles");
  auto* o_time = app.add_option("--time-utc", time_text, "time HH:MM[:SS] UTC (with --date)");
  auto* o_lat = app.add_option("--lat", lat,
                               "latitude of the scene's origin, deg (default: the scene's "
                               "origin, else 40.7484)");
  auto* o_lon = app.add_option("--lon", lon,
                               "longitude of the scene's origin, deg (default: the scene's "
                               "origin, else -73.9857)");
  auto* o_gsd = app.add_option("--gsd", gsd, "ground sample distance, metres per pixel (default 0.5)");
  auto* o_margin = app.add_option("--margin", margin,
                                  "metres of ground shown around the region of interest, so "
                                  "that shadows stay in the image (default 40)");
  auto* o_seed = app.add_option("--seed", seed, "sensor-noise seed (default 1)");
  auto* o_opts = app.add_option("--options", options_path,
                                "satellite image options JSON (strict; command-line values win)");
  app.add_option("--out", out_dir, "output directory")->required();
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  const Stopwatch start;

  SatelliteImageOptions options;
  if (o_opts->count())
    options = SatelliteImageOptions::FromJson(ReadJsonFile(options_path), options_path, options);
  if (o_gsd->count()) options.gsd_m = gsd;
  if (o_margin->count() || !o_opts->count()) options.margin_m = margin;
  if (o_seed->count()) options.seed = seed;
  const Scene scene = LoadScene(scene_arg);
  if (!o_lat->count() && !o_lon->count() && scene.config.origin_lat_lon_alt) {
    lat = scene.config.origin_lat_lon_alt->x();
    lon = scene.config.origin_lat_lon_alt->y();
  }
  OFFSITE_REQUIRE(o_lat->count() == o_lon->count(), "satellite: give both --lat and --lon");

  Json sun_json;
  if (o_date->count() || o_time->count()) {
    OFFSITE_REQUIRE(o_date->count() && o_time->count(),
                    "satellite: --date and --time-utc go together");
    OFFSITE_REQUIRE(!o_az->count() && !o_el->count(),
                    "satellite: give the sun's angles or a date and time, not both");
    const UtcDateTime t = WithUtcTime(ParseUtcDate(date_text), time_text);
    const SolarPosition s = ComputeSolarPosition(t, lat, lon);
    OFFSITE_REQUIRE(s.elevation_deg > 1.0,
                    "satellite: at {} the sun stands {:.2f} deg high at lat {:.4f}, lon {:.4f}: "
                    "no daylight image",
                    t.ToString(), s.elevation_deg, lat, lon);
    options.sun_azimuth_deg = s.azimuth_deg;
    options.sun_elevation_deg = s.elevation_deg;
    sun_json = {{"source", "date_time"}, {"time_utc", t.ToString()}, {"lat_deg", lat},
                {"lon_deg", lon}, {"declination_deg", s.declination_deg},
                {"equation_of_time_min", s.equation_of_time_min}};
  } else {
    if (o_az->count() || !o_opts->count()) options.sun_azimuth_deg = sun_az;
    if (o_el->count() || !o_opts->count()) options.sun_elevation_deg = sun_el;
    sun_json = {{"source", "given"}};
  }
  sun_json["sun_azimuth_deg"] = options.sun_azimuth_deg;
  sun_json["sun_elevation_deg"] = options.sun_elevation_deg;
  OFFSITE_REQUIRE(options.Check(), "satellite: invalid options {}", options.ToJson().dump());

  // The truth: the scene's detailed proxy (its buildings' footprints and heights).
  ProxyOptions proxy_options = SceneProxyOptions(scene);
  proxy_options.detail = "detailed";
  proxy_options.height_noise = 0;
  const ProxyBuildResult proxy = BuildProxyFromScene(scene, proxy_options);
  OFFSITE_REQUIRE(proxy.num_buildings() > 0, "satellite: scene {} has no buildings", scene.config.name);

  spdlog::info("satellite: {} ({} triangles, {} buildings), sun azimuth {:.2f} deg, elevation "
               "{:.2f} deg, {} m/px",
               scene.config.name, scene.mesh.num_triangles(), proxy.num_buildings(),
               options.sun_azimuth_deg, options.sun_elevation_deg, options.gsd_m);
  const SatelliteImage sat = RenderSatelliteImage(scene.mesh, scene.roi, scene.config.ground_z_m, options);

  // Frames: a scene with a CRS keeps it; otherwise its local frame becomes a transverse
  // Mercator centred on (lat, lon), and the footprints are written in lon/lat.
  GeoFrame frame;
  Georef georef;
  if (!scene.config.crs.empty()) {
    frame = GeoFrame::Make(scene.config.crs, Vec2(scene.origin.x(), scene.origin.y()));
    georef = Georef::NorthUp(Vec2(scene.origin.x(), scene.origin.y()) + sat.upper_left,
                             options.gsd_m, options.gsd_m, scene.config.crs);
  } else {
    frame = GeoFrame::Make("OGC:CRS84", Vec2(lon, lat));
    georef = Georef::NorthUp(sat.upper_left, options.gsd_m, options.gsd_m, frame.local_definition());
  }

  std::vector<GeoFootprint> footprints;
  Json truth = Json::array();
  for (const ProxyBuilding& b : proxy.proxy.buildings) {
    GeoFootprint f;
    f.feature_index = static_cast<int>(footprints.size());
    f.properties = {{"id", b.id}};
    for (const ProxyLayer& l : b.layers)
      if (l.z_base_m <= proxy.proxy.ground_z_m + 0.25) f.polygons.push_back(l.footprint);
    if (f.polygons.empty()) continue;
    truth.push_back({{"feature", f.feature_index},
                     {"id", b.id},
                     {"height_m", b.TopZ() - proxy.proxy.ground_z_m},
                     {"layers", b.layers.size()},
                     {"footprint_area_m2", Area(f.polygons[0])}});
    footprints.push_back(std::move(f));
  }

  const Stopwatch t_write;
  MakeDirectories(out_dir);
  const std::filesystem::path out(out_dir);
  WriteImage((out / "satellite.png").string(), sat.image);
  WriteWorldFile((out / "satellite.pgw").string(), georef);
  WriteGeorefJson((out / "georef.json").string(), georef);
  WriteFootprintsGeoJson((out / "footprints.geojson").string(), footprints, frame);
  {
    ImageRgb8 shadow(sat.shadow_truth.width, sat.shadow_truth.height);
    for (size_t i = 0; i < sat.shadow_truth.data.size(); ++i)
      shadow.data[3 * i] = shadow.data[3 * i + 1] = shadow.data[3 * i + 2] =
          static_cast<uint8_t>(std::lround(255.0 * sat.shadow_truth.data[i]));
    WriteImage((out / "shadow_truth.png").string(), shadow);
  }
  Json truth_json = Provenance(1);
  truth_json["scene"] = scene.config.name;
  truth_json["ground_z_m"] = proxy.proxy.ground_z_m;
  truth_json["buildings"] = truth;
  WriteJsonFile((out / "truth.json").string(), truth_json);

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
  summary["buildings"] = footprints.size();
  summary["timings_s"] = {{"render", sat.time_s}, {"proxy", proxy.total_s},
                          {"write", t_write.ElapsedS()}, {"command", start.ElapsedS()}};
  summary["outputs"] = {"satellite.png", "satellite.pgw", "georef.json", "footprints.geojson",
                        "shadow_truth.png", "truth.json", "satellite_summary.json"};
  WriteJsonFile((out / "satellite_summary.json").string(), summary);

  Json brief{{"out", out_dir},
             {"scene", scene.config.name},
             {"width_px", sat.image.width},
             {"height_px", sat.image.height},
             {"buildings", footprints.size()},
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
