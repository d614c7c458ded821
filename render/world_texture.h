// The world-space procedural texture that never repeats, and the diffuse shading, on the CPU.
// These are the CPU twins of the fragment shader's functions: both are compiled from the
// same text (render/world_texture_shared.inc), so a pixel of a rendered image can be
// predicted exactly from its world point (tests compare them).
#pragma once

#include <Eigen/Core>

#include "core/mesh.h"

namespace offsite {

struct TextureParams {
  float scale = 1.0f;     // multiplies every wavelength (2 = patterns twice as large)
  float contrast = 1.0f;  // multiplies every amplitude (0 = the plain base albedo)
};

// Textured albedo (linear RGB in [0, 1]) at world point `p` of a face with unit normal `n`
// (either side), given its label, building id (-1 for none), base albedo and the pixel
// footprint on the surface (metres per pixel; finer detail fades out).
Eigen::Vector3f WorldTextureAlbedo(const Eigen::Vector3f& p, const Eigen::Vector3f& n,
                                   SurfaceLabel label, int building_id,
                                   const Eigen::Vector3f& base, float footprint_m,
                                   const TextureParams& params = {});

// What the renderer needs of the world texture on a face with unit normal `n` (either side),
// label and building id, worked out once per face on the CPU.
struct WorldTextureFace {
  int kind = 0;             // pattern: 0 plain, 1 brick, 2 roof tiles (each its own program)
  float coarsest_m = 0;     // the noise's coarsest wavelength
  float noise_norm = 1;     // the noise sum's normalisation, with the face's gain
  float grass_norm = 1;     // the same with the grass gain
};
WorldTextureFace WorldTextureFaceOf(const Eigen::Vector3f& n, SurfaceLabel label, int building_id);

// The most noise octaves any pixel of a face with that coarsest wavelength evaluates when no
// pixel's footprint on the surface is below min_footprint_m (metres per pixel; finer octaves
// have faded out). The renderer compiles its fragment shaders with this many.
int WorldTextureOctaves(float coarsest_m, float min_footprint_m, const TextureParams& params);

// Base albedo by label for meshes that carry no colour (linear RGB).
Eigen::Vector3f DefaultAlbedo(SurfaceLabel label);

// Diffuse sun plus sky ambient; `n` is the unit normal on the side seen, `sun_dir` unit,
// towards the sun.
Eigen::Vector3f ShadeDiffuse(const Eigen::Vector3f& albedo, const Eigen::Vector3f& n,
                             const Eigen::Vector3f& sun_dir, float sun, float ambient);

// The simulated camera's response, linear to image values in [0, 1]: gamma 2 (square root).
// Image textures are decoded with its inverse (squared) so that unlit they show unchanged.
Eigen::Vector3f EncodeColor(const Eigen::Vector3f& linear);
Eigen::Vector3f SkyColor();  // the flat sky behind everything, linear RGB

// Unit vector towards the sun for an azimuth (compass, clockwise from north) and elevation.
Eigen::Vector3f SunDirection(double azimuth_deg, double elevation_deg);

// The same functions as GLSL 4.50 source text (for the fragment shader).
const char* WorldTextureGlsl();

}  // namespace offsite
