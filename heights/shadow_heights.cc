#include "heights/shadow_heights.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/error.h"
#include "core/statistics.h"
#include "core/stopwatch.h"

namespace offsite {

namespace {
constexpr double kPi = 3.14159265358979323846;

}  // namespace

bool ShadowHeightOptions::Check() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  return pos(ray_spacing_px) && std::isfinite(min_facing_cos) && min_facing_cos >= 0 &&
         min_facing_cos < 1 && pos(step_px) && step_px <= 1 && std::isfinite(start_tolerance_px) &&
         start_tolerance_px >= step_px && std::isfinite(max_gap_px) && max_gap_px >= 0 &&
         pos(max_shadow_length_m) && std::isfinite(agreement_tolerance) &&
         agreement_tolerance >= 0 && std::isfinite(agreement_min_px) && agreement_min_px >= 0 &&
         std::isfinite(min_hit_fraction) && min_hit_fraction >= 0 && min_hit_fraction <= 1 &&
         min_rays >= 1 && std::isfinite(flag_fraction) && flag_fraction > 0 &&
         flag_fraction <= 1 && std::isfinite(length_percentile) && length_percentile >= 0 &&
         length_percentile <= 100;
}

ShadowHeightOptions ShadowHeightOptions::FromJson(const Json& j, const std::string& context,
                                                  const ShadowHeightOptions& defaults) {
  return ReadCheckedFields(j, context, defaults, "invalid shadow height options");
}

Json ShadowHeightOptions::ToJson() const { return WriteFields(*this); }

Json ShadowHeightResult::SummaryJson() const {
  return Json{{"buildings", buildings.size()},
              {"measured", measured},
              {"no_shadow", no_shadow},
              {"too_few_rays", too_few_rays},
              {"outside_image", outside_image},
              {"flagged_cut_by_building", cut_by_building},
              {"flagged_leaves_image", leaves_image},
              {"facing_rays", total_facing_rays},
              {"agreeing_rays", total_agreeing_rays},
              {"direction_score", Score()}};
}

Vec2 ImageAngleToDirection(double image_angle_deg) {
  const double a = image_angle_deg * kPi / 180.0;
  return Vec2(std::sin(a), -std::cos(a));
}

double DirectionToImageAngle(const Vec2& dir) {
  double a = std::atan2(dir.x(), -dir.y()) * 180.0 / kPi;
  if (a < 0) a += 360.0;
  return a;
}

namespace {

// What a ray from a building's wall walks through: the shadow mask, the footprints, the
// shadow direction (unit) and the longest shadow.
struct ShadowRaster {
  const ShadowMask* mask = nullptr;
  const std::vector<int32_t>* building_index = nullptr;
  Vec2 d = Vec2(0, 1);    // shadow direction, unit, image frame
  double max_len_px = 0;  // max_shadow_length_m in pixels
};

// How one ray from a wall of building b ended.
struct ShadowRay {
  bool met = false;  // it ran through shadow
  double last = 0;   // px: its last shadow sample
  RayEnd end = RayEnd::kNoShadow;
  int cutter = -1;       // the other footprint it ran into, or -1
  bool blocked = false;  // it ran straight into another footprint (before any shadow)
};

// Stage 2a: the ray from wall point p stepped along the shadow direction until the shadow
// ends, it leaves the image, meets a footprint or grows too long.
ShadowRay CastShadowRay(const Vec2& p, int b, const ShadowRaster& r,
                        const ShadowHeightOptions& options) {
  const int w = r.mask->width, h = r.mask->height;
  ShadowRay ray;
  double gap = 0;
  for (double tt = options.step_px;; tt += options.step_px) {
    if (tt > r.max_len_px) {
      ray.end = ray.met ? RayEnd::kTooLong : RayEnd::kNoShadow;
      break;
    }
    const Vec2 q = p + tt * r.d;
    const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y()));
    if (x < 0 || y < 0 || x >= w || y >= h) {
      ray.end = ray.met ? RayEnd::kImageBorder : RayEnd::kNoShadow;
      break;
    }
    const size_t i = static_cast<size_t>(y) * w + x;
    const int bi = (*r.building_index)[i];
    if (bi == b) {
      if (!ray.met && tt <= options.start_tolerance_px) continue;  // raster edge of its roof
      ray.end = ray.met ? RayEnd::kOwnBuilding : RayEnd::kNoShadow;
      break;
    }
    if (bi >= 0) {
      ray.cutter = bi;
      if (ray.met) {
        ray.end = RayEnd::kOtherBuilding;
      } else {
        ray.blocked = true;
        ray.end = RayEnd::kNoShadow;
      }
      break;
    }
    if (r.mask->mask[i]) {
      ray.met = true;
      ray.last = tt;
      gap = 0;
    } else if (!ray.met) {
      if (tt > options.start_tolerance_px) break;
    } else {
      gap += options.step_px;
      if (gap > options.max_gap_px) {
        ray.end = RayEnd::kShadowEnds;
        break;
      }
    }
  }
  return ray;
}

// The shadow runs of one building's rays.
struct WallRays {
  std::vector<double> clean_runs, all_runs;  // px: runs that ended on open ground; all
  std::vector<std::pair<Vec2, double>> used_rays, all_rays;  // start, run (px)
  std::set<int> cutters;
  int blocked_rays = 0;  // facing rays that run straight into another footprint
};

// Stage 2: rays ray_spacing_px apart from every wall of `ring` (building b) that faces the
// shadow direction (walls off the image left out); their counts by end into `bs`.
WallRays CastWallRays(const Ring& ring, int b, const ShadowRaster& r,
                      const ShadowHeightOptions& options, BuildingShadow* bs) {
  const int w = r.mask->width, h = r.mask->height;
  const double orientation = SignedArea(ring) >= 0 ? 1.0 : -1.0;
  WallRays rays;
  for (size_t e = 0; e < ring.size(); ++e) {
    const Vec2 a = ring[e], c = ring[(e + 1) % ring.size()];
    const double len = (c - a).norm();
    if (len < 1e-9) continue;
    const Vec2 t = (c - a) / len;
    const Vec2 normal = orientation * Vec2(t.y(), -t.x());
    if (normal.dot(r.d) < options.min_facing_cos) continue;
    const int samples = std::max(1, static_cast<int>(std::floor(len / options.ray_spacing_px)));
    for (int s = 0; s < samples; ++s) {
      const Vec2 p = a + (c - a) * ((s + 0.5) / samples);
      if (p.x() < 0 || p.y() < 0 || p.x() >= w || p.y() >= h) continue;  // edge off-image
      ++bs->facing_rays;
      const ShadowRay ray = CastShadowRay(p, b, r, options);
      if (ray.blocked) ++rays.blocked_rays;
      if (!ray.met) {
        if (ray.cutter >= 0) rays.cutters.insert(ray.cutter);
        continue;
      }
      ++bs->shadow_rays;
      const double run = ray.last + 0.5 * options.step_px;
      switch (ray.end) {
        case RayEnd::kShadowEnds:
          rays.clean_runs.push_back(run);
          break;
        case RayEnd::kOtherBuilding:
          ++bs->cut_rays;
          rays.cutters.insert(ray.cutter);
          break;
        case RayEnd::kImageBorder:
          ++bs->border_rays;
          break;
        case RayEnd::kOwnBuilding:
          ++bs->own_rays;
          break;
        case RayEnd::kTooLong:
          ++bs->long_rays;
          break;
        case RayEnd::kNoShadow:
          break;
      }
      rays.all_runs.push_back(run);
      rays.all_rays.emplace_back(p, run);
      if (ray.end == RayEnd::kShadowEnds) rays.used_rays.emplace_back(p, run);
    }
  }
  return rays;
}

// Stage 3: the flags: cut by another building, the shadow leaving the image.
void FlagBuilding(const WallRays& rays, const ShadowHeightOptions& options, BuildingShadow* bs) {
  bs->cut_by.assign(rays.cutters.begin(), rays.cutters.end());
  const double facing = std::max(1, bs->facing_rays);
  bs->cut_by_building = (bs->cut_rays + rays.blocked_rays) >= options.flag_fraction * facing;
  bs->leaves_image =
      bs->partly_outside_image ||
      (bs->shadow_rays > 0 && bs->border_rays >= options.flag_fraction * bs->shadow_rays);
}

// Stage 4: with enough shadow rays, L_s (a percentile of the runs that ended on open
// ground, or of every run when too few did), the agreeing rays, H_b and the confidence;
// else why not.
void MeasureFromRuns(const WallRays& rays, const ShadowRaster& r, double metres_per_px,
                     double tan_el, const ShadowHeightOptions& options, BuildingShadow* bs) {
  const double facing = std::max(1, bs->facing_rays);
  const bool enough = bs->shadow_rays >= options.min_rays &&
                      bs->shadow_rays >= options.min_hit_fraction * bs->facing_rays;
  if (!enough) {
    bs->status = bs->shadow_rays > 0 ? "too_few_rays" : "no_shadow";
    return;
  }
  // Prefer runs that ended on open ground; fall back to every run (a lower bound, and
  // the flags say why) when too few did.
  const bool use_clean =
      static_cast<int>(rays.clean_runs.size()) >= std::max(options.min_rays, bs->shadow_rays / 3);
  const std::vector<double>& runs = use_clean ? rays.clean_runs : rays.all_runs;
  const auto& starts = use_clean ? rays.used_rays : rays.all_rays;
  bs->shadow_length_px = Percentile(runs, options.length_percentile);
  const double tol =
      std::max(options.agreement_tolerance * bs->shadow_length_px, options.agreement_min_px);
  for (const auto& [p, run] : starts) {
    if (std::abs(run - bs->shadow_length_px) > tol) continue;
    ++bs->agreeing_rays;
    bs->segments_px.emplace_back(p, p + run * r.d);
  }
  bs->shadow_length_m = bs->shadow_length_px * metres_per_px;
  bs->height_m = bs->shadow_length_m * tan_el;
  const double agreement = static_cast<double>(bs->agreeing_rays) / runs.size();
  const double coverage = std::min(1.0, bs->shadow_rays / facing);
  const double cut_share = std::min(1.0, (bs->cut_rays + rays.blocked_rays) / facing);
  bs->confidence = std::clamp(agreement * coverage * (1.0 - cut_share), 0.0, 1.0);
  bs->measured = true;
  bs->status = "measured";
}

// One footprint (stage 1: outside the image or not; stages 2 to 4).
BuildingShadow MeasureBuilding(int b, const Ring& ring, const ShadowRaster& r, double metres_per_px,
                               double tan_el, const ShadowHeightOptions& options) {
  const int w = r.mask->width, h = r.mask->height;
  BuildingShadow bs;
  bs.index = b;
  Vec2 lo, hi;
  BoundsOf(ring, &lo, &hi);
  bs.partly_outside_image = lo.x() < 0 || lo.y() < 0 || hi.x() > w || hi.y() > h;
  if (hi.x() <= 0 || hi.y() <= 0 || lo.x() >= w || lo.y() >= h) {
    bs.status = "outside_image";
    return bs;
  }
  const WallRays rays = CastWallRays(ring, b, r, options, &bs);
  FlagBuilding(rays, options, &bs);
  MeasureFromRuns(rays, r, metres_per_px, tan_el, options, &bs);
  return bs;
}

// The result's counts of one building.
void CountBuilding(const BuildingShadow& bs, ShadowHeightResult* out) {
  if (bs.status == "outside_image") {
    ++out->outside_image;
    return;
  }
  if (bs.status == "too_few_rays") ++out->too_few_rays;
  if (bs.status == "no_shadow") ++out->no_shadow;
  if (bs.measured) ++out->measured;
  if (bs.cut_by_building) ++out->cut_by_building;
  if (bs.leaves_image) ++out->leaves_image;
  out->total_facing_rays += bs.facing_rays;
  out->total_agreeing_rays += bs.agreeing_rays;
}

}  // namespace

ShadowHeightResult MeasureShadowHeights(const ShadowMask& mask,
                                        const std::vector<Polygon>& footprints_px,
                                        const std::vector<int32_t>& building_index,
                                        const Vec2& shadow_dir_px, double metres_per_px,
                                        double sun_elevation_deg,
                                        const ShadowHeightOptions& options) {
  const Stopwatch t0;
  OFFSITE_REQUIRE(options.Check(), "shadow heights: invalid options");
  OFFSITE_REQUIRE(shadow_dir_px.allFinite() && shadow_dir_px.norm() > 1e-9,
                  "shadow heights: no shadow direction");
  OFFSITE_REQUIRE(std::isfinite(metres_per_px) && metres_per_px > 0,
                  "shadow heights: pixel size {} m is not positive", metres_per_px);
  OFFSITE_REQUIRE(std::isfinite(sun_elevation_deg) && sun_elevation_deg > 0 &&
                      sun_elevation_deg < 90,
                  "shadow heights: sun elevation {} deg is not in (0, 90): no usable shadows",
                  sun_elevation_deg);
  OFFSITE_REQUIRE(building_index.size() == static_cast<size_t>(mask.width) * mask.height,
                  "shadow heights: building index of the wrong size");
  ShadowHeightResult out;
  out.shadow_dir_px = shadow_dir_px.normalized();
  out.metres_per_px = metres_per_px;
  out.sun_elevation_deg = sun_elevation_deg;
  ShadowRaster raster;
  raster.mask = &mask;
  raster.building_index = &building_index;
  raster.d = out.shadow_dir_px;
  raster.max_len_px = options.max_shadow_length_m / metres_per_px;
  const double tan_el = std::tan(sun_elevation_deg * kPi / 180.0);
  for (size_t b = 0; b < footprints_px.size(); ++b) {
    BuildingShadow bs = MeasureBuilding(static_cast<int>(b), footprints_px[b].outer, raster,
                                        metres_per_px, tan_el, options);
    CountBuilding(bs, &out);
    out.buildings.push_back(std::move(bs));
  }
  out.time_s = t0.ElapsedS();
  return out;
}

double ShadowExplanationScore(const ShadowMask& mask, const std::vector<Polygon>& footprints_px,
                              const std::vector<int32_t>& building_index,
                              const ShadowHeightResult& result, const ShadowHeightOptions& options) {
  const int w = mask.width, h = mask.height;
  const Vec2 d = result.shadow_dir_px;
  std::vector<uint8_t> predicted(static_cast<size_t>(w) * h, 0), region(predicted.size(), 0);
  bool any = false;
  for (const BuildingShadow& b : result.buildings) {
    if (!b.measured) continue;
    any = true;
    const Ring& ring = footprints_px[b.index].outer;
    const double orientation = SignedArea(ring) >= 0 ? 1.0 : -1.0;
    const double reach = 1.5 * b.shadow_length_px + 3.0;
    for (size_t e = 0; e < ring.size(); ++e) {
      const Vec2 a = ring[e], c = ring[(e + 1) % ring.size()];
      const double len = (c - a).norm();
      if (len < 1e-9) continue;
      const Vec2 t = (c - a) / len;
      const double facing = (orientation * Vec2(t.y(), -t.x())).dot(d);
      const int samples = std::max(1, static_cast<int>(std::ceil(len / options.ray_spacing_px)));
      for (int s = 0; s <= samples; ++s) {
        const Vec2 p = a + (c - a) * (static_cast<double>(s) / samples);
        // The region where shadows of this building could be: a band around it.
        for (double u = 0; u <= reach; u += 0.5) {
          for (double side : {-1.0, 1.0}) {
            if (side < 0 && u > 3.0) continue;
            const Vec2 q = p + side * u * d;
            const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y()));
            if (x >= 0 && y >= 0 && x < w && y < h) region[static_cast<size_t>(y) * w + x] = 1;
          }
        }
        if (facing < options.min_facing_cos) continue;
        for (double u = 0; u <= b.shadow_length_px; u += 0.5) {
          const Vec2 q = p + u * d;
          const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y()));
          if (x < 0 || y < 0 || x >= w || y >= h) break;
          predicted[static_cast<size_t>(y) * w + x] = 1;
        }
      }
    }
  }
  if (!any) return 0;
  int64_t inter = 0, uni = 0;
  for (size_t i = 0; i < predicted.size(); ++i) {
    if (building_index[i] >= 0) continue;
    const bool p = predicted[i], m = mask.mask[i] && region[i];
    inter += p && m;
    uni += p || m;
  }
  return uni > 0 ? static_cast<double>(inter) / uni : 0.0;
}

std::vector<DirectionCandidate> RankShadowDirections(const ShadowDirections& directions,
                                                     const ShadowMask& mask,
                                                     const std::vector<Polygon>& footprints_px,
                                                     const std::vector<int32_t>& building_index,
                                                     const ShadowHeightOptions& options,
                                                     double scan_step_deg) {
  auto evaluate = [&](double angle, const std::string& origin, double votes) {
    DirectionCandidate c;
    c.image_angle_deg = std::fmod(std::fmod(angle, 360.0) + 360.0, 360.0);
    c.origin = origin;
    c.hough_votes = votes;
    const ShadowHeightResult r =
        MeasureShadowHeights(mask, footprints_px, building_index,
                             ImageAngleToDirection(c.image_angle_deg), 1.0, 45.0, options);
    c.ray_agreement = r.Score();
    c.measured = r.measured;
    c.score = ShadowExplanationScore(mask, footprints_px, building_index, r, options);
    return c;
  };
  std::vector<DirectionCandidate> out;
  for (const LineOrientation& o : directions.dominant)
    for (double sense : {0.0, 180.0}) out.push_back(evaluate(o.image_angle_deg + sense, "hough", o.votes));
  if (scan_step_deg > 0)
    for (double a = 0; a < 360.0 - 1e-9; a += scan_step_deg) out.push_back(evaluate(a, "scan", 0));
  auto best = [&]() {
    return *std::max_element(out.begin(), out.end(), [](const DirectionCandidate& a, const DirectionCandidate& b) {
      return a.score < b.score;
    });
  };
  if (!out.empty()) {
    for (double step : {1.0, 0.25}) {
      const DirectionCandidate b = best();
      const double span = step == 1.0 ? std::max(2.0, scan_step_deg) : 1.0;
      for (double a = b.image_angle_deg - span; a <= b.image_angle_deg + span + 1e-9; a += step)
        if (std::abs(a - b.image_angle_deg) > 1e-9) out.push_back(evaluate(a, "refined", 0));
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const DirectionCandidate& a, const DirectionCandidate& b) {
    return a.score > b.score;
  });
  return out;
}

ImageRgb8 RenderShadowPicture(const ShadowMask& mask, const std::vector<Polygon>& footprints_px,
                              const ShadowHeightResult& result,
                              const ShadowDirections* directions) {
  const int w = mask.width, h = mask.height;
  cv::Mat img(h, w, CV_8UC3);
  const ImageF32& n = mask.normalized;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float v = 0;
      for (int c = 0; c < n.channels; ++c) v += n.At(x, y, c);
      v /= n.channels;
      const uint8_t g = cv::saturate_cast<uint8_t>(v * 255.f);
      cv::Vec3b px(g, g, g);  // BGR
      if (mask.At(x, y)) px = cv::Vec3b(cv::saturate_cast<uint8_t>(0.45 * g + 0.55 * 255),
                                        cv::saturate_cast<uint8_t>(0.45 * g + 0.55 * 90),
                                        cv::saturate_cast<uint8_t>(0.45 * g));
      img.at<cv::Vec3b>(y, x) = px;
    }
  }
  const int shift = 4;  // sub-pixel drawing
  auto P = [&](const Vec2& p) {
    return cv::Point(static_cast<int>(std::lround(p.x() * (1 << shift))),
                     static_cast<int>(std::lround(p.y() * (1 << shift))));
  };
  const Vec2 centre(w / 2.0, h / 2.0);
  const double diag = std::hypot(w, h);
  if (directions) {
    for (const LineOrientation& o : directions->dominant) {
      const Vec2 dir = ImageAngleToDirection(o.image_angle_deg);
      cv::line(img, P(centre - diag * dir), P(centre + diag * dir), cv::Scalar(200, 0, 200), 1,
               cv::LINE_AA, shift);
    }
  }
  for (const BuildingShadow& b : result.buildings) {
    for (const auto& [a, c] : b.segments_px)
      cv::line(img, P(a), P(c), cv::Scalar(0, 230, 255), 1, cv::LINE_AA, shift);
  }
  for (size_t i = 0; i < footprints_px.size(); ++i) {
    const BuildingShadow* b = i < result.buildings.size() ? &result.buildings[i] : nullptr;
    cv::Scalar colour(0, 0, 230);  // red: no measurement
    if (b && b->measured) {
      colour = (b->cut_by_building || b->leaves_image) ? cv::Scalar(0, 140, 255)
                                                       : cv::Scalar(0, 200, 0);
    }
    std::vector<cv::Point> pts;
    for (const Vec2& p : footprints_px[i].outer) pts.push_back(P(p));
    cv::polylines(img, std::vector<std::vector<cv::Point>>{pts}, true, colour, 1, cv::LINE_AA, shift);
    const Vec2 ct = Centroid(footprints_px[i]);
    cv::putText(img, std::to_string(i), cv::Point(static_cast<int>(ct.x()) - 6, static_cast<int>(ct.y()) + 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  // The chosen shadow direction: an arrow from the upper-left quarter.
  const double len = std::min(w, h) * 0.1, margin = std::min(w, h) * 0.04;
  const Vec2& sd = result.shadow_dir_px;
  const Vec2 a0(margin + len * std::max(0.0, -sd.x()), margin + len * std::max(0.0, -sd.y()));
  const Vec2 a1 = a0 + len * sd;
  cv::arrowedLine(img, P(a0), P(a1), cv::Scalar(0, 255, 255), 2, cv::LINE_AA, shift, 0.3);
  ImageRgb8 out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      uint8_t* o = out.At(x, y);
      o[0] = p[2];
      o[1] = p[1];
      o[2] = p[0];
    }
  return out;
}

}  // namespace offsite
