#include "planner/safe_path.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <set>

#include "core/error.h"

namespace offsite {
namespace {

double PathLength(const std::vector<Eigen::Vector3d>& w) {
  double l = 0;
  for (size_t i = 0; i + 1 < w.size(); ++i) l += (w[i + 1] - w[i]).norm();
  return l;
}

// Parameters t in [0, 1] where the 2D segment a-b crosses the ring's edges.
void RingCrossings(const Ring& ring, const Vec2& a, const Vec2& b, std::vector<double>* ts) {
  const Vec2 d = b - a;
  for (size_t i = 0, n = ring.size(); i < n; ++i) {
    const Vec2 p = ring[i], e = ring[(i + 1) % n] - p;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-12) continue;
    const Vec2 w = p - a;
    const double t = (w.x() * e.y() - w.y() * e.x()) / den;
    const double u = (w.x() * d.y() - w.y() * d.x()) / den;
    if (t >= 0 && t <= 1 && u >= 0 && u <= 1) ts->push_back(t);
  }
}

struct Graph {
  std::vector<Eigen::Vector3d> nodes;  // 0 = a, 1 = b
  void Add(const Eigen::Vector3d& p, const SafeZone& zone) {
    for (const auto& q : nodes)
      if ((q - p).squaredNorm() < 1e-6) return;
    if (zone.Contains(p)) return;
    nodes.push_back(p);
  }
};

// A* from node 0 to node 1 with lazily tested edges. New blocking obstacles are reported.
bool ShortestPath(const Graph& g, const SafeZone& zone, std::vector<int>* path,
                  std::set<int>* blockers_met) {
  const int n = static_cast<int>(g.nodes.size());
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> prev(n, -1);
  std::vector<char> closed(n, 0);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  auto heuristic = [&](int i) { return (g.nodes[i] - g.nodes[1]).norm(); };
  dist[0] = 0;
  open.push({heuristic(0), 0});
  while (!open.empty()) {
    const int u = open.top().second;
    open.pop();
    if (closed[u]) continue;
    closed[u] = 1;
    if (u == 1) break;
    for (int w = 0; w < n; ++w) {
      if (closed[w] || w == u) continue;
      const double cand = dist[u] + (g.nodes[w] - g.nodes[u]).norm();
      if (cand >= dist[w]) continue;
      int blocker = -1;
      if (!zone.SegmentClear(g.nodes[u], g.nodes[w], &blocker)) {
        if (blocker >= 0) blockers_met->insert(blocker);
        continue;
      }
      dist[w] = cand;
      prev[w] = u;
      open.push({cand + heuristic(w), w});
    }
  }
  if (!closed[1]) return false;
  path->clear();
  for (int v = 1; v != -1; v = prev[v]) path->push_back(v);
  std::reverse(path->begin(), path->end());
  return true;
}

}  // namespace

SafeLeg LegPlanner::Plan(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  OFFSITE_CHECK(!zone_.Contains(a) && !zone_.Contains(b),
                "leg endpoints must lie outside the no-fly zone: ({:.2f} {:.2f} {:.2f}) -> "
                "({:.2f} {:.2f} {:.2f})", a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
  SafeLeg leg;
  if (zone_.SegmentClear(a, b)) {
    leg.waypoints = {a, b};
    leg.length_m = (b - a).norm();
    return leg;
  }
  leg.straight = false;
  const double margin = zone_.margin_m();
  const Vec2 a2(a.x(), a.y()), b2(b.x(), b.y());
  // The climb-cross-descend route above everything under the straight line: clear (a view
  // outside the zone has free air straight above it) unless the altitude ceiling is lower,
  // in which case its nodes are refused and the route goes around.
  const double over_z =
      std::max({a.z(), b.z(), zone_.MaxTopAlong(a2, b2) + margin});
  std::set<int> obstacles;
  for (int o : zone_.Blockers(a, b)) obstacles.insert(o);
  std::vector<Eigen::Vector3d> best;
  double best_len = std::numeric_limits<double>::infinity();
  for (int round = 0; round < max_rounds_; ++round) {
    Graph g;
    g.nodes = {a, b};
    g.Add(Eigen::Vector3d(a.x(), a.y(), over_z), zone_);
    g.Add(Eigen::Vector3d(b.x(), b.y(), over_z), zone_);
    std::set<int> rings;
    for (int o : obstacles)
      if (zone_.RingOf(o) >= 0) rings.insert(zone_.RingOf(o));
    for (int r : rings) {
      const SafeZone::RoutingRing& rr = zone_.rings()[r];
      std::vector<double> levels = {a.z(), b.z()};
      if (std::abs(a.z() - b.z()) < 0.5) levels = {std::max(a.z(), b.z())};
      for (const Vec2& c : rr.ring)
        for (double z : levels) g.Add(Eigen::Vector3d(c.x(), c.y(), z), zone_);
      // Hop over this prism along the straight line.
      std::vector<double> ts;
      RingCrossings(rr.ring, a2, b2, &ts);
      if (!ts.empty()) {
        const auto [lo, hi] = std::minmax_element(ts.begin(), ts.end());
        const double z = std::max(rr.route_top_z_m, std::min(a.z(), b.z()));
        for (double t : {*lo, *hi}) {
          const Vec2 p = a2 + t * (b2 - a2);
          g.Add(Eigen::Vector3d(p.x(), p.y(), z), zone_);
        }
      }
    }
    std::vector<int> path;
    std::set<int> met;
    leg.rounds = round + 1;
    leg.graph_nodes = static_cast<int>(g.nodes.size());
    if (ShortestPath(g, zone_, &path, &met)) {
      std::vector<Eigen::Vector3d> w;
      for (int i : path) w.push_back(g.nodes[i]);
      const double len = PathLength(w);
      if (len < best_len - 1e-9) {
        best_len = len;
        best = std::move(w);
      }
    }
    bool grew = false;
    for (int o : met) grew |= obstacles.insert(o).second;
    if (!grew) break;
  }
  OFFSITE_CHECK(!best.empty(),
                "no safe path found between ({:.2f} {:.2f} {:.2f}) and ({:.2f} {:.2f} {:.2f})",
                a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
  leg.waypoints = std::move(best);
  leg.length_m = best_len;
  return leg;
}

}  // namespace offsite
