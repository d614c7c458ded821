#include "mvs/level_solver.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"

namespace offsite {
namespace patch_match_internal {
namespace {

// Mean of the k smallest of c[0..n) (k <= n <= 32), by insertion into a short sorted list.
inline float MeanOfSmallest(const float* c, int n, int k) {
  float best[32];
  int nb = 0;
  for (int j = 0; j < n; ++j) {
    if (nb == k && c[j] >= best[nb - 1]) continue;
    int pos = nb < k ? nb++ : nb - 1;
    while (pos > 0 && best[pos - 1] > c[j]) {
      best[pos] = best[pos - 1];
      --pos;
    }
    best[pos] = c[j];
  }
  float sum = 0;
  for (int j = 0; j < k; ++j) sum += best[j];
  return sum / k;
}

inline void Normalize(float n[3]) {
  const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (len > 0) {
    n[0] /= len;
    n[1] /= len;
    n[2] /= len;
  }
}

// fn(begin, end) over blocks of the rows of `st`, in parallel.
template <typename Fn>
void ForEachRowBlock(const LevelState& st, Fn&& fn) {
  ParallelFor(static_cast<size_t>(st.height), 0, 4, [&](size_t begin, size_t end) {
    fn(static_cast<int>(begin), static_cast<int>(end));
  });
}

// fn(x, y, window scratch, evaluation count) over every pixel of `st`, rows in parallel;
// the evaluations are added to *counter and, when given, *textured.
template <typename Fn>
void ForEachPixel(const LevelState& st, std::atomic<size_t>* counter,
                  std::atomic<size_t>* textured, Fn&& fn) {
  ForEachRowBlock(st, [&](int begin, int end) {
    RefWindow rw;
    size_t evals = 0;
    for (int y = begin; y < end; ++y)
      for (int x = 0; x < st.width; ++x) fn(x, y, rw, evals);
    counter->fetch_add(evals, std::memory_order_relaxed);
    if (textured) textured->fetch_add(evals, std::memory_order_relaxed);
  });
}

}  // namespace

LevelCamera MakeLevelCamera(const PinholeCamera& c, int w, int h) {
  const double sx = static_cast<double>(w) / c.width, sy = static_cast<double>(h) / c.height;
  LevelCamera l;
  l.width = w;
  l.height = h;
  l.fx = static_cast<float>(c.fx * sx);
  l.fy = static_cast<float>(c.fy * sy);
  l.cx = static_cast<float>(c.cx * sx - 0.5);
  l.cy = static_cast<float>(c.cy * sy - 0.5);
  return l;
}

std::vector<SourceLevel> MakeSourceLevels(const StereoView& ref,
                                          const std::vector<StereoView>& sources,
                                          const LevelCamera& rcam, int level) {
  std::vector<SourceLevel> out;
  Eigen::Matrix3d kr_inv = Eigen::Matrix3d::Identity();
  kr_inv(0, 0) = 1.0 / rcam.fx;
  kr_inv(1, 1) = 1.0 / rcam.fy;
  kr_inv(0, 2) = -rcam.cx / rcam.fx;
  kr_inv(1, 2) = -rcam.cy / rcam.fy;
  for (const StereoView& s : sources) {
    const ImageF32& img = s.image->levels.at(level);
    const LevelCamera scam = MakeLevelCamera(s.camera, img.width, img.height);
    Eigen::Matrix3d ks = Eigen::Matrix3d::Identity();
    ks(0, 0) = scam.fx;
    ks(1, 1) = scam.fy;
    ks(0, 2) = scam.cx;
    ks(1, 2) = scam.cy;
    const Eigen::Isometry3d src_from_ref = s.cam_from_world * ref.cam_from_world.inverse();
    const Eigen::Matrix3d a = ks * src_from_ref.linear() * kr_inv;
    const Eigen::Vector3d b = ks * src_from_ref.translation();
    SourceLevel sl;
    sl.view = GreyView{img.data.data(), img.width, img.height, s.image->quads.at(level).data()};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) sl.a[r * 3 + c] = static_cast<float>(a(r, c));
      sl.b[r] = static_cast<float>(b[r]);
    }
    out.push_back(sl);
  }
  return out;
}

std::vector<GeomSource> MakeGeomSources(const StereoView& ref,
                                        const std::vector<StereoView>& sources,
                                        const std::vector<const ImageF32*>& source_depths,
                                        const std::vector<const ImageF32*>& source_normals) {
  std::vector<GeomSource> geom;
  for (size_t j = 0; j < sources.size(); ++j) {
    GeomSource g;
    const ImageF32* sd = source_depths[j];
    if (sd) {
      OFFSITE_CHECK(sd->channels == 1 && sd->width > 0 && sd->height > 0, "bad source depth map");
      g.depth = sd->data.data();
      if (const ImageF32* sn = source_normals.empty() ? nullptr : source_normals[j]) {
        OFFSITE_CHECK(sn->channels == 3 && sn->width == sd->width && sn->height == sd->height,
                      "source normal map differs from its depth map");
        g.normal = sn->data.data();
      }
      g.width = sd->width;
      g.height = sd->height;
      const LevelCamera sc = MakeLevelCamera(sources[j].camera, sd->width, sd->height);
      g.fx = sc.fx;
      g.fy = sc.fy;
      g.cx = sc.cx;
      g.cy = sc.cy;
    }
    const Eigen::Isometry3d src_from_ref =
        sources[j].cam_from_world * ref.cam_from_world.inverse();
    const Eigen::Matrix3d rot = src_from_ref.linear();
    const Eigen::Vector3d tr = src_from_ref.translation();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        g.r[r * 3 + c] = static_cast<float>(rot(r, c));
        g.rt[r * 3 + c] = static_cast<float>(rot(c, r));
      }
      g.t[r] = static_cast<float>(tr[r]);
    }
    geom.push_back(g);
  }
  return geom;
}

void LevelState::Resize(int w, int h, bool geometric) {
  width = w;
  height = h;
  const size_t n = static_cast<size_t>(w) * h;
  d.assign(n, 0);
  nx.assign(n, 0);
  ny.assign(n, 0);
  nz.assign(n, 0);
  cost.assign(n, kInvalidCost);
  photo.assign(geometric ? n : 0, kInvalidCost);
  skip.assign(geometric ? n : 0, 0);
}

LevelSolver::LevelSolver(const LevelCamera& cam, GreyView ref, std::vector<SourceLevel> src,
                         const WindowPattern& pattern, const float* lut, int lut_size,
                         const PatchMatchOptions& o, float dmin, float dmax,
                         const SourceTiles* tiles, float tile_scale)
    : cam_(cam),
      ref_(ref),
      src_(std::move(src)),
      pattern_(pattern),
      lut_(lut),
      lut_size_(lut_size),
      o_(o),
      dmin_(dmin),
      dmax_(dmax),
      top_k_(std::min<int>(o.top_k, static_cast<int>(src_.size()))),
      tiles_(tiles),
      tile_scale_(tile_scale) {}

uint32_t LevelSolver::SourceMask(int x, int y) const {
  if (!tiles_) return src_.size() >= 32 ? ~0u : (1u << src_.size()) - 1;
  return tiles_->At(static_cast<int>((x + 0.5f) * tile_scale_),
                    static_cast<int>((y + 0.5f) * tile_scale_));
}

void LevelSolver::SetGeometric(std::vector<GeomSource> geom) {
  OFFSITE_CHECK(geom.size() == src_.size(), "one geometric source per source");
  geom_ = std::move(geom);
  geom_weight_ = static_cast<float>(o_.geometric_weight);
  geom_max_px_ = static_cast<float>(o_.geometric_max_error_px);
}

float LevelSolver::GeometricError(const GeomSource& g, const float p[3], float x, float y) const {
  if (!g.depth) return geom_max_px_;
  const float zs = g.r[6] * p[0] + g.r[7] * p[1] + g.r[8] * p[2] + g.t[2];
  if (!(zs > 0)) return geom_max_px_;
  const float xs = g.r[0] * p[0] + g.r[1] * p[1] + g.r[2] * p[2] + g.t[0];
  const float ys = g.r[3] * p[0] + g.r[4] * p[1] + g.r[5] * p[2] + g.t[1];
  const float u = g.fx * xs / zs + g.cx, v = g.fy * ys / zs + g.cy;
  const int iu = static_cast<int>(std::floor(u + 0.5f));
  const int iv = static_cast<int>(std::floor(v + 0.5f));
  if (iu < 0 || iv < 0 || iu >= g.width || iv >= g.height) return geom_max_px_;
  const float ds = g.depth[static_cast<size_t>(iv) * g.width + iu];
  if (!(ds > 0)) return geom_max_px_;
  // The source's point along the same source ray (as COLMAP does), back in the reference.
  const float k = ds / zs;
  const float q[3] = {k * xs - g.t[0], k * ys - g.t[1], k * zs - g.t[2]};
  const float zr = g.rt[6] * q[0] + g.rt[7] * q[1] + g.rt[8] * q[2];
  if (!(zr > 0)) return geom_max_px_;
  const float xr = g.rt[0] * q[0] + g.rt[1] * q[1] + g.rt[2] * q[2];
  const float yr = g.rt[3] * q[0] + g.rt[4] * q[1] + g.rt[5] * q[2];
  const float ex = cam_.fx * xr / zr + cam_.cx - x, ey = cam_.fy * yr / zr + cam_.cy - y;
  return std::min(geom_max_px_, std::sqrt(ex * ex + ey * ey));
}

bool LevelSolver::Prepare(int x, int y, RefWindow* rw) const {
  return PrepareRefWindow(ref_, x, y, pattern_, lut_, lut_size_,
                          static_cast<float>(o_.min_texture_std), rw);
}

void LevelSolver::MakePixel(int x, int y, Pixel* p) const {
  p->x = x;
  p->y = y;
  cam_.Ray(static_cast<float>(x), static_cast<float>(y), p->r);
  const uint32_t mask = SourceMask(x, y);
  p->ns = 0;
  for (int j = 0; j < static_cast<int>(src_.size()); ++j)
    if (mask & (1u << j)) {
      p->views[p->ns] = src_[j].view;
      p->idx[p->ns++] = j;
    }
}

float LevelSolver::Evaluate(int x, int y, const RefWindow& rw, float d, const float n[3],
                            float* photo) const {
  Pixel px;
  MakePixel(x, y, &px);
  return Evaluate(px, rw, d, n, photo);
}
float LevelSolver::Evaluate(const Pixel& px, const RefWindow& rw, float d, const float n[3],
                            float* photo) const {
  const float* r = px.r;
  const float ndr = n[0] * r[0] + n[1] * r[1] + n[2];
  if (photo) *photo = kInvalidCost;
  if (!(ndr < -1e-3f) || !(d > 0)) return kInvalidCost;
  const float q = d * ndr;
  const float m0 = n[0] / cam_.fx / q, m1 = n[1] / cam_.fy / q;
  const float m2 = (n[2] - n[0] * cam_.cx / cam_.fx - n[1] * cam_.cy / cam_.fy) / q;
  const int ns = px.ns;
  const int* idx = px.idx;
  if (ns < 1) return kInvalidCost;
  float hs[32 * 9];
  hs[0] = 0;  // written below; tells GCC's -Wmaybe-uninitialized the array is not unread
  for (int k = 0; k < ns; ++k) {
    const SourceLevel& s = src_[idx[k]];
    float* h = hs + 9 * k;
    for (int row = 0; row < 3; ++row) {
      h[row * 3 + 0] = s.a[row * 3 + 0] + s.b[row] * m0;
      h[row * 3 + 1] = s.a[row * 3 + 1] + s.b[row] * m1;
      h[row * 3 + 2] = s.a[row * 3 + 2] + s.b[row] * m2;
    }
  }
  float costs[32];
  const float x = static_cast<float>(px.x), y = static_cast<float>(px.y);
  WindowCosts(px.views, hs, ns, x, y, pattern_, rw, costs);
  const int top_k = std::min(top_k_, ns);
  const float photometric = MeanOfSmallest(costs, ns, top_k);
  if (photo) *photo = photometric;
  if (geom_.empty()) return photometric;
  const float p[3] = {d * r[0], d * r[1], d};
  for (int k = 0; k < ns; ++k) costs[k] += geom_weight_ * GeometricError(geom_[idx[k]], p, x, y);
  return MeanOfSmallest(costs, ns, top_k);
}

bool LevelSolver::Transfer(int px, int py, float pd, const float n[3], const float r[3],
                           float* d) const {
  float rp[3];
  cam_.Ray(static_cast<float>(px), static_cast<float>(py), rp);
  const float q = pd * (n[0] * rp[0] + n[1] * rp[1] + n[2]);
  const float ndr = n[0] * r[0] + n[1] * r[1] + n[2];
  if (!(ndr < -1e-3f)) return false;
  *d = q / ndr;
  return *d >= dmin_ && *d <= dmax_;
}

float LevelSolver::RandomDepth(Random* rng) const {
  const double inv = 1.0 / dmax_ + rng->Uniform() * (1.0 / dmin_ - 1.0 / dmax_);
  return static_cast<float>(1.0 / inv);
}

void LevelSolver::RandomNormal(int x, int y, Random* rng, float n[3]) const {
  float r[3];
  cam_.Ray(static_cast<float>(x), static_cast<float>(y), r);
  for (int attempt = 0; attempt < 16; ++attempt) {
    // Uniform on the sphere: a point of the unit ball, normalised.
    float len2;
    do {
      n[0] = static_cast<float>(rng->Uniform(-1, 1));
      n[1] = static_cast<float>(rng->Uniform(-1, 1));
      n[2] = static_cast<float>(rng->Uniform(-1, 1));
      len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    } while (len2 > 1.0f || len2 < 1e-6f);
    Normalize(n);
    float ndr = n[0] * r[0] + n[1] * r[1] + n[2];
    if (ndr > 0) {
      n[0] = -n[0];
      n[1] = -n[1];
      n[2] = -n[2];
      ndr = -ndr;
    }
    if (ndr < -0.1f * std::sqrt(r[0] * r[0] + r[1] * r[1] + 1.0f)) return;
  }
  n[0] = 0;  // fronto-parallel
  n[1] = 0;
  n[2] = -1;
}

bool LevelSolver::PerturbNormal(const float r[3], const float n[3], float scale, Random* rng,
                                float out[3]) const {
  out[0] = n[0] + scale * static_cast<float>(rng->Uniform(-1, 1));
  out[1] = n[1] + scale * static_cast<float>(rng->Uniform(-1, 1));
  out[2] = n[2] + scale * static_cast<float>(rng->Uniform(-1, 1));
  Normalize(out);
  return out[0] * r[0] + out[1] * r[1] + out[2] < -0.05f;
}

void LevelSolver::Start(int x, int y, float d, const float n[3], RefWindow* rw, LevelState* st,
                        size_t* evals) const {
  const bool textured = Prepare(x, y, rw);
  float ph = kInvalidCost;
  const float c = textured ? Evaluate(x, y, *rw, d, n, &ph) : kInvalidCost;
  st->Set(st->Index(x, y), d, n, c, ph);
  *evals += textured;
}

void LevelSolver::InitFrom(const ImageF32& depth, const ImageF32& normal, LevelState* st,
                           std::atomic<size_t>* counter, std::atomic<size_t>* textured) const {
  ForEachPixel(*st, counter, textured, [&](int x, int y, RefWindow& rw, size_t& evals) {
    float d, n[3];
    StartPlane(depth, normal, x, y, st->Index(x, y), &d, n);
    Start(x, y, d, n, &rw, st, &evals);
  });
}

bool LevelSolver::StartPlane(const ImageF32& depth, const ImageF32& normal, int x, int y, size_t i,
                             float* d, float n[3]) const {
  for (int c = 0; c < 3; ++c) n[c] = normal.At(x, y, c);
  *d = depth.At(x, y);
  float r[3];
  cam_.Ray(static_cast<float>(x), static_cast<float>(y), r);
  if (*d >= dmin_ && *d <= dmax_ && n[0] * r[0] + n[1] * r[1] + n[2] < -1e-3f) return true;
  Random rng(Random::Derive(o_.seed ^ 0x6E0, i));
  RandomNormal(x, y, &rng, n);
  *d = RandomDepth(&rng);
  return false;
}

bool LevelSolver::Settles(int x, int y, float d, float photo) const {
  return photo <= static_cast<float>(o_.max_cost) &&
         AgreeingSources(x, y, d) >= o_.geometric_settled_views;
}

int LevelSolver::AgreeingSources(int x, int y, float d) const {
  float r[3];
  cam_.Ray(static_cast<float>(x), static_cast<float>(y), r);
  const float p[3] = {d * r[0], d * r[1], d};
  const float max_px = static_cast<float>(o_.geometric_agree_px);
  int agree = 0;
  for (const GeomSource& g : geom_)
    agree += GeometricError(g, p, static_cast<float>(x), static_cast<float>(y)) < max_px;
  return agree;
}

void LevelSolver::RandomInit(LevelState* st, std::atomic<size_t>* counter,
                             std::atomic<size_t>* textured) const {
  ForEachPixel(*st, counter, textured, [&](int x, int y, RefWindow& rw, size_t& evals) {
    const size_t i = st->Index(x, y);
    Random rng(Random::Derive(o_.seed ^ 0x5EED, i));
    float n[3];
    RandomNormal(x, y, &rng, n);
    const float d = RandomDepth(&rng);
    Start(x, y, d, n, &rw, st, &evals);
  });
}

void LevelSolver::Upsample(const LevelState& coarse, const LevelCamera& ccam, LevelState* st,
                           std::atomic<size_t>* counter, std::atomic<size_t>* textured) const {
  ForEachPixel(*st, counter, textured, [&](int x, int y, RefWindow& rw, size_t& evals) {
    const size_t i = st->Index(x, y);
    const int px = std::min(coarse.width - 1, (2 * x + 1) * coarse.width / (2 * st->width));
    const int py = std::min(coarse.height - 1, (2 * y + 1) * coarse.height / (2 * st->height));
    const size_t j = coarse.Index(px, py);
    float n[3] = {coarse.nx[j], coarse.ny[j], coarse.nz[j]};
    float d = 0;
    bool ok = false;
    if (coarse.d[j] > 0) {
      float rp[3], r[3];
      ccam.Ray(static_cast<float>(px), static_cast<float>(py), rp);
      cam_.Ray(static_cast<float>(x), static_cast<float>(y), r);
      const float q = coarse.d[j] * (n[0] * rp[0] + n[1] * rp[1] + n[2]);
      const float ndr = n[0] * r[0] + n[1] * r[1] + n[2];
      if (ndr < -1e-3f) {
        d = q / ndr;
        ok = d >= dmin_ && d <= dmax_;
      }
    }
    if (!ok) {
      Random rng(Random::Derive(o_.seed ^ 0xC0A5E, i));
      RandomNormal(x, y, &rng, n);
      d = RandomDepth(&rng);
    }
    Start(x, y, d, n, &rw, st, &evals);
  });
}

void LevelSolver::Sweeps(LevelState* st, int rng_level, int scale_level, int iterations,
                         bool coarsest, bool far_lines, std::atomic<size_t>* counter) const {
  const int far = far_lines ? std::max(3, o_.far_propagation_px) : 0;
  for (int it = 0; it < iterations; ++it) {
    const float scale = std::ldexp(1.0f, scale_level + iterations - 1 - it);
    const float ds = std::min(0.5f, static_cast<float>(o_.depth_perturbation) * scale);
    const float ns = std::min(1.0f, static_cast<float>(o_.normal_perturbation) * scale);
    for (int colour = 0; colour < 2; ++colour)
      HalfSweep(st, colour, rng_level, it, ds, ns, coarsest, far, counter);
  }
}

void LevelSolver::HalfSweep(LevelState* st, int colour, int level, int iter, float depth_scale,
                            float normal_scale, bool coarsest, int far,
                            std::atomic<size_t>* counter) const {
  ForEachRowBlock(*st, [&](int begin, int end) {
    RefWindow rw;
    size_t evals = 0;
    for (int y = begin; y < end; ++y) {
      for (int x = (y + colour) & 1; x < st->width; x += 2) {
        const size_t i = st->Index(x, y);
        if (!st->skip.empty() && st->skip[i]) continue;  // settled (geometric pass)
        if (!Prepare(x, y, &rw)) continue;  // textureless: left without estimate
        Pixel px;
        MakePixel(x, y, &px);
        Search s;
        s.best.d = st->d[i];
        s.best.n[0] = st->nx[i];
        s.best.n[1] = st->ny[i];
        s.best.n[2] = st->nz[i];
        s.best.cost = st->cost[i];
        if (!st->photo.empty()) s.best.photo = st->photo[i];
        if (s.best.d > 0) {
          s.tried[0] = s.best;
          s.num_tried = 1;
        }
        Propagate(*st, px, rw, far, &s);
        Random rng(Random::Derive(o_.seed, (((static_cast<uint64_t>(level) * 1024 + iter) * 2 +
                                              colour) << 40) ^ i));
        Refine(px, rw, coarsest, depth_scale, normal_scale, &rng, &s);
        st->Set(i, s.best.d, s.best.n, s.best.cost, s.best.photo);
        evals += s.evals;
      }
    }
    counter->fetch_add(evals, std::memory_order_relaxed);
  });
}

void LevelSolver::Consider(const Pixel& px, const RefWindow& rw, float d, const float n[3],
                           Search* s) const {
  for (int t = 0; t < s->num_tried; ++t)
    if (std::abs(s->tried[t].d - d) <= 1e-6f * d && s->tried[t].n[0] == n[0] &&
        s->tried[t].n[1] == n[1] && s->tried[t].n[2] == n[2])
      return;
  if (s->num_tried < 12) {
    s->tried[s->num_tried].d = d;
    std::copy(n, n + 3, s->tried[s->num_tried].n);
    ++s->num_tried;
  }
  ++s->evals;
  float ph;
  const float c = Evaluate(px, rw, d, n, &ph);
  if (c < s->best.cost) {
    s->best.d = d;
    std::copy(n, n + 3, s->best.n);
    s->best.cost = c;
    s->best.photo = ph;
  }
}

void LevelSolver::Propagate(const LevelState& st, const Pixel& px, const RefWindow& rw, int far,
                            Search* s) const {
  const int x = px.x, y = px.y, w = st.width, h = st.height;
  static const int kDir[4][2] = {{0, -1}, {0, 1}, {-1, 0}, {1, 0}};
  for (const auto& dir : kDir) {
    const int nx1 = x + dir[0], ny1 = y + dir[1];
    if (nx1 >= 0 && ny1 >= 0 && nx1 < w && ny1 < h) {
      const size_t j = st.Index(nx1, ny1);
      float d;
      const float n[3] = {st.nx[j], st.ny[j], st.nz[j]};
      if (st.d[j] > 0 && Transfer(nx1, ny1, st.d[j], n, px.r, &d)) Consider(px, rw, d, n, s);
    }
    int best_k = -1;
    float best_c = kInvalidCost;
    for (int k = 3; k <= far; k += 2) {
      const int fx = x + k * dir[0], fy = y + k * dir[1];
      if (fx < 0 || fy < 0 || fx >= w || fy >= h) break;
      const size_t j = st.Index(fx, fy);
      if (st.d[j] > 0 && st.cost[j] < best_c) {
        best_c = st.cost[j];
        best_k = k;
      }
    }
    if (best_k > 0) {
      const int fx = x + best_k * dir[0], fy = y + best_k * dir[1];
      const size_t j = st.Index(fx, fy);
      float d;
      const float n[3] = {st.nx[j], st.ny[j], st.nz[j]};
      if (Transfer(fx, fy, st.d[j], n, px.r, &d)) Consider(px, rw, d, n, s);
    }
  }
}

void LevelSolver::Refine(const Pixel& px, const RefWindow& rw, bool coarsest, float depth_scale,
                         float normal_scale, Random* rng, Search* s) const {
  if (coarsest || s->best.d <= 0) {
    float n[3];
    RandomNormal(px.x, px.y, rng, n);
    Consider(px, rw, RandomDepth(rng), n, s);
  }
  if (s->best.d <= 0) return;
  const Hypothesis base = s->best;
  for (int k = 0; k < o_.num_refinements; ++k) {
    const int type = k % 3;
    float d = base.d, n[3] = {base.n[0], base.n[1], base.n[2]};
    if (type != 2) d = base.d * (1.0f + depth_scale * static_cast<float>(rng->Uniform(-1, 1)));
    if (type != 1 && !PerturbNormal(px.r, base.n, normal_scale, rng, n)) continue;
    if (d < dmin_ || d > dmax_) continue;
    Consider(px, rw, d, n, s);
  }
}

size_t LevelSolver::InitFromSettling(const ImageF32& depth, const ImageF32& normal,
                                     const ImageF32& cost, LevelState* st,
                                     std::atomic<size_t>* counter,
                                     std::atomic<size_t>* textured) const {
  std::atomic<size_t> settled{0};
  ForEachRowBlock(*st, [&](int begin, int end) {
    RefWindow rw;
    size_t evals = 0, carried = 0, count = 0;
    for (int y = begin; y < end; ++y)
      for (int x = 0; x < st->width; ++x) {
        const size_t i = st->Index(x, y);
        float d, n[3];
        const bool own = StartPlane(depth, normal, x, y, i, &d, n);
        const float c = cost.At(x, y);
        if (own && Settles(x, y, d, c)) {
          st->Set(i, d, n, c, c);
          st->skip[i] = 1;
          ++carried;  // textured: the photometric pass estimated it
          ++count;
          continue;
        }
        Start(x, y, d, n, &rw, st, &evals);
        if (Settles(x, y, st->d[i], st->photo[i])) {
          st->skip[i] = 1;
          ++count;
        }
      }
    counter->fetch_add(evals, std::memory_order_relaxed);
    textured->fetch_add(evals + carried, std::memory_order_relaxed);
    settled.fetch_add(count, std::memory_order_relaxed);
  });
  return settled;
}

size_t LevelSolver::MarkSettled(LevelState* st) const {
  std::atomic<size_t> settled{0};
  ForEachRowBlock(*st, [&](int begin, int end) {
    size_t count = 0;
    for (int y = begin; y < end; ++y)
      for (int x = 0; x < st->width; ++x) {
        const size_t i = st->Index(x, y);
        if (Settles(x, y, st->d[i], st->photo[i])) {
          st->skip[i] = 1;
          ++count;
        }
      }
    settled.fetch_add(count, std::memory_order_relaxed);
  });
  return settled;
}

void LevelSolver::SplatSource(const GeomSource& g, int w, int h, Splat* splat) const {
  std::fill(splat->zbuf.begin(), splat->zbuf.end(), std::numeric_limits<float>::infinity());
  for (int v = 0; v < g.height; ++v)
    for (int u = 0; u < g.width; ++u) {
      const size_t k = static_cast<size_t>(v) * g.width + u;
      const float ds = g.depth[k];
      if (!(ds > 0)) continue;
      // The source point and normal in the reference frame: R^T (p - t), R^T n.
      const float ps[3] = {ds * (u - g.cx) / g.fx - g.t[0], ds * (v - g.cy) / g.fy - g.t[1],
                           ds - g.t[2]};
      const float* ns = g.normal + 3 * k;
      float p[3], nr[3];
      for (int r = 0; r < 3; ++r) {
        p[r] = g.rt[r * 3] * ps[0] + g.rt[r * 3 + 1] * ps[1] + g.rt[r * 3 + 2] * ps[2];
        nr[r] = g.rt[r * 3] * ns[0] + g.rt[r * 3 + 1] * ns[1] + g.rt[r * 3 + 2] * ns[2];
      }
      if (!(p[2] > 0)) continue;
      const int x = static_cast<int>(std::floor(cam_.fx * p[0] / p[2] + cam_.cx + 0.5f));
      const int y = static_cast<int>(std::floor(cam_.fy * p[1] / p[2] + cam_.cy + 0.5f));
      if (x < 0 || y < 0 || x >= w || y >= h) continue;
      const size_t i = static_cast<size_t>(y) * w + x;
      if (p[2] >= splat->zbuf[i]) continue;
      splat->zbuf[i] = p[2];
      splat->offset[i] = nr[0] * p[0] + nr[1] * p[1] + nr[2] * p[2];
      std::copy(nr, nr + 3, &splat->normal[3 * i]);
    }
}

size_t LevelSolver::ViewHypotheses(LevelState* st, std::atomic<size_t>* counter) const {
  const size_t n = static_cast<size_t>(st->width) * st->height;
  Splat splat{std::vector<float>(n), std::vector<float>(n), std::vector<float>(3 * n)};
  std::atomic<size_t> taken{0};
  for (const GeomSource& g : geom_) {
    if (!g.depth || !g.normal) continue;
    SplatSource(g, st->width, st->height, &splat);
    ForEachPixel(*st, counter, nullptr, [&](int x, int y, RefWindow& rw, size_t& evals) {
      const size_t i = st->Index(x, y);
      if (st->skip[i] || !(splat.zbuf[i] < std::numeric_limits<float>::infinity())) return;
      const float* nr = &splat.normal[3 * i];
      float r[3];
      cam_.Ray(static_cast<float>(x), static_cast<float>(y), r);
      const float ndr = nr[0] * r[0] + nr[1] * r[1] + nr[2];
      if (!(ndr < -1e-3f)) return;  // seen edge-on or from behind here
      const float d = splat.offset[i] / ndr;
      if (!(d >= dmin_ && d <= dmax_) || !Prepare(x, y, &rw)) return;
      ++evals;
      float ph;
      const float c = Evaluate(x, y, rw, d, nr, &ph);
      if (c < st->cost[i] && AgreeingSources(x, y, d) >= o_.geometric_view_hypothesis_views) {
        st->Set(i, d, nr, c, ph);
        taken.fetch_add(1, std::memory_order_relaxed);
      }
    });
  }
  return taken;
}

}  // namespace patch_match_internal
}  // namespace offsite
