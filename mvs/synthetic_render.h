// A small textured test scene ray-cast into a render folder of the layout the renderer
// writes (images/, depth/, sparse/, render.json), for tests and benchmarks of the MVS that
// must not wait for, or depend on, the OSMesa renderer. Geometry: a ground square with a few
// box buildings; texture: multi-octave value noise of the 3D surface position (never
// repeats), Lambertian sun plus ambient, 3 x 3 supersampling. Depth is exact at pixel
// centres (Embree).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/colmap_io.h"
#include "core/mesh.h"

namespace offsite {

struct SyntheticRenderOptions {
  int width_px = 320;            // px
  int height_px = 240;           // px
  double hfov_deg = 60.0;        // deg, horizontal field of view
  int grid_cols = 4;             // camera grid (columns, along x)
  int grid_rows = 2;             // camera grid (rows, along y)
  double spacing_m = 8.0;        // m, between grid cameras
  double height_m = 40.0;        // m, camera altitude
  double offset_y_m = -16.0;     // m, y of the grid's centre (cameras look at the origin)
  double texture_cell_m = 0.25;  // m, finest texture cell
  int supersampling = 3;         // rays per pixel side
  uint64_t seed = 7;             // texture
  std::string image_ext = "png";  // png or jpg
};

// The scene: a 60 x 60 m ground at z = 0 and four boxes (5..20 m tall).
TriangleMesh SyntheticScene();

// The cameras of `options` as a COLMAP model (images 00000.png ...).
ColmapModel SyntheticCameras(const SyntheticRenderOptions& options);

// Ray-casts the scene into `dir` (created): images/NNNNN.<ext>, depth/NNNNN.pfm (depth
// along the optical axis, 0 where the ray meets nothing), sparse/ text model, render.json
// with "scene_bounds". `mesh` replaces SyntheticScene() when given. Returns the model.
ColmapModel WriteSyntheticRender(const std::string& dir, const SyntheticRenderOptions& options,
                                 const TriangleMesh* mesh = nullptr);

}  // namespace offsite
