// The 2.5D proxy from a ground-truth mesh (METHOD.md, "2.5D proxy"): a top-down height map,
// ground/building separation, connected building regions split into stacked layers by
// height level, outlines at three levels of detail, layer tops from a high percentile.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>

#include "core/image.h"
#include "core/json_io.h"
#include "core/proxy.h"
#include "core/scene.h"
#include "proxy/height_noise.h"

namespace offsite {

struct ProxyOptions {
  std::string detail = "detailed";   // footprint detail: "bbox" | "hull" | "detailed"
  double cell_m = 0.5;               // metres, height-map cell size
  double min_height_m = 2.5;         // metres above ground for a cell to be building
  double min_area_m2 = 20.0;         // m^2; smaller building regions are dropped (counted)
  double height_percentile = 98.0;   // percent; a layer's top from its cells' heights
  double simplify_tolerance_m = -1;  // metres, detailed outlines; < 0 means = cell_m
  int open_cells = 1;                // cells; opening radius removing thin walls/fences (0 = off)
  double min_hole_area_m2 = 4.0;     // m^2; smaller courtyards are filled (counted)
  bool split_layers = true;          // split regions by height level into stacked layers
  int max_layers = 4;                // layers per building at most
  double layer_min_step_m = 3.0;     // metres an upper layer must stand above the one below
  double layer_min_area_m2 = 25.0;   // m^2; smaller high parts stay roof detail
  bool split_by_building_id = true;  // when the mesh has per-triangle building ids, regions
                                     // follow them (touching buildings stay apart, as on a map)
  std::optional<double> ground_z_m;  // metres, local frame; unset = the scene's ground_z_m
  std::string ground = "auto";       // building cells stand min_height_m above: "terrain" (the
                                     // nearest ground-labelled cell), "plane" (ground_z_m), or
                                     // "auto" (terrain when the mesh labels ground triangles)
  double raster_margin_m = 0.0;      // metres; the height map covers the ROI grown by this
  bool skip_vegetation = true;       // rays pass through vegetation-labelled triangles
  double height_noise = 0.0;         // E_r of Eq. 10; 0 = exact heights
  uint64_t seed = 1;                 // seed of the height noise
  int threads = 0;                   // worker threads; 0 = hardware concurrency

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("detail", s.detail);
    v("cell_m", s.cell_m);
    v("min_height_m", s.min_height_m);
    v("min_area_m2", s.min_area_m2);
    v("height_percentile", s.height_percentile);
    v("simplify_tolerance_m", s.simplify_tolerance_m);
    v("open_cells", s.open_cells);
    v("min_hole_area_m2", s.min_hole_area_m2);
    v("split_layers", s.split_layers);
    v("max_layers", s.max_layers);
    v("layer_min_step_m", s.layer_min_step_m);
    v("layer_min_area_m2", s.layer_min_area_m2);
    v("split_by_building_id", s.split_by_building_id);
    v("ground_z_m", s.ground_z_m);  // a number, or null for the scene's
    v("ground", s.ground);
    v("raster_margin_m", s.raster_margin_m);
    v("skip_vegetation", s.skip_vegetation);
    v("height_noise", s.height_noise);
    v("seed", s.seed);
    v("threads", s.threads);
  }
  bool Check() const;
  double SimplifyTolerance() const { return simplify_tolerance_m < 0 ? cell_m : simplify_tolerance_m; }
  // Reads `j` (an object; unknown keys are errors naming `context`) over `defaults`.
  static ProxyOptions FromJson(const Json& j, const std::string& context,
                               const ProxyOptions& defaults);
  Json ToJson() const;
};

// A proxy and the figures a report needs. Also the result of ProxyFromGeoJson.
struct ProxyBuildResult {
  Proxy proxy;
  // Height above ground per cell (metres, row 0 = north; 0 where empty). From a mesh: the
  // rasterised height map; from map footprints: the footprints filled with their heights.
  ImageF32 height_map;
  Vec2 map_origin = Vec2::Zero();  // local (x, y) of the map's south-west corner, metres
  double cell_m = 0.5;             // metres per map cell

  // Frame: input coordinates of the local origin, p_input = origin + p_local (for a mesh the
  // scene's origin; for lon/lat footprints (lon_deg, lat_deg, 0) of the local transverse
  // Mercator's centre; for projected footprints the CRS coordinates of the local origin).
  std::string crs;                  // input CRS ("" = local only)
  std::string local_frame;          // PROJ definition of the local frame when it is derived
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();

  // Counts: nothing dropped silently.
  int num_regions = 0;              // connected building regions (before the area filter)
  int merged_small_regions = 0;     // regions below min_area_m2 merged into a building they
                                    // touch (building-id regions only)
  int skipped_small_regions = 0;    // regions below min_area_m2 (left alone), dropped
  double skipped_small_area_m2 = 0;
  int dropped_holes = 0;            // courtyards below min_hole_area_m2, filled
  int degenerate_outlines = 0;      // outlines lost to tracing/simplification (counted)
  int64_t empty_cells = 0;          // cells where no surface was hit (treated as ground)
  int features = 0;                 // footprints: features read
  int skipped_polygons = 0;         // footprints: invalid polygons skipped
  int repaired_polygons = 0;        // footprints: self-intersecting rings split, unclosed closed
  int skipped_no_height = 0;        // footprints: buildings without a usable height
  int invalid_heights = 0;          // footprints: height / min_height / levels values that are
                                    // no length or number (those buildings have no height)
  HeightNoiseStats noise;           // what ApplyHeightNoise did

  bool used_building_ids = false;   // regions followed the mesh's building ids
  std::string ground_model;         // "terrain" or "plane": what heights were measured from
  double terrain_min_z_m = 0, terrain_max_z_m = 0;  // range of the terrain (terrain model)

  // Timings, seconds (read_s: footprint reading and repair; raster_s: the height map).
  double read_s = 0, raster_s = 0, regions_s = 0, outlines_s = 0, total_s = 0;

  int num_buildings() const { return static_cast<int>(proxy.buildings.size()); }
  int num_layers() const { return static_cast<int>(proxy.NumLayers()); }
  // Counts and timings as JSON (for proxy_summary.json and stdout).
  Json SummaryJson() const;
};

// Builds the proxy of a loaded scene over its region of interest (scene.roi); applies the
// height noise of options.height_noise with options.seed. Throws on invalid options or an
// empty mesh. Deterministic: same scene and options give the same proxy.
ProxyBuildResult BuildProxyFromScene(const Scene& scene, const ProxyOptions& options);

// The same from a bare mesh: `roi` bounds the height map, ground at ground_z_m (local frame).
ProxyBuildResult BuildProxyFromMesh(const TriangleMesh& mesh, const Roi& roi, double ground_z_m,
                                    const ProxyOptions& options);

// The options a scene asks for: scene.config.proxy read over `defaults` (context names the
// scene.json).
ProxyOptions SceneProxyOptions(const Scene& scene, const ProxyOptions& defaults = {});

// A top view (one pixel per map cell, north up): the height map in grey, footprints filled
// with a colour ramp by layer height and outlined. For footprints.png.
ImageRgb8 RenderFootprints(const ProxyBuildResult& result);

}  // namespace offsite
