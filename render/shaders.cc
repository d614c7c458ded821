#include "render/shaders.h"

#include <fmt/format.h>

namespace offsite {
namespace shaders {

// Camera-space transform and projection shared by every program. The projection maps the
// pinhole pixel coordinates (u, v) to window coordinates (u, v): image row 0 is window row 0,
// so glReadPixels returns rows top first. Depth is reversed (near = 1, far = 0) into a
// float buffer for uniform relative precision.
const char* const kCamera = R"GLSL(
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

std::string MeshDefines(bool image_texture, bool world_texture, bool lighting, int kind) {
  return fmt::format(
      "#define IMAGE_TEXTURE {}\n#define WORLD_TEXTURE {}\n#define LIGHTING {}\n"
      "#define FACE_KIND {}\n",
      image_texture ? 1 : 0, world_texture ? 1 : 0, lighting ? 1 : 0, kind);
}

std::string ProgramHead(const std::string& defines, int fbm_octaves) {
  return std::string("#version 450 core\n") + defines +
         fmt::format("const int kWtFbmMaxOctaves = {};\nconst bool kWtFbmBreak = {};\n",
                     fbm_octaves, fbm_octaves == kMaxFbmOctaves ? "true" : "false") +
         kCamera;
}

}  // namespace shaders
}  // namespace offsite
