#include "core/ray_caster.h"

#include <gtest/gtest.h>

#include "core/proxy.h"

namespace offsite {
namespace {

Proxy BoxProxy() {
  Proxy p;
  p.roi.min = Vec2(-50, -50);
  p.roi.max = Vec2(50, 50);
  ProxyBuilding b;
  b.id = 7;
  ProxyLayer l;
  l.footprint.outer = {Vec2(-10, -5), Vec2(10, -5), Vec2(10, 5), Vec2(-10, 5)};
  l.z_top_m = 30;
  b.layers.push_back(l);
  p.buildings.push_back(b);
  return p;
}

TEST(RayCaster, HitsRoofWallAndGroundAtAnalyticDistances) {
  const TriangleMesh mesh = ProxySurfaceMesh(BoxProxy());
  RayCaster rc(mesh);
  RayHit h = rc.Intersect(Eigen::Vector3d(0, 0, 100), Eigen::Vector3d(0, 0, -1));
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 70, 1e-9);
  EXPECT_NEAR(h.normal.z(), 1, 1e-12);
  EXPECT_EQ(mesh.triangle_labels[h.triangle], SurfaceLabel::kRoof);
  h = rc.Intersect(Eigen::Vector3d(40, 0, 10), Eigen::Vector3d(-1, 0, 0));
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 30, 1e-9);
  EXPECT_NEAR(h.normal.x(), 1, 1e-12);  // walls face outward
  h = rc.Intersect(Eigen::Vector3d(30, 30, 10), Eigen::Vector3d(0, 0, -1));
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 10, 1e-9);
  EXPECT_EQ(mesh.triangle_labels[h.triangle], SurfaceLabel::kGround);
  // Nothing under the footprint: the ground there is cut out.
  EXPECT_FALSE(rc.Intersect(Eigen::Vector3d(0, 0, 10), Eigen::Vector3d(0, 0, -1)).hit);
  EXPECT_TRUE(rc.SegmentBlocked(Eigen::Vector3d(-40, 0, 10), Eigen::Vector3d(40, 0, 10)));
  EXPECT_FALSE(rc.SegmentBlocked(Eigen::Vector3d(-40, 0, 40), Eigen::Vector3d(40, 0, 40)));
}

TEST(RayCaster, ClosestPointIsExact) {
  RayCaster rc(ProxySurfaceMesh(BoxProxy()));
  ClosestPoint c = rc.Closest(Eigen::Vector3d(0, 0, 33.5));
  EXPECT_NEAR(c.distance, 3.5, 1e-9);
  c = rc.Closest(Eigen::Vector3d(13, 8, 35));  // off the roof corner (10, 5, 30)
  EXPECT_NEAR(c.distance, std::sqrt(9 + 9 + 25), 1e-6);
  c = rc.Closest(Eigen::Vector3d(0, 0, 200), 10.0);
  EXPECT_EQ(c.triangle, -1);
  EXPECT_TRUE(std::isinf(c.distance));
}

TEST(ProxyMesh, AreasAreExact) {
  const TriangleMesh mesh = ProxySurfaceMesh(BoxProxy());
  double wall = 0, roof = 0, ground = 0;
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    const double a = mesh.TriangleArea(t);
    switch (mesh.triangle_labels[t]) {
      case SurfaceLabel::kWall: wall += a; break;
      case SurfaceLabel::kRoof: roof += a; break;
      case SurfaceLabel::kGround: ground += a; break;
      default: FAIL();
    }
  }
  EXPECT_NEAR(wall, 2 * (20 + 10) * 30, 1e-6);
  EXPECT_NEAR(roof, 200, 1e-6);
  EXPECT_NEAR(ground, 100 * 100 - 200, 1e-3);
}

TEST(NoFly, PrismsAreDilatedAndRaised) {
  NoFlyOptions o;
  o.radius_m = 5;
  const NoFlyZone z = BuildNoFlyZone(BoxProxy(), o);
  ASSERT_EQ(z.prisms.size(), 1u);
  EXPECT_NEAR(z.prisms[0].z_top_m, 35, 1e-12);
  // Conservative: contains the exact rounded offset, and not by much more.
  const double exact = 200 + 2 * 30 * 5 + 3.14159265 * 25;
  EXPECT_GE(Area(z.prisms[0].footprint), exact);
  EXPECT_LT(Area(z.prisms[0].footprint), exact + 0.06 * (60 + 2 * 3.1416 * 5));
  for (double a = 0; a < 6.28; a += 0.01) {  // every point at distance r is inside
    const Vec2 corner(10 + 5 * std::cos(a) * (std::cos(a) > 0), 5 + 5 * std::sin(a) * (std::sin(a) > 0));
    if (std::cos(a) > 0 && std::sin(a) > 0) {
      EXPECT_TRUE(Contains(z.prisms[0].footprint, corner));
    }
  }
  EXPECT_EQ(z.min_altitude_m, 5);
}

}  // namespace
}  // namespace offsite
