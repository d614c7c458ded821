#include "planner/surface_sampling.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/camera.h"
#include "core/error.h"
#include "core/random.h"
#include "planner/grid_key.h"

namespace offsite {

bool SamplingOptions::Check() const {
  return overlap_ratio >= 0 && overlap_ratio < 1 && oversampling >= 1 &&
         std::isfinite(oversampling);
}

SamplingOptions SamplingOptions::FromJson(const Json& j, const std::string& context,
                                          const SamplingOptions& defaults) {
  return ReadCheckedFields(j, context, defaults,
                           "needs 0 <= overlap_ratio < 1 and oversampling >= 1");
}

Json SamplingOptions::ToJson() const { return WriteFields(*this); }

Json SamplingResult::ToJson() const {
  return Json{{"samples", samples.size()},
              {"disk_diameter_m", disk_diameter_m},
              {"surface_area_m2", surface_area_m2},
              {"monte_carlo_points", monte_carlo_points},
              {"wall", wall_samples},
              {"roof", roof_samples},
              {"ground", ground_samples}};
}

double ProjectedFootprintM(double view_distance_m, double horizontal_fov_rad) {
  return 2.0 * view_distance_m * std::tan(0.5 * horizontal_fov_rad);
}

namespace {

// A sparse 3D grid of kept sample indices, cell size = the disk diameter, so a conflict
// can only sit in the 27 cells around a point.
class SpacingGrid {
 public:
  explicit SpacingGrid(double cell_m) : inv_cell_(1.0 / cell_m) {}
  static uint64_t Key(int64_t x, int64_t y, int64_t z) { return GridKey(x, y, z); }
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const { return GridCell(p, inv_cell_); }
  bool Conflicts(const Eigen::Vector3d& p, double min_dist_sq,
                 const std::vector<SurfaceSample>& kept) const {
    const Eigen::Vector3i c = Cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(Key(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it == cells_.end()) continue;
          for (int idx : it->second)
            if ((kept[idx].position - p).squaredNorm() < min_dist_sq) return true;
        }
    return false;
  }
  void Insert(const Eigen::Vector3d& p, int idx) {
    const Eigen::Vector3i c = Cell(p);
    cells_[Key(c.x(), c.y(), c.z())].push_back(idx);
  }

 private:
  double inv_cell_;
  std::unordered_map<uint64_t, std::vector<int>> cells_;
};

}  // namespace

SamplingResult PoissonDiskSample(const TriangleMesh& mesh, double disk_diameter_m, uint64_t seed,
                                 const SamplingOptions& options) {
  OFFSITE_REQUIRE(disk_diameter_m > 0 && std::isfinite(disk_diameter_m),
                  "Poisson-disk sampling: disk diameter must be positive, got {}", disk_diameter_m);
  OFFSITE_REQUIRE(options.Check(), "Poisson-disk sampling: bad options");
  OFFSITE_REQUIRE(!mesh.empty(), "Poisson-disk sampling: the proxy surface has no triangles");
  SamplingResult result;
  result.disk_diameter_m = disk_diameter_m;

  // Area-weighted triangle table (degenerate triangles carry no weight).
  std::vector<double> cdf(mesh.num_triangles());
  double area = 0;
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    area += mesh.TriangleArea(t);
    cdf[t] = area;
  }
  OFFSITE_REQUIRE(area > 0, "Poisson-disk sampling: the proxy surface has zero area");
  result.surface_area_m2 = area;
  const double disk_area = 0.25 * kPi * disk_diameter_m * disk_diameter_m;
  const double wanted = options.oversampling * area / disk_area;
  OFFSITE_REQUIRE(wanted < 2e8,
                  "Poisson-disk sampling: {:.3g} Monte Carlo points for {:.0f} m2 at D_disk = "
                  "{:.3f} m is too many; use a larger view distance",
                  wanted, area, disk_diameter_m);
  const size_t num_mc = std::max<size_t>(1, static_cast<size_t>(std::ceil(wanted)));
  result.monte_carlo_points = num_mc;

  Random rng(seed);
  SpacingGrid grid(disk_diameter_m);
  const double min_dist_sq = disk_diameter_m * disk_diameter_m;
  const bool has_labels = mesh.triangle_labels.size() == mesh.num_triangles();
  const bool has_ids = mesh.triangle_building_ids.size() == mesh.num_triangles();
  // Dart throwing in generation order: the Monte Carlo points are already in random order.
  for (size_t i = 0; i < num_mc; ++i) {
    const double u = rng.Uniform() * area;
    const size_t t = std::min<size_t>(
        std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin(), mesh.num_triangles() - 1);
    double r1 = std::sqrt(rng.Uniform()), r2 = rng.Uniform();
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[tri[2]].cast<double>();
    const Eigen::Vector3d p = (1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c;
    if (grid.Conflicts(p, min_dist_sq, result.samples)) continue;
    SurfaceSample s;
    s.position = p;
    s.normal = mesh.TriangleNormal(t);
    s.label = has_labels ? mesh.triangle_labels[t] : SurfaceLabel::kUnknown;
    s.building_id = has_ids ? mesh.triangle_building_ids[t] : -1;
    s.triangle = static_cast<int32_t>(t);
    grid.Insert(p, static_cast<int>(result.samples.size()));
    result.samples.push_back(s);
    if (s.label == SurfaceLabel::kWall) ++result.wall_samples;
    if (s.label == SurfaceLabel::kRoof) ++result.roof_samples;
    if (s.label == SurfaceLabel::kGround) ++result.ground_samples;
  }
  return result;
}

}  // namespace offsite
