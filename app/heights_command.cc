// `offsite heights`: building heights from their shadows on one satellite image (the paper's
// Sec. 3.1): footprints (GeoJSON) + a georeferenced image + the sun (given, or from the date
// and place) -> footprints_with_heights.geojson, shadows.png and heights.json.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "app/cli.h"
#include "app/command.h"
#include "core/atomic_file.h"
#include "core/image.h"
#include "core/json_io.h"
#include "core/stopwatch.h"
#include "proxy/geojson_footprints.h"
#include "heights/georef_image.h"
#include "heights/shadow_pipeline.h"
#include "heights/solar_position.h"

namespace offsite {
namespace {

int Run(int argc, char** argv) {
  CLI::App app{
      "Estimates building heights from their shadows on a satellite image (the paper's Sec. "
      "3.1): shadow detection (darkness index, mean-shift segmentation, the 70%/0.2 vote), the "
      "shadow direction (Hough, or given), the sun's elevation (given, from date and time, or "
      "from the date and the shadows' azimuth by NOAA's solar position) and H = L_s tan(el) "
      "per footprint. Writes footprints_with_heights.geojson, shadows.png and heights.json "
      "into --out."};
  std::string footprints_path, image_path, georef_path, world_file, world_crs, out_dir;
  std::string date_text, time_text, options_path, footprint_crs;
  double sun_az = 0, sun_el = 0, lat = 0, lon = 0;
  app.add_option("--footprints", footprints_path, "building footprints (GeoJSON, no heights needed)")
      ->required();
  app.add_option("--image", image_path, "satellite image: GeoTIFF, TIFF, PNG or JPEG (8/16 bit)")
      ->required();
  auto* o_georef = app.add_option("--georef", georef_path,
                                  "georeferencing JSON (upper_left, pixel_size, crs); default: "
                                  "the image's GeoTIFF tags");
  auto* o_world = app.add_option("--world-file", world_file,
                                 "world file (.tfw/.pgw/.wld) instead of GeoTIFF tags");
  app.add_option("--world-crs", world_crs,
                 "CRS of the world file's coordinates (default: that of the footprints)");
  auto* o_fcrs = app.add_option("--footprints-crs", footprint_crs,
                                "CRS of the GeoJSON coordinates (default: its crs member, else "
                                "CRS84 lon/lat)");
  auto* o_date = app.add_option("--date", date_text, "capture date YYYY-MM-DD (UTC)");
  auto* o_time = app.add_option("--time-utc", time_text, "capture time HH:MM[:SS] UTC (with --date)");
  auto* o_lat = app.add_option("--lat", lat, "latitude, deg north (default: the image centre)");
  auto* o_lon = app.add_option("--lon", lon, "longitude, deg east (default: the image centre)");
  auto* o_az = app.add_option("--sun-azimuth-deg", sun_az,
                              "direction towards the sun, deg clockwise from true north "
                              "(default: from the shadows' Hough lines)");
  auto* o_el = app.add_option("--sun-elevation-deg", sun_el, "sun elevation above the horizon, deg");
  auto* o_opts = app.add_option("--options", options_path,
                                "options JSON: {detection, direction, heights, sun_search} "
                                "(strict; see docs/readme/heights.md)");
  app.add_option("--out", out_dir, "output directory")->required();
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  const Stopwatch start;

  OFFSITE_REQUIRE(!(o_georef->count() && o_world->count()),
                  "heights: give --georef or --world-file, not both");
  OFFSITE_REQUIRE(!o_time->count() || o_date->count(), "heights: --time-utc needs --date");
  HeightsOptions options;
  if (o_opts->count()) options = HeightsOptions::FromJson(ReadJsonFile(options_path), options_path);

  // Inputs. Everything is computed before anything is written.
  GeoJsonOptions gj;
  gj.min_area_m2 = 0.5;
  if (o_fcrs->count()) gj.crs = footprint_crs;
  GeoFrame frame;
  GeoJsonReadStats stats;
  const std::vector<GeoFootprint> footprints =
      ReadFootprintsGeoJson(footprints_path, gj, &frame, &stats);
  OFFSITE_REQUIRE(!footprints.empty(), "{}: no usable footprint ({} features, {} skipped)",
                  footprints_path, stats.features, stats.skipped_features);
  const RasterImage image = ReadRasterImage(image_path);
  Georef georef;
  std::string georef_source;
  if (o_georef->count()) {
    georef = ReadGeorefJson(georef_path);
    georef_source = georef_path;
  } else if (o_world->count()) {
    georef = ReadWorldFile(world_file, world_crs.empty() ? frame.crs() : world_crs);
    georef_source = world_file;
  } else {
    OFFSITE_REQUIRE(HasGeoTiffGeoref(image_path),
                    "{}: no GeoTIFF georeferencing; give --georef FILE.json or --world-file FILE",
                    image_path);
    georef = ReadGeoTiffGeoref(image_path);
    georef_source = image_path + " (GeoTIFF tags)";
  }
  SunInput sun;
  if (o_az->count()) sun.sun_azimuth_deg = sun_az;
  if (o_el->count()) sun.sun_elevation_deg = sun_el;
  if (o_date->count()) {
    sun.date = ParseUtcDate(date_text);
    if (o_time->count()) {
      sun.date = WithUtcTime(*sun.date, time_text);
      sun.has_time = true;
    }
  }
  if (o_lat->count()) sun.lat_deg = lat;
  if (o_lon->count()) sun.lon_deg = lon;
  spdlog::info("heights: {} footprints, image {} x {} ({}-bit, {} channel{}), georef {} ({})",
               footprints.size(), image.pixels.width, image.pixels.height,
               image.bits_per_sample, image.pixels.channels, image.pixels.channels > 1 ? "s" : "",
               georef_source, georef.crs.empty() ? "no CRS" : georef.crs);

  const ShadowHeightsRun run =
      RunShadowHeights(image.pixels, georef, footprints, frame, sun, options, image_path);
  const std::vector<GeoFootprint> with_heights = FootprintsWithHeights(footprints, run);
  const ImageRgb8 picture =
      RenderShadowPicture(run.mask, run.parts_px, run.parts,
                          run.directions ? &*run.directions : nullptr);

  // Outputs, each atomically.
  const Stopwatch t_write;
  MakeDirectories(out_dir);
  const std::filesystem::path out(out_dir);
  WriteFootprintsGeoJson((out / "footprints_with_heights.geojson").string(), with_heights, frame);
  WriteImage((out / "shadows.png").string(), picture);

  Json summary = Provenance(1);
  summary["command"] = "heights";
  summary["git_revision"] = GitRevision();
  summary["input"] = {{"footprints", footprints_path},
                      {"image", image_path},
                      {"georef", georef_source},
                      {"image_crs", georef.crs},
                      {"footprints_crs", frame.crs()},
                      {"width_px", image.pixels.width},
                      {"height_px", image.pixels.height},
                      {"bits_per_sample", image.bits_per_sample},
                      {"channels", image.pixels.channels},
                      {"features", stats.features},
                      {"skipped_features", stats.skipped_features},
                      {"skipped_polygons", stats.skipped_polygons},
                      {"repaired_polygons", stats.repaired_polygons}};
  summary["options"] = options.ToJson();
  summary["sun"] = run.SunJson();
  summary["shadows"] = run.mask.SummaryJson();
  if (run.directions) summary["hough"] = run.directions->SummaryJson();
  else summary["hough"] = {{"error", run.directions_error}};
  summary["counts"] = {{"footprints", footprints.size()},
                       {"measured", run.features_measured},
                       {"outside_image", run.features_outside_image},
                       {"partly_outside_image", run.features_partly_outside_image},
                       {"flagged_cut_by_building", run.features_cut_by_building},
                       {"flagged_leaves_image", run.features_leaves_image},
                       {"parts", run.parts.SummaryJson()}};
  summary["buildings"] = FeatureHeightsJson(run);
  summary["timings_s"] = {{"detect", run.detect_s},
                          {"hough", run.direction_s},
                          {"measure", run.measure_s},
                          {"pipeline", run.total_s},
                          {"write", t_write.ElapsedS()},
                          {"command", start.ElapsedS()}};
  summary["outputs"] = {"footprints_with_heights.geojson", "shadows.png", "heights.json"};
  WriteJsonFile((out / "heights.json").string(), summary);

  Json brief{{"out", out_dir},
             {"footprints", footprints.size()},
             {"measured", run.features_measured},
             {"outside_image", run.features_outside_image},
             {"flagged_cut_by_building", run.features_cut_by_building},
             {"flagged_leaves_image", run.features_leaves_image},
             {"sun_azimuth_deg", run.sun_azimuth_deg},
             {"sun_elevation_deg", run.sun_elevation_deg},
             {"sun_source", run.sun_source},
             {"time_s", start.ElapsedS()}};
  std::printf("%s\n", brief.dump(2).c_str());
  return 0;
}

}  // namespace

OFFSITE_REGISTER_COMMAND(heights, "heights",
                         "building heights from shadows on a satellite image (Sec. 3.1)", Run);

}  // namespace offsite
