// Building heights from a digital surface model (DSM: a raster of surface heights, from LiDAR
// or photogrammetry): per footprint, roof = a high percentile of the DSM cells whose centres
// lie inside it, ground = a low percentile of the cells in a ring around it (outside every
// footprint), height = roof - ground. Rasters are read and written through GDAL (any raster
// format it reads; geotransform, CRS and nodata). `offsite heights --dsm` runs this and
// `offsite scene dsm` writes a DSM of a scene's mesh.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/json_io.h"
#include "heights/georef_image.h"
#include "proxy/geojson_footprints.h"

namespace offsite {

// A single-band surface model: heights in the CRS's vertical unit (metres), NaN where the
// raster has no data (its nodata value, or a non-finite sample).
struct Dsm {
  ImageF32 z_m;                        // 1 channel, top row first
  Georef georef;                       // GDAL geotransform; crs as the raster states it
  std::optional<double> nodata_value;  // the band's nodata value, if it declares one
  int64_t nodata_cells = 0;            // cells read as NaN
  std::string crs_source;              // "raster" | "--dsm-crs"
};

// Reads band 1 of any raster GDAL opens. `crs` overrides (or supplies) the raster's CRS.
// Throws naming the file when GDAL cannot open it as a raster, it has no geotransform, or no
// CRS is known (neither in the file nor given).
Dsm ReadDsm(const std::string& path, const std::string& crs = "");

// Writes a float32 GeoTIFF (deflate) with the georef's geotransform and CRS; NaN cells are
// written as `nodata_value` and declared as nodata. Atomic (temporary name, then rename).
void WriteDsmGeoTiff(const std::string& path, const ImageF32& z_m, const Georef& georef,
                     double nodata_value = -9999.0);

struct DsmHeightOptions {
  double roof_percentile = 90;    // percent, of the cells inside the footprint
  double ground_percentile = 10;  // percent, of the ground ring's cells
  double ring_inner_m = 2;        // metres outside the footprint where the ring starts
  double ring_outer_m = 8;        // metres outside the footprint where it ends
  int min_roof_cells = 4;         // cells; fewer inside a footprint: flagged, no height
  int min_ground_cells = 4;       // cells; fewer in its ring: flagged, no height

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("roof_percentile", s.roof_percentile);
    v("ground_percentile", s.ground_percentile);
    v("ring_inner_m", s.ring_inner_m);
    v("ring_outer_m", s.ring_outer_m);
    v("min_roof_cells", s.min_roof_cells);
    v("min_ground_cells", s.min_ground_cells);
  }
  bool Check() const {
    auto pct = [](double p) { return std::isfinite(p) && p >= 0 && p <= 100; };
    return pct(roof_percentile) && pct(ground_percentile) && std::isfinite(ring_inner_m) &&
           ring_inner_m >= 0 && std::isfinite(ring_outer_m) && ring_outer_m > ring_inner_m &&
           ring_outer_m <= 1000 && min_roof_cells >= 1 && min_ground_cells >= 1;
  }
  static DsmHeightOptions FromJson(const Json& j, const std::string& context,
                                   const DsmHeightOptions& defaults);
  Json ToJson() const;
};

// One footprint feature (all its polygons together).
struct DsmFeatureHeight {
  int feature = -1;  // index into the footprint list
  // "measured" | "outside_dsm" (no cell centre of it on the raster) | "too_few_roof_cells" |
  // "too_few_ground_cells"
  std::string status;
  bool measured = false;
  double roof_z_m = 0, ground_z_m = 0, height_m = 0;  // set when measured (roof/ground when
                                                       // their cells sufficed)
  int roof_cells = 0;          // valid cells inside
  int ground_cells = 0;        // valid ring cells
  int nodata_cells = 0;        // cells inside that had no data
  bool partly_outside = false; // part of the footprint or its ring lies off the raster
};

struct DsmHeightsRun {
  std::vector<DsmFeatureHeight> features;
  int measured = 0, outside_dsm = 0, too_few_roof_cells = 0, too_few_ground_cells = 0;
  int partly_outside = 0;
  std::vector<int32_t> cell_feature;  // per DSM cell (row-major): the first footprint whose
                                      // inside it is, -1 none
  double cell_m = 0;  // mean cell size at the footprints, metres
  double total_s = 0;
  Json CountsJson() const;
};

// Measures each footprint (local frame of `frame`) on the DSM; footprints are carried into
// the DSM's CRS through PROJ. Throws when the CRSs cannot be transformed.
DsmHeightsRun RunDsmHeights(const Dsm& dsm, const std::vector<GeoFootprint>& footprints,
                            const GeoFrame& frame, const DsmHeightOptions& options);

// The footprints with the run's heights: measured ones get height_m and properties
// "height_source": "dsm", "height_status", "dsm_roof_z_m", "dsm_ground_z_m", the cell counts;
// unmeasured ones no height (an input "height" is kept as "height_input").
std::vector<GeoFootprint> FootprintsWithDsmHeights(const std::vector<GeoFootprint>& footprints,
                                                   const DsmHeightsRun& run);

// Per-building results for heights.json.
Json DsmFeatureHeightsJson(const DsmHeightsRun& run);

// The DSM as a grey hillshade with each footprint's inside cells coloured by its height
// (core Colormap over 0 .. the highest height) and flagged footprints in red. At most
// `max_side_px` pixels a side (the raster is subsampled).
ImageRgb8 RenderDsmPicture(const Dsm& dsm, const DsmHeightsRun& run, int max_side_px = 2048);

}  // namespace offsite
