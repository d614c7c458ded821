#include "planner/safe_zone.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/camera.h"
#include "core/error.h"

namespace offsite {
namespace {

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

int Orientation(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double v = Cross(b - a, c - a);
  const double scale = (b - a).squaredNorm() + (c - a).squaredNorm();
  if (std::abs(v) <= 1e-14 * scale) return 0;
  return v > 0 ? 1 : -1;
}

bool OnSegment(const Vec2& a, const Vec2& b, const Vec2& p) {
  return p.x() >= std::min(a.x(), b.x()) - 1e-12 && p.x() <= std::max(a.x(), b.x()) + 1e-12 &&
         p.y() >= std::min(a.y(), b.y()) - 1e-12 && p.y() <= std::max(a.y(), b.y()) + 1e-12;
}

// Closed segments p1-p2 and q1-q2 touch or cross.
bool SegmentsIntersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const int o1 = Orientation(p1, p2, q1), o2 = Orientation(p1, p2, q2);
  const int o3 = Orientation(q1, q2, p1), o4 = Orientation(q1, q2, p2);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && OnSegment(p1, p2, q1)) return true;
  if (o2 == 0 && OnSegment(p1, p2, q2)) return true;
  if (o3 == 0 && OnSegment(q1, q2, p1)) return true;
  if (o4 == 0 && OnSegment(q1, q2, p2)) return true;
  return false;
}

bool SegmentHitsPolygon2d(const Polygon& poly, const Vec2& a, const Vec2& b) {
  if (Contains(poly, a) || Contains(poly, b)) return true;
  auto ring_hit = [&](const Ring& r) {
    for (size_t i = 0, n = r.size(); i < n; ++i)
      if (SegmentsIntersect(a, b, r[i], r[(i + 1) % n])) return true;
    return false;
  };
  if (ring_hit(poly.outer)) return true;
  for (const auto& h : poly.holes)
    if (ring_hit(h)) return true;
  return false;
}

bool BoxesOverlap(const Vec2& amin, const Vec2& amax, const Vec2& bmin, const Vec2& bmax) {
  return amin.x() <= bmax.x() && bmin.x() <= amax.x() && amin.y() <= bmax.y() &&
         bmin.y() <= amax.y();
}

// Per-thread visit stamps so that an obstacle met in several cells is tested once.
struct StampSet {
  std::vector<uint32_t> stamp;
  uint32_t current = 0;
  void Begin(size_t n) {
    if (stamp.size() < n) stamp.assign(n, 0);
    if (++current == 0) {
      std::fill(stamp.begin(), stamp.end(), 0);
      current = 1;
    }
  }
  bool FirstVisit(int i) {
    if (stamp[i] == current) return false;
    stamp[i] = current;
    return true;
  }
};
thread_local StampSet t_stamps;

}  // namespace

Ring CircumscribedOffset(const Ring& ring, double d, double max_arc_deg) {
  OFFSITE_CHECK(ring.size() >= 3 && d > 0 && max_arc_deg > 0 && max_arc_deg < 90,
                "CircumscribedOffset needs a ring of >= 3 points, d > 0 and an arc in (0, 90)");
  const size_t n = ring.size();
  const double max_arc = DegToRad(max_arc_deg);
  auto normal_angle = [&](size_t i) {  // outward normal of edge i -> i+1 (ccw ring)
    const Vec2 e = ring[(i + 1) % n] - ring[i];
    return std::atan2(-e.x(), e.y());
  };
  Ring out;
  for (size_t i = 0; i < n; ++i) {
    const double th0 = normal_angle((i + n - 1) % n);
    double phi = normal_angle(i) - th0;
    while (phi < 0) phi += 2 * kPi;
    while (phi >= 2 * kPi) phi -= 2 * kPi;
    if (phi > kPi) phi = 0;  // a reflex turn cannot occur on a convex ring; treat as straight
    const int m = std::max(1, static_cast<int>(std::ceil(phi / max_arc - 1e-9)));
    const double delta = phi / m;
    const double radius = d / std::cos(0.5 * delta);
    for (int k = 0; k < m; ++k) {
      const double th = th0 + (k + 0.5) * delta;
      out.push_back(ring[i] + radius * Vec2(std::cos(th), std::sin(th)));
    }
  }
  return out;
}

SafeZone::SafeZone(const Proxy& proxy, const NoFlyOptions& nofly, double routing_margin_m)
    : margin_m_(routing_margin_m) {
  OFFSITE_REQUIRE(routing_margin_m > 0 && std::isfinite(routing_margin_m),
                  "safe zone: routing margin must be positive, got {}", routing_margin_m);
  OFFSITE_REQUIRE(nofly.Check(), "safe zone: {}", nofly.Problem());
  min_z_m_ = proxy.ground_z_m + nofly.MinAltitude();
  max_z_m_ = nofly.HasCeiling() ? proxy.ground_z_m + nofly.max_altitude_m
                                : std::numeric_limits<double>::infinity();
  // The prisms of core's BuildNoFlyZone (each layer's outer ring offset by r_b with round
  // joins, up to z_top + r_b), but with coarser arcs for fast segment tests: the offset grows
  // by core's arc allowance (0.05 m) plus our chord tolerance, so every chord lies outside
  // the exact r_b dilation and this zone contains core's (and the exact one).
  constexpr double kCoreArcAllowance = 0.05, kChordTolerance = 0.25;
  const double reach = nofly.radius_m > 0 ? nofly.radius_m + kCoreArcAllowance + kChordTolerance : 0.0;
  struct RingKey {
    int building;
    double top;
  };
  std::vector<RingKey> keys;
  for (const auto& b : proxy.buildings) {
    for (const auto& l : b.layers) {
      Polygon outer_only;
      outer_only.outer = l.footprint.outer;
      const std::vector<Polygon> dilated =
          nofly.radius_m > 0 ? Offset(outer_only, reach, kChordTolerance) : std::vector<Polygon>{outer_only};
      for (const auto& d : dilated) {
        if (d.outer.size() < 3) continue;
        Obstacle o;
        o.footprint = d;
        BoundsOf(d.outer, &o.min, &o.max);
        o.top_z_m = l.z_top_m + nofly.radius_m;
        o.building_id = b.id;
        max_top_z_m_ = std::max(max_top_z_m_, o.top_z_m);
        obstacles_.push_back(std::move(o));
      }
      // Routing ring: the hull of the footprint, offset beyond the obstacle by the margin.
      const Ring hull = ConvexHull(l.footprint.outer);
      if (hull.size() < 3) continue;
      RoutingRing rr;
      rr.ring = CircumscribedOffset(hull, reach + routing_margin_m);
      BoundsOf(rr.ring, &rr.min, &rr.max);
      rr.route_top_z_m = l.z_top_m + nofly.radius_m + routing_margin_m;
      rings_.push_back(std::move(rr));
      keys.push_back({b.id, l.z_top_m + nofly.radius_m});
    }
  }
  obstacle_ring_.assign(obstacles_.size(), -1);
  for (size_t o = 0; o < obstacles_.size(); ++o) {
    for (size_t r = 0; r < rings_.size(); ++r) {
      if (keys[r].building == obstacles_[o].building_id &&
          std::abs(keys[r].top - obstacles_[o].top_z_m) < 1e-6 &&
          BoxesOverlap(rings_[r].min, rings_[r].max, obstacles_[o].min, obstacles_[o].max)) {
        obstacle_ring_[o] = static_cast<int>(r);
        break;
      }
    }
  }
  // Grid over the obstacles.
  if (obstacles_.empty()) return;
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& o : obstacles_) {
    lo = lo.cwiseMin(o.min);
    hi = hi.cwiseMax(o.max);
  }
  const Vec2 ext = hi - lo;
  cell_m_ = std::max({20.0, ext.x() / 512.0, ext.y() / 512.0});
  grid_min_ = lo;
  nx_ = std::max(1, static_cast<int>(std::ceil(ext.x() / cell_m_)) + 1);
  ny_ = std::max(1, static_cast<int>(std::ceil(ext.y() / cell_m_)) + 1);
  cells_.assign(static_cast<size_t>(nx_) * ny_, {});
  for (size_t i = 0; i < obstacles_.size(); ++i) {
    const Obstacle& o = obstacles_[i];
    const int x0 = static_cast<int>((o.min.x() - lo.x()) / cell_m_);
    const int x1 = std::min(nx_ - 1, static_cast<int>((o.max.x() - lo.x()) / cell_m_));
    const int y0 = static_cast<int>((o.min.y() - lo.y()) / cell_m_);
    const int y1 = std::min(ny_ - 1, static_cast<int>((o.max.y() - lo.y()) / cell_m_));
    for (int x = x0; x <= x1; ++x)
      for (int y = y0; y <= y1; ++y) cells_[static_cast<size_t>(y) * nx_ + x].push_back(static_cast<int>(i));
  }
}

template <typename Fn>
void SafeZone::VisitCellsAlong(const Vec2& a_in, const Vec2& b_in, Fn&& fn) const {
  if (cells_.empty()) return;
  // Clip the segment to the grid's box (Liang-Barsky), then walk its cells (Amanatides-Woo).
  const Vec2 box_min = grid_min_, box_max = grid_min_ + Vec2(nx_ * cell_m_, ny_ * cell_m_);
  Vec2 a = a_in, d = b_in - a_in;
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < box_min[k] || a[k] > box_max[k]) return;
      continue;
    }
    double ta = (box_min[k] - a[k]) / d[k], tb = (box_max[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return;
  }
  const Vec2 p = a + t0 * d, q = a + t1 * d;
  auto cell_of = [&](const Vec2& v, int k, int n) {
    return std::clamp(static_cast<int>(std::floor((v[k] - grid_min_[k]) / cell_m_)), 0, n - 1);
  };
  int cx = cell_of(p, 0, nx_), cy = cell_of(p, 1, ny_);
  const int ex = cell_of(q, 0, nx_), ey = cell_of(q, 1, ny_);
  const Vec2 dq = q - p;
  const int sx = dq.x() > 0 ? 1 : -1, sy = dq.y() > 0 ? 1 : -1;
  auto next_boundary = [&](int c, int s, int k) {
    return grid_min_[k] + (c + (s > 0 ? 1 : 0)) * cell_m_;
  };
  double tmx = std::abs(dq.x()) < 1e-15 ? 1e300 : (next_boundary(cx, sx, 0) - p.x()) / dq.x();
  double tmy = std::abs(dq.y()) < 1e-15 ? 1e300 : (next_boundary(cy, sy, 1) - p.y()) / dq.y();
  const double tdx = std::abs(dq.x()) < 1e-15 ? 1e300 : cell_m_ / std::abs(dq.x());
  const double tdy = std::abs(dq.y()) < 1e-15 ? 1e300 : cell_m_ / std::abs(dq.y());
  for (int guard = 0; guard < nx_ + ny_ + 4; ++guard) {
    if (!fn(cells_[static_cast<size_t>(cy) * nx_ + cx])) return;
    if (cx == ex && cy == ey) return;
    if (tmx < tmy) {
      cx += sx;
      tmx += tdx;
    } else {
      cy += sy;
      tmy += tdy;
    }
    if (cx < 0 || cy < 0 || cx >= nx_ || cy >= ny_) return;
  }
}

bool SafeZone::Contains(const Eigen::Vector3d& p) const {
  if (p.z() < min_z_m_ || p.z() > max_z_m_) return true;
  if (cells_.empty()) return false;
  const int cx = static_cast<int>(std::floor((p.x() - grid_min_.x()) / cell_m_));
  const int cy = static_cast<int>(std::floor((p.y() - grid_min_.y()) / cell_m_));
  if (cx < 0 || cy < 0 || cx >= nx_ || cy >= ny_) return false;
  const Vec2 q(p.x(), p.y());
  for (int i : cells_[static_cast<size_t>(cy) * nx_ + cx]) {
    const Obstacle& o = obstacles_[i];
    if (p.z() > o.top_z_m || !BoxesOverlap(q, q, o.min, o.max)) continue;
    if (offsite::Contains(o.footprint, q) || DistanceToBoundary(o.footprint, q) < 1e-9) return true;
  }
  return false;
}

bool SafeZone::SegmentHitsObstacle(int oi, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const Obstacle& o = obstacles_[oi];
  const double top = o.top_z_m;
  if (a.z() > top && b.z() > top) return false;
  double t0 = 0, t1 = 1;
  if (a.z() > top) {
    t0 = (top - a.z()) / (b.z() - a.z());
  } else if (b.z() > top) {
    t1 = (top - a.z()) / (b.z() - a.z());
  }
  const Eigen::Vector3d p = a + t0 * (b - a), q = a + t1 * (b - a);
  const Vec2 p2(p.x(), p.y()), q2(q.x(), q.y());
  if (!BoxesOverlap(p2.cwiseMin(q2), p2.cwiseMax(q2), o.min, o.max)) return false;
  return SegmentHitsPolygon2d(o.footprint, p2, q2);
}

bool SafeZone::SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int* blocker) const {
  if (blocker) *blocker = -1;
  // A straight segment's altitude lies between its ends'.
  if (a.z() < min_z_m_ || b.z() < min_z_m_ || a.z() > max_z_m_ || b.z() > max_z_m_) return false;
  if (obstacles_.empty()) return true;
  const double zmin = std::min(a.z(), b.z());
  bool clear = true;
  StampSet& stamps = t_stamps;
  stamps.Begin(obstacles_.size());
  VisitCellsAlong(Vec2(a.x(), a.y()), Vec2(b.x(), b.y()), [&](const std::vector<int>& cell) {
    for (int i : cell) {
      if (!stamps.FirstVisit(i)) continue;
      if (zmin > obstacles_[i].top_z_m) continue;
      if (SegmentHitsObstacle(i, a, b)) {
        clear = false;
        if (blocker) *blocker = i;
        return false;
      }
    }
    return true;
  });
  return clear;
}

std::vector<int> SafeZone::Blockers(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  std::vector<int> out;
  if (obstacles_.empty()) return out;
  const double zmin = std::min(a.z(), b.z());
  StampSet& stamps = t_stamps;
  stamps.Begin(obstacles_.size());
  VisitCellsAlong(Vec2(a.x(), a.y()), Vec2(b.x(), b.y()), [&](const std::vector<int>& cell) {
    for (int i : cell) {
      if (!stamps.FirstVisit(i)) continue;
      if (zmin <= obstacles_[i].top_z_m && SegmentHitsObstacle(i, a, b)) out.push_back(i);
    }
    return true;
  });
  std::sort(out.begin(), out.end());
  return out;
}

double SafeZone::MaxTopAlong(const Vec2& a, const Vec2& b) const {
  double top = -std::numeric_limits<double>::infinity();
  if (obstacles_.empty()) return top;
  StampSet& stamps = t_stamps;
  stamps.Begin(obstacles_.size());
  const Vec2 lo = a.cwiseMin(b), hi = a.cwiseMax(b);
  VisitCellsAlong(a, b, [&](const std::vector<int>& cell) {
    for (int i : cell) {
      if (!stamps.FirstVisit(i)) continue;
      const Obstacle& o = obstacles_[i];
      if (o.top_z_m <= top || !BoxesOverlap(lo, hi, o.min, o.max)) continue;
      if (SegmentHitsPolygon2d(o.footprint, a, b)) top = o.top_z_m;
    }
    return true;
  });
  return top;
}

}  // namespace offsite
