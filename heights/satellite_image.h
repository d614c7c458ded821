// A synthetic satellite image of a ground-truth scene: an orthographic view from straight
// above by CPU ray casting (core/ray_caster.h, Embree), the surface's base albedo from the
// mesh's vertex colours (else its material colour, else a colour by surface label), Lambert
// shading under a sun and a sky, and exact cast shadows from one shadow ray per sample.
// This is the simulation-in-the-loop input of heights from shadows (the paper's Sec. 3.1).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>

#include "core/image.h"
#include "core/json_eigen.h"
#include "core/json_io.h"
#include "core/mesh.h"
#include "core/polygon.h"
#include "core/proxy.h"

namespace offsite {

struct SatelliteImageOptions {
  double sun_azimuth_deg = 135.0;  // deg, compass direction towards the sun (cw from north)
  double sun_elevation_deg = 45.0; // deg above the horizon
  double gsd_m = 0.5;              // metres per pixel
  double margin_m = 0.0;           // metres added around the region of interest
  int supersampling = 2;           // rays per pixel along each axis (anti-aliasing)
  double sun_irradiance = 1.0;     // relative; a white surface facing the sun gets this
  double sky_irradiance = 0.3;     // relative; an upward surface gets this from the sky
  Eigen::Vector3d sun_rgb = Eigen::Vector3d(1.0, 0.97, 0.9);   // sun colour (linear)
  Eigen::Vector3d sky_rgb = Eigen::Vector3d(0.75, 0.85, 1.1);  // sky colour (linear, bluish)
  double noise_sigma = 0.01;       // sensor noise, std-dev in [0, 1] encoded units
  uint64_t seed = 1;               // noise seed
  int threads = 0;                 // worker threads; 0 = hardware concurrency

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("sun_azimuth_deg", s.sun_azimuth_deg);
    v("sun_elevation_deg", s.sun_elevation_deg);
    v("gsd_m", s.gsd_m);
    v("margin_m", s.margin_m);
    v("supersampling", s.supersampling);
    v("sun_irradiance", s.sun_irradiance);
    v("sky_irradiance", s.sky_irradiance);
    v("sun_rgb", s.sun_rgb);  // [r, g, b]
    v("sky_rgb", s.sky_rgb);
    v("noise_sigma", s.noise_sigma);
    v("seed", s.seed);
    v("threads", s.threads);
  }
  bool Check() const;
  static SatelliteImageOptions FromJson(const Json& j, const std::string& context,
                                        const SatelliteImageOptions& defaults);
  Json ToJson() const;
};

struct SatelliteImage {
  ImageRgb8 image;        // sRGB, north up
  ImageF32 shadow_truth;  // per pixel: share of its samples on ground-like (up-facing)
                          // surfaces that the sun cannot see (cast shadow), [0, 1]
  Vec2 upper_left = Vec2::Zero();  // local (x, y) of the image's upper-left corner, metres
  double gsd_m = 0.5;

  // Figures.
  int64_t rays = 0;
  int64_t missed_rays = 0;     // primary rays that hit nothing (shaded as flat ground)
  double shadow_fraction = 0;  // mean of shadow_truth
  double time_s = 0;
  Json SummaryJson() const;
};

// Renders `mesh` (local frame, z up) over `roi` grown by options.margin_m. Throws on an
// empty mesh, an invalid ROI, invalid options or an image above 2^26 pixels.
SatelliteImage RenderSatelliteImage(const TriangleMesh& mesh, const Roi& roi, double ground_z_m,
                                    const SatelliteImageOptions& options);

}  // namespace offsite
