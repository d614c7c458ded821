#include "planner/view_similarity.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "planner/grid_key.h"

namespace offsite {

double ViewSimilarity(const Eigen::Vector3d& pi, const Eigen::Vector3d& di,
                      const Eigen::Vector3d& pj, const Eigen::Vector3d& dj, double eps_m) {
  return di.dot(dj) / ((pi - pj).norm() + eps_m);
}

uint64_t ViewSimilarityIndex::Key(int64_t x, int64_t y, int64_t z) { return GridKey(x, y, z); }

ViewSimilarityIndex::ViewSimilarityIndex(const std::vector<View>& views, double cell_m,
                                         double max_radius_m, double eps_m)
    : cell_m_(cell_m), max_radius_m_(max_radius_m), eps_m_(eps_m) {
  OFFSITE_REQUIRE(cell_m > 0 && max_radius_m > 0 && eps_m > 0,
                  "support sets: cell, radius and eps must be positive");
  for (uint32_t v = 0; v < views.size(); ++v) {
    pos_.push_back(views[v].position);
    dir_.push_back(views[v].Direction());
    const Eigen::Vector3i c = GridCell(views[v].position, 1.0 / cell_m_);
    cells_[Key(c.x(), c.y(), c.z())].push_back(v);
    lo_ = v == 0 ? c : lo_.cwiseMin(c);
    hi_ = v == 0 ? c : hi_.cwiseMax(c);
  }
}

std::vector<uint32_t> ViewSimilarityIndex::MostSimilar(
    uint32_t i, size_t k, const std::function<bool(uint32_t)>& accept) const {
  struct Cand {
    double g;
    uint32_t v;
    bool operator<(const Cand& o) const { return g > o.g || (g == o.g && v < o.v); }
  };
  std::vector<Cand> best;  // sorted, at most k
  const Eigen::Vector3i c = GridCell(pos_[i], 1.0 / cell_m_);
  // Rings stop at the radius or at the farthest occupied cell, whichever is nearer, and each
  // ring is clipped to the occupied cells' box: a radius far beyond the scene costs nothing.
  const Eigen::Vector3i below = c - lo_, above = hi_ - c;
  const int occupied_ring = std::max(below.maxCoeff(), above.maxCoeff());
  const double rings = std::min(std::ceil(max_radius_m_ / cell_m_) + 1.0,
                                static_cast<double>(occupied_ring));
  const int max_ring = static_cast<int>(rings);
  for (int r = 0; r <= max_ring; ++r) {
    for (int dx = std::max(-r, -below.x()); dx <= std::min(r, above.x()); ++dx)
      for (int dy = std::max(-r, -below.y()); dy <= std::min(r, above.y()); ++dy)
        for (int dz = std::max(-r, -below.z()); dz <= std::min(r, above.z()); ++dz) {
          if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;  // shell only
          auto it = cells_.find(Key(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it == cells_.end()) continue;
          for (uint32_t j : it->second) {
            if (j == i) continue;
            const double dot = dir_[i].dot(dir_[j]);
            if (dot <= 0) continue;
            const double dist = (pos_[i] - pos_[j]).norm();
            if (dist > max_radius_m_) continue;
            if (!accept(j)) continue;
            const Cand cand{dot / (dist + eps_m_), j};
            if (best.size() == k && !(cand < best.back())) continue;
            best.insert(std::upper_bound(best.begin(), best.end(), cand), cand);
            if (best.size() > k) best.pop_back();
          }
        }
    // Every view in a ring beyond r is at least r * cell away, so g <= 1 / (r cell + eps).
    if (best.size() == k && best.back().g > 1.0 / (r * cell_m_ + eps_m_)) break;
  }
  std::vector<uint32_t> out;
  for (const auto& b : best) out.push_back(b.v);
  return out;
}

}  // namespace offsite
