// The offscreen renderer: a triangle mesh (with its labels, colours and textures, or the
// world-space procedural texture) seen through a pinhole camera, giving an anti-aliased
// colour image and exact metric depth along the optical axis; optionally with overlays
// (coloured points and line segments) for pictures.
//
// One OpenGL context (OSMesa, llvmpipe) per Renderer, reused for every image. A Renderer
// must be used from the thread that made it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/json_io.h"
#include "core/mesh.h"

namespace offsite {

struct RenderOptions {
  // Anti-aliasing. llvmpipe's MSAA costs about 2.5 times the whole single-sample render, so
  // by default one sample per pixel with depth-edge smoothing (textures are prefiltered and
  // need none); msaa_samples 4 for the real thing (slower; edge smoothing then off).
  int msaa_samples = 1;              // colour samples per pixel
  bool edge_smoothing = true;        // blur pixels on depth edges (single sample only)
  double edge_threshold = 0.002;     // relative second difference of inverse depth at an edge
  int max_tile_px = 8192;            // px, largest framebuffer side; bigger images go in tiles
  double sun_azimuth_deg = 135.0;    // deg, compass direction towards the sun (from north, cw)
  double sun_elevation_deg = 50.0;   // deg, sun height above the horizon
  double sun_intensity = 0.75;       // diffuse sun strength (a white face facing the sun)
  double ambient_intensity = 0.45;   // sky light strength
  bool lighting = true;              // false: plain albedo (pictures of error colours)
  bool world_texture = true;         // procedural texture where a surface has no image texture
  double texture_scale = 1.0;        // multiplies every texture wavelength
  double texture_contrast = 1.0;     // multiplies every texture amplitude
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("msaa_samples", s.msaa_samples);
    v("max_tile_px", s.max_tile_px);
    v("sun_azimuth_deg", s.sun_azimuth_deg);
    v("sun_elevation_deg", s.sun_elevation_deg);
    v("sun_intensity", s.sun_intensity);
    v("ambient_intensity", s.ambient_intensity);
    v("lighting", s.lighting);
    v("world_texture", s.world_texture);
    v("texture_scale", s.texture_scale);
    v("texture_contrast", s.texture_contrast);
    v("edge_smoothing", s.edge_smoothing);
    v("edge_threshold", s.edge_threshold);
  }
  bool Check() const;
  // Keys absent from `j` keep the values of `defaults`; unknown keys are errors.
  static RenderOptions FromJson(const Json& j, const std::string& context,
                                const RenderOptions& defaults);
  static RenderOptions FromJson(const Json& j, const std::string& context);
  Json ToJson() const;
};

using Rgb8 = Eigen::Matrix<uint8_t, 3, 1>;

// Things drawn over the mesh in pictures; colours are image values, drawn as given (unlit).
struct Overlays {
  struct Point {
    Eigen::Vector3d position;
    Rgb8 color;
  };
  struct Segment {
    Eigen::Vector3d a, b;
    Rgb8 color;
  };
  std::vector<Point> points;
  std::vector<Segment> segments;
  double point_size_px = 4.0;  // px, disc diameter
  double line_width_px = 2.0;  // px
  double depth_bias = 2e-3;    // relative; > 0 pulls overlays towards the camera
  bool depth_test = true;      // false: overlays are drawn over everything
  bool empty() const { return points.empty() && segments.empty(); }
};

struct RenderTimings {
  double render_s = 0;    // s, drawing until the GL finished
  double readback_s = 0;  // s, reading pixels back into the images
  int tiles = 0;          // framebuffer tiles the image took
};

struct RenderedImage {
  ImageRgb8 color;  // image values (gamma 2 encoded, see EncodeColor)
  ImageF32 depth;   // metres along the optical axis (camera z); 0 where nothing was hit
  RenderTimings timings;
};

class Renderer {
 public:
  // Makes the GL context and compiles the shaders. Throws offsite::Error when no context
  // can be made or the options are invalid.
  Renderer();
  explicit Renderer(const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Uploads a mesh (replacing the previous one): per-triangle labels, building ids and
  // materials; vertex colours as base albedo (else the material's diffuse colour, else a
  // colour by label); image textures of materials where the mesh has UVs (assimp
  // convention: v = 0 at the bottom of the image). Throws naming a texture it cannot read.
  void SetMesh(const TriangleMesh& mesh);
  void SetOverlays(const Overlays& overlays);
  void set_options(const RenderOptions& options);
  const RenderOptions& options() const { return options_; }

  // Renders what `camera` at `world_from_cam` sees (camera frame: x right, y down, z
  // forward). Pixel (i, j) covers [i, i+1) x [j, j+1); depth is sampled at pixel centres.
  // Near and far planes come from the bounds of the mesh and overlays.
  RenderedImage Render(const PinholeCamera& camera, const Eigen::Isometry3d& world_from_cam,
                       bool with_depth = true);
  // The same into `out`, reusing its buffers when the size is unchanged (no allocation, no
  // page faults: that matters at 6000 x 4000). Without depth, out->depth is left empty.
  void Render(const PinholeCamera& camera, const Eigen::Isometry3d& world_from_cam,
              RenderedImage* out, bool with_depth = true);

  // Bounds of what is uploaded (mesh and overlays); empty box if nothing.
  Eigen::AlignedBox3d bounds() const;
  std::string gl_renderer() const;  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string gl_version() const;
  int num_textures() const;  // image textures uploaded for the current mesh

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  RenderOptions options_;
};

}  // namespace offsite
