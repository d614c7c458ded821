// The Held-Karp lower bound on a symmetric TSP: the best 1-tree bound over node penalties pi
// found by subgradient ascent (Held and Karp 1971; step rule of Held, Wolfe and Crowder). A
// 1-tree is a minimum spanning tree over nodes 1..n-1 plus the two cheapest edges at node 0;
// L(pi) = cost_pi(1-tree) - 2 sum(pi) <= the optimal tour cost for every pi.
#pragma once

#include <utility>
#include <vector>

#include "core/json_io.h"

namespace offsite {

struct HeldKarpOptions {
  int max_iterations = 1000;   // subgradient steps
  double time_limit_s = 10;    // seconds
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("max_iterations", s.max_iterations);
    v("time_limit_s", s.time_limit_s);
  }
  bool Check() const { return max_iterations >= 1 && time_limit_s >= 0; }
  static HeldKarpOptions FromJson(const Json& j, const std::string& context,
                                  const HeldKarpOptions& defaults);
  Json ToJson() const;
};

struct HeldKarpResult {
  double bound = 0;           // best L(pi)
  int iterations = 0;
  bool tour_found = false;    // the 1-tree was a tour: the bound is the optimum
  bool time_limited = false;
  std::vector<double> pi;     // penalties of the best bound
  std::vector<std::pair<int, int>> tree;  // edges of the best 1-tree
};

// `cost` is a dense symmetric n x n row-major matrix; upper_bound (a known tour cost) sets
// the step size. `start_pi` (empty or n values) warm-starts the ascent.
HeldKarpResult HeldKarpBound(int n, const std::vector<float>& cost, double upper_bound,
                             const HeldKarpOptions& options,
                             const std::vector<double>& start_pi = {});

}  // namespace offsite
