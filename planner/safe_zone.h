// The planner's own geometry of the no-fly zone (METHOD.md "No-fly zone"): the dilated
// prisms (as core's BuildNoFlyZone makes them, with coarser arcs that keep them a superset)
// the minimum altitude and the altitude ceiling (when set), with a 2D grid for fast point
// and segment queries, and routing rings (convex, a margin outside the prisms) whose
// corners are the nodes of the safe-zone visibility graph. Independent of core's
// CheckFlightSafety, which re-checks every output.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/polygon.h"
#include "core/proxy.h"

namespace offsite {

class SafeZone {
 public:
  struct Obstacle {
    Polygon footprint;  // dilated footprint (contains core's prism)
    Vec2 min, max;      // its bounds
    double top_z_m = 0;  // prism top (z_top + r_b)
    int building_id = 0;
  };
  // A convex ring circumscribing a layer's prism by `routing_margin_m`: paths go around a
  // prism through its corners and over it at route_top_z_m.
  struct RoutingRing {
    Ring ring;
    Vec2 min, max;
    double route_top_z_m = 0;  // prism top + margin
  };

  // routing_margin_m: how far outside the prisms the routing nodes lie (metres).
  SafeZone(const Proxy& proxy, const NoFlyOptions& nofly, double routing_margin_m = 1.0);

  // True inside a prism (boundary included), below the minimum altitude or above the ceiling.
  bool Contains(const Eigen::Vector3d& p) const;
  // True when the closed segment a-b stays outside every prism, above the minimum altitude
  // and under the ceiling. `blocker` (optional) receives the first obstacle hit (-1 for
  // either altitude limit).
  bool SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int* blocker = nullptr) const;
  // Every obstacle whose prism the segment enters.
  std::vector<int> Blockers(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  // Highest prism top among obstacles whose footprint the xy segment a-b touches
  // (-inf when none).
  double MaxTopAlong(const Vec2& a, const Vec2& b) const;

  double min_z_m() const { return min_z_m_; }  // ground + minimum altitude
  double max_z_m() const { return max_z_m_; }  // ground + ceiling (+inf when none)
  double margin_m() const { return margin_m_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const std::vector<RoutingRing>& rings() const { return rings_; }
  // Routing rings of an obstacle's building layer.
  int RingOf(int obstacle) const { return obstacle_ring_[obstacle]; }
  double max_top_z_m() const { return max_top_z_m_; }

 private:
  template <typename Fn>
  void VisitCellsAlong(const Vec2& a, const Vec2& b, Fn&& fn) const;
  bool SegmentHitsObstacle(int o, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

  std::vector<Obstacle> obstacles_;
  std::vector<RoutingRing> rings_;
  std::vector<int> obstacle_ring_;
  double min_z_m_ = 0, max_z_m_ = 0, margin_m_ = 1, max_top_z_m_ = -1e300;
  // Uniform grid over the obstacles' bounds: cell -> obstacle ids.
  Vec2 grid_min_ = Vec2::Zero();
  double cell_m_ = 25;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> cells_;
};

// A convex polygon offset outward by distance_m whose edges circumscribe the round offset
// (corner arcs replaced by tangent segments, each spanning at most max_arc_deg), so it
// contains every point within distance_m of the hull.
Ring CircumscribedOffset(const Ring& convex_ccw, double distance_m, double max_arc_deg = 45.0);

}  // namespace offsite
