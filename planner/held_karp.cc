#include "planner/held_karp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/stopwatch.h"

namespace offsite {

HeldKarpOptions HeldKarpOptions::FromJson(const Json& j, const std::string& context,
                                          const HeldKarpOptions& d) {
  return ReadCheckedFields(j, context, d, "needs max_iterations >= 1 and time_limit_s >= 0");
}

Json HeldKarpOptions::ToJson() const { return WriteFields(*this); }

namespace {

// Minimum 1-tree under penalties pi; returns its penalised cost, fills degrees and edges.
double OneTree(int n, const std::vector<float>& cost, const std::vector<double>& pi,
               std::vector<int>* deg, std::vector<std::pair<int, int>>* edges) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> key(n, inf);
  std::vector<int> parent(n, -1);
  std::vector<char> in_tree(n, 0);
  deg->assign(n, 0);
  edges->clear();
  double total = 0;
  // Prim over nodes 1..n-1 (dense, O(n^2)).
  key[1] = 0;
  for (int it = 1; it < n; ++it) {
    int u = -1;
    double best = inf;
    for (int v = 1; v < n; ++v)
      if (!in_tree[v] && key[v] < best) {
        best = key[v];
        u = v;
      }
    in_tree[u] = 1;
    total += key[u];
    if (parent[u] >= 0) {
      ++(*deg)[u];
      ++(*deg)[parent[u]];
      edges->push_back({parent[u], u});
    }
    const float* row = cost.data() + static_cast<size_t>(u) * n;
    const double pu = pi[u];
    for (int v = 1; v < n; ++v) {
      if (in_tree[v]) continue;
      const double c = row[v] + pu + pi[v];
      if (c < key[v]) {
        key[v] = c;
        parent[v] = u;
      }
    }
  }
  // The two cheapest edges at node 0.
  int b1 = -1, b2 = -1;
  double c1 = inf, c2 = inf;
  for (int v = 1; v < n; ++v) {
    const double c = cost[v] + pi[0] + pi[v];
    if (c < c1) {
      c2 = c1;
      b2 = b1;
      c1 = c;
      b1 = v;
    } else if (c < c2) {
      c2 = c;
      b2 = v;
    }
  }
  total += c1 + c2;
  (*deg)[0] = 2;
  ++(*deg)[b1];
  ++(*deg)[b2];
  edges->push_back({0, b1});
  edges->push_back({0, b2});
  return total;
}

}  // namespace

HeldKarpResult HeldKarpBound(int n, const std::vector<float>& cost, double ub,
                             const HeldKarpOptions& options, const std::vector<double>& start_pi) {
  OFFSITE_REQUIRE(options.Check(), "Held-Karp: bad options");
  HeldKarpResult r;
  OFFSITE_CHECK(cost.size() == static_cast<size_t>(n) * n, "Held-Karp: matrix size");
  if (n <= 1) return r;
  if (n == 2) {
    r.bound = 2.0 * cost[1];
    r.tour_found = true;
    r.tree = {{0, 1}, {0, 1}};
    return r;
  }
  const Stopwatch start;
  std::vector<double> pi = start_pi.size() == static_cast<size_t>(n) ? start_pi : std::vector<double>(n, 0.0);
  std::vector<int> deg;
  std::vector<std::pair<int, int>> edges;
  r.bound = -std::numeric_limits<double>::infinity();
  double lambda = 2.0;
  int since_improvement = 0;
  const int patience = std::max(10, std::min(50, n / 8));
  for (int it = 0; it < options.max_iterations; ++it) {
    r.iterations = it + 1;
    double pi_sum = 0;
    for (double p : pi) pi_sum += p;
    const double l = OneTree(n, cost, pi, &deg, &edges) - 2 * pi_sum;
    if (l > r.bound + 1e-12) {
      r.bound = l;
      r.pi = pi;
      r.tree = edges;
      since_improvement = 0;
    } else if (++since_improvement >= patience) {
      lambda *= 0.5;
      since_improvement = 0;
    }
    double norm_sq = 0;
    for (int v = 0; v < n; ++v) norm_sq += static_cast<double>(deg[v] - 2) * (deg[v] - 2);
    if (norm_sq == 0) {  // the 1-tree is a tour: optimal
      r.tour_found = true;
      break;
    }
    if (lambda < 1e-4) break;
    if (start.ElapsedS() >
        options.time_limit_s) {
      r.time_limited = true;
      break;
    }
    const double gap = std::max(ub - l, 1e-9 * std::abs(ub) + 1e-12);
    const double t = lambda * gap / norm_sq;
    for (int v = 1; v < n; ++v) pi[v] += t * (deg[v] - 2);
    // pi[0] stays: node 0 has degree 2 by construction.
  }
  return r;
}

}  // namespace offsite
