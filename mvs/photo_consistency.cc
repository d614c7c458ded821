#include "mvs/photo_consistency.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace offsite {

WindowPattern MakeWindowPattern(int n, int step_px, double sigma_spatial_px) {
  OFFSITE_CHECK(n >= 1 && n * n <= kMaxWindowSamples && step_px >= 1 && (n % 2 || step_px % 2 == 0),
                "bad window {} x {}, step {} (even sizes need an even step)", n, n, step_px);
  WindowPattern p;
  int k = 0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      p.dx[k] = static_cast<float>((ix - 0.5 * (n - 1)) * step_px);
      p.dy[k] = static_cast<float>((iy - 0.5 * (n - 1)) * step_px);
      const double r2 = p.dx[k] * p.dx[k] + p.dy[k] * p.dy[k];
      p.spatial_weight[k] = static_cast<float>(std::exp(-r2 / (2 * sigma_spatial_px * sigma_spatial_px)));
      ++k;
    }
  if (k % 8 == 1) {  // drop the centre sample (index k / 2) to fill whole blocks of 8
    for (int i = k / 2; i + 1 < k; ++i) {
      p.dx[i] = p.dx[i + 1];
      p.dy[i] = p.dy[i + 1];
      p.spatial_weight[i] = p.spatial_weight[i + 1];
    }
    --k;
  }
  p.num_samples = k;
  p.num_padded = (k + 7) / 8 * 8;
  for (; k < p.num_padded; ++k) {
    p.dx[k] = p.dy[k] = 0;
    p.spatial_weight[k] = 0;
  }
  return p;
}

std::vector<uint64_t> MakeBilinearQuads(const float* data, int w, int h) {
  std::vector<uint64_t> q(static_cast<size_t>(w) * h);
  auto quant = [](float v) {
    return static_cast<uint64_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 65535.0f));
  };
  for (int y = 0; y < h; ++y) {
    const float* r0 = data + static_cast<size_t>(y) * w;
    const float* r1 = data + static_cast<size_t>(std::min(y + 1, h - 1)) * w;
    for (int x = 0; x < w; ++x) {
      const int x1 = std::min(x + 1, w - 1);
      q[static_cast<size_t>(y) * w + x] = quant(r0[x]) | (quant(r0[x1]) << 16) |
                                          (quant(r1[x]) << 32) | (quant(r1[x1]) << 48);
    }
  }
  return q;
}

void MakeColorWeightLut(double sigma_color, int lut_size, float* lut) {
  for (int i = 0; i < lut_size; ++i) {
    const double d = static_cast<double>(i) / (lut_size - 1);
    lut[i] = static_cast<float>(std::exp(-d * d / (2 * sigma_color * sigma_color)));
  }
}

bool PrepareRefWindowPortable(const GreyView& ref, int x, int y, const WindowPattern& p,
                              const float* lut, int lut_size, float min_std, RefWindow* out) {
  const float centre = ref.data[static_cast<size_t>(y) * ref.width + x];
  float values[kMaxWindowSamples];
  double sw = 0, swr = 0, swrr = 0;
  const float lut_scale = static_cast<float>(lut_size - 1);
  for (int k = 0; k < p.num_padded; ++k) {
    const int sx = std::clamp(x + static_cast<int>(p.dx[k]), 0, ref.width - 1);
    const int sy = std::clamp(y + static_cast<int>(p.dy[k]), 0, ref.height - 1);
    const float r = ref.data[static_cast<size_t>(sy) * ref.width + sx];
    const int li = std::min(lut_size - 1, static_cast<int>(std::abs(r - centre) * lut_scale + 0.5f));
    const float w = p.spatial_weight[k] * lut[li];
    const float v = r - centre;  // centred: flat windows come out exactly flat
    values[k] = v;
    out->weight[k] = w;
    sw += w;
    swr += static_cast<double>(w) * v;
    swrr += static_cast<double>(w) * v * v;
  }
  if (sw <= 1e-12) return false;
  const double mean = swr / sw;  // of r - centre
  const double var = std::max(0.0, swrr / sw - mean * mean);
  const double sd = std::sqrt(var);
  out->std = static_cast<float>(sd);
  if (sd < min_std || sd <= 1e-9) return false;
  const float inv_sw = static_cast<float>(1.0 / sw);
  const float inv_sd = static_cast<float>(1.0 / sd);
  const float fmean = static_cast<float>(mean);
  for (int k = 0; k < p.num_padded; ++k) {
    const float w = out->weight[k] * inv_sw;
    out->weight[k] = w;
    out->weighted_ref[k] = w * (values[k] - fmean) * inv_sd;
  }
  return true;
}

namespace {

constexpr float kMinSourceVar = 1e-8f;  // flatter source windows do not correlate

inline float CostFromSums(float a, float b, float c) {
  const float var = c - b * b;
  if (!(var > kMinSourceVar)) return kInvalidCost;
  const float ncc = std::clamp(a / std::sqrt(var), -1.0f, 1.0f);
  return 1.0f - ncc;
}

}  // namespace

float WindowCostPortable(const GreyView& src, const float* h, float x, float y,
                         const WindowPattern& p, const RefWindow& ref) {
  const float h0x = h[0] * x + h[1] * y + h[2];
  const float h0y = h[3] * x + h[4] * y + h[5];
  const float h0z = h[6] * x + h[7] * y + h[8];
  const float wlim = static_cast<float>(src.width - 1), hlim = static_cast<float>(src.height - 1);
  float a = 0, b = 0, c = 0, offset = 0;
  for (int k = 0; k < p.num_padded; ++k) {
    const float dx = p.dx[k], dy = p.dy[k];
    const float hz = h0z + dx * h[6] + dy * h[7];
    if (!(hz > 1e-6f)) return kInvalidCost;
    const float iz = 1.0f / hz;
    const float u = (h0x + dx * h[0] + dy * h[1]) * iz;
    const float v = (h0y + dx * h[3] + dy * h[4]) * iz;
    if (!(u >= 0 && v >= 0 && u < wlim && v < hlim)) return kInvalidCost;
    const float fu = std::floor(u), fv = std::floor(v);
    const int iu = static_cast<int>(fu), iv = static_cast<int>(fv);
    const float* row = src.data + static_cast<size_t>(iv) * src.width + iu;
    const float ax = u - fu, ay = v - fv;
    const float top = row[0] + ax * (row[1] - row[0]);
    const float bot = row[src.width] + ax * (row[src.width + 1] - row[src.width]);
    float s = top + ay * (bot - top);
    if (k == 0) offset = s;
    s -= offset;  // centred for float precision (NCC ignores offsets)
    a += ref.weighted_ref[k] * s;
    const float ws = ref.weight[k] * s;
    b += ws;
    c += ws * s;
  }
  return CostFromSums(a, b, c);
}

namespace {

#define OFFSITE_AVX2 __attribute__((target("avx2,fma")))

// Weighted sums a = sum(w r' s), b = sum(w s), c = sum(w s^2) of one source window, as
// [a, b, c, c] in the low lanes; false when a sample leaves the image or lies behind it.
OFFSITE_AVX2 inline __attribute__((always_inline)) bool SumsAvx2(
    const GreyView& src, const float* h, float x, float y, const WindowPattern& p,
    const RefWindow& ref, __m128* sums) {
  const float h0x = h[0] * x + h[1] * y + h[2];
  const float h0y = h[3] * x + h[4] * y + h[5];
  const float h0z = h[6] * x + h[7] * y + h[8];
  const __m256 vh0x = _mm256_set1_ps(h0x), vh0y = _mm256_set1_ps(h0y),
               vh0z = _mm256_set1_ps(h0z);
  const __m256 h00 = _mm256_set1_ps(h[0]), h01 = _mm256_set1_ps(h[1]);
  const __m256 h10 = _mm256_set1_ps(h[3]), h11 = _mm256_set1_ps(h[4]);
  const __m256 h20 = _mm256_set1_ps(h[6]), h21 = _mm256_set1_ps(h[7]);
  const __m256 zero = _mm256_setzero_ps(), two = _mm256_set1_ps(2.0f);
  const __m256 min_z = _mm256_set1_ps(1e-6f);
  const __m256 wlim = _mm256_set1_ps(static_cast<float>(src.width - 1));
  const __m256 hlim = _mm256_set1_ps(static_cast<float>(src.height - 1));
  const __m256i stride = _mm256_set1_epi32(src.width);
  const __m256i low16 = _mm256_set1_epi32(0xFFFF);
  const long long* quads = reinterpret_cast<const long long*>(src.quads);
  __m256 va = zero, vb = zero, vc = zero, offset = zero;
  for (int k = 0; k < p.num_padded; k += 8) {
    const __m256 dx = _mm256_load_ps(p.dx + k), dy = _mm256_load_ps(p.dy + k);
    const __m256 hz = _mm256_fmadd_ps(dy, h21, _mm256_fmadd_ps(dx, h20, vh0z));
    const __m256 hx = _mm256_fmadd_ps(dy, h01, _mm256_fmadd_ps(dx, h00, vh0x));
    const __m256 hy = _mm256_fmadd_ps(dy, h11, _mm256_fmadd_ps(dx, h10, vh0y));
    __m256 iz = _mm256_rcp_ps(hz);
    iz = _mm256_mul_ps(iz, _mm256_fnmadd_ps(hz, iz, two));  // one Newton step
    const __m256 u = _mm256_mul_ps(hx, iz), v = _mm256_mul_ps(hy, iz);
    __m256 ok = _mm256_and_ps(_mm256_cmp_ps(hz, min_z, _CMP_GT_OQ),
                              _mm256_and_ps(_mm256_cmp_ps(u, zero, _CMP_GE_OQ),
                                            _mm256_cmp_ps(v, zero, _CMP_GE_OQ)));
    ok = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(u, wlim, _CMP_LT_OQ),
                                         _mm256_cmp_ps(v, hlim, _CMP_LT_OQ)));
    if (_mm256_movemask_ps(ok) != 0xFF) return false;
    const __m256 fu = _mm256_floor_ps(u), fv = _mm256_floor_ps(v);
    const __m256i idx = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_cvttps_epi32(fv), stride),
                                         _mm256_cvttps_epi32(fu));
    // Scalar loads beat the gather instruction on AMD Zen. The shuffles below produce the
    // lane order 0 1 4 5 2 3 6 7, so the words are loaded in that (self-inverse) order.
    alignas(32) int ii[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(ii), idx);
    const __m256i qa = _mm256_set_epi64x(quads[ii[5]], quads[ii[4]], quads[ii[1]], quads[ii[0]]);
    const __m256i qb = _mm256_set_epi64x(quads[ii[7]], quads[ii[6]], quads[ii[3]], quads[ii[2]]);
    // 32-bit lanes: even = (top-left | top-right << 16), odd = (bottom-left | bottom-right << 16).
    const __m256i top = _mm256_castps_si256(_mm256_shuffle_ps(
        _mm256_castsi256_ps(qa), _mm256_castsi256_ps(qb), _MM_SHUFFLE(2, 0, 2, 0)));
    const __m256i bot = _mm256_castps_si256(_mm256_shuffle_ps(
        _mm256_castsi256_ps(qa), _mm256_castsi256_ps(qb), _MM_SHUFFLE(3, 1, 3, 1)));
    const __m256 g00 = _mm256_cvtepi32_ps(_mm256_and_si256(top, low16));
    const __m256 g01 = _mm256_cvtepi32_ps(_mm256_srli_epi32(top, 16));
    const __m256 g10 = _mm256_cvtepi32_ps(_mm256_and_si256(bot, low16));
    const __m256 g11 = _mm256_cvtepi32_ps(_mm256_srli_epi32(bot, 16));
    const __m256 ax = _mm256_sub_ps(u, fu), ay = _mm256_sub_ps(v, fv);
    const __m256 t = _mm256_fmadd_ps(ax, _mm256_sub_ps(g01, g00), g00);
    const __m256 b = _mm256_fmadd_ps(ax, _mm256_sub_ps(g11, g10), g10);
    __m256 s = _mm256_fmadd_ps(ay, _mm256_sub_ps(b, t), t);
    if (k == 0) offset = _mm256_permutevar8x32_ps(s, _mm256_setzero_si256());
    s = _mm256_sub_ps(s, offset);  // centred for float precision (NCC ignores offsets)
    va = _mm256_fmadd_ps(_mm256_load_ps(ref.weighted_ref + k), s, va);
    const __m256 ws = _mm256_mul_ps(_mm256_load_ps(ref.weight + k), s);
    vb = _mm256_add_ps(vb, ws);
    vc = _mm256_fmadd_ps(ws, s, vc);
  }
  const __m256 t1 = _mm256_hadd_ps(va, vb);  // a01 a23 b01 b23 | a45 a67 b45 b67
  const __m256 t2 = _mm256_hadd_ps(vc, vc);
  const __m256 t3 = _mm256_hadd_ps(t1, t2);  // a b c c (low half) | a b c c (high half)
  *sums = _mm_add_ps(_mm256_castps256_ps128(t3), _mm256_extractf128_ps(t3, 1));
  return true;
}

// Values are in 1/65535 units: the variance threshold scales accordingly.
inline float CostFromQuadSums(__m128 sums) {
  alignas(16) float r[4];
  _mm_store_ps(r, sums);
  const float var = r[2] - r[1] * r[1];
  if (!(var > kMinSourceVar * 65535.0f * 65535.0f)) return kInvalidCost;
  return 1.0f - std::clamp(r[0] / std::sqrt(var), -1.0f, 1.0f);
}

// PrepareRefWindowPortable with 8 samples a step. The sums are of the values minus the
// centre value in float lanes (the portable version sums them in double): the same
// weights and normalisation to within float rounding.
OFFSITE_AVX2 bool PrepareRefWindowAvx2(const GreyView& ref, int x, int y, const WindowPattern& p,
                                       const float* lut, int lut_size, float min_std,
                                       RefWindow* out) {
  const float centre = ref.data[static_cast<size_t>(y) * ref.width + x];
  const __m256 vc = _mm256_set1_ps(centre);
  const __m256i vx = _mm256_set1_epi32(x), vy = _mm256_set1_epi32(y);
  const __m256i xmax = _mm256_set1_epi32(ref.width - 1), ymax = _mm256_set1_epi32(ref.height - 1);
  const __m256i zero_i = _mm256_setzero_si256(), stride = _mm256_set1_epi32(ref.width);
  const __m256i lut_max = _mm256_set1_epi32(lut_size - 1);
  const __m256 lut_scale = _mm256_set1_ps(static_cast<float>(lut_size - 1));
  const __m256 half = _mm256_set1_ps(0.5f), sign = _mm256_set1_ps(-0.0f);
  alignas(32) float values[kMaxWindowSamples];
  alignas(32) int ii[8];
  alignas(32) float gathered[8];
  __m256 sw = _mm256_setzero_ps(), swv = sw, swvv = sw;
  for (int k = 0; k < p.num_padded; k += 8) {
    const __m256i sx = _mm256_min_epi32(
        xmax, _mm256_max_epi32(zero_i, _mm256_add_epi32(vx, _mm256_cvttps_epi32(_mm256_load_ps(p.dx + k)))));
    const __m256i sy = _mm256_min_epi32(
        ymax, _mm256_max_epi32(zero_i, _mm256_add_epi32(vy, _mm256_cvttps_epi32(_mm256_load_ps(p.dy + k)))));
    _mm256_store_si256(reinterpret_cast<__m256i*>(ii),
                       _mm256_add_epi32(_mm256_mullo_epi32(sy, stride), sx));
    for (int l = 0; l < 8; ++l) gathered[l] = ref.data[ii[l]];  // scalar loads beat gathers on Zen
    const __m256 v = _mm256_sub_ps(_mm256_load_ps(gathered), vc);
    const __m256i li = _mm256_min_epi32(
        lut_max, _mm256_cvttps_epi32(_mm256_fmadd_ps(_mm256_andnot_ps(sign, v), lut_scale, half)));
    _mm256_store_si256(reinterpret_cast<__m256i*>(ii), li);
    for (int l = 0; l < 8; ++l) gathered[l] = lut[ii[l]];
    const __m256 w = _mm256_mul_ps(_mm256_load_ps(p.spatial_weight + k), _mm256_load_ps(gathered));
    _mm256_store_ps(values + k, v);
    _mm256_store_ps(out->weight + k, w);
    sw = _mm256_add_ps(sw, w);
    const __m256 wv = _mm256_mul_ps(w, v);
    swv = _mm256_add_ps(swv, wv);
    swvv = _mm256_fmadd_ps(wv, v, swvv);
  }
  alignas(32) float a[8], b[8], c[8];
  _mm256_store_ps(a, sw);
  _mm256_store_ps(b, swv);
  _mm256_store_ps(c, swvv);
  double sum_w = 0, sum_wv = 0, sum_wvv = 0;
  for (int l = 0; l < 8; ++l) {
    sum_w += a[l];
    sum_wv += b[l];
    sum_wvv += c[l];
  }
  if (sum_w <= 1e-12) return false;
  const double mean = sum_wv / sum_w;  // of v = r - centre
  const double var = std::max(0.0, sum_wvv / sum_w - mean * mean);
  const double sd = std::sqrt(var);
  out->std = static_cast<float>(sd);
  if (sd < min_std || sd <= 1e-9) return false;
  const __m256 inv_sw = _mm256_set1_ps(static_cast<float>(1.0 / sum_w));
  const __m256 inv_sd = _mm256_set1_ps(static_cast<float>(1.0 / sd));
  const __m256 vmean = _mm256_set1_ps(static_cast<float>(mean));
  for (int k = 0; k < p.num_padded; k += 8) {
    const __m256 w = _mm256_mul_ps(_mm256_load_ps(out->weight + k), inv_sw);
    _mm256_store_ps(out->weight + k, w);
    _mm256_store_ps(out->weighted_ref + k,
                    _mm256_mul_ps(_mm256_mul_ps(w, _mm256_sub_ps(_mm256_load_ps(values + k), vmean)),
                                  inv_sd));
  }
  return true;
}

OFFSITE_AVX2 float WindowCostAvx2(const GreyView& src, const float* h, float x, float y,
                                  const WindowPattern& p, const RefWindow& ref) {
  __m128 sums;
  if (!SumsAvx2(src, h, x, y, p, ref, &sums)) return kInvalidCost;
  return CostFromQuadSums(sums);
}

OFFSITE_AVX2 void WindowCostsAvx2(const GreyView* src, const float* h, int num, float x,
                                  float y, const WindowPattern& p, const RefWindow& ref,
                                  float* costs) {
  for (int j = 0; j < num; ++j) {
    __m128 sums;
    costs[j] = SumsAvx2(src[j], h + 9 * j, x, y, p, ref, &sums) ? CostFromQuadSums(sums)
                                                                 : kInvalidCost;
  }
}

bool DetectAvx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

const bool kHasAvx2 = DetectAvx2();

}  // namespace

bool WindowCostUsesAvx2() { return kHasAvx2; }

bool PrepareRefWindow(const GreyView& ref, int x, int y, const WindowPattern& p,
                      const float* lut, int lut_size, float min_std, RefWindow* out) {
  return kHasAvx2 ? PrepareRefWindowAvx2(ref, x, y, p, lut, lut_size, min_std, out)
                  : PrepareRefWindowPortable(ref, x, y, p, lut, lut_size, min_std, out);
}

void WindowCosts(const GreyView* src, const float* h, int num, float x, float y,
                 const WindowPattern& p, const RefWindow& ref, float* costs) {
  bool quads = kHasAvx2;
  for (int j = 0; j < num; ++j) quads = quads && src[j].quads;
  if (quads) {
    WindowCostsAvx2(src, h, num, x, y, p, ref, costs);
    return;
  }
  for (int j = 0; j < num; ++j) costs[j] = WindowCost(src[j], h + 9 * j, x, y, p, ref);
}

float WindowCost(const GreyView& src, const float* h, float x, float y, const WindowPattern& p,
                 const RefWindow& ref) {
  return kHasAvx2 && src.quads ? WindowCostAvx2(src, h, x, y, p, ref)
                               : WindowCostPortable(src, h, x, y, p, ref);
}

}  // namespace offsite
