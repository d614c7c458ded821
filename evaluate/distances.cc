#include "evaluate/distances.h"

#include <nanoflann.hpp>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/progress.h"
#include "core/parallel.h"

namespace offsite {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct PointsAdaptor {
  const std::vector<Eigen::Vector3d>* points;
  size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return (*points)[i][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

// The single nearest neighbour within a squared radius (nanoflann's result-set concept).
class NearestResult {
 public:
  explicit NearestResult(double radius_sq) : worst_sq_(radius_sq) {}
  bool addPoint(double dist_sq, uint32_t index) {
    if (dist_sq < worst_sq_) {
      worst_sq_ = dist_sq;
      index_ = index;
      found_ = true;
    }
    return true;  // keep searching
  }
  double worstDist() const { return worst_sq_; }
  bool full() const { return found_; }
  bool found() const { return found_; }
  double dist_sq() const { return worst_sq_; }

 private:
  double worst_sq_;
  uint32_t index_ = 0;
  bool found_ = false;
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<double, PointsAdaptor, double, uint32_t>, PointsAdaptor, 3,
    uint32_t>;

}  // namespace

std::vector<double> SurfaceDistances(const RayCaster& surface,
                                     const std::vector<Eigen::Vector3d>& queries,
                                     double max_distance_m, double first_radius_m, int threads,
                                     const std::string& progress_label,
                                     std::vector<int32_t>* closest_triangles) {
  std::vector<double> out(queries.size(), kInf);
  if (closest_triangles) closest_triangles->assign(queries.size(), -1);
  const double limit = max_distance_m > 0 ? max_distance_m : kInf;
  const double r0 = std::min(limit, first_radius_m > 0 ? first_radius_m : limit);
  Progress progress(progress_label, queries.size());
  ParallelFor(queries.size(), threads, 4096, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      double r = r0;
      while (true) {
        const ClosestPoint c = surface.Closest(queries[i], r);
        if (c.triangle >= 0) {
          out[i] = c.distance;
          if (closest_triangles) (*closest_triangles)[i] = c.triangle;
          break;
        }
        if (r >= limit) break;  // nothing within the search limit: no neighbour
        r = r * 8 > 1e15 ? limit : std::min(limit, r * 8);
      }
    }
    progress.Add(e - b);
  });
  progress.Finish();
  return out;
}

struct PointIndex::Impl {
  PointsAdaptor adaptor;
  std::unique_ptr<KdTree> tree;
};

PointIndex::PointIndex(const std::vector<Eigen::Vector3d>& points) : impl_(std::make_unique<Impl>()) {
  impl_->adaptor.points = &points;
  if (points.empty()) return;
  OFFSITE_CHECK(points.size() < std::numeric_limits<uint32_t>::max(),
                "too many points for the kd-tree ({})", points.size());
  impl_->tree = std::make_unique<KdTree>(3, impl_->adaptor,
                                         nanoflann::KDTreeSingleIndexAdaptorParams(16));
}

PointIndex::~PointIndex() = default;

double PointIndex::NearestDistance(const Eigen::Vector3d& q, double max_distance_m) const {
  if (!impl_->tree) return kInf;
  NearestResult result(max_distance_m > 0 ? max_distance_m * max_distance_m : kInf);
  impl_->tree->findNeighbors(result, q.data(), nanoflann::SearchParams());
  return result.found() ? std::sqrt(result.dist_sq()) : kInf;
}

std::vector<double> PointIndex::NearestDistances(const std::vector<Eigen::Vector3d>& queries,
                                                 double max_distance_m, int threads,
                                                 const std::string& progress_label) const {
  std::vector<double> out(queries.size(), kInf);
  Progress progress(progress_label, queries.size());
  ParallelFor(queries.size(), threads, 4096, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) out[i] = NearestDistance(queries[i], max_distance_m);
    progress.Add(e - b);
  });
  progress.Finish();
  return out;
}

}  // namespace offsite
