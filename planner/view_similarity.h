// Support sets for reconstructability maximisation (paper Sec. 4.2, Eq. 8): the k candidate
// views most similar to a selected view by g(v_i, v_j) = (o_i . o_j) / (|v_i v_j| + eps).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <unordered_map>
#include <vector>

#include "core/plan_io.h"

namespace offsite {

double ViewSimilarity(const Eigen::Vector3d& pos_i, const Eigen::Vector3d& dir_i,
                      const Eigen::Vector3d& pos_j, const Eigen::Vector3d& dir_j, double eps_m);

class ViewSimilarityIndex {
 public:
  // cell_m: grid cell size; max_radius_m: candidates farther than this are never returned.
  ViewSimilarityIndex(const std::vector<View>& views, double cell_m, double max_radius_m,
                      double eps_m);
  // Up to k views j != i with accept(j) true and o_i . o_j > 0, by decreasing g (ties: lower
  // index first). Exact within max_radius_m.
  std::vector<uint32_t> MostSimilar(uint32_t i, size_t k,
                                    const std::function<bool(uint32_t)>& accept) const;

 private:
  static uint64_t Key(int64_t x, int64_t y, int64_t z);
  std::vector<Eigen::Vector3d> pos_, dir_;
  double cell_m_, max_radius_m_, eps_m_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
  Eigen::Vector3i lo_ = Eigen::Vector3i::Zero(), hi_ = Eigen::Vector3i::Zero();  // occupied cells
};

}  // namespace offsite
