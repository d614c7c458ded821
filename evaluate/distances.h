// Exact distance queries for the evaluator: point to triangle surface (core RayCaster,
// Embree's point query, double-precision closest point) and point to nearest point
// (nanoflann kd-tree, double precision). Both run in parallel over the queries.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "core/ray_caster.h"

namespace offsite {

// Distance from every query to the closest point of `surface`, metres. With
// max_distance_m > 0 a query farther than that gets +inf ("no neighbour"). Searches
// start within first_radius_m and widen by 8x until a surface is found (exact at each
// step: a hit within the radius is the true closest point). With `closest_triangles`, the
// index of the closest triangle of each query is stored there too (-1: no neighbour).
std::vector<double> SurfaceDistances(const RayCaster& surface,
                                     const std::vector<Eigen::Vector3d>& queries,
                                     double max_distance_m, double first_radius_m, int threads,
                                     const std::string& progress_label,
                                     std::vector<int32_t>* closest_triangles = nullptr);

// An exact nearest-neighbour index over a point set (which must outlive the index).
class PointIndex {
 public:
  explicit PointIndex(const std::vector<Eigen::Vector3d>& points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  // Distance to the nearest indexed point, metres; +inf when none lies within
  // max_distance_m (> 0), or when the index is empty.
  double NearestDistance(const Eigen::Vector3d& query, double max_distance_m = 0) const;

  // NearestDistance for every query, in parallel.
  std::vector<double> NearestDistances(const std::vector<Eigen::Vector3d>& queries,
                                       double max_distance_m, int threads,
                                       const std::string& progress_label) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace offsite
