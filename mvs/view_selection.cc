#include "mvs/view_selection.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "core/error.h"
#include "core/parallel.h"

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

// Each of n views on its own, on the cores of the arena in force (each writes only its
// own index).
void ForEachView(size_t n, const std::function<void(size_t)>& body) {
  ParallelFor(n, 0, 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) body(i);
  });
}

// Best first: the higher score, then the lower view index.
bool BetterSource(const SourceView& a, const SourceView& b) {
  return a.score != b.score ? a.score > b.score : a.view < b.view;
}

int CountViewsWithoutSources(const ViewSelection& sel) {
  int count = 0;
  for (const auto& sources : sel.sources)
    if (sources.empty()) ++count;
  return count;
}

enum class DepthSource { kOptions, kBounds, kPoints, kPoses };

// Where the depth ranges come from and the range every view starts from.
struct GlobalDepthRange {
  DepthSource source = DepthSource::kPoses;
  std::string name;       // ViewSelection::depth_range_source
  double lo = 0, hi = 0;  // m along the optical axis; 0: none
  // Probe points start no nearer than this (0: at the span's start). From the poses, the
  // range reaches nearer (axis_near_fraction) than the probes (half the 5th percentile of
  // the axis meetings): near surfaces stay within PatchMatch's reach, while the probes,
  // which choose the sources, stay where the views look. Probing from the nearer end
  // crowded the inverse-depth probes towards the cameras: on tiny's oblique grid at 70/60%
  // overlap 42 of 272 views found no source (24 probing from half), only 39% of the first
  // pass agreed with a candidate (74%), and completeness at 0.75 m fell to 59%.
  double probe_lo = 0;  // m
};

// Stage 1: the depth range's source: the options' range, render.json's scene bounds, the
// sparse points, or the poses alone.
GlobalDepthRange ChooseDepthSource(const MvsDataset& d, const ViewSelectionOptions& o,
                                   double dmin_opt, double dmax_opt) {
  GlobalDepthRange g;
  if (dmin_opt > 0 && dmax_opt > dmin_opt) {
    g.source = DepthSource::kOptions;
    g.lo = dmin_opt;
    g.hi = dmax_opt;
    g.name = "options";
  } else if (d.scene_bounds) {
    g.source = DepthSource::kBounds;
    g.name = "render.json bounds";
  } else if (d.sparse_points.size() >= 10) {
    g.source = DepthSource::kPoints;
    g.name = "sparse points";
  } else {
    // From the poses alone: the depths where the optical axes meet (the views look at the
    // scene), and where the frustum meets the ground plane (nothing lies below it).
    g.source = DepthSource::kPoses;
    g.name = "poses";
    const std::vector<double> meet = AxisMeetingDepths(d);
    if (meet.size() >= 2) {
      const double p5 = Percentile(meet, 0.05);
      g.lo = o.axis_near_fraction * p5;
      g.probe_lo = std::max(g.lo, 0.5 * p5);
      g.hi = 2.0 * Percentile(meet, 0.95);
    }
  }
  return g;
}

// One view's probe rays, the interval of each that may hold the scene ({0, 0}: none) and
// the view's depth range (0, 0 when the scene is not in front of it).
struct ViewProbeRays {
  std::vector<Ray> rays;
  std::vector<std::pair<double, double>> spans;
  double depth_min_m = 0, depth_max_m = 0;
};

// Stage 2: view i's probe rays and their spans within the range of `g`.
ViewProbeRays ProbeSpans(const MvsDataset& d, size_t i, const ViewSelectionOptions& o,
                         const GlobalDepthRange& g) {
  const MvsView& v = d.views[i];
  const PinholeCamera& cam = d.camera;
  ViewProbeRays out;
  out.rays = ProbeRays(v, cam, o.grid_cols, o.grid_rows);
  double lo = g.lo, hi = g.hi;
  if (g.source == DepthSource::kPoses) {
    // Far end: the farthest point of the frustum on the ground plane, if it sees it.
    double ground_far = 0;
    for (const Ray& ray : out.rays)
      if (ray.dir.z() < -1e-9 && ray.origin.z() > o.ground_z_m)
        ground_far = std::max(ground_far, (o.ground_z_m - ray.origin.z()) / ray.dir.z());
    // Grazing rays meet the ground far away: no farther than twice the axis meetings.
    if (g.hi > 0) ground_far = std::min(ground_far, 2 * g.hi);
    if (ground_far > 0) {
      hi = std::max(hi, 1.05 * ground_far);
      if (!(lo > 0)) lo = 0.05 * hi;
    }
    lo = std::min(lo, hi / 1.5);
  }
  const double probe_lo = std::min(g.probe_lo, hi / 1.5);
  if (g.source == DepthSource::kPoints) {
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
  for (const Ray& ray : out.rays) {
    double t0 = lo, t1 = hi;
    if (g.source == DepthSource::kBounds) {
      if (!RayBox(ray, *d.scene_bounds, &t0, &t1)) {
        out.spans.push_back({0, 0});
        continue;
      }
      t0 = std::max(t0, 0.02 * t1);
    }
    if (!(t1 > t0)) {
      out.spans.push_back({0, 0});
      continue;
    }
    out.spans.push_back({probe_lo > t0 && probe_lo < t1 ? probe_lo : t0, t1});
    vmin = std::min(vmin, t0);
    vmax = std::max(vmax, t1);
  }
  if (vmax > 0) {
    out.depth_min_m = vmin;
    out.depth_max_m = vmax;
  }
  return out;
}

// Stage 3: `depth_samples` probe points along each span, evenly in inverse depth, or evenly
// in depth when `even_in_depth`.
std::vector<Eigen::Vector3d> ProbePoints(const ViewProbeRays& p, int depth_samples,
                                         bool even_in_depth) {
  std::vector<Eigen::Vector3d> probes;
  for (size_t r = 0; r < p.rays.size(); ++r) {
    const auto [t0, t1] = p.spans[r];
    if (!(t1 > t0)) continue;
    for (int k = 0; k < depth_samples; ++k) {
      const double f = (k + 0.5) / depth_samples;
      const double t = even_in_depth ? (1 - f) * t0 + f * t1 : 1.0 / ((1 - f) / t0 + f / t1);
      probes.push_back(p.rays[r].origin + p.rays[r].dir * t);
    }
  }
  return probes;
}

// Stage 4: every other view scored over view i's probe points; those that see enough of
// them with a positive score, best first, at most `keep`.
std::vector<SourceView> RankSources(const MvsDataset& d, size_t i,
                                    const std::vector<Eigen::Vector3d>& probes,
                                    const ViewSelectionOptions& o, size_t keep) {
  const PinholeCamera& cam = d.camera;
  const double min_alpha = DegToRad(o.min_parallax_deg), max_alpha = DegToRad(o.max_parallax_deg);
  const Eigen::Vector3d ci = d.views[i].Center();
  std::vector<SourceView> cands;
  std::vector<double> parallax;
  for (size_t j = 0; j < d.views.size(); ++j) {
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
  std::sort(cands.begin(), cands.end(), BetterSource);
  if (cands.size() > keep) cands.resize(keep);
  return cands;
}

}  // namespace

ViewSelection SelectViews(const MvsDataset& d, const ViewSelectionOptions& o, double dmin_opt,
                          double dmax_opt, int keep_at_least) {
  const size_t keep = static_cast<size_t>(std::max(o.num_sources, keep_at_least));
  OFFSITE_CHECK(o.Check(), "invalid ViewSelectionOptions");
  const size_t n = d.views.size();
  ViewSelection sel;
  sel.sources.resize(n);
  sel.depth_min_m.assign(n, 0);
  sel.depth_max_m.assign(n, 0);

  const GlobalDepthRange global = ChooseDepthSource(d, o, dmin_opt, dmax_opt);
  sel.depth_range_source = global.name;
  std::vector<ViewProbeRays> probe_rays(n);
  ForEachView(n, [&](size_t i) {
    probe_rays[i] = ProbeSpans(d, i, o, global);
    sel.depth_min_m[i] = probe_rays[i].depth_min_m;
    sel.depth_max_m[i] = probe_rays[i].depth_max_m;
  });
  if (global.source == DepthSource::kPoses) {
    bool any = false;
    for (size_t i = 0; i < n; ++i) any = any || sel.depth_max_m[i] > 0;
    OFFSITE_REQUIRE(any,
                    "{}: no depth range: render.json has no scene_bounds, sparse/points3D.txt "
                    "no points, the optical axes do not meet and no view sees the ground plane "
                    "z = {} m; give depth_min_m and depth_max_m in --options",
                    d.dir, o.ground_z_m);
  }

  // Evenly in inverse depth, except where the span comes from the ground plane alone
  // (the optical axes do not meet: a nadir grid): evenly in depth there. Such a span
  // runs from 5% of the ground's distance to the ground, and the scene stands on the
  // ground, at its far end; in inverse depth all four probes of a nadir view 47 m up
  // lay within 18 m of the camera, where its neighbours on a grid line of 70% overlap
  // (11 m away) do not see, and no view found a source.
  const bool even_in_depth = global.source == DepthSource::kPoses && !(global.hi > 0);
  ForEachView(n, [&](size_t i) {
    if (sel.depth_max_m[i] <= 0) return;  // the scene is not in front of this view
    const std::vector<Eigen::Vector3d> probes =
        ProbePoints(probe_rays[i], o.depth_samples, even_in_depth);
    if (probes.empty()) return;
    sel.sources[i] = RankSources(d, i, probes, o, keep);
  });
  sel.views_without_sources = CountViewsWithoutSources(sel);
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

namespace {

// A pose-ranked candidate with a first-pass map, and what view i's probes found in it.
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

// The camera of a map: the dataset camera scaled to the map's size.
PinholeCamera MapCamera(const MvsDataset& d, const ImageF32& m) {
  return CameraAtSize(d.camera, m.width, m.height);
}

// The parallax weight of an agreeing point (SourceReselectionOptions): a linear rise from
// min_parallax_deg to 1 at full_parallax_deg, 1 up to wide_parallax_deg, then a Gaussian
// falloff of 10 deg.
struct AgreementWeight {
  explicit AgreementWeight(const SourceReselectionOptions& o)
      : min_alpha(DegToRad(o.min_parallax_deg)),
        full_alpha(DegToRad(o.full_parallax_deg)),
        wide_alpha(DegToRad(o.wide_parallax_deg)) {}
  double operator()(double alpha) const {
    if (alpha < full_alpha) return (alpha - min_alpha) / (full_alpha - min_alpha);
    if (alpha <= wide_alpha) return 1.0;
    const double t = (alpha - wide_alpha) / falloff;
    return std::exp(-t * t);
  }
  double min_alpha, full_alpha, wide_alpha;
  double falloff = DegToRad(10.0);
};

// Stage 1: the first num_candidates of the pose-ranked sources that have a first-pass map.
std::vector<Candidate> CandidatesWithMaps(const MvsDataset& d,
                                          const std::vector<SourceView>& pose_src,
                                          const std::vector<ImageF32>& depths, int num_candidates) {
  std::vector<Candidate> cands;
  for (size_t k = 0; k < pose_src.size() && static_cast<int>(k) < num_candidates; ++k) {
    const int j = pose_src[k].view;
    if (depths[j].data.empty()) continue;
    Candidate c;
    c.view = j;
    c.depth = &depths[j];
    c.camera = MapCamera(d, depths[j]);
    c.from_world = d.views[j].cam_from_world;
    c.centre = d.views[j].Center();
    cands.push_back(std::move(c));
  }
  return cands;
}

// The probes of a reference's first-pass map.
struct Probes {
  size_t count = 0;                         // estimates probed
  std::vector<double> agreeing_depths;      // of those a candidate agrees with
  std::vector<double> own_depths;           // of every probe (cover_own_estimates)
  std::vector<std::pair<float, float>> xy;  // tiled: each probe's pixel in the map
};

// Stage 2: every probe_step_px-th estimate of view i's first-pass map `mi` against every
// candidate's map: agreement, parallax and score are added to the candidates.
Probes ProbeAgreement(const MvsDataset& d, size_t i, const ImageF32& mi,
                      const SourceReselectionOptions& o, std::vector<Candidate>* cands) {
  const PinholeCamera ci = MapCamera(d, mi);
  const Eigen::Isometry3d world_from_i = d.views[i].cam_from_world.inverse();
  const Eigen::Vector3d centre_i = d.views[i].Center();
  const AgreementWeight weight(o);
  const int step = o.probe_step_px;
  const bool tiled = o.source_pool > 0;
  const bool coverage = o.coverage_target > 0;
  Probes probes;
  for (int y = step / 2; y < mi.height; y += step)
    for (int x = step / 2; x < mi.width; x += step) {
      const float z = mi.At(x, y);
      if (!(z > 0)) continue;
      const uint32_t probe = static_cast<uint32_t>(probes.count++);
      if (tiled) probes.xy.emplace_back(x + 0.5f, y + 0.5f);
      if (o.cover_own_estimates) probes.own_depths.push_back(z);
      const Eigen::Vector3d p =
          world_from_i * (ci.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * z);
      const Eigen::Vector3d to_i = centre_i - p;
      bool agreed = false;
      for (Candidate& c : *cands) {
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
        if (alpha < weight.min_alpha) continue;
        agreed = true;
        ++c.agreeing;
        c.parallax.push_back(alpha);
        const double contribution = weight(alpha) * std::min(da, db) / std::max(da, db);
        c.score += contribution;
        if ((coverage || tiled) && contribution > 0)
          c.contributions.emplace_back(probe, static_cast<float>(contribution));
      }
      if (agreed) probes.agreeing_depths.push_back(z);
    }
  return probes;
}

// Stage 3: the depth range of the agreeing (and, with cover_own_estimates, of all)
// first-pass depths, with the margin.
void ReselectedDepthRange(const Probes& probes, const SourceReselectionOptions& o,
                          double* depth_min_m, double* depth_max_m) {
  double lo = Percentile(probes.agreeing_depths, o.depth_percentile);
  double hi = Percentile(probes.agreeing_depths, 1 - o.depth_percentile);
  if (o.cover_own_estimates) {
    lo = std::min(lo, Percentile(probes.own_depths, o.depth_percentile));
    hi = std::max(hi, Percentile(probes.own_depths, 1 - o.depth_percentile));
  }
  *depth_min_m = lo / (1 + o.depth_range_margin);
  *depth_max_m = std::max(hi * (1 + o.depth_range_margin), 1.01 * *depth_min_m);
}

using RankedCandidates = std::vector<std::pair<SourceView, const Candidate*>>;

// Stage 4: the candidates that scored, best first, each with its candidate.
RankedCandidates RankCandidates(const std::vector<Candidate>& cands, size_t num_probes) {
  RankedCandidates ranked;
  for (const Candidate& c : cands) {
    if (!(c.score > 0)) continue;
    SourceView s;
    s.view = c.view;
    s.score = c.score / num_probes;
    s.shared_fraction = static_cast<double>(c.agreeing) / num_probes;
    s.median_parallax_deg = RadToDeg(Percentile(c.parallax, 0.5));
    ranked.emplace_back(s, &c);
  }
  std::sort(ranked.begin(), ranked.end(),
            [](const auto& a, const auto& b) { return BetterSource(a.first, b.first); });
  return ranked;
}

// Stage 5 (coverage_target > 0), greedy cover: each pick is the candidate adding most where
// the reference still has fewer than coverage_target chosen sources; points covered that
// often count only coverage_excess_weight. The picks come first, the rest stay ranked by
// score.
RankedCandidates CoverFirst(const RankedCandidates& ranked, int pool, size_t num_probes,
                            const SourceReselectionOptions& o) {
  std::vector<const Contributions*> lists;
  for (const auto& r : ranked) lists.push_back(&r.second->contributions);
  std::vector<uint16_t> covered(num_probes, 0);
  const std::vector<int> order = GreedyCover(lists, pool, o, &covered);
  std::vector<char> taken(ranked.size(), 0);
  RankedCandidates reranked;
  for (int k : order) {
    taken[k] = 1;
    reranked.push_back(ranked[k]);
  }
  for (size_t k = 0; k < ranked.size(); ++k)
    if (!taken[k]) reranked.push_back(ranked[k]);
  return reranked;
}

std::vector<SourceView> SourcesOf(const RankedCandidates& ranked) {
  std::vector<SourceView> sources;
  for (const auto& r : ranked) sources.push_back(r.first);
  return sources;
}

// Stage 6: too few candidates agree anywhere: the rest of the PatchMatch sources
// pose-ranked (a pool takes only candidates that agree somewhere, and at least
// num_sources). Returns whether any were missing.
bool FillFromPoses(const std::vector<SourceView>& pose_src, int num_sources,
                   std::vector<SourceView>* chosen) {
  if (static_cast<int>(chosen->size()) >= num_sources) return false;
  for (const SourceView& s : pose_src) {
    if (static_cast<int>(chosen->size()) >= num_sources) break;
    if (std::none_of(chosen->begin(), chosen->end(),
                     [&](const SourceView& c) { return c.view == s.view; }))
      chosen->push_back(s);
  }
  return true;
}

// Stage 7 (source_pool > 0): the pool's members with their agreement (none for a
// pose-ranked fill): the first `pool` that agree somewhere, or num_sources; then their
// tiles. (chosen begins with ranked, in its order; pose-ranked fills follow.)
SourceTiles PoolTiles(const MvsDataset& d, const ImageF32& mi, const RankedCandidates& ranked,
                      size_t num_chosen, int pool, int num_sources, const Probes& probes,
                      const SourceReselectionOptions& o) {
  const size_t in_pool = std::min(
      num_chosen,
      static_cast<size_t>(std::max(num_sources, std::min(pool, static_cast<int>(ranked.size())))));
  std::vector<const Contributions*> lists;
  for (size_t k = 0; k < in_pool; ++k)
    lists.push_back(k < ranked.size() ? &ranked[k].second->contributions : nullptr);
  return MakeSourceTiles(lists, probes.xy, static_cast<double>(d.camera.width) / mi.width,
                         d.camera.width, d.camera.height, num_sources, o);
}

// Stage 8: how many of the first num_sources chosen were not among the first num_sources
// pose-ranked ones.
size_t CountChangedSources(const std::vector<SourceView>& chosen,
                           const std::vector<SourceView>& pose_src, int num_sources) {
  size_t changed = 0;
  for (size_t k = 0; k < chosen.size() && static_cast<int>(k) < num_sources; ++k) {
    bool was = false;
    for (size_t m = 0; m < pose_src.size() && static_cast<int>(m) < num_sources; ++m)
      was = was || pose_src[m].view == chosen[k].view;
    changed += !was;
  }
  return changed;
}

// View i chosen again (stages 1 to 8), or its pose choice kept (cut to `keep`) when it has
// no first-pass map, no pose-ranked source or too few agreeing probes.
void ReselectView(const MvsDataset& d, size_t i, const ViewSelection& pose,
                  const std::vector<ImageF32>& depths, const SourceReselectionOptions& o,
                  int num_sources, size_t keep, ViewSelection* sel, ReselectionStats* st) {
  const ImageF32& mi = depths[i];
  const auto& pose_src = pose.sources[i];
  auto keep_pose = [&] {
    ++st->views_kept;
    if (sel->sources[i].size() > keep) sel->sources[i].resize(keep);
  };
  if (mi.data.empty() || pose_src.empty()) return keep_pose();
  OFFSITE_CHECK(mi.channels == 1, "first-pass depth map of {} has {} channels", d.views[i].name,
                mi.channels);
  std::vector<Candidate> cands = CandidatesWithMaps(d, pose_src, depths, o.num_candidates);
  const Probes probes = ProbeAgreement(d, i, mi, o, &cands);
  st->probes = probes.count;
  st->agreeing = probes.agreeing_depths.size();
  if (static_cast<int>(probes.agreeing_depths.size()) < o.min_agreeing_points) return keep_pose();
  ++st->views_reselected;
  ReselectedDepthRange(probes, o, &sel->depth_min_m[i], &sel->depth_max_m[i]);
  RankedCandidates ranked = RankCandidates(cands, probes.count);
  const bool tiled = o.source_pool > 0;
  const int pool = tiled ? std::max(num_sources, o.source_pool) : num_sources;
  if (o.coverage_target > 0) ranked = CoverFirst(ranked, pool, probes.count, o);
  std::vector<SourceView> chosen = SourcesOf(ranked);
  if (FillFromPoses(pose_src, num_sources, &chosen)) ++st->views_filled;
  const size_t kept = std::max(keep, static_cast<size_t>(pool));
  if (chosen.size() > kept) chosen.resize(kept);
  if (tiled) sel->tiles[i] = PoolTiles(d, mi, ranked, chosen.size(), pool, num_sources, probes, o);
  st->sources_changed += CountChangedSources(chosen, pose_src, num_sources);
  sel->sources[i] = std::move(chosen);
}

ReselectionStats SumStats(const std::vector<ReselectionStats>& per) {
  ReselectionStats total;
  for (const ReselectionStats& s : per) {
    total.views_reselected += s.views_reselected;
    total.views_kept += s.views_kept;
    total.views_filled += s.views_filled;
    total.probes += s.probes;
    total.agreeing += s.agreeing;
    total.sources_changed += s.sources_changed;
  }
  return total;
}

}  // namespace

ViewSelection ReselectViews(const MvsDataset& d, const ViewSelection& pose,
                            const std::vector<ImageF32>& depths, const SourceReselectionOptions& o,
                            int num_sources, int keep_at_least, ReselectionStats* stats) {
  OFFSITE_CHECK(o.Check(), "invalid SourceReselectionOptions");
  const size_t n = d.views.size();
  OFFSITE_CHECK(depths.size() == n && pose.sources.size() == n, "{} depth maps for {} views",
                depths.size(), n);
  OFFSITE_CHECK(num_sources >= 1, "num_sources {} < 1", num_sources);
  const size_t keep = static_cast<size_t>(std::max(num_sources, keep_at_least));
  ViewSelection sel = pose;
  sel.tiles.assign(n, SourceTiles());
  std::vector<ReselectionStats> per(n);
  ForEachView(
      n, [&](size_t i) { ReselectView(d, i, pose, depths, o, num_sources, keep, &sel, &per[i]); });
  sel.views_without_sources = CountViewsWithoutSources(sel);
  if (stats) *stats = SumStats(per);
  return sel;
}

}  // namespace offsite
