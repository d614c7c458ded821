// The synthetic satellite image: a box on a ground plane seen from straight above casts the
// exact analytic shadow, and heights from shadows on the rendered image recover the box.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/mesh.h"
#include "heights/satellite_image.h"
#include "heights/shadow_pipeline.h"

namespace offsite {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Ground [-60, 60]^2 at z = 0 and a closed box [x0, x1] x [y0, y1] x [0, h].
TriangleMesh BoxScene(double x0, double y0, double x1, double y1, double h) {
  TriangleMesh m;
  using V = Eigen::Vector3f;
  const float g = 60;
  AddQuad(&m, V(-g, -g, 0), V(g, -g, 0), V(g, g, 0), V(-g, g, 0), SurfaceLabel::kGround);
  const float a = x0, b = y0, c = x1, d = y1, z = h;
  AddQuad(&m, V(a, b, z), V(c, b, z), V(c, d, z), V(a, d, z), SurfaceLabel::kRoof, 0);
  AddQuad(&m, V(a, b, 0), V(c, b, 0), V(c, b, z), V(a, b, z), SurfaceLabel::kWall, 0);  // south
  AddQuad(&m, V(c, b, 0), V(c, d, 0), V(c, d, z), V(c, b, z), SurfaceLabel::kWall, 0);  // east
  AddQuad(&m, V(c, d, 0), V(a, d, 0), V(a, d, z), V(c, d, z), SurfaceLabel::kWall, 0);  // north
  AddQuad(&m, V(a, d, 0), V(a, b, 0), V(a, b, z), V(a, d, z), SurfaceLabel::kWall, 0);  // west
  // Base albedo per vertex: grey ground, lighter roof.
  m.vertex_colors.resize(m.vertices.size());
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const Eigen::Vector3f c = m.triangle_labels[t] == SurfaceLabel::kGround
                                  ? Eigen::Vector3f(0.30f, 0.30f, 0.28f)
                                  : Eigen::Vector3f(0.60f, 0.55f, 0.50f);
    for (int k = 0; k < 3; ++k) m.vertex_colors[m.triangles[t][k]] = c;
  }
  return m;
}

TEST(SatelliteImage, CastShadowMatchesTheAnalyticArea) {
  const double h = 12, el = 35, az = 120;  // sun in the east-south-east
  const TriangleMesh mesh = BoxScene(-10, -8, 10, 8, h);
  Roi roi;
  roi.min = Vec2(-50, -50);
  roi.max = Vec2(50, 50);
  SatelliteImageOptions o;
  o.sun_azimuth_deg = az;
  o.sun_elevation_deg = el;
  o.gsd_m = 0.5;
  o.threads = 2;
  const SatelliteImage img = RenderSatelliteImage(mesh, roi, 0.0, o);
  ASSERT_EQ(img.image.width, 200);
  ASSERT_EQ(img.image.height, 200);
  EXPECT_EQ(img.missed_rays, 0);
  // The ground shadow of a box: the footprint swept by L = h / tan(el) minus the footprint.
  const double len = h / std::tan(el * kPi / 180.0);
  const double s = (az + 180) * kPi / 180.0;
  const double true_area = len * (16 * std::abs(std::sin(s)) + 20 * std::abs(std::cos(s)));
  double area = 0;
  for (float v : img.shadow_truth.data) area += v * 0.25;
  EXPECT_NEAR(area, true_area, 0.03 * true_area);
  // Shadowed ground is darker than lit ground; the roof is brightest.
  const uint8_t* lit = img.image.At(20, 20);                  // far north-west corner
  const Vec2 in_shadow = Vec2(-12.0, 0.0) + 0.5 * len * Vec2(std::sin(s), std::cos(s));
  const int sx = static_cast<int>((in_shadow.x() + 50) / 0.5), sy = static_cast<int>((50 - in_shadow.y()) / 0.5);
  EXPECT_GT(img.shadow_truth.At(sx, sy), 0.99f);
  EXPECT_LT(img.image.At(sx, sy)[1] + 30, lit[1]);
  EXPECT_GT(img.image.At(100, 100)[1], lit[1]);
  // Deterministic.
  const SatelliteImage again = RenderSatelliteImage(mesh, roi, 0.0, o);
  EXPECT_EQ(again.image.data, img.image.data);
}

TEST(SatelliteImage, HeightsFromTheRenderedShadowRecoverTheBox) {
  const double h = 16, el = 42, az = 200;
  const TriangleMesh mesh = BoxScene(-12, -20, 8, -4, h);
  Roi roi;
  roi.min = Vec2(-50, -50);
  roi.max = Vec2(50, 50);
  SatelliteImageOptions o;
  o.sun_azimuth_deg = az;
  o.sun_elevation_deg = el;
  o.threads = 2;
  const SatelliteImage sat = RenderSatelliteImage(mesh, roi, 0.0, o);
  ImageF32 image(sat.image.width, sat.image.height, 3);
  for (size_t i = 0; i < sat.image.data.size(); ++i) image.data[i] = sat.image.data[i];
  const Georef georef = Georef::NorthUp(sat.upper_left, o.gsd_m, o.gsd_m, "");
  GeoFootprint f;
  f.polygons.resize(1);
  f.polygons[0].outer = {Vec2(-12, -20), Vec2(8, -20), Vec2(8, -4), Vec2(-12, -4)};
  SunInput sun;
  sun.sun_azimuth_deg = az;
  sun.sun_elevation_deg = el;
  const ShadowHeightsRun run =
      RunShadowHeights(image, georef, {f}, GeoFrame(), sun, HeightsOptions{}, "rendered");
  ASSERT_TRUE(run.features[0].measured) << run.features[0].status;
  EXPECT_NEAR(run.features[0].height_m, h, o.gsd_m * std::tan(el * kPi / 180.0));
}

TEST(SatelliteImage, BadInputsAreErrors) {
  Roi roi;
  roi.min = Vec2(-50, -50);
  roi.max = Vec2(50, 50);
  SatelliteImageOptions o;
  EXPECT_THROW(RenderSatelliteImage(TriangleMesh(), roi, 0.0, o), Error);
  o.sun_elevation_deg = -5;
  EXPECT_THROW(RenderSatelliteImage(BoxScene(-1, -1, 1, 1, 1), roi, 0.0, o), Error);
  o = SatelliteImageOptions();
  o.gsd_m = 1e-4;  // 1e12 pixels
  EXPECT_THROW(RenderSatelliteImage(BoxScene(-1, -1, 1, 1, 1), roi, 0.0, o), Error);
  EXPECT_THROW(SatelliteImageOptions::FromJson(Json::parse(R"({"gsd": 1})"), "test", {}), Error);
}

}  // namespace
}  // namespace offsite
