// Ray casting and closest-point queries on a triangle mesh: an RAII wrapper of Embree 3.
// Queries are thread-safe once the caster is built.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <vector>

#include "core/mesh.h"

namespace offsite {

struct RayHit {
  bool hit = false;
  double t = 0;           // distance along the (unit) direction, metres
  int32_t triangle = -1;  // index into the mesh's triangles
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // geometric unit normal (winding)
  double u = 0, v = 0;    // barycentrics of vertices 1 and 2
};

struct ClosestPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double distance = 0;  // metres
  int32_t triangle = -1;
};

class RayCaster {
 public:
  // Builds a BVH over `mesh` (copied into Embree buffers; the mesh need not outlive it).
  explicit RayCaster(const TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // First hit along origin + t * dir with t in [t_min, t_max]; dir need not be unit.
  RayHit Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                   double t_min = 0.0, double t_max = 1e30) const;
  // True when anything lies on origin + t * dir for t in [t_min, t_max].
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min = 0.0,
                double t_max = 1e30) const;
  // True when the open segment a -> b (shrunk by `margin_m` at both ends) hits the mesh.
  bool SegmentBlocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      double margin_m = 1e-3) const;
  // Closest point on the surface within max_distance_m (distance = inf, triangle = -1 if none).
  ClosestPoint Closest(const Eigen::Vector3d& p, double max_distance_m = 1e30) const;

  size_t num_triangles() const;

  struct Impl;  // Embree state; public only so the point-query callback can name it

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace offsite
