// Shortest flight legs outside the no-fly zone (paper Sec. 4.3; METHOD.md "Path"): straight
// when the segment is clear of the dilated prisms and between the altitude limits, otherwise a
// shortest path over a visibility graph around or over the prisms in the way. Its nodes are
// the corners of the routing rings (convex, a margin outside the prisms) of every prism met,
// at the altitudes of both ends; "hop" nodes over each prism met (where the straight line
// enters and leaves its routing ring, at its top plus the margin); and the
// climb-cross-descend route above everything under the straight line (always valid without
// an altitude ceiling; nodes above a ceiling are refused). Edges are tested
// with SafeZone::SegmentClear, so every returned segment is clear; prisms found blocking
// edges join the graph for another round.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "planner/safe_zone.h"

namespace offsite {

struct SafeLeg {
  std::vector<Eigen::Vector3d> waypoints;  // from a to b, >= 2 points
  double length_m = 0;
  bool straight = true;
  int rounds = 0;       // visibility-graph rounds (0 when straight)
  int graph_nodes = 0;  // nodes of the last round
};

class LegPlanner {
 public:
  // max_rounds: how often prisms found blocking graph edges are added and the search re-run.
  explicit LegPlanner(const SafeZone& zone, int max_rounds = 4) : zone_(zone), max_rounds_(max_rounds) {}
  // Thread-safe. a and b must lie outside the zone (throws otherwise).
  SafeLeg Plan(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  const SafeZone& zone() const { return zone_; }

 private:
  const SafeZone& zone_;
  int max_rounds_;
};

}  // namespace offsite
