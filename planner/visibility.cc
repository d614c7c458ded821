#include "planner/visibility.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/error.h"
#include "core/progress.h"
#include "planner/grid_key.h"
#include "core/parallel.h"
#include "planner/reconstructability.h"

namespace offsite {

VisibilityOptions VisibilityOptions::FromJson(const Json& j, const std::string& ctx,
                                              const VisibilityOptions& d) {
  return ReadCheckedFields(j, ctx, d, "needs d_max_factor > 0 and surface_offset_m >= 0");
}

Json VisibilityModel::Stats::ToJson() const {
  return Json{{"in_range", in_range},           {"outside_image", outside_image},
              {"occluded", occluded},           {"visible_before_eq4", visible},
              {"removed_by_eq4", removed_eq4},  {"entries", entries},
              {"unseen_samples", unseen_samples}};
}

size_t VisibilityModel::q_values() const {
  size_t n = 0;
  for (const auto& q : q_) n += q.size();
  return n;
}

size_t VisibilityModel::memory_bytes() const {
  return q_values() * sizeof(float) +
         (entry_view_.size() + entry_sample_.size() + view_entries_.size() + sample_begin_.size() +
          view_begin_.size()) * sizeof(uint32_t) + q_.size() * sizeof(std::vector<float>);
}

namespace {

struct ViewGrid {
  double inv_cell;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
  static uint64_t Key(int64_t x, int64_t y, int64_t z) { return GridKey(x, y, z); }
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const { return GridCell(p, inv_cell); }
};

struct PerSample {
  std::vector<uint32_t> views;
  std::vector<float> q;
  size_t in_range = 0, outside_image = 0, occluded = 0, visible = 0, removed = 0;
};

}  // namespace

VisibilityModel VisibilityModel::Build(const std::vector<SurfaceSample>& samples,
                                       const std::vector<View>& views, const PinholeCamera& camera,
                                       const RayCaster& caster, double d_max_m,
                                       const VisibilityOptions& options, int threads) {
  OFFSITE_REQUIRE(d_max_m > 0 && std::isfinite(d_max_m), "visibility: d_max must be positive");
  OFFSITE_REQUIRE(views.size() < (1u << 31) && samples.size() < (1u << 31), "visibility: too many");
  VisibilityModel m;
  m.d_max_m_ = d_max_m;

  ViewGrid grid{1.0 / d_max_m, {}};
  std::vector<Eigen::Matrix3d> cam_from_world(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    const Eigen::Vector3i c = grid.Cell(views[v].position);
    grid.cells[ViewGrid::Key(c.x(), c.y(), c.z())].push_back(static_cast<uint32_t>(v));
    cam_from_world[v] = WorldFromCamRotation(views[v].yaw_rad, views[v].pitch_rad).transpose();
  }

  const double d_max_sq = d_max_m * d_max_m;
  const double cos_max_angle = std::cos(kMaxViewAngleRad);
  const double cos_max_parallax = std::cos(kMaxParallaxRad);
  std::vector<PerSample> per(samples.size());
  Progress progress("visibility and q", samples.size());
  ParallelFor(samples.size(), threads, 32, [&](size_t b, size_t e) {
    std::vector<uint32_t> cand;
    std::vector<Eigen::Vector3d> rays;
    std::vector<double> dist, cos_theta;
    std::vector<float> full;
    for (size_t si = b; si < e; ++si) {
      const SurfaceSample& s = samples[si];
      PerSample& out = per[si];
      cand.clear();
      const Eigen::Vector3i c = grid.Cell(s.position);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = grid.cells.find(ViewGrid::Key(c.x() + dx, c.y() + dy, c.z() + dz));
            if (it == grid.cells.end()) continue;
            for (uint32_t v : it->second) {
              const Eigen::Vector3d r = views[v].position - s.position;
              const double d2 = r.squaredNorm();
              if (d2 >= d_max_sq || d2 <= 0) continue;
              if (s.normal.dot(r) < cos_max_angle * std::sqrt(d2)) continue;  // > 45 deg
              ++out.in_range;
              const Eigen::Vector3d p_cam = cam_from_world[v] * (s.position - views[v].position);
              if (p_cam.z() <= 0 || !camera.InImage(camera.Project(p_cam))) {
                ++out.outside_image;
                continue;
              }
              if (caster.SegmentBlocked(s.position + options.surface_offset_m * s.normal,
                                        views[v].position, 1e-3)) {
                ++out.occluded;
                continue;
              }
              cand.push_back(v);
            }
          }
      std::sort(cand.begin(), cand.end());
      out.visible = cand.size();
      const size_t k = cand.size();
      rays.resize(k);
      dist.resize(k);
      cos_theta.resize(k);
      for (size_t a = 0; a < k; ++a) {
        const Eigen::Vector3d r = views[cand[a]].position - s.position;
        dist[a] = r.norm();
        rays[a] = r / dist[a];
        cos_theta[a] = std::clamp(rays[a].dot(s.normal), -1.0, 1.0);
      }
      full.assign(k * k, 0.0f);
      std::vector<char> alive(k, 0);
      for (size_t a = 0; a < k; ++a) {
        for (size_t bb = a + 1; bb < k; ++bb) {
          const double cos_alpha = rays[a].dot(rays[bb]);
          if (cos_alpha < cos_max_parallax) continue;  // alpha > 60 deg: q = 0
          const double alpha = std::acos(std::clamp(cos_alpha, -1.0, 1.0));
          const double theta_m = std::acos(std::min(cos_theta[a], cos_theta[bb]));
          const double q = PairReconstructability(alpha, std::max(dist[a], dist[bb]), theta_m,
                                                  d_max_m);
          if (q <= 0) continue;
          full[a * k + bb] = full[bb * k + a] = static_cast<float>(q);
          alive[a] = alive[bb] = 1;
        }
      }
      // Eq. 4: drop views with no non-zero pair, and compact the matrix.
      std::vector<size_t> keep;
      for (size_t a = 0; a < k; ++a)
        if (alive[a]) keep.push_back(a);
      out.removed = k - keep.size();
      const size_t kk = keep.size();
      out.views.resize(kk);
      out.q.assign(kk * kk, 0.0f);
      for (size_t a = 0; a < kk; ++a) {
        out.views[a] = cand[keep[a]];
        for (size_t bb = 0; bb < kk; ++bb) out.q[a * kk + bb] = full[keep[a] * k + keep[bb]];
      }
    }
    progress.Add(e - b);
  });
  progress.Finish();

  // Flatten in sample order (deterministic whatever the thread count).
  size_t total = 0;
  for (const auto& p : per) total += p.views.size();
  OFFSITE_REQUIRE(total < (1ULL << 32), "visibility: {} entries exceed the 32-bit index", total);
  m.sample_begin_.reserve(samples.size() + 1);
  m.entry_view_.reserve(total);
  m.entry_sample_.reserve(total);
  m.q_.resize(samples.size());
  std::vector<uint32_t> view_count(views.size() + 1, 0);
  for (size_t si = 0; si < samples.size(); ++si) {
    PerSample& p = per[si];
    m.stats_.in_range += p.in_range;
    m.stats_.outside_image += p.outside_image;
    m.stats_.occluded += p.occluded;
    m.stats_.visible += p.visible;
    m.stats_.removed_eq4 += p.removed;
    if (p.views.empty()) ++m.stats_.unseen_samples;
    for (uint32_t v : p.views) {
      m.entry_view_.push_back(v);
      m.entry_sample_.push_back(static_cast<uint32_t>(si));
      ++view_count[v + 1];
    }
    m.sample_begin_.push_back(static_cast<uint32_t>(m.entry_view_.size()));
    m.q_[si] = std::move(p.q);
    std::vector<uint32_t>().swap(p.views);
  }
  m.stats_.entries = m.entry_view_.size();
  m.view_begin_.assign(views.size() + 1, 0);
  for (size_t v = 0; v < views.size(); ++v) m.view_begin_[v + 1] = m.view_begin_[v] + view_count[v + 1];
  m.view_entries_.resize(total);
  std::vector<uint32_t> fill(m.view_begin_.begin(), m.view_begin_.end() - 1);
  for (uint32_t e = 0; e < total; ++e) m.view_entries_[fill[m.entry_view_[e]]++] = e;
  return m;
}

}  // namespace offsite
