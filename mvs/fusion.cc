#include "mvs/fusion.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"
#include "core/stopwatch.h"

namespace offsite {

namespace {

struct Claim {
  int neighbour = 0;   // index into the reference's neighbour list
  int pixel = 0;       // y * width + x in that view
  Eigen::Vector3d point;
  Eigen::Vector3f normal;  // world frame
  Eigen::Vector3f color;
  Eigen::Vector2f uv;      // pixel centre
};

// A neighbour of the reference view: its maps, the transforms between the two and its
// pixels' used flags.
struct Neighbour {
  int view = -1;
  FusionView v;
  Eigen::Isometry3d from_ref, to_ref;
  Eigen::Isometry3d world_from_cam;
  std::vector<uint8_t>* used;
};

// When a neighbour's pixel agrees with a reference pixel (FusionOptions).
struct Agreement {
  explicit Agreement(const FusionOptions& o)
      : cos_max(std::cos(o.max_normal_error_deg * 3.14159265358979323846 / 180.0)),
        reproj_sq(o.max_reproj_error_px * o.max_reproj_error_px),
        max_relative_depth_error(o.max_relative_depth_error) {}
  double cos_max, reproj_sq, max_relative_depth_error;
};

// Stage 1: the reference's neighbours not visited yet (with revisit: all but itself; each
// once, in view order) that have a depth map, their used flags allocated on first use.
std::vector<Neighbour> LoadNeighbours(int self, const std::vector<int>& neighbours, int num_views,
                                      const std::vector<char>& visited, bool revisit,
                                      const FusionViewProvider& provider,
                                      const Eigen::Isometry3d& ref_world_from_cam,
                                      std::vector<std::vector<uint8_t>>* used) {
  std::vector<int> js;
  for (int j : neighbours)
    if (j >= 0 && j < num_views && j != self && (revisit || !visited[j])) js.push_back(j);
  std::sort(js.begin(), js.end());
  js.erase(std::unique(js.begin(), js.end()), js.end());
  std::vector<Neighbour> nbs;
  for (int j : js) {
    Neighbour nb;
    nb.view = j;
    nb.v = provider(j);
    if (!nb.v.depth) continue;
    nb.from_ref = nb.v.cam_from_world * ref_world_from_cam;
    nb.to_ref = nb.from_ref.inverse();
    nb.world_from_cam = nb.v.cam_from_world.inverse();
    if ((*used)[j].empty())
      (*used)[j].assign(static_cast<size_t>(nb.v.depth->width) * nb.v.depth->height, 0);
    nb.used = &(*used)[j];
    nbs.push_back(std::move(nb));
  }
  return nbs;
}

// Stage 2a: the claims reference pixel (x, y) at depth d makes: every neighbour pixel it
// projects to that nobody took yet, whose depth, reprojection and normal agree.
void ClaimsOfPixel(const FusionView& ref, int x, int y, float d, const std::vector<Neighbour>& nbs,
                   const Agreement& a, std::vector<Claim>* out) {
  const Eigen::Vector3d p = ref.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * d;
  const Eigen::Vector3d n(ref.normal->At(x, y, 0), ref.normal->At(x, y, 1),
                          ref.normal->At(x, y, 2));
  for (size_t k = 0; k < nbs.size(); ++k) {
    const Neighbour& nb = nbs[k];
    const Eigen::Vector3d q = nb.from_ref * p;
    if (q.z() <= 0) continue;
    const Eigen::Vector2d uv = nb.v.camera.Project(q);
    if (!nb.v.camera.InImage(uv)) continue;
    const int qx = static_cast<int>(uv.x()), qy = static_cast<int>(uv.y());
    const int qw = nb.v.depth->width;
    const int qi = qy * qw + qx;
    if ((*nb.used)[qi]) continue;
    const float dq = nb.v.depth->At(qx, qy);
    if (!(dq > 0) || std::abs(q.z() - dq) > a.max_relative_depth_error * dq) continue;
    const Eigen::Vector3d q2 = nb.v.camera.Unproject(Eigen::Vector2d(qx + 0.5, qy + 0.5)) * dq;
    const Eigen::Vector3d p2 = nb.to_ref * q2;
    if (p2.z() <= 0) continue;
    const Eigen::Vector2d back = ref.camera.Project(p2);
    const double ex = back.x() - (x + 0.5), ey = back.y() - (y + 0.5);
    if (ex * ex + ey * ey > a.reproj_sq) continue;
    const Eigen::Vector3d nq(nb.v.normal->At(qx, qy, 0), nb.v.normal->At(qx, qy, 1),
                             nb.v.normal->At(qx, qy, 2));
    if ((nb.from_ref.linear() * n).dot(nq) < a.cos_max) continue;
    Claim c;
    c.neighbour = static_cast<int>(k);
    c.pixel = qi;
    c.point = nb.world_from_cam * q2;
    c.normal = (nb.world_from_cam.linear() * nq).cast<float>();
    const uint8_t* col = nb.v.color->At(qx, qy);
    c.color = Eigen::Vector3f(col[0], col[1], col[2]);
    c.uv = Eigen::Vector2f(qx + 0.5f, qy + 0.5f);
    out->push_back(c);
  }
}

// The claims of a band's sampled row r, pixel after pixel: those of its pixel x / step are
// claims[r][start[r][x / step] .. start[r][x / step + 1]). Kept across bands and views (no
// allocation per pixel).
struct BandClaims {
  BandClaims(int rows, int row_pixels)
      : row_pixels(row_pixels), claims(rows), start(rows, std::vector<int>(row_pixels + 1)) {}
  int row_pixels;
  std::vector<std::vector<Claim>> claims;
  std::vector<std::vector<int>> start;
};

// Stage 2 (parallel, read-only): the claims each sampled reference pixel of rows
// [y0, y1) that nobody took yet would make.
void ClaimBand(const FusionView& ref, const std::vector<uint8_t>& used_ref, int y0, int y1,
               int step, const std::vector<Neighbour>& nbs, const Agreement& a, BandClaims* band) {
  const int w = ref.depth->width;
  const auto claim_rows = [&](size_t begin, size_t end) {
    for (int y = y0 + static_cast<int>(begin); y < y0 + static_cast<int>(end); ++y) {
      if ((y - y0) % step) continue;
      std::vector<Claim>& out = band->claims[(y - y0) / step];
      std::vector<int>& start = band->start[(y - y0) / step];
      out.clear();
      for (int x = 0; x < w; x += step) {
        start[x / step] = static_cast<int>(out.size());
        const size_t pi = static_cast<size_t>(y) * w + x;
        const float d = ref.depth->At(x, y);
        if (!(d > 0) || used_ref[pi]) continue;
        ClaimsOfPixel(ref, x, y, d, nbs, a, &out);
      }
      start[band->row_pixels] = static_cast<int>(out.size());
    }
  };
  ParallelFor(static_cast<size_t>(y1 - y0), 0, static_cast<size_t>(step), claim_rows);
}

// Stage 3a: of the claims of sampled row r's pixel xs (= x / step), those on pixels nobody
// took yet are taken (whether or not the point stays), into `accepted`.
void AcceptClaims(const BandClaims& band, int r, int xs, const std::vector<Neighbour>& nbs,
                  std::vector<const Claim*>* accepted) {
  const Claim* cl = band.claims[r].data();
  accepted->clear();
  for (int k = band.start[r][xs], end = band.start[r][xs + 1]; k < end; ++k) {
    uint8_t& u = (*nbs[cl[k].neighbour].used)[cl[k].pixel];
    if (u) continue;
    u = 1;
    accepted->push_back(&cl[k]);
  }
}

// Stage 3b: the fused point of reference pixel (x, y) at depth d and the accepted claims:
// mean position, normal and colour, and its view count in `num_views`; returns its index in
// the cloud.
int AddFusedPoint(const FusionView& ref, const Eigen::Isometry3d& ref_world_from_cam, int x, int y,
                  float d, const std::vector<const Claim*>& accepted, PointCloud* cloud,
                  std::vector<float>* num_views) {
  const int count = 1 + static_cast<int>(accepted.size());
  const Eigen::Matrix3d ref_rot = ref_world_from_cam.linear();
  const Eigen::Vector3d p_cam = ref.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * d;
  Eigen::Vector3d sum_p = ref_world_from_cam * p_cam;
  Eigen::Vector3f sum_n =
      (ref_rot *
       Eigen::Vector3d(ref.normal->At(x, y, 0), ref.normal->At(x, y, 1), ref.normal->At(x, y, 2)))
          .cast<float>();
  const uint8_t* col = ref.color->At(x, y);
  Eigen::Vector3f sum_c(col[0], col[1], col[2]);
  for (const Claim* c : accepted) {
    sum_p += c->point;
    sum_n += c->normal;
    sum_c += c->color;
  }
  const int index = static_cast<int>(cloud->points.size());
  cloud->points.push_back(sum_p / count);
  const float nlen = sum_n.norm();
  cloud->normals.push_back(nlen > 0 ? Eigen::Vector3f(sum_n / nlen) : Eigen::Vector3f::Zero());
  const Eigen::Vector3f c = sum_c / static_cast<float>(count);
  cloud->colors.push_back(Eigen::Matrix<uint8_t, 3, 1>(static_cast<uint8_t>(std::lround(c.x())),
                                                       static_cast<uint8_t>(std::lround(c.y())),
                                                       static_cast<uint8_t>(std::lround(c.z()))));
  num_views->push_back(static_cast<float>(count));
  return index;
}

// The tracks thinned evenly: the stride doubles and only points at a multiple of it stay.
void ThinTracks(size_t* stride, std::vector<FusedTrack>* tracks) {
  *stride *= 2;
  std::vector<FusedTrack> kept;
  for (auto& tr : *tracks)
    if (tr.point % *stride == 0) kept.push_back(std::move(tr));
  *tracks = std::move(kept);
}

// Stage 3c: the track of point `index` (reference view i's pixel (x, y) and the accepted
// claims), when it falls on the stride; thinned when twice max_tracks are kept.
void AddTrack(int index, int i, int x, int y, const std::vector<const Claim*>& accepted,
              const std::vector<Neighbour>& nbs, size_t max_tracks, size_t* stride,
              std::vector<FusedTrack>* tracks) {
  if (max_tracks == 0 || index % *stride != 0) return;
  FusedTrack t;
  t.point = index;
  t.observations.push_back({i, Eigen::Vector2f(x + 0.5f, y + 0.5f)});
  for (const Claim* c : accepted) t.observations.push_back({nbs[c->neighbour].view, c->uv});
  tracks->push_back(std::move(t));
  if (tracks->size() >= 2 * max_tracks) ThinTracks(stride, tracks);
}

// One reference view: band after band, the claims (stage 2), then in pixel order each
// pixel nobody took yet starts a cluster with the claims nobody took (stage 3) and becomes
// a point when it has min_views pixels.
void FuseView(int i, const FusionView& ref, const std::vector<Neighbour>& nbs,
              const FusionOptions& o, std::vector<uint8_t>* used_ref, size_t* track_stride,
              FusionResult* res) {
  const int w = ref.depth->width, h = ref.depth->height;
  const Eigen::Isometry3d ref_world_from_cam = ref.cam_from_world.inverse();
  const Agreement agreement(o);
  const size_t max_tracks = static_cast<size_t>(o.max_sparse_points);
  const int step = o.pixel_step;
  const int band_rows = 32 * step;
  BandClaims band(32, (w + step - 1) / step);
  std::vector<const Claim*> accepted;
  std::vector<float>& num_views = res->cloud.scalars.at("num_views");
  for (int y0 = 0; y0 < h; y0 += band_rows) {
    const int y1 = std::min(h, y0 + band_rows);
    ClaimBand(ref, *used_ref, y0, y1, step, nbs, agreement, &band);
    for (int y = y0; y < y1; y += step)
      for (int x = 0; x < w; x += step) {
        const size_t pi = static_cast<size_t>(y) * w + x;
        const float d = ref.depth->At(x, y);
        if (!(d > 0) || (*used_ref)[pi]) continue;
        (*used_ref)[pi] = 1;
        ++res->clusters;
        AcceptClaims(band, (y - y0) / step, x / step, nbs, &accepted);
        const int count = 1 + static_cast<int>(accepted.size());
        if (count < o.min_views) {
          ++res->dropped_few_views;
          if (o.revisit) {  // the pixels go back: a later view may fuse them with others
            (*used_ref)[pi] = 0;
            for (const Claim* c : accepted) (*nbs[c->neighbour].used)[c->pixel] = 0;
          }
          continue;
        }
        res->pixels_fused += count;
        const int index =
            AddFusedPoint(ref, ref_world_from_cam, x, y, d, accepted, &res->cloud, &num_views);
        AddTrack(index, i, x, y, accepted, nbs, max_tracks, track_stride, &res->tracks);
      }
  }
}

}  // namespace

FusionView MakeFusionView(const PinholeCamera& camera, const Eigen::Isometry3d& cam_from_world,
                          std::shared_ptr<const DepthNormalMaps> maps,
                          std::shared_ptr<const ImageRgb8> color) {
  FusionView fv;
  fv.camera = camera;
  fv.cam_from_world = cam_from_world;
  if (!maps) return fv;
  fv.depth = std::shared_ptr<const ImageF32>(maps, &maps->depth);
  fv.normal = std::shared_ptr<const ImageF32>(maps, &maps->normal);
  fv.color = std::move(color);
  return fv;
}

std::vector<std::vector<int>> NeighboursBothWays(const std::vector<std::vector<int>>& check) {
  std::vector<std::vector<int>> neighbours(check.size());
  for (size_t i = 0; i < check.size(); ++i)
    for (int j : check[i]) {
      neighbours[i].push_back(j);
      neighbours[j].push_back(static_cast<int>(i));
    }
  return neighbours;
}

FusionResult FuseDepthMaps(int num_views, const std::vector<std::vector<int>>& neighbours,
                           const FusionViewProvider& provider, const FusionOptions& o,
                           const std::function<void(int)>& on_view_done) {
  OFFSITE_CHECK(o.Check(), "invalid FusionOptions");
  OFFSITE_CHECK(static_cast<int>(neighbours.size()) == num_views, "neighbour lists: {} for {} views",
                neighbours.size(), num_views);
  const Stopwatch t0;
  FusionResult res;
  std::vector<std::vector<uint8_t>> used(num_views);
  std::vector<char> visited(num_views, 0);
  size_t track_stride = 1;
  const size_t max_tracks = static_cast<size_t>(o.max_sparse_points);
  res.cloud.scalars.emplace("num_views", std::vector<float>());  // even when no point is fused
  for (int i = 0; i < num_views; ++i) {
    const FusionView ref = provider(i);
    visited[i] = 1;
    if (ref.depth) {
      if (used[i].empty())
        used[i].assign(static_cast<size_t>(ref.depth->width) * ref.depth->height, 0);
      const std::vector<Neighbour> nbs =
          LoadNeighbours(i, neighbours[i], num_views, visited, o.revisit, provider,
                         ref.cam_from_world.inverse(), &used);
      FuseView(i, ref, nbs, o, &used[i], &track_stride, &res);
      if (!o.revisit) std::vector<uint8_t>().swap(used[i]);  // never touched again
    }
    if (on_view_done) on_view_done(i);
  }
  while (res.tracks.size() > max_tracks) ThinTracks(&track_stride, &res.tracks);
  res.time_s = t0.ElapsedS();
  return res;
}

}  // namespace offsite
