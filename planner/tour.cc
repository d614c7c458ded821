#include "planner/tour.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/error.h"
#include "core/progress.h"
#include "core/parallel.h"
#include "core/stopwatch.h"

namespace offsite {

bool TourOptions::Check() const {
  return routing_margin_m > 0 && leg_rounds >= 1 && tsp.Check() && held_karp.Check() &&
         bound_refinements >= 0 && max_bound_nodes >= 0;
}

TourOptions TourOptions::FromJson(const Json& j, const std::string& context, const TourOptions& d) {
  return ReadCheckedFields(j, context, d,
                           "needs routing_margin_m > 0, leg_rounds >= 1, bound_refinements >= 0, "
                           "max_bound_nodes >= 0");
}

Json TourOptions::ToJson() const { return WriteFields(*this); }

double EdgeCost(double l, double alpha) { return l * std::exp(alpha / std::max(l, 0.1)); }

double EdgeCostLowerBound(double d, double alpha) {
  // e(l) falls for l < alpha and rises beyond (and rises for l < 0.1 m where the exponent is
  // clamped), so over l >= d the least value is at d or at alpha.
  return std::min(EdgeCost(d, alpha), EdgeCost(std::max(d, alpha), alpha));
}

Json TourResult::ToJson() const {
  Json j{{"length_m", length_m},
         {"tour_cost", tour_cost},
         {"lower_bound", bound_computed ? Json(lower_bound) : Json(nullptr)},
         {"gap", bound_computed ? Json(gap) : Json(nullptr)},
         {"bound_iterations", bound_iterations},
         {"bound_refinement_rounds", bound_refinement_rounds},
         {"exact_edges", exact_edges},
         {"routed_edges", routed_edges},
         {"legs", path.legs.size()},
         {"routed_legs", routed_legs},
         {"max_leg_waypoints", max_leg_waypoints},
         {"tsp", tsp.ToJson()}};
  return j;
}

namespace {

class EdgeStore {
 public:
  EdgeStore(const std::vector<View>& views, const LegPlanner& planner, bool dense)
      : n_(static_cast<int>(views.size())), planner_(planner) {
    for (const auto& v : views) {
      pos_.push_back(v.position);
      dir_.push_back(v.Direction());
    }
    if (dense) matrix_.assign(static_cast<size_t>(n_) * n_, 0.0f);
  }
  int n() const { return n_; }
  double Alpha(int i, int j) const { return std::acos(std::clamp(dir_[i].dot(dir_[j]), -1.0, 1.0)); }
  double Straight(int i, int j) const { return (pos_[i] - pos_[j]).norm(); }
  double Lower(int i, int j) const {
    if (i == j) return 0;
    auto it = exact_.find(Key(i, j));
    if (it != exact_.end()) return it->second;
    return EdgeCostLowerBound(Straight(i, j), Alpha(i, j));
  }
  bool Known(int i, int j) const { return i == j || exact_.count(Key(i, j)) > 0; }
  double Exact(int i, int j) {
    if (i == j) return 0;
    auto it = exact_.find(Key(i, j));
    if (it != exact_.end()) return it->second;
    const SafeLeg leg = planner_.Plan(pos_[i], pos_[j]);
    Insert(i, j, leg);
    return exact_[Key(i, j)];
  }
  // Computes the missing exact costs of `pairs` in parallel.
  void ComputeMany(std::vector<std::pair<int, int>> pairs, int threads, const char* label) {
    for (auto& p : pairs)
      if (p.first > p.second) std::swap(p.first, p.second);
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    pairs.erase(std::remove_if(pairs.begin(), pairs.end(),
                               [&](const std::pair<int, int>& p) { return Known(p.first, p.second); }),
                pairs.end());
    if (pairs.empty()) return;
    std::vector<SafeLeg> legs(pairs.size());
    Progress progress(label, pairs.size());
    ParallelFor(pairs.size(), threads, 64, [&](size_t b, size_t e) {
      for (size_t k = b; k < e; ++k) legs[k] = planner_.Plan(pos_[pairs[k].first], pos_[pairs[k].second]);
      progress.Add(e - b);
    });
    progress.Finish();
    for (size_t k = 0; k < pairs.size(); ++k) Insert(pairs[k].first, pairs[k].second, legs[k]);
  }
  // Dense matrix of Lower() (exact where known), rounded down to float so it never exceeds
  // the double cost.
  void FillMatrix(int threads) {
    ParallelFor(n_, threads, 16, [&](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i)
        for (int j = 0; j < n_; ++j) matrix_[i * n_ + j] = Down(Lower(static_cast<int>(i), j));
    });
  }
  const std::vector<float>& matrix() const { return matrix_; }
  size_t exact_count() const { return exact_.size(); }
  size_t routed_count() const { return routed_; }

 private:
  static uint64_t Key(int i, int j) {
    if (i > j) std::swap(i, j);
    return (static_cast<uint64_t>(i) << 32) | static_cast<uint32_t>(j);
  }
  static float Down(double x) {
    float f = static_cast<float>(x);
    if (static_cast<double>(f) > x) f = std::nextafter(f, -1e30f);
    return f;
  }
  void Insert(int i, int j, const SafeLeg& leg) {
    const double e = EdgeCost(leg.length_m, Alpha(i, j));
    if (!exact_.emplace(Key(i, j), e).second) return;
    if (!leg.straight) ++routed_;
    if (!matrix_.empty()) {
      matrix_[static_cast<size_t>(i) * n_ + j] = matrix_[static_cast<size_t>(j) * n_ + i] = Down(e);
    }
  }
  int n_;
  const LegPlanner& planner_;
  std::vector<Eigen::Vector3d> pos_, dir_;
  std::unordered_map<uint64_t, double> exact_;
  std::vector<float> matrix_;
  size_t routed_ = 0;
};

}  // namespace

TourResult PlanTour(const std::vector<View>& views, const SafeZone& zone,
                    const TourOptions& options, uint64_t seed, int threads) {
  OFFSITE_REQUIRE(options.Check(), "tour: bad options");
  TourResult r;
  const int n = static_cast<int>(views.size());
  r.path.closed = true;
  if (n == 0) return r;
  for (const auto& v : views)
    OFFSITE_REQUIRE(!zone.Contains(v.position),
                    "tour: view {} at ({:.2f}, {:.2f}, {:.2f}) lies in the no-fly zone", v.id,
                    v.position.x(), v.position.y(), v.position.z());
  const LegPlanner planner(zone, options.leg_rounds);
  const bool dense = n <= options.max_bound_nodes;
  EdgeStore store(views, planner, dense);

  // Neighbour candidates: the nearest views by straight distance, made exact in parallel.
  const Stopwatch t0;
  const int k = std::min(options.tsp.neighbours, n - 1);
  std::vector<std::vector<int>> neighbours(n);
  ParallelFor(n, threads, 16, [&](size_t b, size_t e) {
    std::vector<std::pair<double, int>> d;
    for (size_t i = b; i < e; ++i) {
      d.clear();
      for (int j = 0; j < n; ++j)
        if (j != static_cast<int>(i)) d.push_back({store.Straight(static_cast<int>(i), j), j});
      std::partial_sort(d.begin(), d.begin() + k, d.end());
      for (int m = 0; m < k; ++m) neighbours[i].push_back(d[m].second);
    }
  });
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < n; ++i)
    for (int j : neighbours[i]) pairs.push_back({i, j});
  store.ComputeMany(pairs, threads, "tour: safe-zone paths to neighbours");
  for (int i = 0; i < n; ++i)
    std::sort(neighbours[i].begin(), neighbours[i].end(), [&](int a, int b) {
      const double ca = store.Exact(i, a), cb = store.Exact(i, b);
      return ca < cb || (ca == cb && a < b);
    });
  r.edges_time_s = t0.ElapsedS();

  // TSP.
  const Stopwatch t1;
  TspProblem problem;
  problem.n = n;
  problem.cost = [&](int i, int j) { return store.Exact(i, j); };
  problem.cheap_cost = [&](int i, int j) { return store.Lower(i, j); };
  problem.neighbours = neighbours;
  r.tsp = SolveTsp(problem, options.tsp, seed);
  r.tour_cost = r.tsp.cost;
  r.tsp_time_s = t1.ElapsedS();

  // Held-Karp bound with exact-edge refinement.
  const Stopwatch t2;
  if (dense && n >= 2) {
    store.FillMatrix(threads);
    HeldKarpOptions hk = options.held_karp;
    std::vector<double> pi;
    double best = 0;
    for (int round = 0; round <= options.bound_refinements; ++round) {
      const HeldKarpResult b = HeldKarpBound(n, store.matrix(), r.tour_cost, hk, pi);
      r.bound_iterations += b.iterations;
      r.bound_refinement_rounds = round;
      best = std::max(best, b.bound);
      pi = b.pi;
      std::vector<std::pair<int, int>> missing;
      for (const auto& e : b.tree)
        if (!store.Known(e.first, e.second)) missing.push_back(e);
      if (missing.empty()) break;
      store.ComputeMany(missing, threads, "tour: exact edges of the 1-tree");
    }
    r.lower_bound = best;
    r.bound_computed = true;
    r.gap = best > 0 ? r.tour_cost / best - 1.0 : 0.0;
  }
  r.bound_time_s = t2.ElapsedS();

  // Legs with waypoints, in tour order (closed: the last leg returns to the start).
  const Stopwatch t3;
  const std::vector<int>& tour = r.tsp.tour;
  for (int i : tour) r.path.order.push_back(views[i].id);
  const size_t num_legs = n >= 2 ? tour.size() : 0;
  std::vector<SafeLeg> legs(num_legs);
  ParallelFor(num_legs, threads, 16, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i)
      legs[i] = planner.Plan(views[tour[i]].position, views[tour[(i + 1) % tour.size()]].position);
  });
  for (size_t i = 0; i < num_legs; ++i) {
    PathLeg leg;
    leg.from_view = views[tour[i]].id;
    leg.to_view = views[tour[(i + 1) % tour.size()]].id;
    leg.waypoints = legs[i].waypoints;
    leg.length_m = legs[i].length_m;
    r.length_m += leg.length_m;
    if (!legs[i].straight) ++r.routed_legs;
    r.max_leg_waypoints = std::max(r.max_leg_waypoints, leg.waypoints.size());
    r.path.legs.push_back(std::move(leg));
  }
  r.exact_edges = store.exact_count();
  r.routed_edges = store.routed_count();
  r.legs_time_s = t3.ElapsedS();
  return r;
}

}  // namespace offsite
