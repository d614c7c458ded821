// `offsite proxy`: the 2.5D proxy of a scene (from its ground-truth mesh) or of real 2D
// footprints (GeoJSON), with its surface mesh, no-fly zone and a top-view picture.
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
      "building regions, layers) or of a GeoJSON footprint file, and writes proxy.json, "
      "proxy.ply, nofly.ply, footprints.png and proxy_summary.json into --out."};
  std::string scene_arg, footprints, out_dir;
  std::string detail = "detailed", height_property = "height", levels_property = "levels", crs;
  double height_noise = 0, nofly_radius = 20, cell = 0.5, storey_height = 3.0, default_height = -1;
  double min_area = 0, min_height = 0;
  uint64_t seed = 1;
  int threads = 0;
  app.add_option("scene", scene_arg, "scene name, scene.json (or its folder), or a mesh file");
  app.add_option("--footprints", footprints, "GeoJSON footprints instead of a scene");
  auto* o_detail = app.add_option("--detail", detail,
                                  "footprint detail: bbox | hull | detailed (scene; default "
                                  "detailed) or footprints | bbox | hull (GeoJSON; default "
                                  "footprints)");
  auto* o_noise = app.add_option("--height-noise", height_noise, "E_r of Eq. 10 (0 = none)");
  auto* o_seed = app.add_option("--seed", seed, "seed of the height noise (default 1)");
  auto* o_nofly = app.add_option("--nofly-radius", nofly_radius,
                                 "r_b in metres (default: the scene's nofly.radius_m; 20 for GeoJSON)");
  auto* o_cell = app.add_option("--cell", cell, "height-map cell size in metres (default 0.5)");
  auto* o_min_area = app.add_option("--min-area", min_area,
                                    "smallest building region / polygon kept, m^2 (default 20 "
                                    "for scenes, 1 for GeoJSON)");
  auto* o_min_height = app.add_option("--min-height", min_height,
                                      "height above ground that makes a cell a building, m (default 2.5)");
  auto* o_hprop = app.add_option("--height-property", height_property,
                                 "GeoJSON property holding the height in metres (default height)");
  auto* o_lprop = app.add_option("--levels-property", levels_property,
                                 "GeoJSON property holding the storey count (default levels)");
  auto* o_storey = app.add_option("--storey-height", storey_height, "metres per storey (default 3)");
  auto* o_default = app.add_option("--default-height", default_height,
                                   "height for footprints without one, m (default: skip them)");
  auto* o_crs = app.add_option("--crs", crs,
                               "CRS of the GeoJSON coordinates, e.g. EPSG:32616 (default: the "
                               "file's crs member, else CRS84 lon/lat)");
  auto* o_threads = app.add_option("--threads", threads, "worker threads (0 = all cores)");
  app.add_option("--out", out_dir, "output directory")->required();
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  const Stopwatch start;

  OFFSITE_REQUIRE(scene_arg.empty() != footprints.empty(),
                  "proxy: give either a scene or --footprints FILE.geojson (exactly one)");
  const bool from_geojson = !footprints.empty();
  if (!from_geojson) {
    for (const CLI::Option* o : {o_hprop, o_lprop, o_storey, o_default, o_crs})
      OFFSITE_REQUIRE(o->count() == 0, "proxy: {} applies to --footprints input only", o->get_name());
  } else {
    for (const CLI::Option* o : {o_min_height, o_threads})
      OFFSITE_REQUIRE(o->count() == 0, "proxy: {} applies to scene input only", o->get_name());
  }

  ProxyBuildResult result;
  Json input, options_json;
  NoFlyOptions nofly;
  std::string crs_for_export;
  if (!from_geojson) {
    const Scene scene = LoadScene(scene_arg);
    ProxyOptions options = SceneProxyOptions(scene);
    if (o_detail->count()) options.detail = detail;
    if (o_noise->count()) options.height_noise = height_noise;
    if (o_seed->count()) options.seed = seed;
    if (o_cell->count()) options.cell_m = cell;
    if (o_min_area->count()) options.min_area_m2 = min_area;
    if (o_min_height->count()) options.min_height_m = min_height;
    if (o_threads->count()) options.threads = threads;
    OFFSITE_REQUIRE(options.Check(), "proxy: invalid options {}", options.ToJson().dump());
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
    GeoJsonOptions options;
    if (o_detail->count()) options.detail = detail;
    if (o_noise->count()) options.height_noise = height_noise;
    if (o_seed->count()) options.seed = seed;
    if (o_cell->count()) options.cell_m = cell;
    if (o_min_area->count()) options.min_area_m2 = min_area;
    if (o_hprop->count()) options.height_property = height_property;
    if (o_lprop->count()) options.levels_property = levels_property;
    if (o_storey->count()) options.storey_height_m = storey_height;
    if (o_default->count()) options.default_height_m = default_height;
    if (o_crs->count()) options.crs = crs;
    OFFSITE_REQUIRE(options.Check(), "proxy: invalid options {}", options.ToJson().dump());
    input = {{"footprints", footprints}};
    options_json = options.ToJson();
    spdlog::info("proxy: footprints {}, detail {}", footprints, options.detail);
    result = ProxyFromGeoJson(footprints, options);
  }
  if (o_nofly->count()) nofly.radius_m = nofly_radius;
  OFFSITE_REQUIRE(nofly.Check(), "proxy: --nofly-radius must be finite and >= 0 (got {})",
                  nofly.radius_m);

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
