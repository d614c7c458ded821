// The flight tour through a set of views (paper Sec. 4.3, Eq. 9; METHOD.md "Path"): a
// complete graph whose edge cost is e = l exp(alpha / l), l the safe-zone shortest path
// length and alpha the angle between the two optical axes; a TSP tour over e by our own
// heuristic; the Held-Karp 1-tree bound next to it; every leg's waypoints.
//
// Exact edge costs need a safe-zone path, so they are computed lazily and memoised: first
// for every node's nearest neighbours (in parallel), then for whatever the TSP touches.
// The bound runs on a matrix holding the exact cost where known and elsewhere a lower bound
// of it from the straight-line distance (l >= |v_i v_j|); edges of the best 1-tree that are
// not exact are then made exact and the ascent re-run, so the bound is valid and tight.
//
// Deviation, stated: e = l exp(alpha / l) explodes as l -> 0 for alpha > 0 (two views at
// nearly one position with different headings); the exponent uses max(l, 0.1 m).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/json_io.h"
#include "core/plan_io.h"
#include "planner/held_karp.h"
#include "planner/safe_path.h"
#include "planner/tsp.h"

namespace offsite {

struct TourOptions {
  double routing_margin_m = 1.0;  // metres outside the prisms for routing nodes
  int leg_rounds = 4;             // visibility-graph rounds per leg
  TspOptions tsp;
  HeldKarpOptions held_karp;
  int bound_refinements = 6;      // rounds of making the 1-tree's edges exact
  int max_bound_nodes = 12000;    // no bound above this many views (dense matrix memory)
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("routing_margin_m", s.routing_margin_m);
    v("leg_rounds", s.leg_rounds);
    v("tsp", s.tsp);
    v("held_karp", s.held_karp);
    v("bound_refinements", s.bound_refinements);
    v("max_bound_nodes", s.max_bound_nodes);
  }
  bool Check() const;
  static TourOptions FromJson(const Json& j, const std::string& context, const TourOptions& defaults);
  Json ToJson() const;
};

// e(l, alpha) of Eq. 9 (with the exponent's l clamped at 0.1 m).
double EdgeCost(double length_m, double alpha_rad);
// The least e over every l >= straight_m: a lower bound on the edge cost.
double EdgeCostLowerBound(double straight_m, double alpha_rad);

struct TourResult {
  FlightPath path;              // closed tour over the views' ids
  double length_m = 0;          // sum of l along the tour
  double tour_cost = 0;         // sum of e along the tour
  double lower_bound = 0;       // Held-Karp bound on the optimal tour cost (0 if not run)
  bool bound_computed = false;
  double gap = 0;               // tour_cost / lower_bound - 1
  int bound_iterations = 0, bound_refinement_rounds = 0;
  size_t exact_edges = 0;       // safe-zone paths computed
  size_t routed_edges = 0;      // of which not straight
  size_t routed_legs = 0;       // tour legs that go around or over a building
  size_t max_leg_waypoints = 0;
  TspResult tsp;
  double edges_time_s = 0, tsp_time_s = 0, bound_time_s = 0, legs_time_s = 0;
  Json ToJson() const;
};

TourResult PlanTour(const std::vector<View>& views, const SafeZone& zone,
                    const TourOptions& options, uint64_t seed, int threads = 0);

}  // namespace offsite
