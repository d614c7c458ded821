#include "planner/tsp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/camera.h"
#include "core/random.h"
#include "planner/held_karp.h"
#include "planner/tour.h"

namespace offsite {
namespace {

struct Instance {
  int n;
  std::vector<double> c;
  double operator()(int i, int j) const { return c[static_cast<size_t>(i) * n + j]; }
};

// Random instances of three kinds: Euclidean, Euclidean with the paper's edge cost, and
// arbitrary symmetric costs (no triangle inequality).
Instance RandomInstance(int n, int kind, Random* rng) {
  std::vector<Eigen::Vector3d> p(n), d(n);
  for (int i = 0; i < n; ++i) {
    p[i] = Eigen::Vector3d(rng->Uniform(0, 100), rng->Uniform(0, 100), rng->Uniform(20, 40));
    d[i] = Eigen::Vector3d(rng->Normal(), rng->Normal(), rng->Normal()).normalized();
  }
  Instance inst{n, std::vector<double>(static_cast<size_t>(n) * n, 0.0)};
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double c;
      if (kind == 0) c = (p[i] - p[j]).norm();
      else if (kind == 1) c = EdgeCost((p[i] - p[j]).norm(), std::acos(std::clamp(d[i].dot(d[j]), -1.0, 1.0)));
      else c = rng->Uniform(1, 100);
      inst.c[static_cast<size_t>(i) * n + j] = inst.c[static_cast<size_t>(j) * n + i] = c;
    }
  return inst;
}

TspProblem Problem(const Instance& inst, int k) {
  TspProblem p;
  p.n = inst.n;
  p.cost = [&inst](int i, int j) { return inst(i, j); };
  p.cheap_cost = p.cost;
  p.neighbours.resize(inst.n);
  for (int i = 0; i < inst.n; ++i) {
    for (int j = 0; j < inst.n; ++j)
      if (j != i) p.neighbours[i].push_back(j);
    std::sort(p.neighbours[i].begin(), p.neighbours[i].end(),
              [&](int a, int b) { return inst(i, a) < inst(i, b); });
    p.neighbours[i].resize(std::min<size_t>(k, p.neighbours[i].size()));
  }
  return p;
}

std::vector<float> Matrix(const Instance& inst) {
  std::vector<float> m(inst.c.size());
  for (size_t i = 0; i < m.size(); ++i) {
    float f = static_cast<float>(inst.c[i]);
    if (f > inst.c[i]) f = std::nextafter(f, -1e30f);
    m[i] = f;
  }
  return m;
}

TEST(Tsp, WithinOnePercentOfBruteForceOnSmallInstances) {
  Random rng(2024);
  int trials = 0, exact = 0;
  for (int n = 4; n <= 10; ++n) {
    for (int kind = 0; kind < 3; ++kind) {
      for (int rep = 0; rep < 4; ++rep) {
        const Instance inst = RandomInstance(n, kind, &rng);
        const TspProblem p = Problem(inst, 8);
        const TspResult r = SolveTsp(p, TspOptions(), 17 + rep);
        ASSERT_EQ(static_cast<int>(r.tour.size()), n);
        std::vector<int> sorted = r.tour;
        std::sort(sorted.begin(), sorted.end());
        for (int i = 0; i < n; ++i) ASSERT_EQ(sorted[i], i);  // a permutation
        EXPECT_NEAR(r.cost, TourCost(r.tour, p.cost), 1e-9);
        const double opt = BruteForceTspCost(n, p.cost);
        EXPECT_LE(r.cost, opt * 1.01 + 1e-9) << "n=" << n << " kind=" << kind << " rep=" << rep;
        ++trials;
        exact += r.cost <= opt + 1e-9;
        // The Held-Karp bound is a lower bound, and close on these.
        const HeldKarpResult b = HeldKarpBound(n, Matrix(inst), r.cost, HeldKarpOptions());
        EXPECT_LE(b.bound, opt + 1e-6);
        if (kind == 0) {
          EXPECT_GE(b.bound, 0.9 * opt);
        }
      }
    }
  }
  EXPECT_GE(exact, trials * 9 / 10);
}

TEST(Tsp, LargerEuclideanInstanceNearItsBound) {
  Random rng(5);
  const Instance inst = RandomInstance(300, 0, &rng);
  const TspProblem p = Problem(inst, 12);
  const TspResult r = SolveTsp(p, TspOptions(), 1);
  const HeldKarpResult b = HeldKarpBound(300, Matrix(inst), r.cost, HeldKarpOptions());
  EXPECT_LE(b.bound, r.cost);
  EXPECT_LT(r.cost / b.bound - 1, 0.05);  // within 5% of the Held-Karp bound
  // Same seed, same tour.
  EXPECT_EQ(SolveTsp(p, TspOptions(), 1).tour, r.tour);
}

TEST(Tsp, EdgeCostAndItsLowerBound) {
  EXPECT_NEAR(EdgeCost(10, 0), 10, 1e-12);
  EXPECT_NEAR(EdgeCost(10, kPi), 10 * std::exp(kPi / 10), 1e-12);
  // The lower bound never exceeds e(l) for any l >= the straight distance.
  for (double d : {0.05, 0.5, 1.0, 2.0, 3.0, 10.0})
    for (double a : {0.0, 0.05, 0.5, 1.5, 3.0}) {
      const double lb = EdgeCostLowerBound(d, a);
      for (double l = d; l < d + 50; l += 0.01) ASSERT_LE(lb, EdgeCost(l, a) + 1e-12) << d << " " << a;
    }
}

}  // namespace
}  // namespace offsite
