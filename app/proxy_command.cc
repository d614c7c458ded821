// `offsite proxy`: the 2.5D proxy of a scene (from its ground-truth mesh) or of real 2D
// footprints (GeoJSON, Shapefile, GeoPackage, FlatGeobuf, OSM: any GDAL vector file), with its
// surface mesh, no-fly zone and a top-view picture.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "app/cli.h"
#include "app/command.h"
#include "core/atomic_file.h"
#include "core/image.h"
#include "core/json_io.h"
#include "core/ply_io.h"
#include "core/proxy.h"
#include "core/stopwatch.h"
#include "proxy/geojson_footprints.h"
#include "proxy/proxy_builder.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

// The proxy's footprints as GeoFootprints (one per building, one polygon per layer from the
// ground), for footprints.geojson.
std::vector<GeoFootprint> ProxyFootprints(const Proxy& proxy) {
  std::vector<GeoFootprint> out;
  for (const auto& b : proxy.buildings) {
    GeoFootprint f;
    f.feature_index = b.id;
    f.properties = {{"id", b.id}, {"layers", b.layers.size()}, {"true_height_m", b.true_height_m}};
    Json tops = Json::array();
    for (const auto& l : b.layers) {
      if (l.z_base_m <= proxy.ground_z_m + 0.25) f.polygons.push_back(l.footprint);
      tops.push_back({{"z_base_m", l.z_base_m}, {"z_top_m", l.z_top_m}});
    }
    f.properties["layer_heights"] = tops;
    f.height_m = b.TopZ() - proxy.ground_z_m;
    f.confidence = b.confidence;
    if (!f.polygons.empty()) out.push_back(std::move(f));
  }
  return out;
}

int Run(int argc, char** argv) {
  CLI::App app{
      "Builds the 2.5D proxy of a scene (footprints from its ground-truth mesh: height map, "
      "building regions, layers) or of a footprint file (GeoJSON, Shapefile, GeoPackage, "
      "FlatGeobuf, OpenStreetMap XML/PBF: any vector format GDAL reads), and writes proxy.json, "
      "proxy.ply, nofly.ply, footprints.png and proxy_summary.json into --out."};
  std::string scene_arg, footprints, out_dir;
  KeyFlags flags(app);
  app.add_option("scene", scene_arg, "scene name, scene.json (or its folder), or a mesh file");
  app.add_option("--footprints", footprints,
                 "footprint file instead of a scene: GeoJSON, Shapefile, GeoPackage, FlatGeobuf, "
                 "OSM XML/PBF (any GDAL vector format)");
  flags.Text("--detail", "detail",
             "footprint detail: bbox | hull | detailed (scene; default detailed) or footprints | "
             "bbox | hull (GeoJSON; default footprints)",
             "proxy");
  flags.Number("--height-noise", "height_noise", "E_r of Eq. 10, >= 0 (0 = none)", "proxy");
  flags.Number("--seed", "seed", "seed of the height noise, a whole number >= 0 (default 1)",
               "proxy");
  flags.Number("--nofly-radius", "radius_m",
               "r_b in metres, >= 0 (default: the scene's nofly.radius_m; 20 for GeoJSON)", "nofly");
  flags.Number("--cell", "cell_m", "height-map cell size in metres, > 0 (default 0.5)", "proxy");
  flags.Number("--min-area", "min_area_m2",
               "smallest building region / polygon kept, m^2, >= 0 (default 20 for scenes, 1 for "
               "GeoJSON)",
               "proxy");
  auto* o_min_height = flags.Number(
      "--min-height", "min_height_m",
      "height above ground that makes a cell a building, m, >= 0 (default 2.5)", "proxy");
  auto* o_hprop = flags.Text(
      "--height-property", "height_property",
      "property holding the height in metres, or text with m / ft / ' (default height)", "proxy");
  auto* o_lprop = flags.Text(
      "--levels-property", "levels_property",
      "property holding the storey count (default levels; then building:levels)", "proxy");
  auto* o_storey = flags.Number("--storey-height", "storey_height_m",
                                "metres per storey, > 0 (default 3)", "proxy");
  auto* o_default = flags.Number("--default-height", "default_height_m",
                                 "height for footprints without one, m (default, or < 0: skip "
                                 "them)",
                                 "proxy");
  auto* o_crs = flags.Text("--crs", "crs",
                           "CRS of the footprint coordinates, e.g. EPSG:32616 (default: the file's "
                           "crs member or layer CRS, else CRS84 lon/lat)",
                           "proxy");
  auto* o_threads =
      flags.Number("--threads", "threads", "worker threads, >= 0 (0 = all cores)", "proxy");
  AddOutOption(app, &out_dir, "output directory");
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  const Stopwatch start;

  OFFSITE_REQUIRE(scene_arg.empty() != footprints.empty(),
                  "proxy: give either a scene or --footprints FILE (exactly one)");
  const bool from_geojson = !footprints.empty();
  if (!from_geojson) {
    for (const CLI::Option* o : {o_hprop, o_lprop, o_storey, o_default, o_crs})
      OFFSITE_REQUIRE(o->count() == 0, "proxy: {} applies to --footprints input only", o->get_name());
  } else {
    for (const CLI::Option* o : {o_min_height, o_threads})
      OFFSITE_REQUIRE(o->count() == 0, "proxy: {} applies to scene input only", o->get_name());
  }

  flags.Apply("nofly", NoFlyOptions());  // a bad --nofly-radius fails before the proxy is built

  ProxyBuildResult result;
  Json input, options_json;
  NoFlyOptions nofly;
  std::string crs_for_export;
  if (!from_geojson) {
    const Scene scene = LoadScene(scene_arg);
    const ProxyOptions options = flags.Apply("proxy", SceneProxyOptions(scene));
    nofly = scene.config.nofly;
    input = {{"scene", scene.config.name},
             {"scene_json", scene.config.path},
             {"mesh", scene.config.mesh_path},
             {"generator", scene.config.generator},
             {"triangles", scene.mesh.num_triangles()}};
    options_json = options.ToJson();
    spdlog::info("proxy: scene {} ({} triangles), detail {}, cell {} m", scene.config.name,
                 scene.mesh.num_triangles(), options.detail, options.cell_m);
    result = BuildProxyFromScene(scene, options);
  } else {
    const GeoJsonOptions options = flags.Apply("proxy", GeoJsonOptions());
    input = {{"footprints", footprints}};
    options_json = options.ToJson();
    spdlog::info("proxy: footprints {}, detail {}", footprints, options.detail);
    result = ProxyFromGeoJson(footprints, options);
  }
  nofly = flags.Apply("nofly", nofly);

  // Outputs, each written atomically.
  const Stopwatch t_write;
  MakeDirectories(out_dir);
  const std::filesystem::path out(out_dir);
  WriteProxyJson((out / "proxy.json").string(), result.proxy);
  WriteMeshPly((out / "proxy.ply").string(), ProxySurfaceMesh(result.proxy));
  const NoFlyZone zone = BuildNoFlyZone(result.proxy, nofly);
  WriteMeshPly((out / "nofly.ply").string(), NoFlyMesh(zone));
  WriteImage((out / "footprints.png").string(), RenderFootprints(result));
  std::vector<std::string> outputs = {"proxy.json", "proxy.ply", "nofly.ply", "footprints.png"};
  if (!result.crs.empty()) {
    // The footprints back in lon/lat, through the input CRS and the recorded origin.
    const GeoFrame frame = GeoFrame::Make(result.crs, Vec2(result.origin.x(), result.origin.y()));
    WriteFootprintsGeoJson((out / "footprints.geojson").string(), ProxyFootprints(result.proxy), frame);
    outputs.push_back("footprints.geojson");
  }
  const double write_s = t_write.ElapsedS();

  Json summary = Provenance(1);
  summary["command"] = "proxy";
  summary["created_utc"] = UtcTimestamp();
  summary["git_revision"] = GitRevision();
  summary["input"] = input;
  summary["options"] = options_json;
  summary["seed"] = result.proxy.seed;
  summary["nofly"] = nofly.ToJson();
  summary["nofly"]["prisms"] = zone.prisms.size();
  summary["counts"] = result.SummaryJson();
  summary["timings_s"] = result.SummaryJson()["timings_s"];
  summary["timings_s"]["write"] = write_s;
  summary["timings_s"]["command"] = start.ElapsedS();
  summary["outputs"] = outputs;
  WriteJsonFile((out / "proxy_summary.json").string(), summary);

  Json brief{{"out", out_dir},
             {"source", result.proxy.source},
             {"detail", result.proxy.detail},
             {"buildings", result.num_buildings()},
             {"layers", result.num_layers()},
             {"skipped_small_regions", result.skipped_small_regions},
             {"skipped_polygons", result.skipped_polygons},
             {"skipped_no_height", result.skipped_no_height},
             {"invalid_heights", result.invalid_heights},
             {"height_noise", result.proxy.height_noise},
             {"seed", result.proxy.seed},
             {"time_s", start.ElapsedS()}};
  std::printf("%s\n", brief.dump(2).c_str());
  return 0;
}

}  // namespace

OFFSITE_REGISTER_COMMAND(proxy, "proxy", "2.5D proxy (footprints, layers, heights) and no-fly zone",
                         Run);

}  // namespace offsite
