#include "mvs/view_selection.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace offsite {

double ParallaxWeight(double alpha) {
  const double w1 = 1.0 / (1.0 + std::exp(-32.0 * (alpha - kPi / 16.0)));
  const double w3 = 1.0 - 1.0 / (1.0 + std::exp(-8.0 * (alpha - kPi / 4.0)));
  return w1 * w3;
}

namespace {

struct Ray {
  Eigen::Vector3d origin, dir;  // dir has unit z in the camera frame: t = depth
};

std::vector<Ray> ProbeRays(const MvsView& v, const PinholeCamera& cam, int cols, int rows) {
  std::vector<Ray> rays;
  const Eigen::Matrix3d world_from_cam = v.WorldFromCamRotation();
  const Eigen::Vector3d c = v.Center();
  for (int r = 0; r < rows; ++r)
    for (int q = 0; q < cols; ++q) {
      // Edge to edge (pixel centres of the first and last rows and columns): the depth
      // range must hold the corners.
      const Eigen::Vector2d uv(0.5 + q * (cam.width - 1.0) / (cols - 1),
                               0.5 + r * (cam.height - 1.0) / (rows - 1));
      rays.push_back({c, world_from_cam * cam.Unproject(uv)});
    }
  return rays;
}

// Slab test: the parameter interval of the ray inside the box, t >= 0.
bool RayBox(const Ray& ray, const Eigen::AlignedBox3d& box, double* t0, double* t1) {
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double o = ray.origin[k], d = ray.dir[k];
    if (std::abs(d) < 1e-15) {
      if (o < box.min()[k] || o > box.max()[k]) return false;
      continue;
    }
    double a = (box.min()[k] - o) / d, b = (box.max()[k] - o) / d;
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
  }
  if (!(hi > lo) || hi <= 0) return false;
  *t0 = lo;
  *t1 = hi;
  return true;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Depths along each view's optical axis where it passes closest to another view's axis
// (both in front, axes 3..90 deg apart): the points the views look at.
std::vector<double> AxisMeetingDepths(const MvsDataset& d) {
  std::vector<double> depths;
  const double min_angle = DegToRad(3.0);
  for (size_t i = 0; i < d.views.size(); ++i) {
    const Eigen::Vector3d ci = d.views[i].Center();
    const Eigen::Vector3d ai = d.views[i].WorldFromCamRotation().col(2);
    for (size_t j = 0; j < d.views.size(); ++j) {
      if (j == i) continue;
      const Eigen::Vector3d cj = d.views[j].Center();
      const Eigen::Vector3d aj = d.views[j].WorldFromCamRotation().col(2);
      const double cosang = ai.dot(aj);
      if (cosang > std::cos(min_angle) || cosang < 0) continue;
      // Closest points of ci + s ai and cj + t aj.
      const Eigen::Vector3d w = ci - cj;
      const double b = cosang, dd = ai.dot(w), e = aj.dot(w);
      const double den = 1 - b * b;
      const double s = (b * e - dd) / den, t = (e - b * dd) / den;
      if (s > 0 && t > 0) depths.push_back(s);
    }
  }
  return depths;
}

}  // namespace

ViewSelection SelectViews(const MvsDataset& d, const ViewSelectionOptions& o, double dmin_opt,
                          double dmax_opt, int keep_at_least) {
  const size_t keep = static_cast<size_t>(std::max(o.num_sources, keep_at_least));
  OFFSITE_CHECK(o.Check(), "invalid ViewSelectionOptions");
  const size_t n = d.views.size();
  const PinholeCamera& cam = d.camera;
  ViewSelection sel;
  sel.sources.resize(n);
  sel.depth_min_m.assign(n, 0);
  sel.depth_max_m.assign(n, 0);

  // Per view: probe rays and the interval of each ray that may hold the scene.
  std::vector<std::vector<Ray>> rays(n);
  std::vector<std::vector<std::pair<double, double>>> spans(n);
  double global_lo = 0, global_hi = 0;
  // Probe points start no nearer than this (0: at the span's start). From the poses, the
  // range reaches nearer (axis_near_fraction) than the probes (half the 5th percentile of
  // the axis meetings): near surfaces stay within PatchMatch's reach, while the probes,
  // which choose the sources, stay where the views look. Probing from the nearer end
  // crowded the inverse-depth probes towards the cameras: on tiny's oblique grid at 70/60%
  // overlap 42 of 272 views found no source (24 probing from half), only 39% of the first
  // pass agreed with a candidate (74%), and completeness at 0.75 m fell to 59%.
  double probe_global_lo = 0;
  enum class Source { kOptions, kBounds, kPoints, kPoses } source;
  if (dmin_opt > 0 && dmax_opt > dmin_opt) {
    source = Source::kOptions;
    global_lo = dmin_opt;
    global_hi = dmax_opt;
    sel.depth_range_source = "options";
  } else if (d.scene_bounds) {
    source = Source::kBounds;
    sel.depth_range_source = "render.json bounds";
  } else if (d.sparse_points.size() >= 10) {
    source = Source::kPoints;
    sel.depth_range_source = "sparse points";
  } else {
    // From the poses alone: the depths where the optical axes meet (the views look at the
    // scene), and where the frustum meets the ground plane (nothing lies below it).
    source = Source::kPoses;
    sel.depth_range_source = "poses";
    const std::vector<double> meet = AxisMeetingDepths(d);
    if (meet.size() >= 2) {
      const double p5 = Percentile(meet, 0.05);
      global_lo = o.axis_near_fraction * p5;
      probe_global_lo = std::max(global_lo, 0.5 * p5);
      global_hi = 2.0 * Percentile(meet, 0.95);
    }
  }
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    const MvsView& v = d.views[i];
    rays[i] = ProbeRays(v, cam, o.grid_cols, o.grid_rows);
    double lo = global_lo, hi = global_hi;
    if (source == Source::kPoses) {
      // Far end: the farthest point of the frustum on the ground plane, if it sees it.
      double ground_far = 0;
      for (const Ray& ray : rays[i])
        if (ray.dir.z() < -1e-9 && ray.origin.z() > o.ground_z_m)
          ground_far = std::max(ground_far, (o.ground_z_m - ray.origin.z()) / ray.dir.z());
      // Grazing rays meet the ground far away: no farther than twice the axis meetings.
      if (global_hi > 0) ground_far = std::min(ground_far, 2 * global_hi);
      if (ground_far > 0) {
        hi = std::max(hi, 1.05 * ground_far);
        if (!(lo > 0)) lo = 0.05 * hi;
      }
      lo = std::min(lo, hi / 1.5);
    }
    const double probe_lo = std::min(probe_global_lo, hi / 1.5);
    if (source == Source::kPoints) {
      std::vector<double> z;
      for (const auto& p : d.sparse_points) {
        const Eigen::Vector3d pc = v.cam_from_world * p;
        if (pc.z() > 0 && cam.InImage(cam.Project(pc))) z.push_back(pc.z());
      }
      if (z.size() >= 5) {
        lo = Percentile(z, 0.01) / 1.25;
        hi = Percentile(z, 0.99) * 1.25;
      }
    }
    double vmin = std::numeric_limits<double>::infinity(), vmax = 0;
    for (const Ray& ray : rays[i]) {
      double t0 = lo, t1 = hi;
      if (source == Source::kBounds) {
        if (!RayBox(ray, *d.scene_bounds, &t0, &t1)) {
          spans[i].push_back({0, 0});
          continue;
        }
        t0 = std::max(t0, 0.02 * t1);
      }
      if (!(t1 > t0)) {
        spans[i].push_back({0, 0});
        continue;
      }
      spans[i].push_back({probe_lo > t0 && probe_lo < t1 ? probe_lo : t0, t1});
      vmin = std::min(vmin, t0);
      vmax = std::max(vmax, t1);
    }
    if (vmax > 0) {
      sel.depth_min_m[i] = vmin;
      sel.depth_max_m[i] = vmax;
    }
  });
  if (source == Source::kPoses) {
    bool any = false;
    for (size_t i = 0; i < n; ++i) any = any || sel.depth_max_m[i] > 0;
    OFFSITE_REQUIRE(any,
                    "{}: no depth range: render.json has no scene_bounds, sparse/points3D.txt "
                    "no points, the optical axes do not meet and no view sees the ground plane "
                    "z = {} m; give depth_min_m and depth_max_m in --options",
                    d.dir, o.ground_z_m);
  }

  const double min_alpha = DegToRad(o.min_parallax_deg), max_alpha = DegToRad(o.max_parallax_deg);
  // Evenly in inverse depth, except where the span comes from the ground plane alone
  // (the optical axes do not meet: a nadir grid): evenly in depth there. Such a span
  // runs from 5% of the ground's distance to the ground, and the scene stands on the
  // ground, at its far end; in inverse depth all four probes of a nadir view 47 m up
  // lay within 18 m of the camera, where its neighbours on a grid line of 70% overlap
  // (11 m away) do not see, and no view found a source.
  const bool even_in_depth = source == Source::kPoses && !(global_hi > 0);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    if (sel.depth_max_m[i] <= 0) return;  // the scene is not in front of this view
    const Eigen::Vector3d ci = d.views[i].Center();
    std::vector<Eigen::Vector3d> probes;
    for (size_t r = 0; r < rays[i].size(); ++r) {
      const auto [t0, t1] = spans[i][r];
      if (!(t1 > t0)) continue;
      for (int k = 0; k < o.depth_samples; ++k) {
        const double f = (k + 0.5) / o.depth_samples;
        const double t = even_in_depth ? (1 - f) * t0 + f * t1 : 1.0 / ((1 - f) / t0 + f / t1);
        probes.push_back(rays[i][r].origin + rays[i][r].dir * t);
      }
    }
    if (probes.empty()) return;
    std::vector<SourceView> cands;
    std::vector<double> parallax;
    for (size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const MvsView& vj = d.views[j];
      const Eigen::Vector3d cj = vj.Center();
      double score = 0;
      int seen = 0;
      parallax.clear();
      for (const auto& p : probes) {
        const Eigen::Vector3d pc = vj.cam_from_world * p;
        if (pc.z() <= 0 || !cam.InImage(cam.Project(pc))) continue;
        ++seen;
        const Eigen::Vector3d a = ci - p, b = cj - p;
        const double da = a.norm(), db = b.norm();
        if (da <= 0 || db <= 0) continue;
        const double alpha = std::acos(std::clamp(a.dot(b) / (da * db), -1.0, 1.0));
        parallax.push_back(alpha);
        if (alpha < min_alpha || alpha > max_alpha) continue;
        score += ParallaxWeight(alpha) * std::min(da, db) / std::max(da, db);
      }
      SourceView s;
      s.view = static_cast<int>(j);
      s.shared_fraction = static_cast<double>(seen) / probes.size();
      s.score = score / probes.size();
      s.median_parallax_deg = RadToDeg(Percentile(parallax, 0.5));
      if (s.shared_fraction >= o.min_shared_fraction && s.score > 0) cands.push_back(s);
    }
    std::sort(cands.begin(), cands.end(), [](const SourceView& a, const SourceView& b) {
      return a.score != b.score ? a.score > b.score : a.view < b.view;
    });
    if (cands.size() > keep) cands.resize(keep);
    sel.sources[i] = std::move(cands);
  });
  for (size_t i = 0; i < n; ++i)
    if (sel.sources[i].empty()) ++sel.views_without_sources;
  return sel;
}

Json ReselectionStats::ToJson() const {
  return Json{{"views_reselected", views_reselected},
              {"views_kept_pose_choice", views_kept},
              {"views_filled_from_poses", views_filled},
              {"probes", probes},
              {"agreeing_probes", agreeing},
              {"sources_changed", sources_changed}};
}

namespace {

using Contributions = std::vector<std::pair<uint32_t, float>>;

// Greedy cover: up to `picks` of the candidates (their agreement lists; nullptr = none),
// each the one adding most where fewer than coverage_target picks agree (points covered
// that often count coverage_excess_weight); `covered` counts per probe (updated). Ties keep
// the earlier candidate. Returns the picks in order.
std::vector<int> GreedyCover(const std::vector<const Contributions*>& lists, int picks,
                             const SourceReselectionOptions& o, std::vector<uint16_t>* covered) {
  std::vector<int> order;
  std::vector<char> taken(lists.size(), 0);
  for (int pick = 0; pick < picks && pick < static_cast<int>(lists.size()); ++pick) {
    int best = -1;
    double best_gain = 0;
    for (size_t k = 0; k < lists.size(); ++k) {
      if (taken[k] || !lists[k]) continue;
      double gain = 0;
      for (const auto& [p, w] : *lists[k])
        gain += (*covered)[p] < o.coverage_target ? w : o.coverage_excess_weight * w;
      if (gain > best_gain) {
        best_gain = gain;
        best = static_cast<int>(k);
      }
    }
    if (best < 0) break;
    taken[best] = 1;
    order.push_back(best);
    for (const auto& pw : *lists[best]) ++(*covered)[pw.first];
  }
  return order;
}

// The tiles of one view: for each tile, the num_sources pool members (lists[k]: member k's
// agreement, nullptr = none) of the greedy cover over the probes in the tile and half a
// tile around it, then the pool's first members up to num_sources.
SourceTiles MakeSourceTiles(const std::vector<const Contributions*>& lists,
                            const std::vector<std::pair<float, float>>& probe_xy, double scale,
                            int width, int height, int num_sources, const SourceReselectionOptions& o) {
  SourceTiles t;
  t.pool = static_cast<int>(lists.size());
  t.tile_px = o.tile_px;
  t.cols = (width + o.tile_px - 1) / o.tile_px;
  t.rows = (height + o.tile_px - 1) / o.tile_px;
  const size_t num_tiles = static_cast<size_t>(t.cols) * t.rows;
  // Each member's agreement split by tile (a probe counts for every tile within half a
  // tile of it).
  std::vector<std::vector<Contributions>> by_tile(num_tiles, std::vector<Contributions>(lists.size()));
  const double half = 0.5 * o.tile_px;
  for (size_t k = 0; k < lists.size(); ++k) {
    if (!lists[k]) continue;
    for (const auto& pw : *lists[k]) {
      const double x = probe_xy[pw.first].first * scale, y = probe_xy[pw.first].second * scale;
      const int x0 = std::max(0, static_cast<int>(std::floor((x - half) / o.tile_px)));
      const int x1 = std::min(t.cols - 1, static_cast<int>(std::floor((x + half) / o.tile_px)));
      const int y0 = std::max(0, static_cast<int>(std::floor((y - half) / o.tile_px)));
      const int y1 = std::min(t.rows - 1, static_cast<int>(std::floor((y + half) / o.tile_px)));
      for (int ty = y0; ty <= y1; ++ty)
        for (int tx = x0; tx <= x1; ++tx)
          by_tile[static_cast<size_t>(ty) * t.cols + tx][k].push_back(pw);
    }
  }
  t.masks.assign(num_tiles, 0);
  std::vector<uint16_t> covered(probe_xy.size(), 0);
  for (size_t tile = 0; tile < num_tiles; ++tile) {
    std::vector<const Contributions*> tl;
    for (const Contributions& c : by_tile[tile]) tl.push_back(c.empty() ? nullptr : &c);
    uint32_t mask = 0;
    int count = 0;
    for (int k : GreedyCover(tl, num_sources, o, &covered)) {
      mask |= 1u << k;
      ++count;
    }
    for (int k = 0; k < t.pool && count < num_sources; ++k)
      if (!(mask & (1u << k))) {
        mask |= 1u << k;
        ++count;
      }
    t.masks[tile] = mask;
    for (const Contributions& c : by_tile[tile])  // reset what this tile counted
      for (const auto& pw : c) covered[pw.first] = 0;
  }
  return t;
}

}  // namespace

int PatchMatchSourceCount(const ViewSelection& sel, int i, int num_sources) {
  const SourceTiles* t = TilesOf(sel, i);
  const int n = static_cast<int>(sel.sources[i].size());
  return std::min(n, t ? t->pool : num_sources);
}

const SourceTiles* TilesOf(const ViewSelection& sel, int i) {
  if (static_cast<size_t>(i) >= sel.tiles.size() || sel.tiles[i].pool == 0) return nullptr;
  return &sel.tiles[i];
}

ViewSelection ReselectViews(const MvsDataset& d, const ViewSelection& pose,
                            const std::vector<ImageF32>& depths,
                            const SourceReselectionOptions& o, int num_sources,
                            int keep_at_least, ReselectionStats* stats) {
  OFFSITE_CHECK(o.Check(), "invalid SourceReselectionOptions");
  const size_t n = d.views.size();
  OFFSITE_CHECK(depths.size() == n && pose.sources.size() == n, "{} depth maps for {} views",
                depths.size(), n);
  OFFSITE_CHECK(num_sources >= 1, "num_sources {} < 1", num_sources);
  const size_t keep = static_cast<size_t>(std::max(num_sources, keep_at_least));
  // The camera of each map: the dataset camera scaled to the map's size.
  auto map_camera = [&](const ImageF32& m) { return CameraAtSize(d.camera, m.width, m.height); };
  ViewSelection sel = pose;
  sel.tiles.assign(n, SourceTiles());
  std::vector<ReselectionStats> per(n);
  const double min_alpha = DegToRad(o.min_parallax_deg);
  const double full_alpha = DegToRad(o.full_parallax_deg), wide_alpha = DegToRad(o.wide_parallax_deg);
  const double falloff = DegToRad(10.0);
  auto weight = [&](double alpha) {
    if (alpha < full_alpha) return (alpha - min_alpha) / (full_alpha - min_alpha);
    if (alpha <= wide_alpha) return 1.0;
    const double t = (alpha - wide_alpha) / falloff;
    return std::exp(-t * t);
  };
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    ReselectionStats& st = per[i];
    const ImageF32& mi = depths[i];
    const auto& pose_src = pose.sources[i];
    auto keep_pose = [&] {
      ++st.views_kept;
      if (sel.sources[i].size() > keep) sel.sources[i].resize(keep);
    };
    if (mi.data.empty() || pose_src.empty()) return keep_pose();
    OFFSITE_CHECK(mi.channels == 1, "first-pass depth map of {} has {} channels",
                  d.views[i].name, mi.channels);
    const PinholeCamera ci = map_camera(mi);
    const Eigen::Isometry3d world_from_i = d.views[i].cam_from_world.inverse();
    const Eigen::Vector3d centre_i = d.views[i].Center();
    struct Candidate {
      int view = -1;
      const ImageF32* depth = nullptr;
      PinholeCamera camera;
      Eigen::Isometry3d from_world;
      Eigen::Vector3d centre;
      double score = 0;
      size_t agreeing = 0;
      std::vector<double> parallax;
      Contributions contributions;  // (probe, weight), for the greedy cover and the tiles
    };
    std::vector<Candidate> cands;
    for (size_t k = 0; k < pose_src.size() && static_cast<int>(k) < o.num_candidates; ++k) {
      const int j = pose_src[k].view;
      if (depths[j].data.empty()) continue;
      Candidate c;
      c.view = j;
      c.depth = &depths[j];
      c.camera = map_camera(depths[j]);
      c.from_world = d.views[j].cam_from_world;
      c.centre = d.views[j].Center();
      cands.push_back(std::move(c));
    }
    std::vector<double> agreeing_depths, own_depths;
    const int step = o.probe_step_px;
    const bool tiled = o.source_pool > 0;
    const bool coverage = o.coverage_target > 0;
    std::vector<std::pair<float, float>> probe_xy;  // tiled: each probe's pixel in the map
    for (int y = step / 2; y < mi.height; y += step)
      for (int x = step / 2; x < mi.width; x += step) {
        const float z = mi.At(x, y);
        if (!(z > 0)) continue;
        const uint32_t probe = static_cast<uint32_t>(st.probes++);
        if (tiled) probe_xy.emplace_back(x + 0.5f, y + 0.5f);
        if (o.cover_own_estimates) own_depths.push_back(z);
        const Eigen::Vector3d p =
            world_from_i * (ci.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * z);
        const Eigen::Vector3d to_i = centre_i - p;
        bool agreed = false;
        for (Candidate& c : cands) {
          const Eigen::Vector3d q = c.from_world * p;
          if (!(q.z() > 0)) continue;
          const Eigen::Vector2d uv = c.camera.Project(q);
          if (!c.camera.InImage(uv)) continue;
          const float dj = c.depth->At(static_cast<int>(uv.x()), static_cast<int>(uv.y()));
          // Agreement: the candidate sees this very surface (no occluder in front of it,
          // not farther either) and both estimates hold.
          if (!(dj > 0) || std::abs(q.z() - dj) > o.max_relative_depth_error * dj) continue;
          const Eigen::Vector3d to_j = c.centre - p;
          const double da = to_i.norm(), db = to_j.norm();
          if (!(da > 0 && db > 0)) continue;
          const double alpha = std::acos(std::clamp(to_i.dot(to_j) / (da * db), -1.0, 1.0));
          if (alpha < min_alpha) continue;
          agreed = true;
          ++c.agreeing;
          c.parallax.push_back(alpha);
          const double contribution = weight(alpha) * std::min(da, db) / std::max(da, db);
          c.score += contribution;
          if ((coverage || tiled) && contribution > 0)
            c.contributions.emplace_back(probe, static_cast<float>(contribution));
        }
        if (agreed) agreeing_depths.push_back(z);
      }
    st.agreeing = agreeing_depths.size();
    if (static_cast<int>(agreeing_depths.size()) < o.min_agreeing_points) return keep_pose();
    ++st.views_reselected;
    double lo = Percentile(agreeing_depths, o.depth_percentile);
    double hi = Percentile(agreeing_depths, 1 - o.depth_percentile);
    if (o.cover_own_estimates) {
      lo = std::min(lo, Percentile(own_depths, o.depth_percentile));
      hi = std::max(hi, Percentile(own_depths, 1 - o.depth_percentile));
    }
    sel.depth_min_m[i] = lo / (1 + o.depth_range_margin);
    sel.depth_max_m[i] = std::max(hi * (1 + o.depth_range_margin), 1.01 * sel.depth_min_m[i]);
    // The scored candidates, best first, each with its candidate (its contributions).
    std::vector<std::pair<SourceView, const Candidate*>> ranked;
    for (const Candidate& c : cands) {
      if (!(c.score > 0)) continue;
      SourceView s;
      s.view = c.view;
      s.score = c.score / st.probes;
      s.shared_fraction = static_cast<double>(c.agreeing) / st.probes;
      s.median_parallax_deg = RadToDeg(Percentile(c.parallax, 0.5));
      ranked.emplace_back(s, &c);
    }
    std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
      return a.first.score != b.first.score ? a.first.score > b.first.score
                                            : a.first.view < b.first.view;
    });
    std::vector<SourceView> chosen;
    for (const auto& r : ranked) chosen.push_back(r.first);
    const int pool = tiled ? std::max(num_sources, o.source_pool) : num_sources;
    if (coverage) {
      // Greedy cover: each pick is the candidate adding most where the reference still has
      // fewer than coverage_target chosen sources; points covered that often count only
      // coverage_excess_weight. The picks come first, the rest stay ranked by score.
      std::vector<const Contributions*> lists;
      for (const auto& r : ranked) lists.push_back(&r.second->contributions);
      std::vector<uint16_t> covered(st.probes, 0);
      const std::vector<int> order = GreedyCover(lists, pool, o, &covered);
      std::vector<char> taken(chosen.size(), 0);
      std::vector<std::pair<SourceView, const Candidate*>> reranked;
      for (int k : order) {
        taken[k] = 1;
        reranked.push_back(ranked[k]);
      }
      for (size_t k = 0; k < chosen.size(); ++k)
        if (!taken[k]) reranked.push_back(ranked[k]);
      ranked = std::move(reranked);
      chosen.clear();
      for (const auto& r : ranked) chosen.push_back(r.first);
    }
    if (static_cast<int>(chosen.size()) < num_sources) {
      // Too few candidates agree anywhere: the rest of the PatchMatch sources pose-ranked
      // (a pool takes only candidates that agree somewhere, and at least num_sources).
      ++st.views_filled;
      for (const SourceView& s : pose_src) {
        if (static_cast<int>(chosen.size()) >= num_sources) break;
        if (std::none_of(chosen.begin(), chosen.end(), [&](const SourceView& c) { return c.view == s.view; }))
          chosen.push_back(s);
      }
    }
    if (chosen.size() > std::max(keep, static_cast<size_t>(pool))) chosen.resize(std::max(keep, static_cast<size_t>(pool)));
    if (tiled) {
      // The pool's members with their agreement (none for a pose-ranked fill): the first
      // `pool` that agree somewhere, or num_sources.
      const size_t in_pool = std::min(chosen.size(), static_cast<size_t>(std::max(
          num_sources, std::min(pool, static_cast<int>(ranked.size())))));
      // (chosen begins with ranked, in its order; pose-ranked fills follow.)
      std::vector<const Contributions*> lists;
      for (size_t k = 0; k < in_pool; ++k)
        lists.push_back(k < ranked.size() ? &ranked[k].second->contributions : nullptr);
      sel.tiles[i] = MakeSourceTiles(lists, probe_xy, static_cast<double>(d.camera.width) / mi.width,
                                     d.camera.width, d.camera.height, num_sources, o);
    }
    for (size_t k = 0; k < chosen.size() && static_cast<int>(k) < num_sources; ++k) {
      bool was = false;
      for (size_t m = 0; m < pose_src.size() && static_cast<int>(m) < num_sources; ++m)
        was = was || pose_src[m].view == chosen[k].view;
      st.sources_changed += !was;
    }
    sel.sources[i] = std::move(chosen);
  });
  ReselectionStats total;
  for (const ReselectionStats& s : per) {
    total.views_reselected += s.views_reselected;
    total.views_kept += s.views_kept;
    total.views_filled += s.views_filled;
    total.probes += s.probes;
    total.agreeing += s.agreeing;
    total.sources_changed += s.sources_changed;
  }
  sel.views_without_sources = 0;
  for (size_t i = 0; i < n; ++i)
    if (sel.sources[i].empty()) ++sel.views_without_sources;
  if (stats) *stats = total;
  return sel;
}

}  // namespace offsite
