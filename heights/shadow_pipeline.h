// Heights from shadows, end to end (the paper's Sec. 3.1): footprints reprojected into a
// georeferenced image, shadow detection, the shadows' direction (Hough, or given), the sun's
// elevation (given, from date and time, or from the date and the shadows' azimuth through
// NOAA's solar position), and each building's height from its shadow's length. The
// `offsite heights` command and bench/heights_bench.cc both run this.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/json_io.h"
#include "proxy/geojson_footprints.h"
#include "heights/dsm_heights.h"
#include "heights/georef_image.h"
#include "heights/shadow_detection.h"
#include "heights/shadow_direction.h"
#include "heights/shadow_heights.h"
#include "heights/solar_position.h"

namespace offsite {

struct HeightsOptions {
  ShadowDetectionOptions detection;
  ShadowDirectionOptions direction;
  ShadowHeightOptions heights;
  SunSearchOptions sun_search;
  DsmHeightOptions dsm;  // heights from a DSM (--dsm) instead of shadows

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("detection", s.detection);
    v("direction", s.direction);
    v("heights", s.heights);
    v("sun_search", s.sun_search);
    v("dsm", s.dsm);
  }
  bool Check() const {
    return detection.Check() && direction.Check() && heights.Check() && sun_search.Check() &&
           dsm.Check();
  }
  // {"detection": {...}, "direction": {...}, "heights": {...}, "sun_search": {...},
  // "dsm": {...}}, each
  // optional and strict.
  static HeightsOptions FromJson(const Json& j, const std::string& context,
                                 const HeightsOptions& defaults = {});
  Json ToJson() const;
};

// What the user knows about the sun. Azimuths are compass directions towards the sun,
// degrees clockwise from true north (the image's grid convergence is applied).
struct SunInput {
  std::optional<double> sun_azimuth_deg;
  std::optional<double> sun_elevation_deg;
  std::optional<UtcDateTime> date;  // capture date (UTC)
  bool has_time = false;            // date carries the capture time (UTC)
  std::optional<double> lat_deg, lon_deg;  // default: the image centre (needs a CRS)
};

// One footprint feature's result (a MultiPolygon's parts are measured separately; the part
// with the most agreeing rays gives the height, flags are combined).
struct FeatureHeight {
  int feature = -1;                // index into the footprint list
  int part = -1;                   // index into ShadowHeightsRun::parts_px (the chosen part)
  std::string status;              // "measured" | "no_shadow" | "too_few_rays" | "outside_image"
  bool measured = false;
  double height_m = 0;
  double shadow_length_m = 0;
  double confidence = 0;
  bool cut_by_building = false;
  bool leaves_image = false;
  bool partly_outside_image = false;
  std::vector<int> cut_by_features;
};

struct ShadowHeightsRun {
  // The sun used.
  std::string sun_source;       // "given" | "date_time" | "date_and_azimuth"
  std::string azimuth_source;   // "given" | "date_time" | "hough"
  double sun_azimuth_deg = 0;   // true north
  double sun_elevation_deg = 0;
  double shadow_azimuth_deg = 0;      // sun azimuth + 180
  double shadow_image_angle_deg = 0;  // the same direction in the image, cw from up
  double north_image_angle_deg = 0;   // image angle of true north (grid convergence)
  double lat_deg = 0, lon_deg = 0;    // where the sun was computed (date input)
  bool has_location = false;
  std::optional<SolarPosition> sun_at_time;
  std::optional<SunSearchResult> search;
  double metres_per_px = 0;

  // Stages.
  ShadowMask mask;
  std::optional<ShadowDirections> directions;  // unset when Hough found no line
  std::string directions_error;                // why, then
  std::vector<DirectionCandidate> candidates;  // ranked (Hough azimuth only)
  std::vector<Polygon> parts_px;               // footprint parts in pixels
  std::vector<int> part_feature;               // feature of each part
  std::vector<int32_t> building_index;         // part index per pixel (-1 none)
  ShadowHeightResult parts;                    // per part
  std::vector<FeatureHeight> features;

  int features_outside_image = 0;
  int features_partly_outside_image = 0;
  int features_measured = 0;
  int features_cut_by_building = 0;
  int features_leaves_image = 0;
  double detect_s = 0, direction_s = 0, measure_s = 0, total_s = 0;

  Json SunJson() const;
};

// Runs the chain. Throws offsite::Error with a clear message when no footprint overlaps the
// image, when no shadow is detected, when the sun input is incomplete or impossible (the
// sun never reaches the azimuth), or when no building could be measured.
ShadowHeightsRun RunShadowHeights(const ImageF32& image, const Georef& georef,
                                  const std::vector<GeoFootprint>& footprints,
                                  const GeoFrame& frame, const SunInput& sun,
                                  const HeightsOptions& options, const std::string& image_name);

// The footprints with the run's heights: measured features get height_m, confidence and
// properties "shadow_length_m", "height_source": "shadow", "height_status" and the flags
// "shadow_cut_by_building" / "shadow_leaves_image"; unmeasured ones get no height (an input
// "height" property is kept as "height_input").
std::vector<GeoFootprint> FootprintsWithHeights(const std::vector<GeoFootprint>& footprints,
                                                const ShadowHeightsRun& run);

// Per-building results for heights.json.
Json FeatureHeightsJson(const ShadowHeightsRun& run);

}  // namespace offsite
