// What the renderer does with a tile once the GL has drawn it: the RGBA colour rows into the
// RGB image (with depth-edge smoothing), and the depth buffer into metres. Per-row kernels
// with an AVX2 version chosen at run time (bit for bit the plain version's results), rows
// in parallel.
// Internal to render/: only render/*.cc include this header.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/image.h"

namespace offsite {

// The reversed depth buffer's d = a / z - b (z metres along the optical axis; see
// ClipFromCam in render/shaders.cc), 0 where nothing was drawn.
struct DepthMapping {
  float a = 1, b = 0;
  float InverseDepth(float d) const { return d > 0.f ? (d + b) * (1.f / a) : 0.f; }
  float Depth(float d) const { return d > 0.f ? a / (d + b) : 0.f; }
};

// Depth buffer values (rows of `stride` floats) into metres in place; 0 stays 0 (sky).
void LineariseDepth(const DepthMapping& m, int w, int h, size_t stride, float* rows);

// RGBA tile rows (w x h, top first) into the RGB image at (x0, y0). With `depth` (the tile's
// depth buffer values, `depth_stride` floats per row), pixels on a depth edge (a silhouette
// or a crease, where the second difference of inverse depth exceeds `threshold` relative to
// it; planes have none) are replaced by a 3 x 3 tent blur: cheap anti-aliasing of geometric
// edges without MSAA. Textures need none: they are prefiltered.
void ConvertTile(const uint8_t* rgba, int w, int h, const float* depth, size_t depth_stride,
                 const DepthMapping& mapping, float threshold, ImageRgb8* out, int x0, int y0);

}  // namespace offsite
