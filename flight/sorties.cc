#include "flight/sorties.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/error.h"
#include "core/flight_safety.h"
#include "core/polygon.h"

namespace offsite {

bool SortieOptions::Check() const {
  return std::isfinite(battery_min) && battery_min > 0 && reserve_fraction >= 0 &&
         reserve_fraction < 1 && std::isfinite(transit_margin_m) && transit_margin_m >= 0 &&
         std::isfinite(home_clearance_m) && home_clearance_m >= 0 && home_step_m > 0 &&
         std::isfinite(home_search_m) && home_search_m >= 0;
}

SortieOptions SortieOptions::FromJson(const Json& j, const std::string& context,
                                      const SortieOptions& defaults) {
  return ReadCheckedFields(j, context, defaults,
                           "needs battery_min > 0, 0 <= reserve_fraction < 1, home_step_m > 0 and "
                           "finite margins >= 0");
}

Json SortieOptions::ToJson() const {
  Json j = WriteFields(*this);
  j["budget_s"] = BudgetS();
  return j;
}

const char* MissionPointKindName(MissionPoint::Kind kind) {
  switch (kind) {
    case MissionPoint::Kind::kTakeoff: return "takeoff";
    case MissionPoint::Kind::kTransit: return "transit";
    case MissionPoint::Kind::kPath: return "path";
    case MissionPoint::Kind::kView: return "view";
    case MissionPoint::Kind::kLand: return "land";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------
// Planar distances for the transit altitude.

static double PointSegmentDistance2d(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len_sq = ab.squaredNorm();
  const double t = len_sq > 0 ? std::clamp((p - a).dot(ab) / len_sq, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

static double Cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

static bool SegmentsCross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = Cross2(b - a, c - a), d2 = Cross2(b - a, d - a);
  const double d3 = Cross2(d - c, a - c), d4 = Cross2(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

// Distance from segment a-b to the region inside `ring` (0 when they meet).
static double SegmentRingDistance(const Vec2& a, const Vec2& b, const Ring& ring) {
  if (ring.empty()) return std::numeric_limits<double>::infinity();
  if (Contains(ring, a) || Contains(ring, b)) return 0;
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0, n = ring.size(); i < n; ++i) {
    const Vec2& c = ring[i];
    const Vec2& e = ring[(i + 1) % n];
    if (SegmentsCross(a, b, c, e)) return 0;
    d = std::min({d, PointSegmentDistance2d(c, a, b), PointSegmentDistance2d(e, a, b),
                  PointSegmentDistance2d(a, c, e), PointSegmentDistance2d(b, c, e)});
  }
  return d;
}

static Vec2 Xy(const Eigen::Vector3d& p) { return Vec2(p.x(), p.y()); }

static void PushDistinct(std::vector<Eigen::Vector3d>* pts, const Eigen::Vector3d& p) {
  if (pts->empty() || (p - pts->back()).norm() > 1e-6) pts->push_back(p);
}

std::vector<Eigen::Vector3d> TransitRoute(const Eigen::Vector3d& home, const Eigen::Vector3d& target,
                                          const Proxy& proxy, const NoFlyOptions& nofly,
                                          double margin_m, double* transit_z_m) {
  const double r = nofly.radius_m;
  double z = std::max(target.z(), proxy.ground_z_m + nofly.MinAltitude());
  const Vec2 a = Xy(home), b = Xy(target);
  for (const auto& building : proxy.buildings)
    for (const auto& layer : building.layers)
      if (layer.z_top_m + r + margin_m > z &&
          SegmentRingDistance(a, b, layer.footprint.outer) < r + margin_m)
        z = layer.z_top_m + r + margin_m;
  if (transit_z_m) *transit_z_m = z;
  std::vector<Eigen::Vector3d> route;
  PushDistinct(&route, home);
  PushDistinct(&route, Eigen::Vector3d(home.x(), home.y(), z));
  PushDistinct(&route, Eigen::Vector3d(target.x(), target.y(), z));
  PushDistinct(&route, target);
  return route;
}

Eigen::Vector3d DefaultHome(const Proxy& proxy, const NoFlyOptions& nofly,
                            const std::vector<View>& views, const SortieOptions& options,
                            double* outside_roi_m) {
  OFFSITE_REQUIRE(proxy.roi.valid(), "home: the proxy has no valid region of interest");
  Vec2 centre = 0.5 * (proxy.roi.min + proxy.roi.max);
  if (!views.empty()) {
    centre.setZero();
    for (const auto& v : views) centre += Xy(v.position);
    centre /= static_cast<double>(views.size());
  }
  // The ROI's edge first; where buildings crowd it, rectangles further out.
  for (double grow = 0; grow <= options.home_search_m + 1e-9; grow += options.home_step_m) {
    const Vec2 lo = proxy.roi.min - Vec2(grow, grow), hi = proxy.roi.max + Vec2(grow, grow);
    const Vec2 corners[4] = {lo, Vec2(hi.x(), lo.y()), hi, Vec2(lo.x(), hi.y())};
    double best_d = std::numeric_limits<double>::infinity();
    Eigen::Vector3d best = Eigen::Vector3d::Zero();
    for (int e = 0; e < 4; ++e) {
      const Vec2 a = corners[e], b = corners[(e + 1) % 4];
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / options.home_step_m)));
      for (int s = 0; s < n; ++s) {
        const Vec2 q = a + (b - a) * (static_cast<double>(s) / n);
        const Eigen::Vector3d p(q.x(), q.y(), proxy.ground_z_m);
        // Take-off and landing are below the altitude floor by design: the prisms alone.
        if (PrismClearance(proxy, nofly, p) < options.home_clearance_m) continue;
        const double d = (q - centre).norm();
        if (d < best_d - 1e-9) {
          best_d = d;
          best = p;
        }
      }
    }
    if (std::isfinite(best_d)) {
      if (outside_roi_m) *outside_roi_m = grow;
      return best;
    }
  }
  throw Error(fmt::format("home: no point on or up to {} m outside the region's edge lies {} m outside "
                          "the no-fly zone; give --home",
                          options.home_search_m, options.home_clearance_m));
}

// ---------------------------------------------------------------------------------------

void OpenTour(const std::vector<View>& views, const FlightPath& path,
              const FlightTimeOptions& time, std::vector<View>* ordered,
              std::vector<PathLeg>* legs, int* rotated_to_view) {
  std::vector<View> order = ViewsInFlightOrder(views, path);
  const size_t n = order.size();
  std::map<std::pair<int, int>, const PathLeg*> by_pair;
  for (const auto& leg : path.legs) by_pair[{leg.from_view, leg.to_view}] = &leg;
  auto leg_between = [&](const View& a, const View& b) {
    PathLeg out;
    auto it = by_pair.find({a.id, b.id});
    if (it != by_pair.end()) {
      out = *it->second;
    } else {
      auto rev = by_pair.find({b.id, a.id});
      OFFSITE_REQUIRE(rev != by_pair.end(), "path: no leg joins view {} to view {}", a.id, b.id);
      out = *rev->second;
      std::reverse(out.waypoints.begin(), out.waypoints.end());
      std::swap(out.from_view, out.to_view);
    }
    OFFSITE_REQUIRE(out.waypoints.size() >= 2 && (out.waypoints.front() - a.position).norm() < 0.05 &&
                        (out.waypoints.back() - b.position).norm() < 0.05,
                    "path: the leg from view {} to view {} does not start and end at the views",
                    a.id, b.id);
    out.waypoints.front() = a.position;
    out.waypoints.back() = b.position;
    return out;
  };
  std::vector<PathLeg> open;
  for (size_t k = 0; k + 1 < n; ++k) open.push_back(leg_between(order[k], order[k + 1]));
  *rotated_to_view = -1;
  if (path.closed && n > 2) {
    // Cut the ring at its slowest leg: the sorties fly home instead.
    std::vector<PathLeg> ring = open;
    ring.push_back(leg_between(order[n - 1], order[0]));
    FlightPath fp;
    fp.legs = ring;
    const FlightTimeResult t = EstimateFlightTime(order, fp, time);
    size_t cut = 0;
    for (size_t k = 1; k < t.legs.size(); ++k)
      if (t.legs[k].time_s > t.legs[cut].time_s) cut = k;
    std::vector<View> rotated;
    std::vector<PathLeg> rotated_legs;
    for (size_t k = 0; k < n; ++k) rotated.push_back(order[(cut + 1 + k) % n]);
    for (size_t k = 0; k + 1 < n; ++k) rotated_legs.push_back(ring[(cut + 1 + k) % n]);
    order = std::move(rotated);
    open = std::move(rotated_legs);
    *rotated_to_view = order.front().id;
  }
  *ordered = std::move(order);
  *legs = std::move(open);
}

FlightPath Sortie::AirRoute() const {
  FlightPath fp;
  fp.order = view_ids;
  auto pos = [&](size_t k) {
    Eigen::Vector3d p = points[k].position;
    const auto kind = points[k].kind;
    if (kind == MissionPoint::Kind::kTakeoff || kind == MissionPoint::Kind::kLand)
      p.z() = std::max(p.z(), floor_z_m);
    return p;
  };
  auto id_of = [&](size_t k) {
    return points[k].kind == MissionPoint::Kind::kView ? points[k].view_id : -1;
  };
  size_t start = 0;
  for (size_t k = 1; k < points.size(); ++k) {
    if (points[k].kind != MissionPoint::Kind::kView && k + 1 != points.size()) continue;
    PathLeg leg;
    leg.from_view = id_of(start);
    leg.to_view = id_of(k);
    for (size_t w = start; w <= k; ++w) PushDistinct(&leg.waypoints, pos(w));
    if (leg.waypoints.size() == 1) leg.waypoints.push_back(leg.waypoints.front());
    for (size_t w = 0; w + 1 < leg.waypoints.size(); ++w)
      leg.length_m += (leg.waypoints[w + 1] - leg.waypoints[w]).norm();
    fp.legs.push_back(std::move(leg));
    start = k;
  }
  return fp;
}

static double MotionWithRotation(double motion_s, double rotation_s, const FlightTimeOptions& o) {
  return o.rotate_while_moving ? std::max(motion_s, rotation_s) : motion_s + rotation_s;
}

SortiePlan PlanSorties(const std::vector<View>& ordered, const std::vector<PathLeg>& legs,
                       const Eigen::Vector3d& home, const Proxy& proxy, const NoFlyOptions& nofly,
                       const FlightTimeOptions& time, const SortieOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "sorties: invalid options {}", options.ToJson().dump());
  OFFSITE_REQUIRE(time.Check(), "sorties: invalid flight-time options {}", time.ToJson().dump());
  const size_t n = ordered.size();
  OFFSITE_REQUIRE(legs.size() + 1 == n || n == 0, "sorties: {} views need {} legs, got {}", n,
                  n ? n - 1 : 0, legs.size());
  SortiePlan plan;
  plan.home = home;
  plan.budget_s = options.BudgetS();
  if (n == 0) return plan;
  const double floor_z = proxy.ground_z_m + nofly.MinAltitude();

  FlightPath tour;
  for (const auto& v : ordered) tour.order.push_back(v.id);
  tour.legs = legs;
  const FlightTimeResult tour_time = EstimateFlightTime(ordered, tour, time);
  plan.tour_s = tour_time.total_s;

  // Trips from home to each view and back.
  std::vector<std::vector<Eigen::Vector3d>> out_route(n);
  std::vector<double> out_s(n), back_s(n), out_z(n);
  for (size_t i = 0; i < n; ++i) {
    const View& v = ordered[i];
    out_route[i] = TransitRoute(home, v.position, proxy, nofly, options.transit_margin_m, &out_z[i]);
    out_s[i] = MotionWithRotation(PolylineTime(out_route[i], time),
                                  RotationTime(0, 0, v.yaw_rad, v.pitch_rad, time), time);
    std::vector<Eigen::Vector3d> back(out_route[i].rbegin(), out_route[i].rend());
    back_s[i] = PolylineTime(back, time);
  }

  // best[k]: fewest sorties (then least time) covering views [0, k).
  struct Best {
    int count = std::numeric_limits<int>::max();
    double time_s = 0;
    int prev = -1;
  };
  std::vector<Best> best(n + 1);
  best[0].count = 0;
  const double budget = options.BudgetS();
  for (size_t j = 0; j < n; ++j) {
    double inner = 0;  // hovers and legs of views i..j
    for (size_t i = j + 1; i-- > 0;) {
      inner += time.hover_s + (i < j ? tour_time.legs[i].time_s : 0.0);
      if (inner > budget) break;
      const double cost = out_s[i] + inner + back_s[j];
      if (cost > budget || best[i].count == std::numeric_limits<int>::max()) continue;
      const int count = best[i].count + 1;
      const double t = best[i].time_s + cost;
      if (count < best[j + 1].count || (count == best[j + 1].count && t < best[j + 1].time_s - 1e-9)) {
        best[j + 1].count = count;
        best[j + 1].time_s = t;
        best[j + 1].prev = static_cast<int>(i);
      }
    }
    if (best[j + 1].count == std::numeric_limits<int>::max()) {
      const double alone = out_s[j] + time.hover_s + back_s[j];
      OFFSITE_REQUIRE(alone > budget,
                      "sorties: no way to reach view {} within the budget (internal)", ordered[j].id);
      throw Error(fmt::format(
          "sorties: view {} alone needs {:.0f} s (there, one photo, back) but one battery gives "
          "{:.0f} s ({} min less {:.0f}% reserve)",
          ordered[j].id, alone, budget, options.battery_min, 100 * options.reserve_fraction));
    }
  }
  std::vector<std::pair<size_t, size_t>> ranges;
  for (int k = static_cast<int>(n); k > 0; k = best[k].prev)
    ranges.push_back({static_cast<size_t>(best[k].prev), static_cast<size_t>(k - 1)});
  std::reverse(ranges.begin(), ranges.end());

  for (const auto& [i, j] : ranges) {
    Sortie s;
    s.index = static_cast<int>(plan.sorties.size()) + 1;
    s.floor_z_m = floor_z;
    s.transit_out_z_m = out_z[i];
    s.transit_back_z_m = out_z[j];
    auto add = [&](MissionPoint::Kind kind, const Eigen::Vector3d& p, const View* v) {
      MissionPoint mp;
      mp.kind = kind;
      mp.position = p;
      if (v) {
        mp.view_id = v->id;
        mp.yaw_rad = v->yaw_rad;
        mp.pitch_rad = v->pitch_rad;
      }
      s.points.push_back(mp);
    };
    add(MissionPoint::Kind::kTakeoff, home, nullptr);
    for (size_t k = 1; k + 1 < out_route[i].size(); ++k)
      add(MissionPoint::Kind::kTransit, out_route[i][k], nullptr);
    s.tour_s = 0;
    for (size_t k = i; k <= j; ++k) {
      if (k > i) {
        const PathLeg& leg = legs[k - 1];
        for (size_t w = 1; w + 1 < leg.waypoints.size(); ++w)
          add(MissionPoint::Kind::kPath, leg.waypoints[w], nullptr);
        s.tour_s += tour_time.legs[k - 1].time_s;
      }
      add(MissionPoint::Kind::kView, ordered[k].position, &ordered[k]);
      s.view_ids.push_back(ordered[k].id);
      s.tour_s += time.hover_s;
    }
    for (size_t k = out_route[j].size() - 1; k-- > 1;)
      add(MissionPoint::Kind::kTransit, out_route[j][k], nullptr);
    add(MissionPoint::Kind::kLand, home, nullptr);
    s.out_s = out_s[i];
    s.back_s = back_s[j];
    s.time_s = s.out_s + s.tour_s + s.back_s;
    for (size_t k = 0; k + 1 < s.points.size(); ++k)
      s.length_m += (s.points[k + 1].position - s.points[k].position).norm();
    plan.total_s += s.time_s;
    plan.sorties.push_back(std::move(s));
  }
  return plan;
}

Json SortiePlan::ToJson() const {
  Json arr = Json::array();
  for (const auto& s : sorties) {
    int waypoints = 0;
    for (const auto& p : s.points)
      if (p.kind != MissionPoint::Kind::kTakeoff && p.kind != MissionPoint::Kind::kLand) ++waypoints;
    arr.push_back({{"index", s.index},
                   {"views", s.view_ids.size()},
                   {"first_view", s.view_ids.front()},
                   {"last_view", s.view_ids.back()},
                   {"waypoints", waypoints},
                   {"length_m", s.length_m},
                   {"time_s", s.time_s},
                   {"time_min", s.time_s / 60.0},
                   {"out_s", s.out_s},
                   {"tour_s", s.tour_s},
                   {"back_s", s.back_s},
                   {"transit_out_z_m", s.transit_out_z_m},
                   {"transit_back_z_m", s.transit_back_z_m},
                   {"view_ids", s.view_ids}});
  }
  return Json{{"count", sorties.size()},
              {"budget_s", budget_s},
              {"total_s", total_s},
              {"total_min", total_s / 60.0},
              {"tour_only_s", tour_s},
              {"home_local", {home.x(), home.y(), home.z()}},
              {"closed_tour_cut_before_view", rotated_to_view},
              {"sorties", arr}};
}

}  // namespace offsite
