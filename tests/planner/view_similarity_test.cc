// Support sets (paper Eq. 8): ViewSimilarityIndex::MostSimilar against a brute-force scan
// of every view, with a radius inside the scene and one far beyond it.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "planner/view_similarity.h"

namespace offsite {
namespace {

std::vector<View> RandomViews(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-100, 100), height(10, 80), yaw(-3.14, 3.14),
      pitch(-1.5, 0);
  std::vector<View> views(n);
  for (int i = 0; i < n; ++i) {
    views[i].id = i;
    views[i].position = Eigen::Vector3d(pos(rng), pos(rng), height(rng));
    views[i].yaw_rad = yaw(rng);
    views[i].pitch_rad = pitch(rng);
  }
  return views;
}

// The k best by g among accepted views within the radius with o_i . o_j > 0 (ties: lower
// index first), by scanning them all.
std::vector<uint32_t> BruteForce(const std::vector<View>& views, uint32_t i, size_t k,
                                 double radius_m, double eps_m,
                                 const std::function<bool(uint32_t)>& accept) {
  std::vector<std::pair<double, uint32_t>> all;
  for (uint32_t j = 0; j < views.size(); ++j) {
    if (j == i || !accept(j)) continue;
    const double dot = views[i].Direction().dot(views[j].Direction());
    const double dist = (views[i].position - views[j].position).norm();
    if (dot <= 0 || dist > radius_m) continue;
    all.emplace_back(ViewSimilarity(views[i].position, views[i].Direction(), views[j].position,
                                    views[j].Direction(), eps_m),
                     j);
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  std::vector<uint32_t> out;
  for (size_t m = 0; m < all.size() && m < k; ++m) out.push_back(all[m].second);
  return out;
}

TEST(ViewSimilarityIndex, MostSimilarIsTheBruteForceTopK) {
  const std::vector<View> views = RandomViews(300, 7);
  const double eps = 1.0;
  auto odd_only = [](uint32_t j) { return j % 2 == 1; };
  auto all = [](uint32_t) { return true; };
  // 40 m: a radius inside the scene; 1e7 m: far beyond it, so that the rings must stop at
  // the occupied cells (before, a radius this large meant 10^6 rings of cells to visit).
  for (double radius : {40.0, 1e7}) {
    const ViewSimilarityIndex index(views, 5.0, radius, eps);
    for (uint32_t i : {0u, 17u, 123u, 299u})
      for (size_t k : {1u, 8u, 64u, 400u}) {
        EXPECT_EQ(index.MostSimilar(i, k, all), BruteForce(views, i, k, radius, eps, all))
            << "radius " << radius << " view " << i << " k " << k;
        EXPECT_EQ(index.MostSimilar(i, k, odd_only),
                  BruteForce(views, i, k, radius, eps, odd_only))
            << "radius " << radius << " view " << i << " k " << k << " (odd only)";
      }
  }
  // k beyond the views within reach returns all of them.
  const ViewSimilarityIndex far(views, 5.0, 1e7, eps);
  EXPECT_EQ(far.MostSimilar(5, 1000, all).size(), BruteForce(views, 5, 1000, 1e7, eps, all).size());
}

}  // namespace
}  // namespace offsite
