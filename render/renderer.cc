#include "render/renderer.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <immintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <tuple>

#include "core/error.h"
#include "core/stopwatch.h"
#include "render/gl_functions.h"
#include "render/osmesa_context.h"
#include "render/world_texture.h"

namespace offsite {

bool RenderOptions::Check() const {
  return msaa_samples >= 1 && msaa_samples <= 16 && max_tile_px >= 16 &&
         std::isfinite(sun_azimuth_deg) && sun_elevation_deg >= -90 &&
         sun_elevation_deg <= 90 && sun_intensity >= 0 && ambient_intensity >= 0 &&
         std::isfinite(sun_intensity) && std::isfinite(ambient_intensity) &&
         texture_scale > 0 && std::isfinite(texture_scale) && texture_contrast >= 0 &&
         std::isfinite(texture_contrast) && edge_threshold > 0 && std::isfinite(edge_threshold);
}

RenderOptions RenderOptions::FromJson(const Json& j, const std::string& context,
                                      const RenderOptions& defaults) {
  return ReadCheckedFields(j, context, defaults,
                           "invalid render options (msaa_samples in [1, 16], max_tile_px >= 16, "
                           "sun_elevation_deg in [-90, 90], intensities >= 0, texture_scale > 0, "
                           "texture_contrast >= 0)");
}

RenderOptions RenderOptions::FromJson(const Json& j, const std::string& context) {
  return FromJson(j, context, RenderOptions());
}

Json RenderOptions::ToJson() const { return WriteFields(*this); }

namespace {

// Camera-space transform and projection shared by every program. The projection maps the
// pinhole pixel coordinates (u, v) to window coordinates (u, v): image row 0 is window row 0,
// so glReadPixels returns rows top first. Depth is reversed (near = 1, far = 0) into a
// float buffer for uniform relative precision.
const char* const kCameraGlsl = R"GLSL(
uniform mat3 u_cam_from_world;
uniform vec3 u_cam_position;
uniform vec4 u_proj;   // (2 fx / w, 2 fy / h, 2 cx / w - 1, 2 cy / h - 1), tile camera
uniform vec2 u_depth;  // (n f / (f - n), n / (f - n))
vec4 ClipFromCam(vec3 pc) {
  return vec4(u_proj.x * pc.x + u_proj.z * pc.z, u_proj.y * pc.y + u_proj.w * pc.z,
              u_depth.x - u_depth.y * pc.z, pc.z);
}
)GLSL";

// Which variant a mesh program is: IMAGE_TEXTURE, WORLD_TEXTURE and LIGHTING are 0 or 1;
// FACE_KIND is the world texture's pattern of the batch's faces (WtFace::kind).
// With the world texture, what it needs of a face (WtFace) is worked out per vertex and
// passed flat; so is the normal, turned to the side the camera sees (the same at every
// vertex of a plane, so the provoking vertex's is the face's).
const char* const kMeshVs = R"GLSL(
#define FACE_TEXTURE (WORLD_TEXTURE != 0 && IMAGE_TEXTURE == 0)
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_albedo;
layout(location = 3) in vec2 a_uv;
layout(location = 4) in ivec2 a_label_building;
layout(location = 5) in vec2 a_noise_norms;  // WorldTextureFace's noise_norm, grass_norm
uniform vec3 u_sun_dir;
uniform float u_sun;
uniform float u_ambient;
uniform float u_inv_focal_px;
uniform float u_texture_scale;
uniform float u_texture_contrast;
out vec3 v_world;
out float v_depth;
out vec3 v_albedo;
out vec2 v_uv;
flat out vec3 v_normal;
flat out ivec2 v_label_building;
// What the fragment shader needs of the uniforms, passed flat: llvmpipe reads a uniform in a
// fragment shader lane by lane (a bounds-checked gather of 8 lanes, some 20 instructions per
// float), a flat input is one broadcast. The light is a constant of the face (its normal).
flat out vec3 v_cam_position;
flat out vec3 v_texture;  // footprint per depth (1 / focal px), texture scale, contrast
flat out float v_light;   // WtLight of the face
#if FACE_TEXTURE
flat out WtFace v_face;
#endif
invariant gl_Position;  // the depth-only pass (MSAA) and the colour pass must agree bit for bit
void main() {
  vec3 pc = u_cam_from_world * (a_position - u_cam_position);
  v_world = a_position;
  v_depth = pc.z;
  v_albedo = a_albedo;
  v_uv = a_uv;
  vec3 n = a_normal;
  if (dot(n, u_cam_position - a_position) < 0.0) n = -n;
  v_normal = n;
  v_label_building = a_label_building;
  v_cam_position = u_cam_position;
  v_texture = vec3(u_inv_focal_px, u_texture_scale, u_texture_contrast);
  v_light = WtLight(n, u_sun_dir, u_sun, u_ambient);
#if FACE_TEXTURE
  // The batch's faces are all of pattern FACE_KIND; their normalisations come from the CPU.
  v_face = WtFaceOfKind(n, a_label_building.x, FACE_KIND, a_noise_norms.x, a_noise_norms.y);
#endif
  gl_Position = ClipFromCam(pc);
}
)GLSL";

const char* const kMeshColorFs = R"GLSL(
#define FACE_TEXTURE (WORLD_TEXTURE != 0 && IMAGE_TEXTURE == 0)
in vec3 v_world;
in float v_depth;
in vec3 v_albedo;
in vec2 v_uv;
flat in vec3 v_normal;
flat in ivec2 v_label_building;
flat in vec3 v_cam_position;
flat in vec3 v_texture;
flat in float v_light;
#if FACE_TEXTURE
flat in WtFace v_face;
#endif
uniform sampler2D u_texture;
layout(location = 0) out vec4 o_color;
void main() {
  // No uniforms here (see the vertex shader).
  vec3 to_cam = v_cam_position - v_world;
  vec3 n = v_normal;
  vec3 albedo = v_albedo;
#if IMAGE_TEXTURE
  vec3 t = texture(u_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb;
  albedo = t * t;  // the inverse of the camera's gamma 2
#elif WORLD_TEXTURE
  float cos_incidence = abs(dot(n, to_cam)) / max(length(to_cam), 1e-9);
  float footprint_m = v_depth * v_texture.x / max(cos_incidence, 0.25);
  albedo = WtFaceAlbedo(v_world, v_face, FACE_KIND, v_label_building.x, albedo, footprint_m,
                        v_texture.y, v_texture.z);
#endif
#if LIGHTING
  vec3 c = albedo * v_light;  // WtShade
#else
  vec3 c = albedo;
#endif
  o_color = vec4(WtEncode(c), 1.0);
}
)GLSL";

// The reversed depth buffer's d = a / z - b (z metres along the optical axis; see
// ClipFromCam), 0 where nothing was drawn.
struct DepthMapping {
  float a = 1, b = 0;
  float InverseDepth(float d) const { return d > 0.f ? (d + b) * (1.f / a) : 0.f; }
  float Depth(float d) const { return d > 0.f ? a / (d + b) : 0.f; }
};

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

// Depth buffer values (rows of `stride` floats) into metres in place; 0 stays 0 (sky).
void LineariseDepth(const DepthMapping& m, int w, int h, size_t stride, float* rows) {
  const bool avx2 = HasAvx2();
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 64), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      float* d = rows + static_cast<size_t>(y) * stride;
      if (avx2)
        DepthRowAvx2(m, d, w);
      else
        DepthRow(m, d, w);
    }
  });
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

// RGBA tile rows (top first) into the RGB image at (x0, y0). With `depth` (the tile's depth
// buffer values, `depth_stride` floats per row), pixels on a depth edge (a silhouette or a
// crease, where the second difference of inverse depth is large; planes have none) are
// replaced by a 3 x 3 tent blur: cheap anti-aliasing of geometric edges without MSAA.
// Textures need none: they are prefiltered. Rows go in blocks, each keeping three rows of
// inverse depth; the edge test is a vector sweep and only edge pixels are blurred.
void ConvertTile(const uint8_t* rgba, int w, int h, const float* depth, size_t depth_stride,
                 const DepthMapping& mapping, float threshold, ImageRgb8* out, int x0, int y0) {
  const bool avx2 = HasAvx2();
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 32), [&](const tbb::blocked_range<int>& r) {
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
      load(r.begin() - 1, above);
      load(r.begin(), here);
    }
    for (int row = r.begin(); row < r.end(); ++row) {
      const uint8_t* src = rgba + static_cast<size_t>(row) * w * 4;
      uint8_t* dst = out->At(x0, y0 + row);
      if (avx2)
        RgbaToRgbAvx2(src, w, dst);
      else
        RgbaToRgb(src, w, dst);
      if (!depth) continue;
      load(row + 1, below);
      const bool inner_row = row > 0 && row + 1 < h;
      const size_t line = static_cast<size_t>(w) * 4;
      // The tent blur of pixel i: weights 1 2 1 / 2 4 2 / 1 2 1, borders clamped.
      const auto blur = [&](int i) {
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
      };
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

const char* const kDepthOnlyFs = R"GLSL(
void main() {}
)GLSL";

const char* const kOverlayVs = R"GLSL(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_color;
out vec3 g_color;
out float g_depth;
void main() {
  vec3 pc = u_cam_from_world * (a_position - u_cam_position);
  g_color = a_color.rgb;
  g_depth = pc.z;
  gl_Position = ClipFromCam(pc);
}
)GLSL";

const char* const kPointGs = R"GLSL(
layout(points) in;
layout(triangle_strip, max_vertices = 4) out;
in vec3 g_color[];
in float g_depth[];
uniform vec2 u_viewport;  // px
uniform float u_size_px;
uniform float u_bias;
out vec3 f_color;
out vec2 f_corner;
out float f_depth;
void main() {
  vec4 p = gl_in[0].gl_Position;
  if (p.w <= 0.0 || p.z > p.w || p.z < 0.0) return;
  p.z = min(p.z * (1.0 + u_bias), p.w);
  vec2 d = vec2(u_size_px / u_viewport.x, u_size_px / u_viewport.y) * p.w;
  for (int i = 0; i < 4; ++i) {
    vec2 c = vec2(float(i & 1) * 2.0 - 1.0, float(i & 2) - 1.0);
    gl_Position = p + vec4(c * d, 0.0, 0.0);
    f_color = g_color[0];
    f_corner = c;
    f_depth = g_depth[0];
    EmitVertex();
  }
  EndPrimitive();
}
)GLSL";

const char* const kLineGs = R"GLSL(
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
in vec3 g_color[];
in float g_depth[];
uniform vec2 u_viewport;  // px
uniform float u_size_px;  // line width
uniform float u_bias;
out vec3 f_color;
out vec2 f_corner;
out float f_depth;
void main() {
  vec4 a = gl_in[0].gl_Position;
  vec4 b = gl_in[1].gl_Position;
  vec3 ca = g_color[0];
  vec3 cb = g_color[1];
  float za = g_depth[0];
  float zb = g_depth[1];
  // Clip against the near plane (inside where w - z >= 0) before dividing by w.
  float da = a.w - a.z;
  float db = b.w - b.z;
  if (da < 0.0 && db < 0.0) return;
  if (da < 0.0) { float t = da / (da - db); a = mix(a, b, t); ca = mix(ca, cb, t); za = mix(za, zb, t); }
  if (db < 0.0) { float t = db / (db - da); b = mix(b, a, t); cb = mix(cb, ca, t); zb = mix(zb, za, t); }
  vec2 half_vp = 0.5 * u_viewport;
  vec2 sa = a.xy / a.w * half_vp;
  vec2 sb = b.xy / b.w * half_vp;
  vec2 dir = sb - sa;
  dir = length(dir) > 1e-6 ? normalize(dir) : vec2(1.0, 0.0);
  vec2 off = vec2(-dir.y, dir.x) * (0.5 * u_size_px) / half_vp;
  a.z = min(a.z * (1.0 + u_bias), a.w);
  b.z = min(b.z * (1.0 + u_bias), b.w);
  gl_Position = a + vec4(off * a.w, 0.0, 0.0); f_color = ca; f_corner = vec2(0.0); f_depth = za; EmitVertex();
  gl_Position = a - vec4(off * a.w, 0.0, 0.0); f_color = ca; f_corner = vec2(0.0); f_depth = za; EmitVertex();
  gl_Position = b + vec4(off * b.w, 0.0, 0.0); f_color = cb; f_corner = vec2(0.0); f_depth = zb; EmitVertex();
  gl_Position = b - vec4(off * b.w, 0.0, 0.0); f_color = cb; f_corner = vec2(0.0); f_depth = zb; EmitVertex();
  EndPrimitive();
}
)GLSL";

const char* const kOverlayFs = R"GLSL(
in vec3 f_color;
in vec2 f_corner;
in float f_depth;
layout(location = 0) out vec4 o_color;
void main() {
  if (dot(f_corner, f_corner) > 1.0) discard;
  o_color = vec4(f_color, 1.0);
}
)GLSL";

// Each triangle's cell of a square grid over the mesh's horizontal extent (at most
// kCellsPerSide a side), by its centroid: the draw batches, ordered nearest first for each
// view so that the depth test rejects most hidden fragments before they are shaded.
constexpr int kCellsPerSide = 40;

// The most octaves of the world texture's noise a program evaluates (WtFbm's kWtFbmMaxOctaves;
// 4 m down to the finest 3 mm is 8, whatever the texture_scale): the bound of programs that
// do not draw the world texture.
constexpr int kMaxFbmOctaves = 16;

// The least and greatest camera z (depth along the optical axis) over a non-empty box: z is
// linear in the point, so both are at corners.
Eigen::Vector2d CameraZRange(const Eigen::AlignedBox3d& box,
                             const Eigen::Isometry3d& cam_from_world) {
  Eigen::Vector2d range(std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity());
  for (int i = 0; i < 8; ++i) {
    const double z =
        (cam_from_world * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i))).z();
    range = Eigen::Vector2d(std::min(range.x(), z), std::max(range.y(), z));
  }
  return range;
}
std::vector<int> SpatialCells(const TriangleMesh& mesh, const Eigen::AlignedBox3d& bounds) {
  std::vector<int> cell(mesh.num_triangles(), 0);
  if (bounds.isEmpty()) return cell;
  const double side = std::max({bounds.sizes().x(), bounds.sizes().y(), 1e-9}) / kCellsPerSide;
  for (size_t t = 0; t < cell.size(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += mesh.vertices[mesh.triangles[t][k]].cast<double>();
    c /= 3.0;
    const auto index = [&](double v, double lo) {
      return std::clamp(static_cast<int>((v - lo) / side), 0, kCellsPerSide - 1);
    };
    cell[t] = index(c.y(), bounds.min().y()) * kCellsPerSide + index(c.x(), bounds.min().x());
  }
  return cell;
}

struct SoupVertex {
  float position[3];
  float normal[3];
  float albedo[3];
  float uv[2];
  int32_t label_building[2];
  float noise_norms[2];  // WorldTextureFace::noise_norm, grass_norm
};

struct OverlayVertex {
  float position[3];
  uint8_t color[4];
};

}  // namespace

struct Renderer::Impl {
  OsmesaContext context;
  const GlFunctions& gl;
  // Colour programs by variant: bit 0 image texture, bit 1 world texture, bit 2 lighting,
  // bits 3-4 the face kind, bits 5-9 the noise octaves. Variants are compiled, not branched on
  // uniforms or flat inputs: llvmpipe pays for untaken branches.
  std::map<int, GLuint> color_programs;
  GLuint depth_program = 0, point_program = 0, line_program = 0;
  GLuint mesh_vao = 0, mesh_vbo = 0;
  struct Batch {
    GLint first = 0;
    GLsizei count = 0;
    GLuint texture = 0;  // 0: no image texture
    int kind = 0;        // the world texture's pattern (WorldTextureFace::kind) of its faces
    float coarsest_m = 0;  // the largest coarsest noise wavelength of its faces (world texture)
    Eigen::AlignedBox3d box;  // of the batch's triangles
  };
  std::vector<Batch> batches;
  std::vector<int> draw_order;  // batch indices, nearest box first (per view)
  std::vector<GLuint> textures;
  Eigen::AlignedBox3d mesh_bounds, overlay_bounds;
  GLuint point_vao = 0, point_vbo = 0, line_vao = 0, line_vbo = 0;
  GLsizei num_points = 0, num_line_vertices = 0;
  Overlays overlay_style;
  // Framebuffers for the current tile size.
  int fb_w = 0, fb_h = 0, fb_samples = 0;
  GLuint fbo_main = 0, rb_main_color = 0, rb_main_depth = 0;
  GLuint fbo_resolve = 0, rb_resolve_color = 0;
  GLuint fbo_depth = 0, rb_depth_depth = 0;
  std::vector<uint8_t> rgba;
  std::vector<float> depth_scratch;

  Impl() : gl(context.gl()) {}
  ~Impl() {
    DeleteFramebuffers();
    for (GLuint t : textures) gl.DeleteTextures(1, &t);
    GLuint vaos[] = {mesh_vao, point_vao, line_vao};
    for (GLuint v : vaos)
      if (v) gl.DeleteVertexArrays(1, &v);
    GLuint vbos[] = {mesh_vbo, point_vbo, line_vbo};
    for (GLuint b : vbos)
      if (b) gl.DeleteBuffers(1, &b);
    GLuint progs[] = {depth_program, point_program, line_program};
    for (GLuint p : progs)
      if (p) gl.DeleteProgram(p);
    for (const auto& kv : color_programs) gl.DeleteProgram(kv.second);
  }

  GLuint Compile(GLenum type, const std::string& source, const char* name) {
    GLuint s = gl.CreateShader(type);
    const char* src = source.c_str();
    gl.ShaderSource(s, 1, &src, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      std::string log(8192, '\0');
      GLsizei len = 0;
      gl.GetShaderInfoLog(s, static_cast<GLsizei>(log.size()), &len, log.data());
      log.resize(len);
      gl.DeleteShader(s);
      throw Error(fmt::format("cannot compile the {} shader: {}", name, log));
    }
    return s;
  }

  // `fbm_octaves`: the world texture's kWtFbmMaxOctaves (see WtFbm) in this program.
  GLuint Link(const char* name, const std::string& vs, const std::string& fs,
              const std::string& gs = "", const std::string& defines = "",
              int fbm_octaves = kMaxFbmOctaves) {
    // With fewer than the most octaves the loop is unrolled, so it must not exit early.
    const std::string head =
        std::string("#version 450 core\n") + defines +
        fmt::format("const int kWtFbmMaxOctaves = {};\nconst bool kWtFbmBreak = {};\n",
                    fbm_octaves, fbm_octaves == kMaxFbmOctaves ? "true" : "false") +
        kCameraGlsl;
    const std::string texture = WorldTextureGlsl();
    GLuint p = gl.CreateProgram();
    std::vector<GLuint> shaders = {Compile(GL_VERTEX_SHADER, head + texture + "\n" + vs, name),
                                   Compile(GL_FRAGMENT_SHADER, head + texture + "\n" + fs, name)};
    if (!gs.empty()) shaders.push_back(Compile(GL_GEOMETRY_SHADER, head + gs, name));
    for (GLuint s : shaders) gl.AttachShader(p, s);
    gl.LinkProgram(p);
    for (GLuint s : shaders) gl.DeleteShader(s);
    GLint ok = 0;
    gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
      std::string log(8192, '\0');
      GLsizei len = 0;
      gl.GetProgramInfoLog(p, static_cast<GLsizei>(log.size()), &len, log.data());
      log.resize(len);
      gl.DeleteProgram(p);
      throw Error(fmt::format("cannot link the {} program: {}", name, log));
    }
    return p;
  }

  static std::string MeshDefines(bool image_texture, bool world_texture, bool lighting,
                                 int kind = 0) {
    return fmt::format(
        "#define IMAGE_TEXTURE {}\n#define WORLD_TEXTURE {}\n#define LIGHTING {}\n"
        "#define FACE_KIND {}\n",
        image_texture ? 1 : 0, world_texture ? 1 : 0, lighting ? 1 : 0, kind);
  }

  // The face kind and the octave count only matter to the world texture: other variants
  // share kind 0 and the most octaves. Compiled when first asked for (llvmpipe compiles a
  // program's machine code at its first draw, a few tens of milliseconds).
  GLuint ColorProgram(bool image_texture, bool world_texture, bool lighting, int kind,
                      int fbm_octaves = kMaxFbmOctaves) {
    if (image_texture || !world_texture) {
      kind = 0;
      fbm_octaves = kMaxFbmOctaves;
    }
    fbm_octaves = std::clamp(fbm_octaves, 0, kMaxFbmOctaves);
    const int key = (image_texture ? 1 : 0) | (world_texture ? 2 : 0) | (lighting ? 4 : 0) |
                    (kind << 3) | (fbm_octaves << 5);
    auto it = color_programs.find(key);
    if (it != color_programs.end()) return it->second;
    const GLuint p = Link("mesh colour", kMeshVs, kMeshColorFs, "",
                          MeshDefines(image_texture, world_texture, lighting, kind), fbm_octaves);
    gl.UseProgram(p);
    gl.Uniform1i(gl.GetUniformLocation(p, "u_texture"), 0);
    color_programs[key] = p;
    return p;
  }

  void DeleteFramebuffers() {
    GLuint fbos[] = {fbo_main, fbo_resolve, fbo_depth};
    for (GLuint f : fbos)
      if (f) gl.DeleteFramebuffers(1, &f);
    GLuint rbs[] = {rb_main_color, rb_main_depth, rb_resolve_color, rb_depth_depth};
    for (GLuint r : rbs)
      if (r) gl.DeleteRenderbuffers(1, &r);
    fbo_main = rb_main_color = rb_main_depth = 0;
    fbo_resolve = rb_resolve_color = fbo_depth = rb_depth_depth = 0;
    fb_w = fb_h = fb_samples = 0;
  }

  GLuint Renderbuffer(GLenum format, int w, int h, int samples) {
    GLuint rb = 0;
    gl.GenRenderbuffers(1, &rb);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rb);
    if (samples > 1)
      gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, w, h);
    else
      gl.RenderbufferStorage(GL_RENDERBUFFER, format, w, h);
    return rb;
  }

  void CheckFramebuffer(const char* what, int w, int h, int samples) {
    const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      throw Error(fmt::format(
          "cannot make the {} framebuffer of {} x {} px with {} samples (status 0x{:x}); "
          "lower max_tile_px or msaa_samples",
          what, w, h, samples, status));
    }
    context.CheckError(what);
  }

  // Framebuffers of w x h: a colour + depth target (multisampled with MSAA); with MSAA also
  // a resolve target and a single-sample depth target for the depth pass. Metric depth comes
  // from the (reversed, float) depth buffer itself, linearised on the CPU: a second colour
  // output for it would cost every shaded pixel a store and the frame a clear.
  void EnsureFramebuffers(int w, int h, int samples) {
    if (w == fb_w && h == fb_h && samples == fb_samples) return;
    DeleteFramebuffers();
    gl.GenFramebuffers(1, &fbo_main);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_main);
    rb_main_color = Renderbuffer(GL_RGBA8, w, h, samples);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_main_color);
    rb_main_depth = Renderbuffer(GL_DEPTH_COMPONENT32F, w, h, samples);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_main_depth);
    const GLenum bufs[] = {GL_COLOR_ATTACHMENT0};
    gl.DrawBuffers(1, bufs);
    CheckFramebuffer("colour", w, h, samples);
    if (samples > 1) {
      gl.GenFramebuffers(1, &fbo_resolve);
      gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_resolve);
      rb_resolve_color = Renderbuffer(GL_RGBA8, w, h, 1);
      gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                 rb_resolve_color);
      CheckFramebuffer("resolve", w, h, 1);
      gl.GenFramebuffers(1, &fbo_depth);
      gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_depth);
      const GLenum none[] = {GL_NONE};
      gl.DrawBuffers(1, none);
      rb_depth_depth = Renderbuffer(GL_DEPTH_COMPONENT32F, w, h, 1);
      gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_depth_depth);
      CheckFramebuffer("depth", w, h, 1);
    }
    fb_w = w;
    fb_h = h;
    fb_samples = samples;
  }

  void SetCameraUniforms(GLuint program, const PinholeCamera& tile, const Eigen::Matrix3d& cam_from_world,
                         const Eigen::Vector3d& cam_position, double near_m, double far_m) {
    gl.UseProgram(program);
    Eigen::Matrix3f r = cam_from_world.cast<float>();  // column-major, as GL expects
    gl.UniformMatrix3fv(gl.GetUniformLocation(program, "u_cam_from_world"), 1, GL_FALSE, r.data());
    gl.Uniform3f(gl.GetUniformLocation(program, "u_cam_position"), static_cast<float>(cam_position.x()),
                 static_cast<float>(cam_position.y()), static_cast<float>(cam_position.z()));
    const GLint proj = gl.GetUniformLocation(program, "u_proj");
    if (proj >= 0) {
      gl.Uniform4f(proj, static_cast<float>(2.0 * tile.fx / tile.width),
                   static_cast<float>(2.0 * tile.fy / tile.height),
                   static_cast<float>(2.0 * tile.cx / tile.width - 1.0),
                   static_cast<float>(2.0 * tile.cy / tile.height - 1.0));
    }
    gl.Uniform2f(gl.GetUniformLocation(program, "u_depth"),
                 static_cast<float>(near_m * far_m / (far_m - near_m)),
                 static_cast<float>(near_m / (far_m - near_m)));
  }
};

Renderer::Renderer(const RenderOptions& options) : options_(options) {
  OFFSITE_REQUIRE(options.Check(), "invalid render options: {}", options.ToJson().dump());
  impl_ = std::make_unique<Impl>();
  Impl& m = *impl_;
  const GlFunctions& gl = m.gl;
  OFFSITE_REQUIRE(options.msaa_samples <= std::max(1, m.context.max_samples()),
                  "msaa_samples {} exceeds the GL limit {}", options.msaa_samples,
                  m.context.max_samples());
  for (int kind = 0; kind < 3; ++kind)
    m.ColorProgram(false, options.world_texture, options.lighting, kind);
  m.depth_program =
      m.Link("depth only", kMeshVs, kDepthOnlyFs, "", Impl::MeshDefines(false, false, false));
  m.point_program = m.Link("overlay points", kOverlayVs, kOverlayFs, kPointGs);
  m.line_program = m.Link("overlay lines", kOverlayVs, kOverlayFs, kLineGs);
  gl.ClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  gl.Disable(GL_CULL_FACE);
  m.context.CheckError("renderer set-up");
}

Renderer::Renderer() : Renderer(RenderOptions()) {}

Renderer::~Renderer() = default;

void Renderer::set_options(const RenderOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "invalid render options: {}", options.ToJson().dump());
  OFFSITE_REQUIRE(options.msaa_samples <= std::max(1, impl_->context.max_samples()),
                  "msaa_samples {} exceeds the GL limit {}", options.msaa_samples,
                  impl_->context.max_samples());
  options_ = options;
}

std::string Renderer::gl_renderer() const { return impl_->context.renderer(); }
std::string Renderer::gl_version() const { return impl_->context.version(); }
int Renderer::num_textures() const { return static_cast<int>(impl_->textures.size()); }

Eigen::AlignedBox3d Renderer::bounds() const {
  Eigen::AlignedBox3d b = impl_->mesh_bounds;
  b.extend(impl_->overlay_bounds);
  return b;
}

void Renderer::SetMesh(const TriangleMesh& mesh) {
  mesh.Validate("render mesh");
  Impl& m = *impl_;
  const GlFunctions& gl = m.gl;
  for (GLuint t : m.textures) gl.DeleteTextures(1, &t);
  m.textures.clear();
  m.batches.clear();

  // Image textures per material (only when the mesh has UVs); shared files load once.
  std::vector<int> material_texture(mesh.materials.size(), -1);
  if (!mesh.vertex_uvs.empty()) {
    std::map<std::string, int> by_path;
    for (size_t i = 0; i < mesh.materials.size(); ++i) {
      const std::string& path = mesh.materials[i].texture_path;
      if (path.empty()) continue;
      auto it = by_path.find(path);
      if (it != by_path.end()) {
        material_texture[i] = it->second;
        continue;
      }
      cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
      if (bgr.empty()) ThrowFileError(path, "cannot read the texture image of a mesh material");
      cv::Mat rgba;
      cv::cvtColor(bgr, rgba, cv::COLOR_BGR2RGBA);
      GLuint tex = 0;
      gl.GenTextures(1, &tex);
      gl.BindTexture(GL_TEXTURE_2D, tex);
      gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rgba.cols, rgba.rows, 0, GL_RGBA,
                    GL_UNSIGNED_BYTE, rgba.data);
      gl.GenerateMipmap(GL_TEXTURE_2D);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
      m.context.CheckError("texture upload");
      by_path[path] = static_cast<int>(m.textures.size());
      material_texture[i] = static_cast<int>(m.textures.size());
      m.textures.push_back(tex);
    }
  }

  // Triangles grouped by texture (untextured first) and, within a texture, by the world
  // texture's pattern (its own program) and grid cell (SpatialCells), as an unindexed soup so
  // that normals, labels and building ids are per face. Each group is one draw batch.
  const size_t nt = mesh.num_triangles();
  std::vector<int> tri_texture(nt, -1);
  for (size_t t = 0; t < nt; ++t) {
    if (mesh.triangle_materials.empty()) break;
    const int mat = mesh.triangle_materials[t];
    if (mat >= 0 && mat < static_cast<int>(material_texture.size()))
      tri_texture[t] = material_texture[mat];
  }
  m.mesh_bounds = mesh.Bounds();
  const std::vector<int> cell = SpatialCells(mesh, m.mesh_bounds);
  std::vector<size_t> order(nt);
  for (size_t t = 0; t < nt; ++t) order[t] = t;
  // What the shaders see of each face: its normal, label and building id.
  const auto face_normal = [&](size_t t) -> Eigen::Vector3f {
    const Eigen::Vector3f n = mesh.TriangleNormal(t).cast<float>();
    return n.squaredNorm() < 0.5f ? Eigen::Vector3f::UnitZ() : n;  // degenerate: covers no pixel
  };
  const auto face_label = [&](size_t t) {
    return mesh.triangle_labels.empty() ? SurfaceLabel::kUnknown : mesh.triangle_labels[t];
  };
  const auto face_building = [&](size_t t) -> int32_t {
    return mesh.triangle_building_ids.empty() ? -1 : mesh.triangle_building_ids[t];
  };
  std::vector<WorldTextureFace> tri_face(nt);
  for (size_t t = 0; t < nt; ++t)
    if (tri_texture[t] < 0)
      tri_face[t] = WorldTextureFaceOf(face_normal(t), face_label(t), face_building(t));
  const auto key = [&](size_t t) {
    return std::make_tuple(tri_texture[t], tri_face[t].kind, cell[t]);
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return key(a) < key(b); });
  std::vector<SoupVertex> soup(nt * 3);
  for (size_t k = 0; k < nt; ++k) {
    const size_t t = order[k];
    const Eigen::Vector3f n = face_normal(t);
    const SurfaceLabel label = face_label(t);
    const int32_t building = face_building(t);
    Eigen::Vector3f face_albedo = DefaultAlbedo(label);
    if (!mesh.triangle_materials.empty()) {
      const int mat = mesh.triangle_materials[t];
      if (mat >= 0 && mat < static_cast<int>(mesh.materials.size()))
        face_albedo = mesh.materials[mat].diffuse;
    }
    for (int c = 0; c < 3; ++c) {
      const int vi = mesh.triangles[t][c];
      SoupVertex& sv = soup[k * 3 + c];
      const Eigen::Vector3f& p = mesh.vertices[vi];
      const Eigen::Vector3f a = mesh.vertex_colors.empty() ? face_albedo : mesh.vertex_colors[vi];
      for (int d = 0; d < 3; ++d) {
        sv.position[d] = p[d];
        sv.normal[d] = n[d];
        sv.albedo[d] = a[d];
      }
      sv.uv[0] = mesh.vertex_uvs.empty() ? 0.f : mesh.vertex_uvs[vi].x();
      sv.uv[1] = mesh.vertex_uvs.empty() ? 0.f : mesh.vertex_uvs[vi].y();
      sv.label_building[0] = static_cast<int32_t>(label);
      sv.label_building[1] = building;
      sv.noise_norms[0] = tri_face[t].noise_norm;
      sv.noise_norms[1] = tri_face[t].grass_norm;
    }
  }
  for (size_t k = 0; k < nt;) {
    size_t e = k;
    Impl::Batch b;
    while (e < nt && key(order[e]) == key(order[k])) {
      for (int c = 0; c < 3; ++c)
        b.box.extend(mesh.vertices[mesh.triangles[order[e]][c]].cast<double>());
      b.coarsest_m = std::max(b.coarsest_m, tri_face[order[e]].coarsest_m);
      ++e;
    }
    b.first = static_cast<GLint>(k * 3);
    b.count = static_cast<GLsizei>((e - k) * 3);
    b.texture = tri_texture[order[k]] >= 0 ? m.textures[tri_texture[order[k]]] : 0;
    b.kind = tri_face[order[k]].kind;
    m.batches.push_back(b);
    k = e;
  }

  if (!m.mesh_vao) {
    gl.GenVertexArrays(1, &m.mesh_vao);
    gl.GenBuffers(1, &m.mesh_vbo);
  }
  gl.BindVertexArray(m.mesh_vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, m.mesh_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(soup.size() * sizeof(SoupVertex)),
                soup.data(), GL_STATIC_DRAW);
  const GLsizei stride = sizeof(SoupVertex);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(offsetof(SoupVertex, position)));
  gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(offsetof(SoupVertex, normal)));
  gl.VertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(offsetof(SoupVertex, albedo)));
  gl.VertexAttribPointer(3, 2, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(offsetof(SoupVertex, uv)));
  gl.VertexAttribIPointer(4, 2, GL_INT, stride,
                          reinterpret_cast<const void*>(offsetof(SoupVertex, label_building)));
  gl.VertexAttribPointer(5, 2, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(offsetof(SoupVertex, noise_norms)));
  for (GLuint i = 0; i < 6; ++i) gl.EnableVertexAttribArray(i);
  gl.BindVertexArray(0);
  m.context.CheckError("mesh upload");
}

void Renderer::SetOverlays(const Overlays& overlays) {
  Impl& m = *impl_;
  const GlFunctions& gl = m.gl;
  OFFSITE_REQUIRE(overlays.point_size_px > 0 && overlays.line_width_px > 0 &&
                      std::isfinite(overlays.depth_bias),
                  "overlay point size and line width must be positive");
  m.overlay_style = overlays;
  m.overlay_style.points.clear();
  m.overlay_style.segments.clear();
  m.overlay_bounds.setEmpty();
  std::vector<OverlayVertex> points, lines;
  const auto vertex = [&](const Eigen::Vector3d& p, const Rgb8& c) {
    OFFSITE_REQUIRE(p.allFinite(), "overlay position is NaN or infinite");
    m.overlay_bounds.extend(p);
    OverlayVertex v;
    for (int d = 0; d < 3; ++d) {
      v.position[d] = static_cast<float>(p[d]);
      v.color[d] = c[d];
    }
    v.color[3] = 255;
    return v;
  };
  for (const auto& p : overlays.points) points.push_back(vertex(p.position, p.color));
  for (const auto& s : overlays.segments) {
    lines.push_back(vertex(s.a, s.color));
    lines.push_back(vertex(s.b, s.color));
  }
  const auto upload = [&](GLuint* vao, GLuint* vbo, const std::vector<OverlayVertex>& data) {
    if (!*vao) {
      gl.GenVertexArrays(1, vao);
      gl.GenBuffers(1, vbo);
    }
    gl.BindVertexArray(*vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, *vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(OverlayVertex)),
                  data.data(), GL_STATIC_DRAW);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(OverlayVertex),
                           reinterpret_cast<const void*>(offsetof(OverlayVertex, position)));
    gl.VertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(OverlayVertex),
                           reinterpret_cast<const void*>(offsetof(OverlayVertex, color)));
    gl.EnableVertexAttribArray(0);
    gl.EnableVertexAttribArray(1);
    gl.BindVertexArray(0);
  };
  upload(&m.point_vao, &m.point_vbo, points);
  upload(&m.line_vao, &m.line_vbo, lines);
  m.num_points = static_cast<GLsizei>(points.size());
  m.num_line_vertices = static_cast<GLsizei>(lines.size());
  m.context.CheckError("overlay upload");
}

RenderedImage Renderer::Render(const PinholeCamera& camera, const Eigen::Isometry3d& world_from_cam,
                               bool with_depth) {
  RenderedImage out;
  Render(camera, world_from_cam, &out, with_depth);
  return out;
}

void Renderer::Render(const PinholeCamera& camera, const Eigen::Isometry3d& world_from_cam,
                      RenderedImage* out_image, bool with_depth) {
  OFFSITE_REQUIRE(camera.width > 0 && camera.height > 0 && camera.fx > 0 && camera.fy > 0,
                  "render: camera needs a positive size and focal length");
  OFFSITE_REQUIRE(world_from_cam.matrix().allFinite(), "render: camera pose is NaN or infinite");
  Impl& m = *impl_;
  const GlFunctions& gl = m.gl;
  m.context.MakeCurrent();
  OFFSITE_REQUIRE(!m.batches.empty() || m.num_points > 0 || m.num_line_vertices > 0,
                  "render: nothing to draw (call SetMesh first)");
  const Eigen::Isometry3d cam_from_world = world_from_cam.inverse();
  const Eigen::Vector3d cam_position = world_from_cam.translation();

  // Near and far planes from the bounds of everything drawn: far beyond the farthest corner,
  // near before anything inside the (whole image's) field of view can come.
  const Eigen::AlignedBox3d box = bounds();
  double far_m = 1.0;
  double near_m = 1e-3;
  if (!box.isEmpty()) {
    far_m = std::max(1.0, std::max(0.0, CameraZRange(box, cam_from_world).y()) * 1.01 + 1e-3);
    const double dx = std::max(camera.cx, camera.width - camera.cx) / camera.fx;
    const double dy = std::max(camera.cy, camera.height - camera.cy) / camera.fy;
    const double cos_half_diagonal = 1.0 / std::sqrt(1.0 + dx * dx + dy * dy);
    near_m = std::max({0.99 * box.exteriorDistance(cam_position) * cos_half_diagonal,
                       far_m * 1e-6, 1e-3});
    if (near_m >= far_m) far_m = near_m * 2;
  }

  RenderedImage& out = *out_image;
  out.timings = RenderTimings();
  if (out.color.width != camera.width || out.color.height != camera.height)
    out.color = ImageRgb8(camera.width, camera.height);
  if (!with_depth) {
    out.depth = ImageF32();
  } else if (out.depth.width != camera.width || out.depth.height != camera.height ||
             out.depth.channels != 1) {
    out.depth = ImageF32(camera.width, camera.height, 1, 0.f);
  }
  const int samples = options_.msaa_samples;
  const int max_tile = std::min(options_.max_tile_px, m.context.max_renderbuffer_px());
  const int ntx = (camera.width + max_tile - 1) / max_tile;
  const int nty = (camera.height + max_tile - 1) / max_tile;
  const int tile_w = (camera.width + ntx - 1) / ntx;
  const int tile_h = (camera.height + nty - 1) / nty;
  m.EnsureFramebuffers(tile_w, tile_h, samples);
  m.rgba.resize(static_cast<size_t>(tile_w) * tile_h * 4);
  const Eigen::Matrix3d r_cw = cam_from_world.linear();
  const Eigen::Vector3f sun_dir = SunDirection(options_.sun_azimuth_deg, options_.sun_elevation_deg);
  m.draw_order.resize(m.batches.size());
  {
    std::vector<double> dist(m.batches.size());
    for (size_t i = 0; i < m.batches.size(); ++i) {
      m.draw_order[i] = static_cast<int>(i);
      dist[i] = m.batches[i].box.exteriorDistance(cam_position);
    }
    std::stable_sort(m.draw_order.begin(), m.draw_order.end(),
                     [&](int a, int b) { return dist[a] < dist[b]; });
  }
  const Overlays& style = m.overlay_style;
  const bool has_overlays = m.num_points > 0 || m.num_line_vertices > 0;

  for (int ty = 0; ty < nty; ++ty) {
    for (int tx = 0; tx < ntx; ++tx) {
      const int x0 = tx * tile_w, y0 = ty * tile_h;
      const int w = std::min(tile_w, camera.width - x0);
      const int h = std::min(tile_h, camera.height - y0);
      PinholeCamera tile = camera;
      tile.width = w;
      tile.height = h;
      tile.cx -= x0;
      tile.cy -= y0;
      const Stopwatch t_render;
      gl.BindFramebuffer(GL_FRAMEBUFFER, m.fbo_main);
      gl.Viewport(0, 0, w, h);
      const float zero[4] = {0.f, 0.f, 0.f, 0.f};
      const Eigen::Vector3f sky = EncodeColor(SkyColor());
      const float sky_rgba[4] = {sky.x(), sky.y(), sky.z(), 1.f};
      gl.DepthMask(GL_TRUE);
      gl.ClearBufferfv(GL_DEPTH, 0, zero);
      gl.ClearBufferfv(GL_COLOR, 0, sky_rgba);
      gl.Enable(GL_DEPTH_TEST);
      gl.DepthFunc(GL_GREATER);

      const auto draw_depth = [&](GLuint program) {
        m.SetCameraUniforms(program, tile, r_cw, cam_position, near_m, far_m);
        gl.BindVertexArray(m.mesh_vao);
        for (int i : m.draw_order)
          gl.DrawArrays(GL_TRIANGLES, m.batches[i].first, m.batches[i].count);
      };
      // No depth pre-pass: the batches go nearest first (draw_order), so the early depth test
      // rejects most hidden fragments before the costly colour shader runs; a second
      // rasterisation of every triangle for the pre-pass cost more than the few fragments
      // still shaded twice.
      // Each program's uniforms once; the batches then only switch programs. A world-textured
      // batch's program has the most noise octaves any of its pixels can need: from the
      // smallest footprint, at the box's corner nearest the image plane (camera z is linear,
      // so its minimum over the box is at a corner; nothing is drawn nearer than near_m).
      std::vector<GLuint> programs(m.batches.size()), set_up;
      const double inv_focal_px = 1.0 / std::sqrt(camera.fx * camera.fy);
      const TextureParams texture_params{static_cast<float>(options_.texture_scale),
                                         static_cast<float>(options_.texture_contrast)};
      for (size_t i = 0; i < m.batches.size(); ++i) {
        const Impl::Batch& b = m.batches[i];
        int octaves = kMaxFbmOctaves;
        if (b.texture == 0 && options_.world_texture && !b.box.isEmpty()) {
          const double z_min = CameraZRange(b.box, cam_from_world).x();
          octaves = WorldTextureOctaves(
              b.coarsest_m, static_cast<float>(std::max(z_min, near_m) * inv_focal_px),
              texture_params);
        }
        const GLuint program = m.ColorProgram(b.texture != 0, options_.world_texture,
                                              options_.lighting, b.kind, octaves);
        programs[i] = program;
        if (std::find(set_up.begin(), set_up.end(), program) == set_up.end()) {
          set_up.push_back(program);
          m.SetCameraUniforms(program, tile, r_cw, cam_position, near_m, far_m);
          gl.Uniform3f(gl.GetUniformLocation(program, "u_sun_dir"), sun_dir.x(), sun_dir.y(),
                       sun_dir.z());
          gl.Uniform1f(gl.GetUniformLocation(program, "u_sun"),
                       static_cast<float>(options_.sun_intensity));
          gl.Uniform1f(gl.GetUniformLocation(program, "u_ambient"),
                       static_cast<float>(options_.ambient_intensity));
          gl.Uniform1f(gl.GetUniformLocation(program, "u_inv_focal_px"),
                       static_cast<float>(inv_focal_px));
          gl.Uniform1f(gl.GetUniformLocation(program, "u_texture_scale"),
                       static_cast<float>(options_.texture_scale));
          gl.Uniform1f(gl.GetUniformLocation(program, "u_texture_contrast"),
                       static_cast<float>(options_.texture_contrast));
        }
      }
      gl.BindVertexArray(m.mesh_vao);
      GLuint last_program = 0;
      for (int i : m.draw_order) {
        const Impl::Batch& b = m.batches[i];
        if (programs[i] != last_program) {
          gl.UseProgram(programs[i]);
          last_program = programs[i];
        }
        gl.ActiveTexture(GL_TEXTURE0);
        gl.BindTexture(GL_TEXTURE_2D, b.texture);
        gl.DrawArrays(GL_TRIANGLES, b.first, b.count);
      }
      gl.DepthMask(GL_TRUE);
      gl.DepthFunc(GL_GREATER);

      const auto draw_overlays = [&]() {
        const auto draw = [&](GLuint program, GLuint vao, GLenum mode, GLsizei count, double size) {
          if (count == 0) return;
          m.SetCameraUniforms(program, tile, r_cw, cam_position, near_m, far_m);
          gl.Uniform2f(gl.GetUniformLocation(program, "u_viewport"), static_cast<float>(w),
                       static_cast<float>(h));
          gl.Uniform1f(gl.GetUniformLocation(program, "u_size_px"), static_cast<float>(size));
          gl.Uniform1f(gl.GetUniformLocation(program, "u_bias"),
                       static_cast<float>(style.depth_bias));
          gl.BindVertexArray(vao);
          gl.DrawArrays(mode, 0, count);
        };
        draw(m.line_program, m.line_vao, GL_LINES, m.num_line_vertices, style.line_width_px);
        draw(m.point_program, m.point_vao, GL_POINTS, m.num_points, style.point_size_px);
      };
      if (has_overlays && style.depth_test) draw_overlays();

      if (has_overlays && !style.depth_test) {
        gl.Disable(GL_DEPTH_TEST);
        draw_overlays();
        gl.Enable(GL_DEPTH_TEST);
      }

      GLuint color_fbo = m.fbo_main;
      GLuint depth_fbo = m.fbo_main;
      if (samples > 1) {
        gl.BindFramebuffer(GL_READ_FRAMEBUFFER, m.fbo_main);
        gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, m.fbo_resolve);
        gl.BlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        color_fbo = m.fbo_resolve;
        if (with_depth) {
          // Depth at pixel centres from a single-sample pass (MSAA would mix edges).
          gl.BindFramebuffer(GL_FRAMEBUFFER, m.fbo_depth);
          gl.ClearBufferfv(GL_DEPTH, 0, zero);
          gl.DepthFunc(GL_GREATER);
          draw_depth(m.depth_program);
          depth_fbo = m.fbo_depth;
        }
      }
      gl.Finish();
      out.timings.render_s += t_render.ElapsedS();
      m.context.CheckError("rendering");

      const Stopwatch t_read;
      gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
      // Depth first: the edge smoothing of the colour needs it.
      const bool smooth = samples == 1 && options_.edge_smoothing;
      const float* depth_rows = nullptr;
      size_t depth_stride = 0;
      // The depth buffer holds d = a / z - b (reversed, see ClipFromCam), 0 where nothing was
      // drawn; inverse depth 1 / z = (d + b) / a is affine in it.
      const DepthMapping mapping{static_cast<float>(near_m * far_m / (far_m - near_m)),
                                 static_cast<float>(near_m / (far_m - near_m))};
      if (with_depth || smooth) {
        gl.BindFramebuffer(GL_READ_FRAMEBUFFER, depth_fbo);
        if (with_depth) {
          gl.PixelStorei(GL_PACK_ROW_LENGTH, camera.width);
          gl.ReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, &out.depth.At(x0, y0));
          depth_rows = &out.depth.At(x0, y0);
          depth_stride = static_cast<size_t>(camera.width);
        } else {
          m.depth_scratch.resize(static_cast<size_t>(w) * h);
          gl.PixelStorei(GL_PACK_ROW_LENGTH, 0);
          gl.ReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, m.depth_scratch.data());
          depth_rows = m.depth_scratch.data();
          depth_stride = static_cast<size_t>(w);
        }
      }
      gl.PixelStorei(GL_PACK_ROW_LENGTH, 0);
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, color_fbo);
      gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
      gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, m.rgba.data());
      ConvertTile(m.rgba.data(), w, h, smooth ? depth_rows : nullptr, depth_stride, mapping,
                  static_cast<float>(options_.edge_threshold), &out.color, x0, y0);
      if (with_depth) LineariseDepth(mapping, w, h, depth_stride, &out.depth.At(x0, y0));
      m.context.CheckError("reading pixels back");
      out.timings.readback_s += t_read.ElapsedS();
      ++out.timings.tiles;
    }
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  gl.BindVertexArray(0);
}

}  // namespace offsite
