#include "heights/shadow_pipeline.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/stopwatch.h"

namespace offsite {

HeightsOptions HeightsOptions::FromJson(const Json& j, const std::string& context,
                                        const HeightsOptions& defaults) {
  OFFSITE_REQUIRE(j.is_object(), "{}: heights options must be a JSON object", context);
  return ReadFields(j, context, defaults);
}

Json HeightsOptions::ToJson() const { return WriteFields(*this); }

Json ShadowHeightsRun::SunJson() const {
  Json j{{"source", sun_source},
         {"azimuth_source", azimuth_source},
         {"sun_azimuth_deg", sun_azimuth_deg},
         {"sun_elevation_deg", sun_elevation_deg},
         {"shadow_azimuth_deg", shadow_azimuth_deg},
         {"shadow_image_angle_deg", shadow_image_angle_deg},
         {"true_north_image_angle_deg", north_image_angle_deg},
         {"ground_m_per_px_along_shadow", metres_per_px}};
  if (has_location) {
    j["lat_deg"] = lat_deg;
    j["lon_deg"] = lon_deg;
  }
  if (sun_at_time) {
    j["declination_deg"] = sun_at_time->declination_deg;
    j["equation_of_time_min"] = sun_at_time->equation_of_time_min;
    j["hour_angle_deg"] = sun_at_time->hour_angle_deg;
    j["refraction_deg"] = sun_at_time->refraction_deg;
  }
  if (search) {
    Json sols = Json::array();
    for (const SunSolution& s : search->solutions)
      sols.push_back({{"time_utc", s.time.ToString()},
                      {"local_mean_solar_time_h", s.local_mean_solar_time_h},
                      {"sun_azimuth_deg", s.sun.azimuth_deg},
                      {"sun_elevation_deg", s.sun.elevation_deg}});
    j["solved_time_utc"] = search->chosen.time.ToString();
    j["solutions"] = sols;
    j["max_elevation_that_day_deg"] = search->max_elevation_deg;
  }
  if (!candidates.empty()) {
    Json c = Json::array();
    for (size_t i = 0; i < candidates.size() && i < 12; ++i) {
      const DirectionCandidate& d = candidates[i];
      c.push_back({{"shadow_image_angle_deg", d.image_angle_deg},
                   {"origin", d.origin},
                   {"hough_votes", d.hough_votes},
                   {"score", d.score},
                   {"ray_agreement", d.ray_agreement},
                   {"measured_buildings", d.measured}});
    }
    j["direction_candidates"] = c;  // the best 12
    j["direction_candidates_scored"] = candidates.size();
  }
  return j;
}

namespace {

// Stage 1: each footprint polygon (a MultiPolygon's parts apart) in image pixels.
void ProjectFootprints(const std::vector<GeoFootprint>& footprints, const GeoFrame& frame,
                       const Georef& georef, ShadowHeightsRun* run) {
  const std::string input_crs = frame.valid() ? frame.crs() : std::string();
  const bool same_frame = georef.crs.empty() || input_crs.empty() || input_crs == georef.crs;
  std::unique_ptr<CrsTransform> to_image;
  if (!same_frame) to_image = std::make_unique<CrsTransform>(input_crs, georef.crs);
  for (size_t f = 0; f < footprints.size(); ++f) {
    for (const Polygon& poly : footprints[f].polygons) {
      auto map = [&](const Vec2& local) {
        const Vec2 in = frame.valid() ? frame.ToInput(local) : local;
        return georef.CrsToPixel(to_image ? to_image->Apply(in) : in);
      };
      Polygon px;
      for (const Vec2& p : poly.outer) px.outer.push_back(map(p));
      for (const Ring& hole : poly.holes) {
        Ring r;
        for (const Vec2& p : hole) r.push_back(map(p));
        px.holes.push_back(r);
      }
      run->parts_px.push_back(px);
      run->part_feature.push_back(static_cast<int>(f));
    }
  }
}

// Stage 1, continued: which features overlap the image at all (none is an error naming
// both extents), counted; then the parts rasterised into the building index.
void PlaceFootprintsInImage(size_t num_footprints, int w, int h, const Georef& georef,
                            const std::string& image_name, ShadowHeightsRun* run) {
  int overlapping_features = 0;
  std::vector<int> feature_overlap(num_footprints, 0), feature_partly(num_footprints, 0);
  for (size_t i = 0; i < run->parts_px.size(); ++i) {
    Vec2 lo, hi;
    BoundsOf(run->parts_px[i].outer, &lo, &hi);
    const bool overlaps = hi.x() > 0 && hi.y() > 0 && lo.x() < w && lo.y() < h;
    const bool partly = lo.x() < 0 || lo.y() < 0 || hi.x() > w || hi.y() > h;
    if (overlaps) feature_overlap[run->part_feature[i]] = 1;
    if (overlaps && partly) feature_partly[run->part_feature[i]] = 1;
  }
  for (size_t f = 0; f < num_footprints; ++f) {
    if (feature_overlap[f]) ++overlapping_features;
    else ++run->features_outside_image;
    if (feature_partly[f]) ++run->features_partly_outside_image;
  }
  if (overlapping_features == 0) {
    Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const Polygon& p : run->parts_px)
      for (const Vec2& v : p.outer) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
    const Vec2 c0 = georef.PixelToCrs(Vec2(0, 0)), c1 = georef.PixelToCrs(Vec2(w, h));
    throw Error(fmt::format(
        "{}: none of the {} footprints overlaps the image: the image covers x {:.2f}..{:.2f}, "
        "y {:.2f}..{:.2f} in {}; the footprints fall on pixels x {:.0f}..{:.0f}, y {:.0f}..{:.0f} "
        "of a {} x {} image (wrong georeferencing, CRS or footprint file?)",
        image_name, num_footprints, std::min(c0.x(), c1.x()), std::max(c0.x(), c1.x()),
        std::min(c0.y(), c1.y()), std::max(c0.y(), c1.y()),
        georef.crs.empty() ? std::string("the image frame") : georef.crs, lo.x(), hi.x(), lo.y(),
        hi.y(), w, h));
  }
  if (run->features_outside_image > 0)
    spdlog::warn("heights: {} of {} footprints lie outside the image (no height for them)",
                 run->features_outside_image, num_footprints);
  run->building_index = RasteriseFootprints(run->parts_px, w, h);
}

// Stage 2: the shadow mask; no shadow at all is an error.
void DetectShadowMask(const ImageF32& image, double pixel_size_m,
                      const ShadowDetectionOptions& options, const std::string& image_name,
                      ShadowHeightsRun* run) {
  const Stopwatch t;
  run->mask = DetectShadows(image, run->building_index, pixel_size_m, options);
  run->detect_s = t.ElapsedS();
  OFFSITE_REQUIRE(run->mask.shadow_pixels > 0,
                  "{}: no shadows detected ({} segments, {} of {} pixels with shadow likelihood "
                  ">= {}, {} in segments that passed the vote, {} of them on roofs): an image "
                  "without shadows (overcast, or the sun overhead) gives no heights",
                  image_name, run->mask.num_segments, run->mask.likely_pixels,
                  static_cast<int64_t>(image.width) * image.height, options.vote_likelihood,
                  run->mask.voted_pixels, run->mask.roof_pixels_removed);
  spdlog::info("heights: {} shadow pixels ({:.1f}% of the image) in {} components; {} segments",
               run->mask.shadow_pixels, 100.0 * run->mask.ShadowFraction(),
               run->mask.num_components, run->mask.num_segments);
}

// Stage 3: the shadows' dominant directions (always reported when there are any; why not,
// otherwise) and the image angle of true north.
void FindDirections(const Georef& georef, const Vec2& centre, double pixel_size_m,
                    const ShadowDirectionOptions& options, ShadowHeightsRun* run) {
  const Stopwatch t;
  try {
    run->directions = FindShadowDirections(run->mask, run->building_index, pixel_size_m, options);
  } catch (const Error& e) {
    run->directions_error = e.what();
  }
  run->direction_s = t.ElapsedS();
  run->north_image_angle_deg = TrueNorthToImageUpDeg(georef, centre);
}

// Stage 4a: where date-based sun positions are computed: given, or the image centre.
void LocateSun(const SunInput& sun, const Georef& georef, const Vec2& centre,
               ShadowHeightsRun* run) {
  if (sun.lat_deg && sun.lon_deg) {
    run->lat_deg = *sun.lat_deg;
    run->lon_deg = *sun.lon_deg;
    run->has_location = true;
  } else if (sun.lat_deg || sun.lon_deg) {
    throw Error("heights: give both --lat and --lon (or neither, to use the image centre)");
  } else if (sun.date && !georef.crs.empty()) {
    CrsTransform to_ll(georef.crs, "OGC:CRS84");
    const Vec2 ll = to_ll.Apply(georef.PixelToCrs(centre));
    run->lon_deg = ll.x();
    run->lat_deg = ll.y();
    run->has_location = true;
  }
}

// Stage 4b, a date without a time: the time of day when the sun stands opposite the
// shadows' azimuth (given, or the best-scoring Hough direction), and its elevation then.
void SunFromDateAndAzimuth(const SunInput& sun, const Georef& georef, const Vec2& centre,
                           const HeightsOptions& options, const std::string& image_name,
                           ShadowHeightsRun* run) {
  OFFSITE_REQUIRE(run->has_location,
                  "heights: a date needs --lat and --lon (the image has no CRS to locate it)");
  run->sun_source = "date_and_azimuth";
  double shadow_az = 0;
  if (sun.sun_azimuth_deg) {
    run->azimuth_source = "given";
    shadow_az = WrapDeg360(*sun.sun_azimuth_deg + 180.0);
  } else {
    run->azimuth_source = "hough";
    OFFSITE_REQUIRE(run->directions.has_value(), "{}: {}", image_name, run->directions_error);
    run->candidates = RankShadowDirections(*run->directions, run->mask, run->parts_px,
                                           run->building_index, options.heights,
                                           options.direction.scan_step_deg);
    OFFSITE_REQUIRE(!run->candidates.empty() && run->candidates[0].score > 0,
                    "{}: no Hough direction lets a footprint's rays run through shadow; give "
                    "the sun's azimuth with --sun-azimuth-deg",
                    image_name);
    shadow_az = PixelDirectionToAzimuth(georef, centre,
                                        ImageAngleToDirection(run->candidates[0].image_angle_deg));
    spdlog::info("heights: shadow direction from Hough: image angle {:.2f} deg (score {:.3f}), "
                 "azimuth {:.2f} deg",
                 run->candidates[0].image_angle_deg, run->candidates[0].score, shadow_az);
  }
  run->search = SolveSunForShadowAzimuth(*sun.date, run->lat_deg, run->lon_deg, shadow_az,
                                         options.sun_search);
  run->sun_azimuth_deg = run->search->sun_azimuth_deg;
  run->sun_elevation_deg = run->search->chosen.sun.elevation_deg;
  run->sun_at_time = run->search->chosen.sun;
  if (run->search->solutions.size() > 1)
    spdlog::warn("heights: the sun reaches azimuth {:.2f} deg {} times that day; taking {} "
                 "(nearest {:.1f} h local solar time)",
                 run->sun_azimuth_deg, run->search->solutions.size(),
                 run->search->chosen.time.ToString(),
                 options.sun_search.preferred_local_solar_time_h);
}

// Stage 4: the sun's azimuth and elevation, given, from the date and time, or from the date
// and the shadows' azimuth; an incomplete or contradictory input is an error.
void ResolveSun(const SunInput& sun, const Georef& georef, const Vec2& centre,
                const HeightsOptions& options, const std::string& image_name,
                ShadowHeightsRun* run) {
  LocateSun(sun, georef, centre, run);
  if (sun.sun_elevation_deg && sun.date && sun.has_time)
    throw Error("heights: give either the sun's angles or the capture date and time, not both");
  if (sun.sun_azimuth_deg && sun.sun_elevation_deg) {
    run->sun_source = "given";
    run->azimuth_source = "given";
    run->sun_azimuth_deg = WrapDeg360(*sun.sun_azimuth_deg);
    run->sun_elevation_deg = *sun.sun_elevation_deg;
  } else if (sun.date && sun.has_time) {
    OFFSITE_REQUIRE(run->has_location,
                    "heights: a date needs --lat and --lon (the image has no CRS to locate it)");
    OFFSITE_REQUIRE(!sun.sun_azimuth_deg,
                    "heights: --sun-azimuth-deg with --time-utc: give one of them");
    run->sun_at_time = ComputeSolarPosition(*sun.date, run->lat_deg, run->lon_deg);
    run->sun_source = "date_time";
    run->azimuth_source = "date_time";
    run->sun_azimuth_deg = run->sun_at_time->azimuth_deg;
    run->sun_elevation_deg = run->sun_at_time->elevation_deg;
    OFFSITE_REQUIRE(run->sun_elevation_deg > 0,
                    "heights: at {} the sun is below the horizon at lat {:.4f}, lon {:.4f} "
                    "(elevation {:.2f} deg): no shadows",
                    sun.date->ToString(), run->lat_deg, run->lon_deg, run->sun_elevation_deg);
  } else if (sun.date) {
    SunFromDateAndAzimuth(sun, georef, centre, options, image_name, run);
  } else if (sun.sun_azimuth_deg) {
    throw Error("heights: the sun's azimuth alone is not enough: give --sun-elevation-deg, or "
                "--date (with --lat/--lon) to find the elevation from it");
  } else if (sun.sun_elevation_deg) {
    throw Error("heights: the sun's elevation alone is not enough: give --sun-azimuth-deg as well "
                "(or --date to combine with the shadows' Hough direction)");
  } else {
    throw Error("heights: no sun input: give --sun-azimuth-deg and --sun-elevation-deg, or "
                "--date YYYY-MM-DD [--time-utc HH:MM] [--lat --lon]");
  }
  OFFSITE_REQUIRE(std::isfinite(run->sun_elevation_deg) && run->sun_elevation_deg > 0 &&
                      run->sun_elevation_deg < 90,
                  "heights: sun elevation {} deg is not in (0, 90): no usable shadows",
                  run->sun_elevation_deg);
  run->shadow_azimuth_deg = WrapDeg360(run->sun_azimuth_deg + 180.0);
}

// Stage 5: each part's height from its shadow's length along the shadow direction.
void MeasureParts(const Georef& georef, const Vec2& centre, const ShadowHeightOptions& options,
                  ShadowHeightsRun* run) {
  const Vec2 dir = AzimuthToPixelDirection(georef, centre, run->shadow_azimuth_deg);
  run->shadow_image_angle_deg = DirectionToImageAngle(dir);
  run->metres_per_px = GroundMetresPerPixel(georef, centre, run->shadow_azimuth_deg);
  const Stopwatch t;
  run->parts = MeasureShadowHeights(run->mask, run->parts_px, run->building_index, dir,
                                    run->metres_per_px, run->sun_elevation_deg, options);
  run->measure_s = t.ElapsedS();
}

// Stage 6: per feature, the best of its parts (measured before too few rays before no
// shadow; among measured ones, the most agreeing rays) with the flags of all of them, and
// the counts; no building measured is an error.
void AssembleFeatures(size_t num_footprints, const std::string& image_name,
                      ShadowHeightsRun* run) {
  run->features.resize(num_footprints);
  for (size_t f = 0; f < num_footprints; ++f) {
    run->features[f].feature = static_cast<int>(f);
    run->features[f].status = "outside_image";
  }
  auto rank = [](const std::string& s) {
    return s == "measured" ? 3 : s == "too_few_rays" ? 2 : s == "no_shadow" ? 1 : 0;
  };
  for (size_t i = 0; i < run->parts.buildings.size(); ++i) {
    const BuildingShadow& b = run->parts.buildings[i];
    FeatureHeight& fh = run->features[run->part_feature[i]];
    fh.cut_by_building |= b.cut_by_building;
    fh.leaves_image |= b.leaves_image;
    fh.partly_outside_image |= b.partly_outside_image;
    for (int c : b.cut_by) {
      const int cf = run->part_feature[c];
      if (cf != fh.feature &&
          std::find(fh.cut_by_features.begin(), fh.cut_by_features.end(), cf) == fh.cut_by_features.end())
        fh.cut_by_features.push_back(cf);
    }
    const bool better =
        rank(b.status) > rank(fh.status) ||
        (b.measured && fh.measured &&
         b.agreeing_rays > run->parts.buildings[fh.part].agreeing_rays);
    if (!better) continue;
    fh.part = static_cast<int>(i);
    fh.status = b.status;
    fh.measured = b.measured;
    fh.height_m = b.height_m;
    fh.shadow_length_m = b.shadow_length_m;
    fh.confidence = b.confidence;
  }
  for (FeatureHeight& fh : run->features) {
    std::sort(fh.cut_by_features.begin(), fh.cut_by_features.end());
    if (fh.measured) ++run->features_measured;
    if (fh.cut_by_building) ++run->features_cut_by_building;
    if (fh.leaves_image) ++run->features_leaves_image;
  }
  OFFSITE_REQUIRE(run->features_measured > 0,
                  "{}: no building could be measured: {} shadow pixels, but along the shadow "
                  "azimuth {:.2f} deg no footprint's sun-opposite walls touch enough shadow ({} "
                  "footprints without shadow, {} with too few rays); check the sun azimuth",
                  image_name, run->mask.shadow_pixels, run->shadow_azimuth_deg,
                  run->parts.no_shadow, run->parts.too_few_rays);
}

}  // namespace

ShadowHeightsRun RunShadowHeights(const ImageF32& image, const Georef& georef,
                                  const std::vector<GeoFootprint>& footprints,
                                  const GeoFrame& frame, const SunInput& sun,
                                  const HeightsOptions& options, const std::string& image_name) {
  const Stopwatch t_start;
  OFFSITE_REQUIRE(options.Check(), "heights: invalid options");
  OFFSITE_REQUIRE(!footprints.empty(), "heights: no footprints to measure");
  OFFSITE_REQUIRE(georef.valid(), "{}: invalid georeferencing", image_name);
  const int w = image.width, h = image.height;
  ShadowHeightsRun run;
  ProjectFootprints(footprints, frame, georef, &run);
  PlaceFootprintsInImage(footprints.size(), w, h, georef, image_name, &run);

  const Vec2 centre(w / 2.0, h / 2.0);
  const double pixel_size_m = GroundMetresPerPixel(georef, centre, 90.0);
  DetectShadowMask(image, pixel_size_m, options.detection, image_name, &run);
  FindDirections(georef, centre, pixel_size_m, options.direction, &run);
  ResolveSun(sun, georef, centre, options, image_name, &run);
  MeasureParts(georef, centre, options.heights, &run);
  AssembleFeatures(footprints.size(), image_name, &run);
  run.total_s = t_start.ElapsedS();
  return run;
}

std::vector<GeoFootprint> FootprintsWithHeights(const std::vector<GeoFootprint>& footprints,
                                                const ShadowHeightsRun& run) {
  std::vector<GeoFootprint> out = footprints;
  for (size_t f = 0; f < out.size(); ++f) {
    GeoFootprint& g = out[f];
    const FeatureHeight& fh = run.features[f];
    SetHeightSource(&g, "shadow", fh.status);
    g.properties["shadow_cut_by_building"] = fh.cut_by_building;
    g.properties["shadow_leaves_image"] = fh.leaves_image;
    if (fh.measured) {
      g.height_m = fh.height_m;
      g.confidence = fh.confidence;
      g.properties["shadow_length_m"] = fh.shadow_length_m;
      g.properties["confidence"] = fh.confidence;
    } else {
      g.height_m.reset();
      g.confidence = 0;
      g.properties["confidence"] = 0.0;
      g.properties.erase("shadow_length_m");
    }
  }
  return out;
}

Json FeatureHeightsJson(const ShadowHeightsRun& run) {
  Json arr = Json::array();
  for (const FeatureHeight& fh : run.features) {
    Json j{{"feature", fh.feature},
           {"status", fh.status},
           {"shadow_cut_by_building", fh.cut_by_building},
           {"shadow_leaves_image", fh.leaves_image},
           {"footprint_partly_outside_image", fh.partly_outside_image},
           {"cut_by_features", fh.cut_by_features}};
    if (fh.measured) {
      j["height_m"] = fh.height_m;
      j["shadow_length_m"] = fh.shadow_length_m;
      j["confidence"] = fh.confidence;
    }
    if (fh.part >= 0) {
      const BuildingShadow& b = run.parts.buildings[fh.part];
      j["shadow_length_px"] = b.shadow_length_px;
      j["rays"] = {{"facing", b.facing_rays},   {"met_shadow", b.shadow_rays},
                   {"agreeing", b.agreeing_rays}, {"cut_by_building", b.cut_rays},
                   {"image_border", b.border_rays}, {"own_footprint", b.own_rays},
                   {"too_long", b.long_rays}};
    }
    arr.push_back(j);
  }
  return arr;
}

}  // namespace offsite
