// Building heights from their shadows (the paper's Sec. 3.1, "Height estimation"): rays
// marched from each footprint's edge along the shadow direction through the shadow mask,
// the shadow length L_s robustly over many rays (the median run of the rays that leave the
// building's sun-opposite walls), and H_b = L_s * tan(sun elevation). A confidence comes
// from how well the rays agree; flags say where a shadow is cut by another building's
// footprint (the height is then a lower bound: the paper's Table 2, building 8) or leaves
// the image.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/image.h"
#include "core/json_io.h"
#include "core/polygon.h"
#include "heights/shadow_detection.h"
#include "heights/shadow_direction.h"

namespace offsite {

struct ShadowHeightOptions {
  double ray_spacing_px = 0.5;        // pixels between ray starts along footprint edges
  double min_facing_cos = 0.25;       // rays start on walls whose outward normal n has
                                      // n . d >= this (d = shadow direction)
  double step_px = 0.25;              // pixels per marching step
  double start_tolerance_px = 2.0;    // a ray must meet shadow this close to the edge
  double max_gap_px = 1.5;            // non-shadow gaps up to this long do not end a run
  double max_shadow_length_m = 500.0; // metres; longer runs are cut and counted
  double agreement_tolerance = 0.1;   // a ray agrees when |run - L_s| <= this * L_s ...
  double agreement_min_px = 1.5;      // ... or this many pixels, whichever is larger
  double min_hit_fraction = 0.25;     // facing rays meeting shadow needed for a measurement
  int min_rays = 3;                   // rays meeting shadow needed for a measurement
  double flag_fraction = 0.25;        // share of shadow rays cut by a footprint / leaving
                                      // the image that raises the building's flag
  double length_percentile = 50.0;    // percent; L_s = this percentile of the runs (median)

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("ray_spacing_px", s.ray_spacing_px);
    v("min_facing_cos", s.min_facing_cos);
    v("step_px", s.step_px);
    v("start_tolerance_px", s.start_tolerance_px);
    v("max_gap_px", s.max_gap_px);
    v("max_shadow_length_m", s.max_shadow_length_m);
    v("agreement_tolerance", s.agreement_tolerance);
    v("agreement_min_px", s.agreement_min_px);
    v("min_hit_fraction", s.min_hit_fraction);
    v("min_rays", s.min_rays);
    v("flag_fraction", s.flag_fraction);
    v("length_percentile", s.length_percentile);
  }
  bool Check() const;
  static ShadowHeightOptions FromJson(const Json& j, const std::string& context,
                                      const ShadowHeightOptions& defaults);
  Json ToJson() const;
};

// How one ray ended.
enum class RayEnd : uint8_t {
  kNoShadow = 0,     // never met shadow near the edge
  kShadowEnds = 1,   // left the shadow onto open ground: a clean measurement
  kOtherBuilding = 2,// entered another building's footprint while in shadow (cut)
  kOwnBuilding = 3,  // re-entered its own footprint (a concave building)
  kImageBorder = 4,  // left the image while in shadow
  kTooLong = 5,      // reached max_shadow_length_m
};

struct BuildingShadow {
  int index = -1;                 // position in the footprint list
  std::string status;             // "measured" | "no_shadow" | "outside_image" | "too_few_rays"
  bool measured = false;
  int facing_rays = 0;            // rays started on sun-opposite walls
  int shadow_rays = 0;            // of those, rays that met shadow
  int agreeing_rays = 0;          // shadow rays within the agreement tolerance of L_s
  int cut_rays = 0;               // shadow rays ended by another building's footprint
  int border_rays = 0;            // shadow rays ended by the image border
  int own_rays = 0;               // shadow rays ended by the building itself
  int long_rays = 0;              // shadow rays cut at max_shadow_length_m
  double shadow_length_px = 0;    // L_s, pixels (0 when not measured)
  double shadow_length_m = 0;     // L_s, metres
  double height_m = 0;            // H_b = L_s tan(elevation) (0 when not measured)
  double confidence = 0;          // in [0, 1]: agreement * coverage * (1 - cut share)
  bool cut_by_building = false;   // flag: the shadow is cut by another footprint
  bool leaves_image = false;      // flag: the shadow leaves the image
  bool partly_outside_image = false;  // the footprint itself crosses the image border
  std::vector<int> cut_by;        // indices of the footprints that cut it
  // The matched shadow: agreeing rays' segments (pixels), for the picture.
  std::vector<std::pair<Vec2, Vec2>> segments_px;
};

struct ShadowHeightResult {
  Vec2 shadow_dir_px = Vec2(0, 1);  // unit, image frame (+x right, +y down)
  double metres_per_px = 0;         // ground metres per pixel along shadow_dir_px
  double sun_elevation_deg = 0;
  std::vector<BuildingShadow> buildings;
  int measured = 0, no_shadow = 0, outside_image = 0, too_few_rays = 0;
  int cut_by_building = 0, leaves_image = 0;
  int total_facing_rays = 0, total_agreeing_rays = 0;
  double time_s = 0;
  // Share of facing rays (over all buildings) that agree with their building's L_s: the
  // direction score used to choose among Hough candidates.
  double Score() const {
    return total_facing_rays > 0 ? static_cast<double>(total_agreeing_rays) / total_facing_rays : 0;
  }
  Json SummaryJson() const;
};

// Measures every footprint's shadow. footprints_px are in pixel coordinates (x = column,
// y = row); building_index is RasteriseFootprints of them; shadow_dir_px the unit direction
// shadows point to in the image; metres_per_px the ground length of one pixel along it.
ShadowHeightResult MeasureShadowHeights(const ShadowMask& mask,
                                        const std::vector<Polygon>& footprints_px,
                                        const std::vector<int32_t>& building_index,
                                        const Vec2& shadow_dir_px, double metres_per_px,
                                        double sun_elevation_deg,
                                        const ShadowHeightOptions& options);

// A candidate shadow direction from a Hough orientation and its score.
struct DirectionCandidate {
  double image_angle_deg = 0;  // direction (with sense), clockwise from image up, [0, 360)
  std::string origin;          // "hough" (a dominant orientation), "scan" or "refined"
  double hough_votes = 0;      // of its Hough orientation (0 for scanned directions)
  double score = 0;            // ShadowExplanationScore along it
  double ray_agreement = 0;    // ShadowHeightResult::Score along it
  int measured = 0;
};

// How well a direction and the lengths measured along it explain the detected shadows: the
// intersection over union of the mask (within reach of the measured footprints) and the
// shadow predicted by sweeping every measured footprint's sun-opposite walls by its L_s.
// In [0, 1]; 0 when nothing was measured.
double ShadowExplanationScore(const ShadowMask& mask, const std::vector<Polygon>& footprints_px,
                              const std::vector<int32_t>& building_index,
                              const ShadowHeightResult& result, const ShadowHeightOptions& options);

// Candidate shadow directions, best first: both senses of each dominant Hough orientation
// and, when scan_step_deg > 0, a scan of all directions at that step; the best is refined
// to 0.25 deg. Scored by ShadowExplanationScore (the side edges of a grid city's shadows are
// often outvoted in the Hough accumulator by edges parallel to the streets, so the Hough
// peaks alone can miss the sun's direction: the scan keeps the choice honest).
std::vector<DirectionCandidate> RankShadowDirections(const ShadowDirections& directions,
                                                     const ShadowMask& mask,
                                                     const std::vector<Polygon>& footprints_px,
                                                     const std::vector<int32_t>& building_index,
                                                     const ShadowHeightOptions& options,
                                                     double scan_step_deg = 5.0);

// Unit image direction of an image angle (clockwise from up) and back.
Vec2 ImageAngleToDirection(double image_angle_deg);
double DirectionToImageAngle(const Vec2& dir);

// shadows.png (the paper's Fig. 2): the image in grey, the shadow mask tinted blue, the
// footprints outlined (green measured, orange flagged, red without a measurement), each
// building's matched shadow rays in yellow, the dominant Hough orientations as thin lines
// through the image centre and the chosen shadow direction as an arrow.
ImageRgb8 RenderShadowPicture(const ShadowMask& mask, const std::vector<Polygon>& footprints_px,
                              const ShadowHeightResult& result,
                              const ShadowDirections* directions);

}  // namespace offsite
