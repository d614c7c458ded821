#include "render/readback.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/parallel.h"

namespace offsite {
namespace {

// The per-row kernels below have an AVX2 version (same arithmetic, no FMA: results are
// bit for bit those of the plain version) chosen at run time.
#define OFFSITE_AVX2 __attribute__((target("avx2")))
bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

void RgbaToRgb(const uint8_t* src, int n, uint8_t* dst) {
  for (int i = 0; i < n; ++i) {
    dst[3 * i] = src[4 * i];
    dst[3 * i + 1] = src[4 * i + 1];
    dst[3 * i + 2] = src[4 * i + 2];
  }
}

OFFSITE_AVX2 void RgbaToRgbAvx2(const uint8_t* src, int n, uint8_t* dst) {
  // Per 128-bit lane: four RGBA pixels to 12 bytes; then the two lanes' 12 bytes together.
  const __m256i shuffle = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
                                           0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  const __m256i pack = _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7);
  int i = 0;
  for (; i + 11 <= n; i += 8) {  // the 32-byte store stays inside the row's 3 n bytes
    __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + 4 * i));
    v = _mm256_permutevar8x32_epi32(_mm256_shuffle_epi8(v, shuffle), pack);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + 3 * i), v);
  }
  RgbaToRgb(src + 4 * i, n - i, dst + 3 * i);
}

void InverseDepthRow(const DepthMapping& m, const float* d, int n, float* out) {
  for (int i = 0; i < n; ++i) out[i] = m.InverseDepth(d[i]);
}

OFFSITE_AVX2 void InverseDepthRowAvx2(const DepthMapping& m, const float* d, int n, float* out) {
  const __m256 b = _mm256_set1_ps(m.b), inv_a = _mm256_set1_ps(1.f / m.a);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 v = _mm256_loadu_ps(d + i);
    const __m256 hit = _mm256_cmp_ps(v, _mm256_setzero_ps(), _CMP_GT_OQ);
    _mm256_storeu_ps(out + i, _mm256_and_ps(_mm256_mul_ps(_mm256_add_ps(v, b), inv_a), hit));
  }
  InverseDepthRow(m, d + i, n - i, out + i);
}

void DepthRow(const DepthMapping& m, float* d, int n) {
  for (int i = 0; i < n; ++i) d[i] = m.Depth(d[i]);
}

OFFSITE_AVX2 void DepthRowAvx2(const DepthMapping& m, float* d, int n) {
  const __m256 a = _mm256_set1_ps(m.a), b = _mm256_set1_ps(m.b);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 v = _mm256_loadu_ps(d + i);
    const __m256 hit = _mm256_cmp_ps(v, _mm256_setzero_ps(), _CMP_GT_OQ);
    _mm256_storeu_ps(d + i, _mm256_and_ps(_mm256_div_ps(a, _mm256_add_ps(v, b)), hit));
  }
  DepthRow(m, d + i, n - i);
}

// Whether pixel i of a row is on a depth edge, from inverse depths of the pixel (c), its
// left and right (l, r) and upper and lower (u, b) neighbours.
inline bool IsEdge(float l, float c, float r, float u, float b, float threshold) {
  const float sx = std::abs(l - 2.f * c + r);
  const float sy = std::abs(u - 2.f * c + b);
  const float limit = threshold * std::max(c, 1e-6f);
  return sx > limit || sy > limit;
}

// Calls edge(i) for every interior pixel from <= i < w - 1 of a row on a depth edge.
template <typename Edge>
void InteriorEdges(const float* u, const float* c, const float* b, int w, float threshold,
                   Edge&& edge, int from = 1) {
  for (int i = from; i + 1 < w; ++i)
    if (IsEdge(c[i - 1], c[i], c[i + 1], u[i], b[i], threshold)) edge(i);
}

template <typename Edge>
OFFSITE_AVX2 void InteriorEdgesAvx2(const float* u, const float* c, const float* b, int w,
                                    float threshold, Edge&& edge) {
  const __m256 two = _mm256_set1_ps(2.f), thr = _mm256_set1_ps(threshold);
  const __m256 tiny = _mm256_set1_ps(1e-6f), sign = _mm256_set1_ps(-0.f);
  int i = 1;
  for (; i + 8 < w; i += 8) {
    const __m256 cc = _mm256_loadu_ps(c + i);
    const __m256 twice = _mm256_mul_ps(two, cc);
    const __m256 sx = _mm256_andnot_ps(
        sign, _mm256_add_ps(_mm256_sub_ps(_mm256_loadu_ps(c + i - 1), twice),
                            _mm256_loadu_ps(c + i + 1)));
    const __m256 sy = _mm256_andnot_ps(
        sign, _mm256_add_ps(_mm256_sub_ps(_mm256_loadu_ps(u + i), twice), _mm256_loadu_ps(b + i)));
    const __m256 limit = _mm256_mul_ps(thr, _mm256_max_ps(cc, tiny));
    unsigned bits = static_cast<unsigned>(_mm256_movemask_ps(_mm256_or_ps(
        _mm256_cmp_ps(sx, limit, _CMP_GT_OQ), _mm256_cmp_ps(sy, limit, _CMP_GT_OQ))));
    while (bits) {
      edge(i + __builtin_ctz(bits));
      bits &= bits - 1;
    }
  }
  InteriorEdges(u, c, b, w, threshold, edge, i);
}

// The 3 x 3 tent blur (weights 1 2 1 / 2 4 2 / 1 2 1, rounded) of the RGBA pixel right of
// `p` into 3 RGB bytes, in 16-bit SSE2 lanes (the same integers as a plain sum): each row's
// 16 bytes from `p` (pixels i - 1 .. i + 2; the fourth is read, not used) and the rows
// `line` bytes above and below.
inline void TentBlurPixel(const uint8_t* p, size_t line, uint8_t* out) {
  const __m128i zero = _mm_setzero_si128();
  const auto row = [&](const uint8_t* r) {  // lanes 0-3: left + 2 centre + right, per channel
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r));
    const __m128i lo = _mm_unpacklo_epi8(v, zero);  // pixels i - 1, i
    const __m128i hi = _mm_unpackhi_epi8(v, zero);  // pixels i + 1, i + 2
    return _mm_add_epi16(_mm_add_epi16(lo, hi), _mm_slli_epi16(_mm_srli_si128(lo, 8), 1));
  };
  __m128i sum = _mm_add_epi16(_mm_add_epi16(row(p - line), row(p + line)),
                              _mm_slli_epi16(row(p), 1));
  sum = _mm_srli_epi16(_mm_add_epi16(sum, _mm_set1_epi16(8)), 4);
  const uint32_t rgba = static_cast<uint32_t>(_mm_cvtsi128_si32(_mm_packus_epi16(sum, sum)));
  out[0] = static_cast<uint8_t>(rgba);
  out[1] = static_cast<uint8_t>(rgba >> 8);
  out[2] = static_cast<uint8_t>(rgba >> 16);
}

// The tent blur (weights 1 2 1 / 2 4 2 / 1 2 1, borders clamped) of pixel i of row `row` of
// the RGBA tile (w x h pixels, top first) into the 3 bytes at dst + 3 i (dst: the RGB row).
inline void TentBlur(const uint8_t* rgba, int w, int h, int row, int i, uint8_t* dst) {
  const size_t line = static_cast<size_t>(w) * 4;
  const uint8_t* src = rgba + static_cast<size_t>(row) * line;
  const bool inner_row = row > 0 && row + 1 < h;
  if (inner_row && i > 0 && i + 2 < w) {  // pixels i - 1 .. i + 2 of three rows exist
    TentBlurPixel(src + 4 * (i - 1), line, dst + 3 * i);
    return;
  }
  if (inner_row && i > 0 && i + 1 < w) {
    const uint8_t* p = src + 4 * (i - 1);
    for (int k = 0; k < 3; ++k) {
      const uint8_t* q = p - line + k;
      const int top = q[0] + 2 * q[4] + q[8];
      q += line;
      const int mid = q[0] + 2 * q[4] + q[8];
      q += line;
      const int bottom = q[0] + 2 * q[4] + q[8];
      dst[3 * i + k] = static_cast<uint8_t>((top + 2 * mid + bottom + 8) / 16);
    }
    return;
  }
  for (int k = 0; k < 3; ++k) {
    int sum = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = std::min(std::max(row + dy, 0), h - 1);
      const uint8_t* l = rgba + static_cast<size_t>(y) * line;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = std::min(std::max(i + dx, 0), w - 1);
        sum += l[4 * x + k] * ((dx == 0 ? 2 : 1) * (dy == 0 ? 2 : 1));
      }
    }
    dst[3 * i + k] = static_cast<uint8_t>((sum + 8) / 16);
  }
}

}  // namespace

void LineariseDepth(const DepthMapping& m, int w, int h, size_t stride, float* rows) {
  const bool avx2 = HasAvx2();
  ParallelFor(static_cast<size_t>(h), 0, 64, [&](size_t begin, size_t end) {
    for (size_t y = begin; y < end; ++y) {
      float* d = rows + y * stride;
      if (avx2)
        DepthRowAvx2(m, d, w);
      else
        DepthRow(m, d, w);
    }
  });
}

// Rows go in blocks, each keeping three rows of inverse depth; the edge test is a vector
// sweep and only edge pixels are blurred.
void ConvertTile(const uint8_t* rgba, int w, int h, const float* depth, size_t depth_stride,
                 const DepthMapping& mapping, float threshold, ImageRgb8* out, int x0, int y0) {
  const bool avx2 = HasAvx2();
  ParallelFor(static_cast<size_t>(h), 0, 32, [&](size_t block_begin, size_t block_end) {
    const int begin = static_cast<int>(block_begin), end = static_cast<int>(block_end);
    std::vector<float> inv_buf(depth ? static_cast<size_t>(w) * 3 : 0);
    // Row y's inverse depth into dst[0..w), clamped rows at the tile border.
    const auto load = [&](int y, float* dst) {
      y = std::min(std::max(y, 0), h - 1);
      const float* d = depth + static_cast<size_t>(y) * depth_stride;
      if (avx2)
        InverseDepthRowAvx2(mapping, d, w, dst);
      else
        InverseDepthRow(mapping, d, w, dst);
    };
    float* above = nullptr;
    float* here = nullptr;
    float* below = nullptr;
    if (depth) {
      above = inv_buf.data();
      here = above + w;
      below = here + w;
      load(begin - 1, above);
      load(begin, here);
    }
    for (int row = begin; row < end; ++row) {
      const uint8_t* src = rgba + static_cast<size_t>(row) * w * 4;
      uint8_t* dst = out->At(x0, y0 + row);
      if (avx2)
        RgbaToRgbAvx2(src, w, dst);
      else
        RgbaToRgb(src, w, dst);
      if (!depth) continue;
      load(row + 1, below);
      const auto blur = [&](int i) { TentBlur(rgba, w, h, row, i, dst); };
      if (IsEdge(here[0], here[0], here[std::min(1, w - 1)], above[0], below[0], threshold))
        blur(0);
      if (avx2)
        InteriorEdgesAvx2(above, here, below, w, threshold, blur);
      else
        InteriorEdges(above, here, below, w, threshold, blur);
      if (w > 1 && IsEdge(here[w - 2], here[w - 1], here[w - 1], above[w - 1], below[w - 1],
                          threshold))
        blur(w - 1);
      float* t = above;
      above = here;
      here = below;
      below = t;
    }
  });
}

}  // namespace offsite
