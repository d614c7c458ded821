#include "render/world_texture.h"

#include <algorithm>
#include <cmath>

#include "core/camera.h"
#include "render/glsl_compat.h"

namespace offsite {
namespace glsl {
constexpr int kWtFbmMaxOctaves = 16;  // the CPU's loop stops by its break (see WtFbm)
constexpr bool kWtFbmBreak = true;
#define OFFSITE_SHARED_SOURCE(...) __VA_ARGS__
#include "render/world_texture_shared.inc"
#undef OFFSITE_SHARED_SOURCE
}  // namespace glsl

namespace {

#define OFFSITE_SHARED_SOURCE(...) #__VA_ARGS__
const char* const kWorldTextureGlsl =
#include "render/world_texture_shared.inc"
    ;
#undef OFFSITE_SHARED_SOURCE

glsl::vec3 ToGlsl(const Eigen::Vector3f& v) { return glsl::vec3(v.x(), v.y(), v.z()); }
Eigen::Vector3f FromGlsl(const glsl::vec3& v) { return Eigen::Vector3f(v.x, v.y, v.z); }

}  // namespace

Eigen::Vector3f WorldTextureAlbedo(const Eigen::Vector3f& p, const Eigen::Vector3f& n,
                                   SurfaceLabel label, int building_id,
                                   const Eigen::Vector3f& base, float footprint_m,
                                   const TextureParams& params) {
  return FromGlsl(glsl::WtAlbedo(ToGlsl(p), ToGlsl(n), static_cast<int>(label), building_id,
                                 ToGlsl(base), footprint_m, params.scale, params.contrast));
}

WorldTextureFace WorldTextureFaceOf(const Eigen::Vector3f& n, SurfaceLabel label, int building_id) {
  const glsl::WtFace f = glsl::WtFaceOf(ToGlsl(n), static_cast<int>(label), building_id);
  WorldTextureFace out;
  out.kind = f.kind;
  out.coarsest_m = f.noise.x;
  out.noise_norm = f.noise.w;
  out.grass_norm = f.grass_norm;
  return out;
}

int WorldTextureOctaves(float coarsest_m, float min_footprint_m, const TextureParams& params) {
  // As WtFaceAlbedo scales the footprint; 1% smaller for the rounding of the shader's own
  // footprint, which can only add an octave that fades to nothing.
  const float fp = std::max(min_footprint_m / params.scale, 1e-5f) * 0.99f;
  return glsl::WtFbmOctaves(coarsest_m, glsl::kWtFinestM, fp);
}

Eigen::Vector3f DefaultAlbedo(SurfaceLabel label) {
  return FromGlsl(glsl::WtDefaultAlbedo(static_cast<int>(label)));
}

Eigen::Vector3f ShadeDiffuse(const Eigen::Vector3f& albedo, const Eigen::Vector3f& n,
                             const Eigen::Vector3f& sun_dir, float sun, float ambient) {
  return FromGlsl(glsl::WtShade(ToGlsl(albedo), ToGlsl(n), ToGlsl(sun_dir), sun, ambient));
}

Eigen::Vector3f EncodeColor(const Eigen::Vector3f& linear) {
  return FromGlsl(glsl::WtEncode(ToGlsl(linear)));
}

Eigen::Vector3f SkyColor() { return FromGlsl(glsl::WtSky()); }

Eigen::Vector3f SunDirection(double azimuth_deg, double elevation_deg) {
  return ViewDirection(DegToRad(azimuth_deg), DegToRad(elevation_deg)).cast<float>();
}

const char* WorldTextureGlsl() { return kWorldTextureGlsl; }

}  // namespace offsite
