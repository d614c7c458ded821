#include "heights/satellite_image.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/ray_caster.h"
#include "core/stopwatch.h"

namespace offsite {

namespace {
constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d LabelColour(SurfaceLabel label) {
  switch (label) {
    case SurfaceLabel::kGround: return {0.32, 0.32, 0.30};
    case SurfaceLabel::kWall: return {0.55, 0.52, 0.48};
    case SurfaceLabel::kRoof: return {0.50, 0.47, 0.45};
    case SurfaceLabel::kRoofDetail: return {0.45, 0.45, 0.45};
    case SurfaceLabel::kWindow: return {0.25, 0.30, 0.35};
    case SurfaceLabel::kBridge: return {0.45, 0.42, 0.40};
    case SurfaceLabel::kVegetation: return {0.18, 0.32, 0.14};
    default: return {0.5, 0.5, 0.5};
  }
}

double EncodeSrgb(double linear) {
  linear = std::clamp(linear, 0.0, 1.0);
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}
}  // namespace

bool SatelliteImageOptions::Check() const {
  auto fin = [](double v) { return std::isfinite(v); };
  return fin(sun_azimuth_deg) && fin(sun_elevation_deg) && sun_elevation_deg > 0 &&
         sun_elevation_deg <= 90 && fin(gsd_m) && gsd_m > 0 && fin(margin_m) && margin_m >= 0 &&
         supersampling >= 1 && supersampling <= 8 && fin(sun_irradiance) && sun_irradiance >= 0 &&
         fin(sky_irradiance) && sky_irradiance >= 0 && sun_rgb.allFinite() &&
         (sun_rgb.array() >= 0).all() && sky_rgb.allFinite() && (sky_rgb.array() >= 0).all() &&
         fin(noise_sigma) && noise_sigma >= 0 && threads >= 0;
}

SatelliteImageOptions SatelliteImageOptions::FromJson(const Json& j, const std::string& context,
                                                      const SatelliteImageOptions& defaults) {
  const SatelliteImageOptions o = ReadFields(j, context, defaults);
  OFFSITE_REQUIRE(o.Check(), "{}: {}", context,
                  OptionsProblem(o,
                                 "sun_elevation_deg in (0, 90], gsd_m > 0, margin_m >= 0, "
                                 "supersampling 1..8, irradiances, colours and noise >= 0"));
  return o;
}

Json SatelliteImageOptions::ToJson() const { return WriteFields(*this); }

Json SatelliteImage::SummaryJson() const {
  return Json{{"width_px", image.width},
              {"height_px", image.height},
              {"gsd_m", gsd_m},
              {"upper_left_local_m", {upper_left.x(), upper_left.y()}},
              {"rays", rays},
              {"missed_rays", missed_rays},
              {"shadow_fraction", shadow_fraction}};
}

SatelliteImage RenderSatelliteImage(const TriangleMesh& mesh, const Roi& roi, double ground_z_m,
                                    const SatelliteImageOptions& options) {
  const Stopwatch t0;
  OFFSITE_REQUIRE(options.Check(), "satellite image: invalid options");
  OFFSITE_REQUIRE(!mesh.empty(), "satellite image: the mesh has no triangles");
  OFFSITE_REQUIRE(roi.valid(), "satellite image: invalid region of interest");
  const Vec2 lo = roi.min - Vec2::Constant(options.margin_m);
  const Vec2 hi = roi.max + Vec2::Constant(options.margin_m);
  const double wd = std::ceil((hi.x() - lo.x()) / options.gsd_m - 1e-9);
  const double hd = std::ceil((hi.y() - lo.y()) / options.gsd_m - 1e-9);
  OFFSITE_REQUIRE(wd * hd <= double(1 << 26),
                  "satellite image: {} x {} px is too large; raise --gsd", wd, hd);
  const int w = static_cast<int>(wd), h = static_cast<int>(hd);

  SatelliteImage out;
  out.gsd_m = options.gsd_m;
  out.upper_left = Vec2(lo.x(), lo.y() + h * options.gsd_m);
  out.image = ImageRgb8(w, h);
  out.shadow_truth = ImageF32(w, h, 1);

  const RayCaster caster(mesh);
  const Eigen::AlignedBox3d bounds = mesh.Bounds();
  const double z_top = std::max(bounds.max().z(), ground_z_m) + 10.0;
  const double az = options.sun_azimuth_deg * kPi / 180.0, el = options.sun_elevation_deg * kPi / 180.0;
  const Eigen::Vector3d sun(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
  const int ss = options.supersampling;
  const bool has_vc = mesh.vertex_colors.size() == mesh.vertices.size();
  const bool has_mat = !mesh.triangle_materials.empty() && !mesh.materials.empty();
  const bool has_labels = mesh.triangle_labels.size() == mesh.triangles.size();
  std::atomic<int64_t> missed{0};

  auto albedo_of = [&](const RayHit& hit) -> Eigen::Vector3d {
    const int t = hit.triangle;
    if (has_vc) {
      const Eigen::Vector3i& tri = mesh.triangles[t];
      const Eigen::Vector3f c = (1 - hit.u - hit.v) * mesh.vertex_colors[tri[0]] +
                                hit.u * mesh.vertex_colors[tri[1]] + hit.v * mesh.vertex_colors[tri[2]];
      return c.cast<double>();
    }
    if (has_mat) {
      const int m = mesh.triangle_materials[t];
      if (m >= 0 && m < static_cast<int>(mesh.materials.size()))
        return mesh.materials[m].diffuse.cast<double>();
    }
    return LabelColour(has_labels ? mesh.triangle_labels[t] : SurfaceLabel::kUnknown);
  };

  auto render_rows = [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      for (int x = 0; x < w; ++x) {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int ground_samples = 0, ground_shadow = 0;
        for (int sy = 0; sy < ss; ++sy) {
          for (int sx = 0; sx < ss; ++sx) {
            const double px = out.upper_left.x() + (x + (sx + 0.5) / ss) * options.gsd_m;
            const double py = out.upper_left.y() - (y + (sy + 0.5) / ss) * options.gsd_m;
            const Eigen::Vector3d origin(px, py, z_top);
            const RayHit hit = caster.Intersect(origin, Eigen::Vector3d(0, 0, -1));
            Eigen::Vector3d p, n, albedo;
            if (hit.hit) {
              p = origin + hit.t * Eigen::Vector3d(0, 0, -1);
              n = hit.normal;
              if (n.z() < 0) n = -n;  // face the (overhead) viewer
              albedo = albedo_of(hit);
            } else {
              missed.fetch_add(1, std::memory_order_relaxed);
              p = Eigen::Vector3d(px, py, ground_z_m);
              n = Eigen::Vector3d::UnitZ();
              albedo = LabelColour(SurfaceLabel::kGround);
            }
            const double cos_sun = n.dot(sun);
            bool lit = cos_sun > 0;
            if (lit) lit = !caster.Occluded(p + 1e-3 * n, sun, 1e-3, 1e5);
            if (n.z() > 0.7) {
              ++ground_samples;
              if (!lit) ++ground_shadow;
            }
            const double sky_view = 0.5 * (1.0 + n.z());
            const Eigen::Vector3d irradiance =
                (lit ? options.sun_irradiance * cos_sun : 0.0) * options.sun_rgb +
                options.sky_irradiance * sky_view * options.sky_rgb;
            sum += albedo.cwiseProduct(irradiance);
          }
        }
        sum /= ss * ss;
        const size_t idx = static_cast<size_t>(y) * w + x;
        Random rng(Random::Derive(options.seed, idx));
        uint8_t* o = out.image.At(x, y);
        for (int c = 0; c < 3; ++c) {
          double v = EncodeSrgb(sum[c]);
          if (options.noise_sigma > 0) v += rng.Normal(0.0, options.noise_sigma);
          o[c] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
        }
        out.shadow_truth.data[idx] =
            ground_samples > 0 ? static_cast<float>(ground_shadow) / ground_samples : 0.f;
      }
    }
  };
  ParallelFor(static_cast<size_t>(h), options.threads, 8, [&](size_t begin, size_t end) {
    render_rows(static_cast<int>(begin), static_cast<int>(end));
  });
  out.rays = static_cast<int64_t>(w) * h * ss * ss;
  out.missed_rays = missed.load();
  double s = 0;
  for (float v : out.shadow_truth.data) s += v;
  out.shadow_fraction = s / std::max<size_t>(1, out.shadow_truth.data.size());
  out.time_s = t0.ElapsedS();
  return out;
}

}  // namespace offsite
