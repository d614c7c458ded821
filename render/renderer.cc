#include "render/renderer.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <tuple>
#include <utility>

#include "core/error.h"
#include "core/stopwatch.h"
#include "render/gl_functions.h"
#include "render/osmesa_context.h"
#include "render/readback.h"
#include "render/shaders.h"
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

using shaders::kMaxFbmOctaves;

// Each triangle's cell of a square grid over the mesh's horizontal extent (at most
// kCellsPerSide a side), by its centroid: the draw batches, ordered nearest first for each
// view so that the depth test rejects most hidden fragments before they are shaded.
constexpr int kCellsPerSide = 40;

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

// Triangles of the soup drawn with one program and one texture.
struct DrawBatch {
  GLint first = 0;
  GLsizei count = 0;
  GLuint texture = 0;       // 0: no image texture
  int kind = 0;             // the world texture's pattern (WorldTextureFace::kind) of its faces
  float coarsest_m = 0;     // the largest coarsest noise wavelength of its faces (world texture)
  Eigen::AlignedBox3d box;  // of the batch's triangles
};

struct MeshSoup {
  std::vector<SoupVertex> vertices;  // three per triangle
  std::vector<DrawBatch> batches;
};

// The mesh's triangles grouped by texture (untextured first) and, within a texture, by the
// world texture's pattern (its own program) and grid cell (SpatialCells), as an unindexed
// soup so that normals, labels and building ids are per face. Each group is one draw batch.
// `material_texture`: per material an index into `textures` (the GL names), -1 for none.
MeshSoup MakeMeshSoup(const TriangleMesh& mesh, const Eigen::AlignedBox3d& bounds,
                      const std::vector<int>& material_texture,
                      const std::vector<GLuint>& textures) {
  const size_t nt = mesh.num_triangles();
  std::vector<int> tri_texture(nt, -1);
  for (size_t t = 0; t < nt; ++t) {
    if (mesh.triangle_materials.empty()) break;
    const int mat = mesh.triangle_materials[t];
    if (mat >= 0 && mat < static_cast<int>(material_texture.size()))
      tri_texture[t] = material_texture[mat];
  }
  const std::vector<int> cell = SpatialCells(mesh, bounds);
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
  MeshSoup soup;
  soup.vertices.resize(nt * 3);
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
      SoupVertex& sv = soup.vertices[k * 3 + c];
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
    DrawBatch b;
    while (e < nt && key(order[e]) == key(order[k])) {
      for (int c = 0; c < 3; ++c)
        b.box.extend(mesh.vertices[mesh.triangles[order[e]][c]].cast<double>());
      b.coarsest_m = std::max(b.coarsest_m, tri_face[order[e]].coarsest_m);
      ++e;
    }
    b.first = static_cast<GLint>(k * 3);
    b.count = static_cast<GLsizei>((e - k) * 3);
    b.texture = tri_texture[order[k]] >= 0 ? textures[tri_texture[order[k]]] : 0;
    b.kind = tri_face[order[k]].kind;
    soup.batches.push_back(b);
    k = e;
  }
  return soup;
}

// One view as each of its tiles is drawn: the camera and its pose, the clip planes (and the
// depth buffer's mapping for them), the light, and the tiles the image goes in.
struct Frame {
  PinholeCamera camera;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  Eigen::Vector3d cam_position = Eigen::Vector3d::Zero();
  double near_m = 1e-3, far_m = 1.0;
  DepthMapping depth;
  Eigen::Vector3f sun_dir = Eigen::Vector3f::UnitZ();
  int tiles_x = 1, tiles_y = 1;  // tiles per row and column
  int tile_w = 0, tile_h = 0;    // px, the largest tile
};

// Part of the image drawn in one go: its camera (the frame's, shifted) and where it lies.
struct Tile {
  PinholeCamera camera;
  int x0 = 0, y0 = 0, w = 0, h = 0;  // px
};

// The frame of `camera` at `world_from_cam` over what is drawn (`box`), in tiles of at most
// max_tile_px a side.
Frame MakeFrame(const PinholeCamera& camera, const Eigen::Isometry3d& world_from_cam,
                const Eigen::AlignedBox3d& box, const RenderOptions& options, int max_tile_px) {
  Frame f;
  f.camera = camera;
  f.cam_from_world = world_from_cam.inverse();
  f.cam_position = world_from_cam.translation();
  // Near and far planes from the bounds of everything drawn: far beyond the farthest corner,
  // near before anything inside the (whole image's) field of view can come.
  if (!box.isEmpty()) {
    f.far_m = std::max(1.0, std::max(0.0, CameraZRange(box, f.cam_from_world).y()) * 1.01 + 1e-3);
    const double dx = std::max(camera.cx, camera.width - camera.cx) / camera.fx;
    const double dy = std::max(camera.cy, camera.height - camera.cy) / camera.fy;
    const double cos_half_diagonal = 1.0 / std::sqrt(1.0 + dx * dx + dy * dy);
    f.near_m = std::max({0.99 * box.exteriorDistance(f.cam_position) * cos_half_diagonal,
                         f.far_m * 1e-6, 1e-3});
    if (f.near_m >= f.far_m) f.far_m = f.near_m * 2;
  }
  // The depth buffer holds d = a / z - b (reversed, see ClipFromCam), 0 where nothing was
  // drawn; inverse depth 1 / z = (d + b) / a is affine in it.
  f.depth = DepthMapping{static_cast<float>(f.near_m * f.far_m / (f.far_m - f.near_m)),
                         static_cast<float>(f.near_m / (f.far_m - f.near_m))};
  f.sun_dir = SunDirection(options.sun_azimuth_deg, options.sun_elevation_deg);
  f.tiles_x = (camera.width + max_tile_px - 1) / max_tile_px;
  f.tiles_y = (camera.height + max_tile_px - 1) / max_tile_px;
  f.tile_w = (camera.width + f.tiles_x - 1) / f.tiles_x;
  f.tile_h = (camera.height + f.tiles_y - 1) / f.tiles_y;
  return f;
}

Tile TileOf(const Frame& f, int tx, int ty) {
  Tile t;
  t.x0 = tx * f.tile_w;
  t.y0 = ty * f.tile_h;
  t.w = std::min(f.tile_w, f.camera.width - t.x0);
  t.h = std::min(f.tile_h, f.camera.height - t.y0);
  t.camera = f.camera;
  t.camera.width = t.w;
  t.camera.height = t.h;
  t.camera.cx -= t.x0;
  t.camera.cy -= t.y0;
  return t;
}

// `out` sized for `camera`, reusing its buffers when the size is unchanged; without depth
// its depth image is left empty.
void PrepareOutput(const PinholeCamera& camera, bool with_depth, RenderedImage* out) {
  out->timings = RenderTimings();
  if (out->color.width != camera.width || out->color.height != camera.height)
    out->color = ImageRgb8(camera.width, camera.height);
  if (!with_depth) {
    out->depth = ImageF32();
  } else if (out->depth.width != camera.width || out->depth.height != camera.height ||
             out->depth.channels != 1) {
    out->depth = ImageF32(camera.width, camera.height, 1, 0.f);
  }
}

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
  std::vector<DrawBatch> batches;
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
    const std::string head = shaders::ProgramHead(defines, fbm_octaves);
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
    const GLuint p =
        Link("mesh colour", shaders::kMeshVs, shaders::kMeshColorFs, "",
             shaders::MeshDefines(image_texture, world_texture, lighting, kind), fbm_octaves);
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

  // The framebuffers the colour and the depth of a tile are read from.
  struct TileTargets {
    GLuint color_fbo = 0, depth_fbo = 0;
  };

  void SetCameraUniforms(GLuint program, const Frame& f, const Tile& t) {
    gl.UseProgram(program);
    Eigen::Matrix3f r = f.cam_from_world.linear().cast<float>();  // column-major, as GL expects
    gl.UniformMatrix3fv(gl.GetUniformLocation(program, "u_cam_from_world"), 1, GL_FALSE, r.data());
    gl.Uniform3f(gl.GetUniformLocation(program, "u_cam_position"),
                 static_cast<float>(f.cam_position.x()), static_cast<float>(f.cam_position.y()),
                 static_cast<float>(f.cam_position.z()));
    const GLint proj = gl.GetUniformLocation(program, "u_proj");
    if (proj >= 0) {
      const PinholeCamera& tile = t.camera;
      gl.Uniform4f(proj, static_cast<float>(2.0 * tile.fx / tile.width),
                   static_cast<float>(2.0 * tile.fy / tile.height),
                   static_cast<float>(2.0 * tile.cx / tile.width - 1.0),
                   static_cast<float>(2.0 * tile.cy / tile.height - 1.0));
    }
    gl.Uniform2f(gl.GetUniformLocation(program, "u_depth"), f.depth.a, f.depth.b);
  }

  // Image textures per material (only when the mesh has UVs), appended to `textures`; shared
  // files load once. Returns per material its index into `textures`, -1 for none.
  std::vector<int> LoadTextures(const TriangleMesh& mesh) {
    std::vector<int> material_texture(mesh.materials.size(), -1);
    if (mesh.vertex_uvs.empty()) return material_texture;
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
      cv::Mat rgba_image;
      cv::cvtColor(bgr, rgba_image, cv::COLOR_BGR2RGBA);
      GLuint tex = 0;
      gl.GenTextures(1, &tex);
      gl.BindTexture(GL_TEXTURE_2D, tex);
      gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rgba_image.cols, rgba_image.rows, 0, GL_RGBA,
                    GL_UNSIGNED_BYTE, rgba_image.data);
      gl.GenerateMipmap(GL_TEXTURE_2D);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
      context.CheckError("texture upload");
      by_path[path] = static_cast<int>(textures.size());
      material_texture[i] = static_cast<int>(textures.size());
      textures.push_back(tex);
    }
    return material_texture;
  }

  // The soup into the mesh's vertex buffer, with its attribute layout.
  void UploadSoup(const std::vector<SoupVertex>& soup) {
    if (!mesh_vao) {
      gl.GenVertexArrays(1, &mesh_vao);
      gl.GenBuffers(1, &mesh_vbo);
    }
    gl.BindVertexArray(mesh_vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, mesh_vbo);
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
  }

  bool has_overlays() const { return num_points > 0 || num_line_vertices > 0; }

  // draw_order: the batches nearest first as seen from `cam_position`.
  void SortBatches(const Eigen::Vector3d& cam_position) {
    draw_order.resize(batches.size());
    std::vector<double> dist(batches.size());
    for (size_t i = 0; i < batches.size(); ++i) {
      draw_order[i] = static_cast<int>(i);
      dist[i] = batches[i].box.exteriorDistance(cam_position);
    }
    std::stable_sort(draw_order.begin(), draw_order.end(),
                     [&](int a, int b) { return dist[a] < dist[b]; });
  }

  // The tile's colour target bound, cleared to the sky and to depth 0 (the far end of the
  // reversed depth), with the depth test on.
  void ClearTile(const Tile& t) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_main);
    gl.Viewport(0, 0, t.w, t.h);
    const float zero[4] = {0.f, 0.f, 0.f, 0.f};
    const Eigen::Vector3f sky = EncodeColor(SkyColor());
    const float sky_rgba[4] = {sky.x(), sky.y(), sky.z(), 1.f};
    gl.DepthMask(GL_TRUE);
    gl.ClearBufferfv(GL_DEPTH, 0, zero);
    gl.ClearBufferfv(GL_COLOR, 0, sky_rgba);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_GREATER);
  }

  // Each batch's colour program for this tile, with each program's uniforms set once (the
  // batches then only switch programs). A world-textured batch's program has the most noise
  // octaves any of its pixels can need: from the smallest footprint, at the box's corner
  // nearest the image plane (camera z is linear, so its minimum over the box is at a corner;
  // nothing is drawn nearer than near_m).
  std::vector<GLuint> BatchPrograms(const Frame& f, const Tile& t, const RenderOptions& o) {
    std::vector<GLuint> programs(batches.size()), set_up;
    const double inv_focal_px = 1.0 / std::sqrt(f.camera.fx * f.camera.fy);
    const TextureParams texture_params{static_cast<float>(o.texture_scale),
                                       static_cast<float>(o.texture_contrast)};
    for (size_t i = 0; i < batches.size(); ++i) {
      const DrawBatch& b = batches[i];
      int octaves = kMaxFbmOctaves;
      if (b.texture == 0 && o.world_texture && !b.box.isEmpty()) {
        const double z_min = CameraZRange(b.box, f.cam_from_world).x();
        octaves = WorldTextureOctaves(
            b.coarsest_m, static_cast<float>(std::max(z_min, f.near_m) * inv_focal_px),
            texture_params);
      }
      const GLuint program =
          ColorProgram(b.texture != 0, o.world_texture, o.lighting, b.kind, octaves);
      programs[i] = program;
      if (std::find(set_up.begin(), set_up.end(), program) != set_up.end()) continue;
      set_up.push_back(program);
      SetCameraUniforms(program, f, t);
      gl.Uniform3f(gl.GetUniformLocation(program, "u_sun_dir"), f.sun_dir.x(), f.sun_dir.y(),
                   f.sun_dir.z());
      gl.Uniform1f(gl.GetUniformLocation(program, "u_sun"), static_cast<float>(o.sun_intensity));
      gl.Uniform1f(gl.GetUniformLocation(program, "u_ambient"),
                   static_cast<float>(o.ambient_intensity));
      gl.Uniform1f(gl.GetUniformLocation(program, "u_inv_focal_px"),
                   static_cast<float>(inv_focal_px));
      gl.Uniform1f(gl.GetUniformLocation(program, "u_texture_scale"),
                   static_cast<float>(o.texture_scale));
      gl.Uniform1f(gl.GetUniformLocation(program, "u_texture_contrast"),
                   static_cast<float>(o.texture_contrast));
    }
    return programs;
  }

  // The batches in draw order, each with its program (BatchPrograms) and texture. No depth
  // pre-pass: the batches go nearest first, so the early depth test rejects most hidden
  // fragments before the costly colour shader runs; a second rasterisation of every triangle
  // for the pre-pass cost more than the few fragments still shaded twice.
  void DrawBatches(const std::vector<GLuint>& programs) {
    gl.BindVertexArray(mesh_vao);
    GLuint last_program = 0;
    for (int i : draw_order) {
      const DrawBatch& b = batches[i];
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
  }

  // Every batch with the depth-only program.
  void DrawDepthOnly(const Frame& f, const Tile& t) {
    SetCameraUniforms(depth_program, f, t);
    gl.BindVertexArray(mesh_vao);
    for (int i : draw_order) gl.DrawArrays(GL_TRIANGLES, batches[i].first, batches[i].count);
  }

  // One kind of overlay (`count` vertices of `vao`) with its program.
  void DrawOverlay(GLuint program, GLuint vao, GLenum mode, GLsizei count, double size_px,
                   const Frame& f, const Tile& t) {
    if (count == 0) return;
    SetCameraUniforms(program, f, t);
    gl.Uniform2f(gl.GetUniformLocation(program, "u_viewport"), static_cast<float>(t.w),
                 static_cast<float>(t.h));
    gl.Uniform1f(gl.GetUniformLocation(program, "u_size_px"), static_cast<float>(size_px));
    gl.Uniform1f(gl.GetUniformLocation(program, "u_bias"),
                 static_cast<float>(overlay_style.depth_bias));
    gl.BindVertexArray(vao);
    gl.DrawArrays(mode, 0, count);
  }

  // Lines, then points, through the depth test or (depth_test false) over everything.
  void DrawOverlays(const Frame& f, const Tile& t) {
    if (!has_overlays()) return;
    const Overlays& style = overlay_style;
    if (!style.depth_test) gl.Disable(GL_DEPTH_TEST);
    DrawOverlay(line_program, line_vao, GL_LINES, num_line_vertices, style.line_width_px, f, t);
    DrawOverlay(point_program, point_vao, GL_POINTS, num_points, style.point_size_px, f, t);
    if (!style.depth_test) gl.Enable(GL_DEPTH_TEST);
  }

  // With MSAA, the colour resolved into its single-sample target and, with depth, the depth
  // at pixel centres from a single-sample pass (MSAA would mix edges).
  TileTargets Resolve(const Frame& f, const Tile& t, int samples, bool with_depth) {
    TileTargets targets{fbo_main, fbo_main};
    if (samples <= 1) return targets;
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_main);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_resolve);
    gl.BlitFramebuffer(0, 0, t.w, t.h, 0, 0, t.w, t.h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    targets.color_fbo = fbo_resolve;
    if (with_depth) {
      gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_depth);
      const float zero[4] = {0.f, 0.f, 0.f, 0.f};
      gl.ClearBufferfv(GL_DEPTH, 0, zero);
      gl.DepthFunc(GL_GREATER);
      DrawDepthOnly(f, t);
      targets.depth_fbo = fbo_depth;
    }
    return targets;
  }

  // The tile's depth buffer values: into the output's depth image (`into_image`, rows of
  // image_width) or, for the edge smoothing alone, into depth_scratch. Returns the rows and
  // their stride (floats).
  std::pair<float*, size_t> ReadDepth(GLuint fbo, const Tile& t, bool into_image,
                                      int image_width, RenderedImage* out) {
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    if (into_image) {
      float* rows = &out->depth.At(t.x0, t.y0);
      gl.PixelStorei(GL_PACK_ROW_LENGTH, image_width);
      gl.ReadPixels(0, 0, t.w, t.h, GL_DEPTH_COMPONENT, GL_FLOAT, rows);
      return {rows, static_cast<size_t>(image_width)};
    }
    depth_scratch.resize(static_cast<size_t>(t.w) * t.h);
    gl.PixelStorei(GL_PACK_ROW_LENGTH, 0);
    gl.ReadPixels(0, 0, t.w, t.h, GL_DEPTH_COMPONENT, GL_FLOAT, depth_scratch.data());
    return {depth_scratch.data(), static_cast<size_t>(t.w)};
  }

  // The tile's RGBA colour into `rgba`.
  void ReadColor(GLuint fbo, const Tile& t) {
    gl.PixelStorei(GL_PACK_ROW_LENGTH, 0);
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl.ReadPixels(0, 0, t.w, t.h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  }

  // The tile into `out`: depth first (the edge smoothing of the colour needs it), then the
  // colour converted (and smoothed), then the depth in metres.
  void ReadTile(const Frame& f, const Tile& t, const TileTargets& targets,
                const RenderOptions& o, bool with_depth, RenderedImage* out) {
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    const bool smooth = o.msaa_samples == 1 && o.edge_smoothing;
    std::pair<float*, size_t> depth(nullptr, 0);
    if (with_depth || smooth)
      depth = ReadDepth(targets.depth_fbo, t, with_depth, f.camera.width, out);
    ReadColor(targets.color_fbo, t);
    ConvertTile(rgba.data(), t.w, t.h, smooth ? depth.first : nullptr, depth.second, f.depth,
                static_cast<float>(o.edge_threshold), &out->color, t.x0, t.y0);
    if (with_depth) LineariseDepth(f.depth, t.w, t.h, depth.second, depth.first);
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
      m.Link("depth only", shaders::kMeshVs, shaders::kDepthOnlyFs, "",
             shaders::MeshDefines(false, false, false));
  m.point_program =
      m.Link("overlay points", shaders::kOverlayVs, shaders::kOverlayFs, shaders::kPointGs);
  m.line_program =
      m.Link("overlay lines", shaders::kOverlayVs, shaders::kOverlayFs, shaders::kLineGs);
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
  for (GLuint t : m.textures) m.gl.DeleteTextures(1, &t);
  m.textures.clear();
  m.batches.clear();
  const std::vector<int> material_texture = m.LoadTextures(mesh);
  m.mesh_bounds = mesh.Bounds();
  MeshSoup soup = MakeMeshSoup(mesh, m.mesh_bounds, material_texture, m.textures);
  m.batches = std::move(soup.batches);
  m.UploadSoup(soup.vertices);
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
                      RenderedImage* out, bool with_depth) {
  OFFSITE_REQUIRE(camera.width > 0 && camera.height > 0 && camera.fx > 0 && camera.fy > 0,
                  "render: camera needs a positive size and focal length");
  OFFSITE_REQUIRE(world_from_cam.matrix().allFinite(), "render: camera pose is NaN or infinite");
  Impl& m = *impl_;
  m.context.MakeCurrent();
  OFFSITE_REQUIRE(!m.batches.empty() || m.has_overlays(),
                  "render: nothing to draw (call SetMesh first)");
  const Frame frame = MakeFrame(camera, world_from_cam, bounds(), options_,
                                std::min(options_.max_tile_px, m.context.max_renderbuffer_px()));
  PrepareOutput(camera, with_depth, out);
  m.EnsureFramebuffers(frame.tile_w, frame.tile_h, options_.msaa_samples);
  m.rgba.resize(static_cast<size_t>(frame.tile_w) * frame.tile_h * 4);
  m.SortBatches(frame.cam_position);
  for (int ty = 0; ty < frame.tiles_y; ++ty) {
    for (int tx = 0; tx < frame.tiles_x; ++tx) {
      const Tile tile = TileOf(frame, tx, ty);
      const Stopwatch t_render;
      m.ClearTile(tile);
      m.DrawBatches(m.BatchPrograms(frame, tile, options_));
      m.DrawOverlays(frame, tile);
      const Impl::TileTargets targets =
          m.Resolve(frame, tile, options_.msaa_samples, with_depth);
      m.gl.Finish();
      out->timings.render_s += t_render.ElapsedS();
      m.context.CheckError("rendering");

      const Stopwatch t_read;
      m.ReadTile(frame, tile, targets, options_, with_depth, out);
      m.context.CheckError("reading pixels back");
      out->timings.readback_s += t_read.ElapsedS();
      ++out->timings.tiles;
    }
  }
  m.gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  m.gl.BindVertexArray(0);
}

}  // namespace offsite
