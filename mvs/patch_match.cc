#include "mvs/patch_match.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <ctime>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "core/stopwatch.h"
#include "mvs/photo_consistency.h"

namespace offsite {

size_t GreyPyramid::Bytes() const {
  size_t b = 0;
  for (const auto& l : levels) b += l.data.size() * sizeof(float);
  for (const auto& q : quads) b += q.size() * sizeof(uint64_t);
  return b;
}

size_t DepthNormalMap::Bytes() const {
  return (depth.data.size() + normal.data.size() + cost.data.size()) * sizeof(float);
}

int PatchMatchLevels(int width, int height, const PatchMatchOptions& o) {
  if (o.num_levels > 0) return o.num_levels;
  int levels = 1;
  int longer = std::max(width, height);
  while (longer / 2 >= o.min_level_px && levels < 8) {
    longer /= 2;
    ++levels;
  }
  return levels;
}

GreyPyramid MakeGreyPyramid(const ImageRgb8& rgb, int num_levels) {
  OFFSITE_CHECK(rgb.width > 0 && rgb.height > 0 && num_levels >= 1, "empty image");
  GreyPyramid p;
  ImageF32 base(rgb.width, rgb.height, 1);
  const size_t n = static_cast<size_t>(rgb.width) * rgb.height;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* c = &rgb.data[i * 3];
    base.data[i] = (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]) * (1.0f / 255.0f);
  }
  p.levels.push_back(std::move(base));
  for (int l = 1; l < num_levels; ++l) {
    const ImageF32& prev = p.levels.back();
    const int w = std::max(1, (prev.width + 1) / 2), h = std::max(1, (prev.height + 1) / 2);
    cv::Mat src(prev.height, prev.width, CV_32F, const_cast<float*>(prev.data.data()));
    ImageF32 next(w, h, 1);
    cv::Mat dst(h, w, CV_32F, next.data.data());
    cv::resize(src, dst, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    p.levels.push_back(std::move(next));
  }
  for (const auto& l : p.levels) p.quads.push_back(MakeBilinearQuads(l.data.data(), l.width, l.height));
  return p;
}

namespace {

// Intrinsics in pixel index coordinates (integer = pixel centre) at one pyramid level.
struct LevelCamera {
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  void Ray(float x, float y, float r[3]) const {
    r[0] = (x - cx) / fx;
    r[1] = (y - cy) / fy;
    r[2] = 1.0f;
  }
};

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

// Source geometry at one level: H(plane) = A + b m^T with A = K_s R K_r^-1, b = K_s t.
struct SourceLevel {
  GreyView view;
  float a[9];
  float b[3];
};

// A source's photometric depth map for the geometric pass, with the transform from the
// reference camera to the source's and back (both cameras in index coordinates at level 0).
struct GeomSource {
  const float* depth = nullptr;   // nullptr: the source has no map (maximal error)
  const float* normal = nullptr;  // its normals (3 channels), nullptr: none (no view hypotheses)
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float r[9], t[3];          // source_from_ref
  float rt[9];               // R^T (ref_from_source = R^T (p - t))
};

struct Hypothesis {
  float d = 0;
  float n[3] = {0, 0, 0};
  float cost = kInvalidCost;
  float photo = kInvalidCost;  // its photometric part (the geometric pass)
};

struct LevelState {
  int width = 0, height = 0;
  std::vector<float> d, nx, ny, nz, cost;
  // The geometric pass only: the photometric part of each cost (the output's cost), and the
  // pixels left out of the sweeps (settled: already consistent with enough sources).
  std::vector<float> photo;
  std::vector<uint8_t> skip;
  void Resize(int w, int h, bool geometric = false) {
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
  size_t Index(int x, int y) const { return static_cast<size_t>(y) * width + x; }
  void Set(size_t i, float depth, const float n[3], float c, float ph) {
    d[i] = depth;
    nx[i] = n[0];
    ny[i] = n[1];
    nz[i] = n[2];
    cost[i] = c;
    if (!photo.empty()) photo[i] = ph;
  }
};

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

class LevelSolver {
 public:
  LevelSolver(const LevelCamera& cam, GreyView ref, std::vector<SourceLevel> src,
              const WindowPattern& pattern, const float* lut, int lut_size,
              const PatchMatchOptions& o, float dmin, float dmax,
              const SourceTiles* tiles = nullptr, float tile_scale = 1)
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
        tile_scale_(tile_scale) {
  }

  // The sources matched at pixel (x, y) of this level: its tile's, or all.
  uint32_t SourceMask(int x, int y) const {
    if (!tiles_) return src_.size() >= 32 ? ~0u : (1u << src_.size()) - 1;
    return tiles_->At(static_cast<int>((x + 0.5f) * tile_scale_),
                      static_cast<int>((y + 0.5f) * tile_scale_));
  }

  // Turns on the geometric term (one entry per source, in the order of the sources).
  void SetGeometric(std::vector<GeomSource> geom) {
    OFFSITE_CHECK(geom.size() == src_.size(), "one geometric source per source");
    geom_ = std::move(geom);
    geom_weight_ = static_cast<float>(o_.geometric_weight);
    geom_max_px_ = static_cast<float>(o_.geometric_max_error_px);
  }

  // Forward-backward reprojection error (px, clamped) of the reference point `p` (camera
  // frame) seen from reference pixel (x, y), against source g's depth map: p into the
  // source, the source's depth at the nearest pixel, that point back into the reference.
  float GeometricError(const GeomSource& g, const float p[3], float x, float y) const {
    if (!g.depth) return geom_max_px_;
    const float zs = g.r[6] * p[0] + g.r[7] * p[1] + g.r[8] * p[2] + g.t[2];
    if (!(zs > 0)) return geom_max_px_;
    const float xs = g.r[0] * p[0] + g.r[1] * p[1] + g.r[2] * p[2] + g.t[0];
    const float ys = g.r[3] * p[0] + g.r[4] * p[1] + g.r[5] * p[2] + g.t[1];
    const float u = g.fx * xs / zs + g.cx, v = g.fy * ys / zs + g.cy;
    const int iu = static_cast<int>(std::floor(u + 0.5f)), iv = static_cast<int>(std::floor(v + 0.5f));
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

  bool Prepare(int x, int y, RefWindow* rw) const {
    return PrepareRefWindow(ref_, x, y, pattern_, lut_, lut_size_,
                            static_cast<float>(o_.min_texture_std), rw);
  }

  // What every plane evaluated at pixel (x, y) shares: its ray and its tile's sources
  // (all without tiles), compacted. Made once per pixel, not once per plane.
  struct Pixel {
    int x = 0, y = 0;
    float r[3];
    int ns = 0;
    int idx[32];
    GreyView views[32];
  };
  void MakePixel(int x, int y, Pixel* p) const {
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

  // Aggregated cost of plane (d, n) at pixel (x, y), with the geometric term when it is on;
  // *photo (when given) receives the photometric aggregate alone.
  float Evaluate(int x, int y, const RefWindow& rw, float d, const float n[3],
                 float* photo = nullptr) const {
    Pixel px;
    MakePixel(x, y, &px);
    return Evaluate(px, rw, d, n, photo);
  }
  float Evaluate(const Pixel& px, const RefWindow& rw, float d, const float n[3],
                 float* photo = nullptr) const {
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

  // Depth along ray r (of the pixel it is transferred to) of the plane through neighbour
  // (px, py) at depth pd with normal n.
  bool Transfer(int px, int py, float pd, const float n[3], const float r[3], float* d) const {
    float rp[3];
    cam_.Ray(static_cast<float>(px), static_cast<float>(py), rp);
    const float q = pd * (n[0] * rp[0] + n[1] * rp[1] + n[2]);
    const float ndr = n[0] * r[0] + n[1] * r[1] + n[2];
    if (!(ndr < -1e-3f)) return false;
    *d = q / ndr;
    return *d >= dmin_ && *d <= dmax_;
  }

  float RandomDepth(Random* rng) const {
    const double inv = 1.0 / dmax_ + rng->Uniform() * (1.0 / dmin_ - 1.0 / dmax_);
    return static_cast<float>(1.0 / inv);
  }

  // A random unit normal facing the camera at (x, y).
  void RandomNormal(int x, int y, Random* rng, float n[3]) const {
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

  // n perturbed by up to `scale` per component; false when it no longer faces ray r.
  bool PerturbNormal(const float r[3], const float n[3], float scale, Random* rng, float out[3]) const {
    out[0] = n[0] + scale * static_cast<float>(rng->Uniform(-1, 1));
    out[1] = n[1] + scale * static_cast<float>(rng->Uniform(-1, 1));
    out[2] = n[2] + scale * static_cast<float>(rng->Uniform(-1, 1));
    Normalize(out);
    return out[0] * r[0] + out[1] * r[1] + out[2] < -0.05f;
  }

  // One red (colour 0) or black (colour 1) half-sweep.
  // `level` keys the random draws (distinct per pass); `far_lines` turns on propagation
  // along the 4 longer lines.
  void HalfSweep(LevelState* st, int colour, int level, int iter, float depth_scale,
                 float normal_scale, bool coarsest, bool far_lines,
                 std::atomic<size_t>* counter) const {
    const int w = st->width, h = st->height;
    const int far = far_lines ? std::max(3, o_.far_propagation_px) : 0;
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
      RefWindow rw;
      size_t evals = 0;
      for (int y = rows.begin(); y < rows.end(); ++y) {
        for (int x = (y + colour) & 1; x < w; x += 2) {
          const size_t i = st->Index(x, y);
          if (!st->skip.empty() && st->skip[i]) continue;  // settled (geometric pass)
          if (!Prepare(x, y, &rw)) continue;  // textureless: left without estimate
          Pixel px;
          MakePixel(x, y, &px);
          Hypothesis best;
          best.d = st->d[i];
          best.n[0] = st->nx[i];
          best.n[1] = st->ny[i];
          best.n[2] = st->nz[i];
          best.cost = st->cost[i];
          if (!st->photo.empty()) best.photo = st->photo[i];
          Hypothesis tried[12];
          int num_tried = 0;
          auto consider = [&](float d, const float n[3]) {
            for (int t = 0; t < num_tried; ++t)
              if (std::abs(tried[t].d - d) <= 1e-6f * d && tried[t].n[0] == n[0] &&
                  tried[t].n[1] == n[1] && tried[t].n[2] == n[2])
                return;
            if (num_tried < 12) {
              tried[num_tried].d = d;
              std::copy(n, n + 3, tried[num_tried].n);
              ++num_tried;
            }
            ++evals;
            float ph;
            const float c = Evaluate(px, rw, d, n, &ph);
            if (c < best.cost) {
              best.d = d;
              std::copy(n, n + 3, best.n);
              best.cost = c;
              best.photo = ph;
            }
          };
          if (best.d > 0) {
            tried[0] = best;
            num_tried = 1;
          }
          // Propagation: 4 adjacent neighbours and the best of 4 longer lines.
          static const int kDir[4][2] = {{0, -1}, {0, 1}, {-1, 0}, {1, 0}};
          for (const auto& dir : kDir) {
            const int nx1 = x + dir[0], ny1 = y + dir[1];
            if (nx1 >= 0 && ny1 >= 0 && nx1 < w && ny1 < h) {
              const size_t j = st->Index(nx1, ny1);
              float d;
              const float n[3] = {st->nx[j], st->ny[j], st->nz[j]};
              if (st->d[j] > 0 && Transfer(nx1, ny1, st->d[j], n, px.r, &d)) consider(d, n);
            }
            int best_k = -1;
            float best_c = kInvalidCost;
            for (int k = 3; k <= far; k += 2) {
              const int fx = x + k * dir[0], fy = y + k * dir[1];
              if (fx < 0 || fy < 0 || fx >= w || fy >= h) break;
              const size_t j = st->Index(fx, fy);
              if (st->d[j] > 0 && st->cost[j] < best_c) {
                best_c = st->cost[j];
                best_k = k;
              }
            }
            if (best_k > 0) {
              const int fx = x + best_k * dir[0], fy = y + best_k * dir[1];
              const size_t j = st->Index(fx, fy);
              float d;
              const float n[3] = {st->nx[j], st->ny[j], st->nz[j]};
              if (Transfer(fx, fy, st->d[j], n, px.r, &d)) consider(d, n);
            }
          }
          // Refinement: random perturbations around the best plane.
          Random rng(Random::Derive(o_.seed, (((static_cast<uint64_t>(level) * 1024 + iter) * 2 +
                                                colour) << 40) ^ i));
          if (coarsest || best.d <= 0) {
            float n[3];
            RandomNormal(x, y, &rng, n);
            consider(RandomDepth(&rng), n);
          }
          if (best.d > 0) {
            const Hypothesis base = best;
            for (int k = 0; k < o_.num_refinements; ++k) {
              const int type = k % 3;
              float d = base.d, n[3] = {base.n[0], base.n[1], base.n[2]};
              if (type != 2)
                d = base.d * (1.0f + depth_scale * static_cast<float>(rng.Uniform(-1, 1)));
              if (type != 1 && !PerturbNormal(px.r, base.n, normal_scale, &rng, n)) continue;
              if (d < dmin_ || d > dmax_) continue;
              consider(d, n);
            }
          }
          st->Set(i, best.d, best.n, best.cost, best.photo);
        }
      }
      counter->fetch_add(evals, std::memory_order_relaxed);
    });
  }

  // fn(x, y, window scratch, evaluation count) over every pixel of `st`, rows in parallel;
  // the evaluations are added to *counter and, when given, *textured.
  template <typename Fn>
  static void ForEachPixel(const LevelState& st, std::atomic<size_t>* counter,
                           std::atomic<size_t>* textured, Fn&& fn) {
    tbb::parallel_for(tbb::blocked_range<int>(0, st.height, 4), [&](const tbb::blocked_range<int>& rows) {
      RefWindow rw;
      size_t evals = 0;
      for (int y = rows.begin(); y < rows.end(); ++y)
        for (int x = 0; x < st.width; ++x) fn(x, y, rw, evals);
      counter->fetch_add(evals, std::memory_order_relaxed);
      if (textured) textured->fetch_add(evals, std::memory_order_relaxed);
    });
  }

  // A level's starting hypothesis at (x, y), with its cost where the window is textured
  // (counted in *evals); untextured pixels keep the invalid cost.
  void Start(int x, int y, float d, const float n[3], RefWindow* rw, LevelState* st,
             size_t* evals) const {
    const bool textured = Prepare(x, y, rw);
    float ph = kInvalidCost;
    const float c = textured ? Evaluate(x, y, *rw, d, n, &ph) : kInvalidCost;
    st->Set(st->Index(x, y), d, n, c, ph);
    *evals += textured;
  }

  // The given map's hypotheses where it has one (depth > 0, a normal facing the camera),
  // random ones elsewhere (geometric pass).
  void InitFrom(const ImageF32& depth, const ImageF32& normal, LevelState* st,
                std::atomic<size_t>* counter, std::atomic<size_t>* textured) const {
    ForEachPixel(*st, counter, textured, [&](int x, int y, RefWindow& rw, size_t& evals) {
      float d, n[3];
      StartPlane(depth, normal, x, y, st->Index(x, y), &d, n);
      Start(x, y, d, n, &rw, st, &evals);
    });
  }

  // The start plane at (x, y) from a given map: its own (true) where it has a depth in range
  // and a normal facing the camera, else a random one keyed by pixel index i (false).
  bool StartPlane(const ImageF32& depth, const ImageF32& normal, int x, int y, size_t i,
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

  // Whether plane depth d at (x, y) with photometric cost `photo` is settled: valid
  // (photo <= max_cost) and agreeing with at least geometric_settled_views sources' maps.
  bool Settles(int x, int y, float d, float photo) const {
    return photo <= static_cast<float>(o_.max_cost) &&
           AgreeingSources(x, y, d) >= o_.geometric_settled_views;
  }

  // InitFrom and MarkSettled at once, for a start map whose photometric costs are known
  // (`cost`: the photometric pass's own, from the same sources, window and tiles). Where
  // the start is a valid plane with cost <= max_cost that agrees with enough sources, the
  // pixel is settled with that cost and not evaluated again; everywhere else it starts as
  // InitFrom starts it and is settled as MarkSettled would settle it. Only the settled
  // pixels' aggregate cost differs from InitFrom (photometric alone, without the geometric
  // term): it ranks nothing while far propagation is off. Returns the settled pixels.
  size_t InitFromSettling(const ImageF32& depth, const ImageF32& normal, const ImageF32& cost,
                          LevelState* st, std::atomic<size_t>* counter,
                          std::atomic<size_t>* textured) const {
    std::atomic<size_t> settled{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, st->height, 4), [&](const tbb::blocked_range<int>& rows) {
      RefWindow rw;
      size_t evals = 0, carried = 0, count = 0;
      for (int y = rows.begin(); y < rows.end(); ++y)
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

  // Sources whose maps agree with plane depth d at (x, y): forward-backward error under
  // geometric_agree_px.
  int AgreeingSources(int x, int y, float d) const {
    float r[3];
    cam_.Ray(static_cast<float>(x), static_cast<float>(y), r);
    const float p[3] = {d * r[0], d * r[1], d};
    const float max_px = static_cast<float>(o_.geometric_agree_px);
    int agree = 0;
    for (const GeomSource& g : geom_)
      agree += GeometricError(g, p, static_cast<float>(x), static_cast<float>(y)) < max_px;
    return agree;
  }

  // Marks the pixels whose hypothesis is settled: photometrically valid (photo <= max_cost)
  // and agreeing with at least geometric_settled_views sources' maps. The sweeps leave them
  // as they are (they still propagate to their neighbours).
  size_t MarkSettled(LevelState* st) const {
    std::atomic<size_t> settled{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, st->height, 4), [&](const tbb::blocked_range<int>& rows) {
      size_t count = 0;
      for (int y = rows.begin(); y < rows.end(); ++y)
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

  // View hypotheses: each source's map splatted into the reference (the nearest point per
  // pixel), and at every pixel not settled the plane of the splatted point tried as a
  // hypothesis. A surface the reference's own search missed but a source found comes in
  // this way; propagation then spreads it. Returns the pixels that took one.
  size_t ViewHypotheses(LevelState* st, std::atomic<size_t>* counter) const {
    const int w = st->width, h = st->height;
    const size_t n = static_cast<size_t>(w) * h;
    // Per reference pixel: the splatted point's depth (z-buffer), its plane offset
    // n . P and normal, all in the reference camera frame.
    std::vector<float> zbuf(n), offset(n), normal(3 * n);
    std::atomic<size_t> taken{0};
    for (const GeomSource& g : geom_) {
      if (!g.depth || !g.normal) continue;
      std::fill(zbuf.begin(), zbuf.end(), std::numeric_limits<float>::infinity());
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
          const size_t i = st->Index(x, y);
          if (p[2] >= zbuf[i]) continue;
          zbuf[i] = p[2];
          offset[i] = nr[0] * p[0] + nr[1] * p[1] + nr[2] * p[2];
          std::copy(nr, nr + 3, &normal[3 * i]);
        }
      ForEachPixel(*st, counter, nullptr, [&](int x, int y, RefWindow& rw, size_t& evals) {
        const size_t i = st->Index(x, y);
        if (st->skip[i] || !(zbuf[i] < std::numeric_limits<float>::infinity())) return;
        const float* nr = &normal[3 * i];
        float r[3];
        cam_.Ray(static_cast<float>(x), static_cast<float>(y), r);
        const float ndr = nr[0] * r[0] + nr[1] * r[1] + nr[2];
        if (!(ndr < -1e-3f)) return;  // seen edge-on or from behind here
        const float d = offset[i] / ndr;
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

  // Random hypotheses everywhere (coarsest level).
  void RandomInit(LevelState* st, std::atomic<size_t>* counter,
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

  // Plane-exact upsampling of `coarse` (camera `ccam`) into `st`, costs evaluated here.
  void Upsample(const LevelState& coarse, const LevelCamera& ccam, LevelState* st,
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

 private:
  LevelCamera cam_;
  GreyView ref_;
  std::vector<SourceLevel> src_;
  const WindowPattern& pattern_;
  const float* lut_;
  int lut_size_;
  const PatchMatchOptions& o_;
  float dmin_, dmax_;
  int top_k_;
  const SourceTiles* tiles_;  // nullptr: every source at every pixel
  float tile_scale_;          // working-resolution px per px of this level
  std::vector<GeomSource> geom_;  // empty: photometric cost only
  float geom_weight_ = 0, geom_max_px_ = 0;
};

std::vector<SourceLevel> MakeSourceLevels(const StereoView& ref, const std::vector<StereoView>& sources,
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

DepthNormalMap MakeOutput(const LevelState& st, size_t textured, double max_cost, int levels,
                          size_t evals, const Stopwatch& t0, double cpu0,
                          PatchMatchStats* stats) {
  DepthNormalMap out;
  out.depth = ImageF32(st.width, st.height, 1, 0.f);
  out.normal = ImageF32(st.width, st.height, 3, 0.f);
  out.cost = ImageF32(st.width, st.height, 1, kInvalidCost);
  PatchMatchStats s;
  s.pixels = static_cast<size_t>(st.width) * st.height;
  s.levels = levels;
  s.textured = textured;
  for (size_t i = 0; i < s.pixels; ++i) {
    out.cost.data[i] = st.cost[i];
    if (st.cost[i] <= max_cost) {
      out.depth.data[i] = st.d[i];
      out.normal.data[i * 3 + 0] = st.nx[i];
      out.normal.data[i * 3 + 1] = st.ny[i];
      out.normal.data[i * 3 + 2] = st.nz[i];
      ++s.estimated;
    }
  }
  s.dropped_cost = s.textured >= s.estimated ? s.textured - s.estimated : 0;
  s.hypotheses = evals;
  s.time_s = t0.ElapsedS();
  s.cpu_s = ProcessCpuSeconds() - cpu0;
  if (stats) *stats = s;
  return out;
}

// What both passes share: the checked inputs, the depth bounds with their margin and the
// colour-weight table.
struct PassSetup {
  static constexpr int kLut = 1024;
  float dmin = 0, dmax = 0;
  std::vector<float> lut = std::vector<float>(kLut);
  PassSetup(const std::vector<StereoView>& sources, double depth_min_m, double depth_max_m,
            const PatchMatchOptions& o) {
    OFFSITE_CHECK(o.Check(), "invalid PatchMatchOptions");
    OFFSITE_CHECK(!sources.empty() && sources.size() <= 32,
                  "PatchMatch needs 1..32 sources, got {}", sources.size());
    OFFSITE_CHECK(depth_min_m > 0 && depth_max_m > depth_min_m, "bad depth range [{}, {}]",
                  depth_min_m, depth_max_m);
    dmin = static_cast<float>(depth_min_m / (1 + o.depth_range_margin));
    dmax = static_cast<float>(depth_max_m * (1 + o.depth_range_margin));
    MakeColorWeightLut(o.sigma_color, kLut, lut.data());
  }
};

// Tiles, when given, for these sources: the pool is the source list, every mask non-empty.
void CheckTiles(const SourceTiles* t, size_t num_sources) {
  if (!t) return;
  OFFSITE_CHECK(t->pool == static_cast<int>(num_sources) && t->tile_px > 0 && t->cols > 0 &&
                    t->rows > 0 && t->masks.size() == static_cast<size_t>(t->cols) * t->rows,
                "source tiles for {} sources do not fit {} sources", t->pool, num_sources);
  const uint32_t all = num_sources >= 32 ? ~0u : (1u << num_sources) - 1;
  for (uint32_t m : t->masks)
    OFFSITE_CHECK(m != 0 && (m & ~all) == 0, "a source tile with no source or an unknown one");
}

// `iterations` red-black sweeps whose perturbations shrink from 2^(scale_level + iterations
// - 1) times the finest-level ones; `rng_level` keys the random draws.
void Sweeps(const LevelSolver& solver, LevelState* state, int rng_level, int scale_level,
            int iterations, bool coarsest, bool far, const PatchMatchOptions& o,
            std::atomic<size_t>* evals) {
  for (int it = 0; it < iterations; ++it) {
    const float scale = std::ldexp(1.0f, scale_level + iterations - 1 - it);
    const float ds = std::min(0.5f, static_cast<float>(o.depth_perturbation) * scale);
    const float ns = std::min(1.0f, static_cast<float>(o.normal_perturbation) * scale);
    for (int colour = 0; colour < 2; ++colour)
      solver.HalfSweep(state, colour, rng_level, it, ds, ns, coarsest, far, evals);
  }
}

}  // namespace

DepthNormalMap RunPatchMatch(const StereoView& ref, const std::vector<StereoView>& sources,
                             double depth_min_m, double depth_max_m, const PatchMatchOptions& o,
                             uint64_t image_key, PatchMatchStats* stats, int output_level,
                             const SourceTiles* tiles) {
  const Stopwatch t0;
  const double cpu0 = ProcessCpuSeconds();
  const PassSetup setup(sources, depth_min_m, depth_max_m, o);
  CheckTiles(tiles, sources.size());
  const int levels = static_cast<int>(ref.image->levels.size());
  OFFSITE_CHECK(output_level >= 0 && output_level < levels, "output level {} of {} levels",
                output_level, levels);
  for (const auto& s : sources)
    OFFSITE_CHECK(static_cast<int>(s.image->levels.size()) >= levels, "source pyramid too short");
  PatchMatchOptions opt = o;
  opt.seed = Random::Derive(o.seed, image_key);
  const WindowPattern pattern = MakeWindowPattern(o.window_samples, o.window_step_px, o.sigma_spatial_px);
  const WindowPattern finest_pattern =
      o.finest_window_samples > 0
          ? MakeWindowPattern(o.finest_window_samples, o.window_step_px, o.sigma_spatial_px)
          : pattern;

  std::atomic<size_t> evals{0};
  size_t textured_finest = 0;
  LevelState state, coarse;
  LevelCamera coarse_cam;
  for (int level = levels - 1; level >= output_level; --level) {
    const ImageF32& img = ref.image->levels[level];
    const LevelCamera cam = MakeLevelCamera(ref.camera, img.width, img.height);
    LevelSolver solver(cam, GreyView{img.data.data(), img.width, img.height},
                       MakeSourceLevels(ref, sources, cam, level),
                       level == 0 ? finest_pattern : pattern, setup.lut.data(),
                       PassSetup::kLut, opt, setup.dmin, setup.dmax, tiles,
                       static_cast<float>(ref.image->levels[0].width) / img.width);
    state.Resize(img.width, img.height);
    const bool coarsest = level == levels - 1;
    std::atomic<size_t> textured{0};
    if (coarsest)
      solver.RandomInit(&state, &evals, &textured);
    else
      solver.Upsample(coarse, coarse_cam, &state, &evals, &textured);
    if (level == output_level) textured_finest = textured;
    const int iterations = coarsest ? o.coarse_iterations : (level == 0 ? o.finest_iterations : o.fine_iterations);
    Sweeps(solver, &state, level, level, iterations, coarsest,
           level > 0 || o.finest_far_propagation, o, &evals);
    coarse = std::move(state);
    coarse_cam = cam;
  }

  DepthNormalMap out = MakeOutput(coarse, textured_finest, o.max_cost, levels - output_level,
                                  evals, t0, cpu0, stats);
  return out;
}

DepthNormalMap RunPatchMatchGeometric(const StereoView& ref, const std::vector<StereoView>& sources,
                                      const std::vector<const ImageF32*>& source_depths,
                                      const std::vector<const ImageF32*>& source_normals,
                                      const ImageF32& initial_depth, const ImageF32& initial_normal,
                                      double depth_min_m, double depth_max_m,
                                      const PatchMatchOptions& o, uint64_t image_key,
                                      PatchMatchStats* stats, const SourceTiles* tiles,
                                      const ImageF32* initial_cost) {
  const Stopwatch t0;
  const double cpu0 = ProcessCpuSeconds();
  const PassSetup setup(sources, depth_min_m, depth_max_m, o);
  CheckTiles(tiles, sources.size());
  OFFSITE_CHECK(source_depths.size() == sources.size(), "{} source depth maps for {} sources",
                source_depths.size(), sources.size());
  OFFSITE_CHECK(source_normals.empty() || source_normals.size() == sources.size(),
                "{} source normal maps for {} sources", source_normals.size(), sources.size());
  const ImageF32& img = ref.image->levels.at(0);
  OFFSITE_CHECK(initial_depth.width == img.width && initial_depth.height == img.height &&
                    initial_normal.width == img.width && initial_normal.height == img.height &&
                    initial_normal.channels == 3,
                "initial maps differ in size from the image");
  OFFSITE_CHECK(!initial_cost || (initial_cost->width == img.width &&
                                  initial_cost->height == img.height && initial_cost->channels == 1),
                "initial cost map differs in size from the image");
  PatchMatchOptions opt = o;
  opt.seed = Random::Derive(o.seed, image_key ^ 0x9E0A);
  const WindowPattern pattern = MakeWindowPattern(
      o.finest_window_samples > 0 ? o.finest_window_samples : o.window_samples, o.window_step_px,
      o.sigma_spatial_px);

  const LevelCamera cam = MakeLevelCamera(ref.camera, img.width, img.height);
  LevelSolver solver(cam, GreyView{img.data.data(), img.width, img.height},
                     MakeSourceLevels(ref, sources, cam, 0), pattern, setup.lut.data(),
                     PassSetup::kLut, opt, setup.dmin, setup.dmax, tiles);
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
    const Eigen::Isometry3d src_from_ref = sources[j].cam_from_world * ref.cam_from_world.inverse();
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
  solver.SetGeometric(std::move(geom));
  std::atomic<size_t> evals{0}, textured{0};
  LevelState state;
  state.Resize(img.width, img.height, true);
  // With the start's costs known, settled pixels are not evaluated again (the same
  // result while far propagation, which ranks by cost, is off).
  const bool settle = o.geometric_iterations > 0 && o.geometric_settled_views > 0;
  size_t settled = 0, from_views = 0;
  if (settle && initial_cost && !o.finest_far_propagation) {
    settled = solver.InitFromSettling(initial_depth, initial_normal, *initial_cost, &state,
                                      &evals, &textured);
  } else {
    solver.InitFrom(initial_depth, initial_normal, &state, &evals, &textured);
    if (settle) settled = solver.MarkSettled(&state);
  }
  if (o.geometric_iterations > 0 && o.geometric_view_hypotheses)
    from_views = solver.ViewHypotheses(&state, &evals);
  // Random draws keyed apart from the first pass's levels (16), perturbations as at level 0.
  Sweeps(solver, &state, 16, 0, o.geometric_iterations, false, o.finest_far_propagation, o,
         &evals);
  // The output's cost (and max_cost) is the photometric one, as in the first pass; geometric
  // disagreement is left to the consistency filter.
  state.cost.swap(state.photo);
  DepthNormalMap out = MakeOutput(state, textured, o.max_cost, 1, evals, t0, cpu0, stats);
  if (stats) {
    stats->settled = settled;
    stats->from_views = from_views;
  }
  return out;
}

}  // namespace offsite
