// A symmetric TSP heuristic of our own (no TSP package exists here; the paper used LKH):
// greedy-edge construction over candidate neighbour edges, then 2-opt and Or-opt local
// search with neighbour lists and don't-look bits, then iterated local search with
// segment-local double-bridge kicks (accepted only when they improve). Deterministic for a
// seed; the time limit is a safety net, the kick count is what normally stops it.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/json_io.h"

namespace offsite {

struct TspOptions {
  int neighbours = 12;         // candidate neighbours per node
  int or_opt_max_segment = 3;  // Or-opt moves segments of 1..this many nodes
  int kicks_per_node = 30;     // iterated local search: kicks = kicks_per_node * n ...
  int max_kicks = 50000;       // ... capped here
  double time_limit_s = 30;    // seconds; safety net (results then depend on speed)
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("neighbours", s.neighbours);
    v("or_opt_max_segment", s.or_opt_max_segment);
    v("kicks_per_node", s.kicks_per_node);
    v("max_kicks", s.max_kicks);
    v("time_limit_s", s.time_limit_s);
  }
  bool Check() const;
  static TspOptions FromJson(const Json& j, const std::string& context, const TspOptions& defaults);
  Json ToJson() const;
};

struct TspProblem {
  int n = 0;
  std::function<double(int, int)> cost;          // exact, symmetric
  // A lower bound of cost (may equal it), cheap to evaluate: screens moves before their
  // exact cost is asked for, and guides the construction's fragment joins.
  std::function<double(int, int)> cheap_cost;
  std::vector<std::vector<int>> neighbours;      // per node, sorted by increasing cost
};

struct TspResult {
  std::vector<int> tour;  // a closed tour (the last node connects back to the first)
  double cost = 0;        // sum of cost over the closed tour
  double construction_cost = 0, local_search_cost = 0;
  size_t two_opt_moves = 0, or_opt_moves = 0, kicks = 0, kicks_accepted = 0;
  bool time_limited = false;
  double time_s = 0;
  Json ToJson() const;
};

TspResult SolveTsp(const TspProblem& problem, const TspOptions& options, uint64_t seed);

// Cost of a closed tour.
double TourCost(const std::vector<int>& tour, const std::function<double(int, int)>& cost);

// Exhaustive optimum for small n (<= 11), for tests.
double BruteForceTspCost(int n, const std::function<double(int, int)>& cost);

}  // namespace offsite
