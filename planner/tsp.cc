#include "planner/tsp.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

#include "core/error.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/stopwatch.h"

namespace offsite {

bool TspOptions::Check() const {
  return neighbours >= 1 && or_opt_max_segment >= 1 && kicks_per_node >= 0 && max_kicks >= 0 &&
         time_limit_s >= 0;
}

TspOptions TspOptions::FromJson(const Json& j, const std::string& context, const TspOptions& d) {
  return ReadCheckedFields(j, context, d,
                           "needs neighbours >= 1, or_opt_max_segment >= 1, kicks >= 0, "
                           "time_limit_s >= 0");
}

Json TspOptions::ToJson() const { return WriteFields(*this); }

Json TspResult::ToJson() const {
  return Json{{"cost", cost},
              {"construction_cost", construction_cost},
              {"local_search_cost", local_search_cost},
              {"two_opt_moves", two_opt_moves},
              {"or_opt_moves", or_opt_moves},
              {"kicks", kicks},
              {"kicks_accepted", kicks_accepted},
              {"time_limited", time_limited}};
}

double TourCost(const std::vector<int>& tour, const std::function<double(int, int)>& cost) {
  double c = 0;
  for (size_t i = 0; i + 1 < tour.size(); ++i) c += cost(tour[i], tour[i + 1]);
  if (tour.size() > 2) c += cost(tour.back(), tour.front());
  else if (tour.size() == 2) c += cost(tour[1], tour[0]);
  return c;
}

double BruteForceTspCost(int n, const std::function<double(int, int)>& cost) {
  OFFSITE_CHECK(n >= 1 && n <= 11, "brute force TSP is for 1..11 nodes, got {}", n);
  if (n <= 1) return 0;
  std::vector<int> perm(n - 1);
  std::iota(perm.begin(), perm.end(), 1);
  double best = 1e300;
  do {
    if (n > 2 && perm.front() > perm.back()) continue;  // each cycle once per direction
    double c = cost(0, perm.front()) + cost(perm.back(), 0);
    for (size_t i = 0; i + 1 < perm.size(); ++i) c += cost(perm[i], perm[i + 1]);
    best = std::min(best, c);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

namespace {

class Tour {
 public:
  Tour(const TspProblem& p, std::vector<int> order) : p_(p), t_(std::move(order)), pos_(t_.size()) {
    Reindex();
  }
  int n() const { return static_cast<int>(t_.size()); }
  int Succ(int c) const { return t_[(pos_[c] + 1) % n()]; }
  int Pred(int c) const { return t_[(pos_[c] + n() - 1) % n()]; }
  int At(int i) const { return t_[((i % n()) + n()) % n()]; }
  int Pos(int c) const { return pos_[c]; }
  const std::vector<int>& order() const { return t_; }
  double C(int a, int b) const { return p_.cost(a, b); }

  // Reverses the tour path from city `from` to city `to` (following successors).
  void ReversePath(int from, int to) {
    int i = pos_[from], j = pos_[to];
    int len = (j - i + n()) % n() + 1;
    if (2 * len > n()) {  // reverse the complement instead (same cycle, other direction)
      const int ni = (j + 1) % n(), nj = (i + n() - 1) % n();
      i = ni;
      j = nj;
      len = n() - len;
    }
    for (int k = 0; k < len / 2; ++k) {
      const int a = (i + k) % n(), b = (j - k + n()) % n();
      std::swap(t_[a], t_[b]);
      pos_[t_[a]] = a;
      pos_[t_[b]] = b;
    }
  }

  // Moves the path s1..s2 (successor order) to between c and Succ(c), reversed if asked.
  void MoveSegment(int s1, int s2, int c, bool reversed) {
    std::vector<int> seg;
    for (int x = s1;; x = Succ(x)) {
      seg.push_back(x);
      if (x == s2) break;
    }
    if (reversed) std::reverse(seg.begin(), seg.end());
    std::vector<char> in_seg(n(), 0);
    for (int x : seg) in_seg[x] = 1;
    std::vector<int> out;
    out.reserve(n());
    const int start = Succ(s2);
    for (int x = start, k = 0; k < n(); ++k, x = Succ(x)) {
      if (in_seg[x]) continue;
      out.push_back(x);
      if (x == c) out.insert(out.end(), seg.begin(), seg.end());
    }
    t_ = std::move(out);
    Reindex();
  }

  // Swaps the adjacent paths [p1+1 .. p2] and [p2+1 .. p3] (positions relative to p1).
  void SwapSegments(int p1, int len1, int len2) {
    std::vector<int> out;
    out.reserve(n());
    out.push_back(At(p1));
    for (int k = 0; k < len2; ++k) out.push_back(At(p1 + 1 + len1 + k));
    for (int k = 0; k < len1; ++k) out.push_back(At(p1 + 1 + k));
    for (int k = 1 + len1 + len2; k < n(); ++k) out.push_back(At(p1 + k));
    t_ = std::move(out);
    Reindex();
  }

  void Assign(const std::vector<int>& order) {
    t_ = order;
    Reindex();
  }

 private:
  void Reindex() {
    pos_.resize(t_.size());
    for (int i = 0; i < n(); ++i) pos_[t_[i]] = i;
  }
  const TspProblem& p_;
  std::vector<int> t_, pos_;
};

std::vector<int> GreedyEdgeTour(const TspProblem& p) {
  const int n = p.n;
  struct Edge {
    double c;
    int a, b;
  };
  std::vector<Edge> edges;
  for (int a = 0; a < n; ++a)
    for (int b : p.neighbours[a])
      if (a < b || std::find(p.neighbours[b].begin(), p.neighbours[b].end(), a) == p.neighbours[b].end())
        edges.push_back({p.cheap_cost(a, b), std::min(a, b), std::max(a, b)});
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return x.c < y.c || (x.c == y.c && (x.a < y.a || (x.a == y.a && x.b < y.b)));
  });
  std::vector<int> parent(n), deg(n, 0);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<std::vector<int>> adj(n);
  int added = 0;
  for (const Edge& e : edges) {
    if (added == n - 1) break;
    if (e.a == e.b || deg[e.a] >= 2 || deg[e.b] >= 2) continue;
    const int ra = find(e.a), rb = find(e.b);
    if (ra == rb) continue;
    parent[ra] = rb;
    ++deg[e.a];
    ++deg[e.b];
    adj[e.a].push_back(e.b);
    adj[e.b].push_back(e.a);
    ++added;
  }
  // Join the fragments: walk one, then jump to the nearest free end of another.
  std::vector<char> visited(n, 0);
  std::vector<int> tour;
  tour.reserve(n);
  auto walk_from = [&](int start) {
    int prev = -1, cur = start;
    while (cur != -1) {
      visited[cur] = 1;
      tour.push_back(cur);
      int next = -1;
      for (int x : adj[cur])
        if (x != prev && !visited[x]) next = x;
      prev = cur;
      cur = next;
    }
  };
  std::vector<int> ends;
  for (int i = 0; i < n; ++i)
    if (deg[i] < 2) ends.push_back(i);
  int start = ends.empty() ? 0 : ends.front();
  walk_from(start);
  while (static_cast<int>(tour.size()) < n) {
    const int last = tour.back();
    int best = -1;
    double best_c = 1e300;
    for (int e : ends) {
      if (visited[e]) continue;
      const double c = p.cheap_cost(last, e);
      if (c < best_c) {
        best_c = c;
        best = e;
      }
    }
    OFFSITE_CHECK(best >= 0, "greedy TSP construction lost a fragment");
    walk_from(best);
  }
  return tour;
}

class LocalSearch {
 public:
  LocalSearch(const TspProblem& p, const TspOptions& o, Tour* tour, TspResult* stats)
      : p_(p), o_(o), t_(*tour), stats_(*stats), queued_(p.n, 0) {}

  void Push(int c) {
    if (!queued_[c]) {
      queued_[c] = 1;
      queue_.push_back(c);
    }
  }
  // Runs until no queued node improves. Returns the total change of cost (<= 0).
  double Run() {
    double change = 0;
    while (!queue_.empty()) {
      const int a = queue_.front();
      queue_.pop_front();
      queued_[a] = 0;
      double d = 0;
      if (TryTwoOpt(a, &d) || TryOrOpt(a, &d)) {
        change += d;
        Push(a);
      }
    }
    return change;
  }

 private:
  static constexpr double kEps = 1e-10;

  bool TryTwoOpt(int a, double* delta) {
    if (t_.n() < 4) return false;
    for (int dir = 0; dir < 2; ++dir) {
      const int b = dir == 0 ? t_.Succ(a) : t_.Pred(a);
      const double cab = t_.C(a, b);
      for (int c : p_.neighbours[a]) {
        const double cac = t_.C(a, c);
        if (cac >= cab - kEps) break;
        const int d = dir == 0 ? t_.Succ(c) : t_.Pred(c);
        if (c == b || d == a) continue;
        // Screen with the cheap lower bound first: only a move that might improve pays for
        // the exact cost of its new edge (b, d).
        const double ccd = t_.C(c, d);
        if (cac + p_.cheap_cost(b, d) - cab - ccd >= -kEps) continue;
        const double g = cac + t_.C(b, d) - cab - ccd;
        if (g < -kEps) {
          if (dir == 0) t_.ReversePath(b, c);  // a b ... c d -> a c ... b d
          else t_.ReversePath(c, b);           // d c ... b a -> d b ... c a
          Push(b);
          Push(c);
          Push(d);
          ++stats_.two_opt_moves;
          *delta = g;
          return true;
        }
      }
    }
    return false;
  }

  bool TryOrOpt(int a, double* delta) {
    const int n = t_.n();
    if (n < 5) return false;
    for (int len = 1; len <= o_.or_opt_max_segment && len <= n - 3; ++len) {
      const int s1 = a;
      const int s2 = t_.At(t_.Pos(a) + len - 1);
      const int pr = t_.Pred(s1), nx = t_.Succ(s2);
      const double removed = t_.C(pr, s1) + t_.C(s2, nx) - t_.C(pr, nx);
      if (removed <= kEps) continue;
      auto in_seg = [&](int x) { return (t_.Pos(x) - t_.Pos(s1) + n) % n < len; };
      for (int end = 0; end < 2; ++end) {
        const int s = end == 0 ? s1 : s2;
        for (int c : p_.neighbours[s]) {
          if (t_.C(s, c) >= removed - kEps) break;
          if (in_seg(c)) continue;
          for (int side = 0; side < 2; ++side) {
            // Insertion edge (x, y) with y = Succ(x), c being one of its ends.
            const int x = side == 0 ? c : t_.Pred(c);
            const int y = t_.Succ(x);
            if (in_seg(x) || in_seg(y)) continue;
            const double base = t_.C(x, y);
            const double fwd_lb = p_.cheap_cost(x, s1) + p_.cheap_cost(s2, y);
            const double rev_lb = p_.cheap_cost(x, s2) + p_.cheap_cost(s1, y);
            if (std::min(fwd_lb, rev_lb) - base - removed >= -kEps) continue;
            const double fwd = t_.C(x, s1) + t_.C(s2, y) - base;  // x s1..s2 y
            const double rev = t_.C(x, s2) + t_.C(s1, y) - base;  // x s2..s1 y
            const bool use_rev = rev < fwd;
            const double g = std::min(fwd, rev) - removed;
            if (g < -kEps) {
              t_.MoveSegment(s1, s2, x, use_rev);
              Push(pr);
              Push(nx);
              Push(x);
              Push(y);
              Push(s1);
              Push(s2);
              ++stats_.or_opt_moves;
              *delta = g;
              return true;
            }
          }
        }
      }
    }
    return false;
  }

  const TspProblem& p_;
  const TspOptions& o_;
  Tour& t_;
  TspResult& stats_;
  std::vector<char> queued_;
  std::deque<int> queue_;
};

}  // namespace

TspResult SolveTsp(const TspProblem& p, const TspOptions& o, uint64_t seed) {
  OFFSITE_REQUIRE(o.Check(), "TSP: bad options");
  OFFSITE_CHECK(p.n >= 0 && static_cast<int>(p.neighbours.size()) == p.n,
                "TSP: {} neighbour lists for {} nodes", p.neighbours.size(), p.n);
  const Stopwatch start;
  auto elapsed = [&] {
    return start.ElapsedS();
  };
  TspResult r;
  if (p.n <= 3) {
    for (int i = 0; i < p.n; ++i) r.tour.push_back(i);
    r.cost = r.construction_cost = r.local_search_cost = TourCost(r.tour, p.cost);
    return r;
  }
  Tour tour(p, GreedyEdgeTour(p));
  r.construction_cost = TourCost(tour.order(), p.cost);
  LocalSearch ls(p, o, &tour, &r);
  for (int c : tour.order()) ls.Push(c);
  double cost = r.construction_cost + ls.Run();
  r.local_search_cost = cost;
  // Iterated local search with segment swaps (a double bridge local to a window).
  std::vector<int> best = tour.order();
  double best_cost = cost;
  Random rng(seed);
  const int n = p.n;
  const size_t kicks =
      std::min<size_t>(static_cast<size_t>(o.kicks_per_node) * n, static_cast<size_t>(o.max_kicks));
  const int window = std::max(1, std::min(n / 3 - 1, 10));
  Progress progress("TSP: iterated local search", kicks);
  for (size_t k = 0; k < kicks && n >= 8; ++k) {
    if ((k & 255) == 0) progress.Add(std::min<size_t>(256, kicks - k));
    if ((k & 63) == 0 && elapsed() > o.time_limit_s) {
      r.time_limited = true;
      break;
    }
    ++r.kicks;
    const int p1 = rng.UniformInt(0, n - 1);
    const int len1 = rng.UniformInt(1, window), len2 = rng.UniformInt(1, window);
    if (1 + len1 + len2 >= n) continue;
    const int a = tour.At(p1), b = tour.At(p1 + 1), c = tour.At(p1 + len1), d = tour.At(p1 + len1 + 1);
    const int e = tour.At(p1 + len1 + len2), f = tour.At(p1 + len1 + len2 + 1);
    // a [b..c] [d..e] f -> a [d..e] [b..c] f
    const double delta = p.cost(a, d) + p.cost(e, b) + p.cost(c, f) - p.cost(a, b) -
                         p.cost(c, d) - p.cost(e, f);
    tour.SwapSegments(p1, len1, len2);
    for (int x : {a, b, c, d, e, f}) ls.Push(x);
    const double after = best_cost + delta + ls.Run();
    if (after < best_cost - 1e-9) {
      best_cost = after;
      best = tour.order();
      ++r.kicks_accepted;
    } else {
      tour.Assign(best);
    }
  }
  progress.Finish();
  // Rotate so the tour starts at node 0 (a closed tour has no natural start).
  auto it = std::find(best.begin(), best.end(), 0);
  std::rotate(best.begin(), it, best.end());
  r.tour = best;
  r.cost = TourCost(best, p.cost);
  r.time_s = elapsed();
  return r;
}

}  // namespace offsite
