// `offsite heights`: building heights from their shadows on one satellite image (the paper's
// Sec. 3.1): footprints (GeoJSON) + a georeferenced image + the sun (given, or from the date
// and place) -> footprints_with_heights.geojson, shadows.png and heights.json; or, with
// --dsm, from a digital surface model (roof percentile minus ground ring percentile) ->
// footprints_with_heights.geojson, dsm_heights.png and heights.json. Both are one command
// because they share the footprints, the output files and what `offsite proxy --footprints`
// lifts; only the height source differs.
#include <spdlog/spdlog.h>

#include <cctype>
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
#include "heights/dsm_heights.h"
#include "heights/georef_image.h"
#include "heights/shadow_pipeline.h"
#include "heights/solar_position.h"
#include "proxy/geojson_footprints.h"

namespace offsite {
namespace {

// The command line as given.
struct HeightsArgs {
  std::string footprints_path, image_path, georef_path, world_file, world_crs, out_dir;
  std::string date_text, time_text, options_path, footprint_crs, dsm_path, dsm_crs;
  double sun_az = 0, sun_el = 0, lat = 0, lon = 0;
  GivenOptions given;
  std::unique_ptr<CLI::App> app;   // owns the KeyFlags' storage
  std::unique_ptr<KeyFlags> flags;  // DSM options as flags (target "dsm")
};

// Flags only the shadow path reads, and only the DSM path reads.
const char* const kShadowFlags[] = {"--image",     "--georef",  "--world-file",
                                    "--world-crs", "--date",    "--time-utc",
                                    "--lat",       "--lon",     "--sun-azimuth-deg",
                                    "--sun-elevation-deg"};
const char* const kDsmFlags[] = {"--dsm-crs",      "--roof-percentile", "--ground-percentile",
                                 "--ring-inner-m", "--ring-outer-m",    "--min-roof-cells",
                                 "--min-ground-cells"};

// Returns -1 to go on, or the exit code (--help, a usage error).
int ParseHeightsArgs(int argc, char** argv, HeightsArgs* a) {
  a->app = std::make_unique<CLI::App>(
      "Estimates building heights from their shadows on a satellite image (the paper's Sec. "
      "3.1): shadow detection (darkness index, mean-shift segmentation, the 70%/0.2 vote), the "
      "shadow direction (Hough, or given), the sun's elevation (given, from date and time, or "
      "from the date and the shadows' azimuth by NOAA's solar position) and H = L_s tan(el) "
      "per footprint; writes footprints_with_heights.geojson, shadows.png and heights.json "
      "into --out. With --dsm instead of --image: heights from a digital surface model (any "
      "raster GDAL reads), roof = a high percentile of the cells inside each footprint minus "
      "ground = a low percentile of a ring around it outside every footprint; writes "
      "footprints_with_heights.geojson, dsm_heights.png and heights.json.");
  CLI::App& app = *a->app;
  a->flags = std::make_unique<KeyFlags>(app);
  KeyFlags& flags = *a->flags;
  app.add_option("--footprints", a->footprints_path,
                 "building footprints (GeoJSON, or any vector format GDAL reads; no heights "
                 "needed)")
      ->required();
  app.add_option("--image", a->image_path,
                 "satellite image: GeoTIFF, TIFF, PNG or JPEG (8/16 bit); or give --dsm");
  app.add_option("--dsm", a->dsm_path,
                 "digital surface model instead of --image: any raster GDAL reads (band 1, "
                 "metres; geotransform, CRS and nodata from the file)");
  app.add_option("--dsm-crs", a->dsm_crs,
                 "CRS of the DSM (\"EPSG:28992\", a PROJ string, WKT), overriding the "
                 "raster's; needed when it has none");
  flags.Number("--roof-percentile", "roof_percentile",
               "DSM: percentile of the cells inside a footprint taken as its roof, [0, 100] "
               "(default 90)",
               "dsm");
  flags.Number("--ground-percentile", "ground_percentile",
               "DSM: percentile of the ground ring's cells taken as the ground, [0, 100] "
               "(default 10)",
               "dsm");
  flags.Number("--ring-inner-m", "ring_inner_m",
               "DSM: metres outside the footprint where the ground ring starts (default 2)",
               "dsm");
  flags.Number("--ring-outer-m", "ring_outer_m",
               "DSM: metres outside the footprint where the ground ring ends (default 8)", "dsm");
  flags.Number("--min-roof-cells", "min_roof_cells",
               "DSM: fewer valid cells inside a footprint are flagged, no height (default 4)",
               "dsm");
  flags.Number("--min-ground-cells", "min_ground_cells",
               "DSM: fewer valid ground ring cells are flagged, no height (default 4)", "dsm");
  app.add_option("--georef", a->georef_path,
                 "georeferencing JSON (upper_left, pixel_size, crs); default: "
                 "the image's GeoTIFF tags");
  app.add_option("--world-file", a->world_file,
                 "world file (.tfw/.pgw/.wld) instead of GeoTIFF tags");
  app.add_option("--world-crs", a->world_crs,
                 "CRS of the world file's coordinates (default: the .prj file beside it, else "
                 "that of the footprints)");
  app.add_option("--footprints-crs", a->footprint_crs,
                 "CRS of the footprint coordinates (default: its crs member or layer CRS, "
                 "else CRS84 lon/lat)");
  app.add_option("--date", a->date_text, "capture date YYYY-MM-DD (UTC)");
  app.add_option("--time-utc", a->time_text, "capture time HH:MM[:SS] UTC (with --date)");
  app.add_option("--lat", a->lat, "latitude, deg north, [-90, 90] (default: the image centre)")
      ->check(FiniteIn(-90, 90));
  app.add_option("--lon", a->lon, "longitude, deg east, [-180, 180] (default: the image centre)")
      ->check(FiniteIn(-180, 180));
  app.add_option("--sun-azimuth-deg", a->sun_az,
                 "direction towards the sun, deg clockwise from true north, [-360, 360] "
                 "(default: from the shadows' Hough lines)")
      ->check(FiniteIn(-360, 360));
  app.add_option("--sun-elevation-deg", a->sun_el,
                 "sun elevation above the horizon, deg, (0, 90]")
      ->check(FiniteIn(0, 90, true));
  app.add_option("--options", a->options_path,
                 "options JSON: {detection, direction, heights, sun_search, dsm} "
                 "(strict; see docs/readme/heights.md)");
  AddOutOption(app, &a->out_dir, "output directory");
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  a->given = GivenOptions(app);
  return -1;
}

// Stage 1: the footprints (none usable is an error), their frame and what reading found.
std::vector<GeoFootprint> ReadFootprints(const HeightsArgs& a, GeoFrame* frame,
                                         GeoJsonReadStats* stats) {
  GeoJsonOptions gj;
  gj.min_area_m2 = 0.5;
  if (a.given("--footprints-crs")) gj.crs = a.footprint_crs;
  std::vector<GeoFootprint> footprints = ReadFootprintsGeoJson(a.footprints_path, gj, frame, stats);
  OFFSITE_REQUIRE(!footprints.empty(), "{}: no usable footprint ({} features, {} skipped)",
                  a.footprints_path, stats->features, stats->skipped_features);
  return footprints;
}

// Stage 2: the image's georeferencing: --georef, else --world-file (in --world-crs, else
// the footprints' CRS), else its GeoTIFF tags; `source` says which.
Georef ReadImageGeoref(const HeightsArgs& a, const GeoFrame& frame, std::string* source) {
  if (a.given("--georef")) {
    *source = a.georef_path;
    return ReadGeorefJson(a.georef_path);
  }
  if (a.given("--world-file")) {
    *source = a.world_file;
    if (!a.world_crs.empty()) return ReadWorldFile(a.world_file, a.world_crs);
    // The CRS of the .prj beside it (satellite.pgw -> satellite.prj), else the footprints'.
    const std::string prj = std::filesystem::path(a.world_file).replace_extension(".prj").string();
    if (FileExists(prj)) {
      std::string wkt = ReadFileToString(prj);
      while (!wkt.empty() && std::isspace(static_cast<unsigned char>(wkt.back()))) wkt.pop_back();
      OFFSITE_REQUIRE(!wkt.empty(), "{}: empty .prj file", prj);
      *source = a.world_file + " (CRS from " + prj + ")";
      return ReadWorldFile(a.world_file, wkt);
    }
    spdlog::warn("heights: {} has no {} beside it: its coordinates are taken in the footprints' "
                 "CRS {} (give --world-crs otherwise)",
                 a.world_file, prj, frame.crs());
    return ReadWorldFile(a.world_file, frame.crs());
  }
  OFFSITE_REQUIRE(HasGeoTiffGeoref(a.image_path),
                  "{}: no GeoTIFF georeferencing; give --georef FILE.json or --world-file FILE",
                  a.image_path);
  *source = a.image_path + " (GeoTIFF tags)";
  return ReadGeoTiffGeoref(a.image_path);
}

// Stage 3: what is known of the sun: its angles, the date (and time) and the place.
SunInput SunFromArgs(const HeightsArgs& a) {
  SunInput sun;
  if (a.given("--sun-azimuth-deg")) sun.sun_azimuth_deg = a.sun_az;
  if (a.given("--sun-elevation-deg")) sun.sun_elevation_deg = a.sun_el;
  if (a.given("--date")) {
    sun.date = ParseUtcDate(a.date_text);
    if (a.given("--time-utc")) {
      sun.date = WithUtcTime(*sun.date, a.time_text);
      sun.has_time = true;
    }
  }
  if (a.given("--lat")) sun.lat_deg = a.lat;
  if (a.given("--lon")) sun.lon_deg = a.lon;
  return sun;
}

// Stage 5: heights.json.
Json HeightsSummary(const HeightsArgs& a, const HeightsOptions& options, const RasterImage& image,
                    const Georef& georef, const std::string& georef_source, const GeoFrame& frame,
                    const GeoJsonReadStats& stats, size_t num_footprints,
                    const ShadowHeightsRun& run) {
  Json summary = Provenance(1);
  summary["command"] = "heights";
  summary["git_revision"] = GitRevision();
  summary["input"] = {{"footprints", a.footprints_path},
                      {"image", a.image_path},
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
  summary["counts"] = {{"footprints", num_footprints},
                       {"measured", run.features_measured},
                       {"outside_image", run.features_outside_image},
                       {"partly_outside_image", run.features_partly_outside_image},
                       {"flagged_cut_by_building", run.features_cut_by_building},
                       {"flagged_leaves_image", run.features_leaves_image},
                       {"parts", run.parts.SummaryJson()}};
  summary["buildings"] = FeatureHeightsJson(run);
  return summary;
}

// The options file (if any), its "dsm" part with the DSM flags over it.
HeightsOptions ReadOptions(const HeightsArgs& a) {
  HeightsOptions options;
  if (a.given("--options"))
    options = HeightsOptions::FromJson(ReadJsonFile(a.options_path), a.options_path);
  options.dsm = a.flags->Apply("dsm", options.dsm);
  return options;
}

// `offsite heights --dsm`: everything is computed before anything is written.
int RunDsm(const HeightsArgs& a) {
  const Stopwatch start;
  for (const char* flag : kShadowFlags)
    OFFSITE_REQUIRE(!a.given(flag), "heights: {} is for heights from shadows (--image), not --dsm",
                    flag);
  const HeightsOptions options = ReadOptions(a);
  GeoFrame frame;
  GeoJsonReadStats stats;
  const std::vector<GeoFootprint> footprints = ReadFootprints(a, &frame, &stats);
  const Dsm dsm = ReadDsm(a.dsm_path, a.given("--dsm-crs") ? a.dsm_crs : "");
  spdlog::info("heights: {} footprints, DSM {} x {} cells ({}, CRS {}), {} nodata cells",
               footprints.size(), dsm.z_m.width, dsm.z_m.height, a.dsm_path, dsm.georef.crs,
               dsm.nodata_cells);
  const DsmHeightsRun run = RunDsmHeights(dsm, footprints, frame, options.dsm);
  OFFSITE_REQUIRE(run.outside_dsm < static_cast<int>(footprints.size()),
                  "{}: no footprint of {} lies on the DSM (CRS {} vs {})", a.dsm_path,
                  a.footprints_path, frame.crs(), dsm.georef.crs);
  const std::vector<GeoFootprint> with_heights = FootprintsWithDsmHeights(footprints, run);
  const ImageRgb8 picture = RenderDsmPicture(dsm, run);

  Json summary = Provenance(1);
  summary["command"] = "heights";
  summary["height_source"] = "dsm";
  summary["git_revision"] = GitRevision();
  summary["input"] = {{"footprints", a.footprints_path},
                      {"dsm", a.dsm_path},
                      {"dsm_crs", dsm.georef.crs},
                      {"dsm_crs_source", dsm.crs_source},
                      {"footprints_crs", frame.crs()},
                      {"width_cells", dsm.z_m.width},
                      {"height_cells", dsm.z_m.height},
                      {"cell_m", run.cell_m},
                      {"nodata_value", dsm.nodata_value ? Json(*dsm.nodata_value) : Json()},
                      {"nodata_cells", dsm.nodata_cells},
                      {"features", stats.features},
                      {"skipped_features", stats.skipped_features},
                      {"skipped_polygons", stats.skipped_polygons},
                      {"repaired_polygons", stats.repaired_polygons}};
  summary["options"] = {{"dsm", options.dsm.ToJson()}};
  summary["counts"] = run.CountsJson();
  summary["buildings"] = DsmFeatureHeightsJson(run);

  const Stopwatch t_write;
  MakeDirectories(a.out_dir);
  const std::filesystem::path out(a.out_dir);
  WriteFootprintsGeoJson((out / "footprints_with_heights.geojson").string(), with_heights, frame);
  WriteImage((out / "dsm_heights.png").string(), picture);
  summary["timings_s"] = {
      {"measure", run.total_s}, {"write", t_write.ElapsedS()}, {"command", start.ElapsedS()}};
  summary["outputs"] = {"footprints_with_heights.geojson", "dsm_heights.png", "heights.json"};
  WriteJsonFile((out / "heights.json").string(), summary);

  Json brief = run.CountsJson();
  brief["out"] = a.out_dir;
  brief["time_s"] = start.ElapsedS();
  std::printf("%s\n", brief.dump(2).c_str());
  return 0;
}

int Run(int argc, char** argv) {
  HeightsArgs a;
  if (int rc = ParseHeightsArgs(argc, argv, &a); rc >= 0) return rc;
  OFFSITE_REQUIRE(a.given("--image") != a.given("--dsm"),
                  "heights: give --image (heights from shadows) or --dsm (from a surface model), "
                  "exactly one");
  if (a.given("--dsm")) return RunDsm(a);
  for (const char* flag : kDsmFlags)
    OFFSITE_REQUIRE(!a.given(flag), "heights: {} is for heights from a DSM (--dsm)", flag);
  const Stopwatch start;

  OFFSITE_REQUIRE(!(a.given("--georef") && a.given("--world-file")),
                  "heights: give --georef or --world-file, not both");
  OFFSITE_REQUIRE(!a.given("--time-utc") || a.given("--date"), "heights: --time-utc needs --date");
  const HeightsOptions options = ReadOptions(a);

  // Inputs. Everything is computed before anything is written.
  GeoFrame frame;
  GeoJsonReadStats stats;
  const std::vector<GeoFootprint> footprints = ReadFootprints(a, &frame, &stats);
  const RasterImage image = ReadRasterImage(a.image_path);
  std::string georef_source;
  const Georef georef = ReadImageGeoref(a, frame, &georef_source);
  const SunInput sun = SunFromArgs(a);
  spdlog::info("heights: {} footprints, image {} x {} ({}-bit, {} channel{}), georef {} ({})",
               footprints.size(), image.pixels.width, image.pixels.height, image.bits_per_sample,
               image.pixels.channels, image.pixels.channels > 1 ? "s" : "", georef_source,
               georef.crs.empty() ? "no CRS" : georef.crs);

  // Stage 4: the pipeline, its footprints with heights and its picture.
  const ShadowHeightsRun run =
      RunShadowHeights(image.pixels, georef, footprints, frame, sun, options, a.image_path);
  const std::vector<GeoFootprint> with_heights = FootprintsWithHeights(footprints, run);
  const ImageRgb8 picture = RenderShadowPicture(run.mask, run.parts_px, run.parts,
                                                run.directions ? &*run.directions : nullptr);

  // Outputs, each atomically.
  const Stopwatch t_write;
  MakeDirectories(a.out_dir);
  const std::filesystem::path out(a.out_dir);
  WriteFootprintsGeoJson((out / "footprints_with_heights.geojson").string(), with_heights, frame);
  WriteImage((out / "shadows.png").string(), picture);
  Json summary = HeightsSummary(a, options, image, georef, georef_source, frame, stats,
                                footprints.size(), run);
  summary["timings_s"] = {{"detect", run.detect_s},
                          {"hough", run.direction_s},
                          {"measure", run.measure_s},
                          {"pipeline", run.total_s},
                          {"write", t_write.ElapsedS()},
                          {"command", start.ElapsedS()}};
  summary["outputs"] = {"footprints_with_heights.geojson", "shadows.png", "heights.json"};
  WriteJsonFile((out / "heights.json").string(), summary);

  Json brief{{"out", a.out_dir},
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
