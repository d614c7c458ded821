// A 64-bit key for a cell of a sparse 3D grid (21 bits per axis, wrapping), shared by the
// planner's spatial hashes.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>

namespace offsite {

inline uint64_t GridKey(int64_t x, int64_t y, int64_t z) {
  const uint64_t m = (1ULL << 21) - 1;
  return ((static_cast<uint64_t>(x) & m) << 42) | ((static_cast<uint64_t>(y) & m) << 21) |
         (static_cast<uint64_t>(z) & m);
}

inline Eigen::Vector3i GridCell(const Eigen::Vector3d& p, double inv_cell) {
  return Eigen::Vector3i(static_cast<int>(std::floor(p.x() * inv_cell)),
                         static_cast<int>(std::floor(p.y() * inv_cell)),
                         static_cast<int>(std::floor(p.z() * inv_cell)));
}

}  // namespace offsite
