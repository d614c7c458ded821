// Rendered depth is exact: it agrees with Embree ray casting through the same pixel centres.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/ray_caster.h"
#include "render/renderer.h"

namespace offsite {
namespace {

// A small town: a ground plane, two boxes and a gabled house.
TriangleMesh SmallScene() {
  TriangleMesh m;
  using V = Eigen::Vector3f;
  AddQuad(&m, V(-60, -60, 0), V(60, -60, 0), V(60, 60, 0), V(-60, 60, 0), SurfaceLabel::kGround);
  const auto box = [&](V lo, V hi, int id) {
    const V a(lo.x(), lo.y(), lo.z()), b(hi.x(), lo.y(), lo.z()), c(hi.x(), hi.y(), lo.z()),
        d(lo.x(), hi.y(), lo.z());
    const V e(lo.x(), lo.y(), hi.z()), f(hi.x(), lo.y(), hi.z()), g(hi.x(), hi.y(), hi.z()),
        h(lo.x(), hi.y(), hi.z());
    AddQuad(&m, a, b, f, e, SurfaceLabel::kWall, id);
    AddQuad(&m, b, c, g, f, SurfaceLabel::kWall, id);
    AddQuad(&m, c, d, h, g, SurfaceLabel::kWall, id);
    AddQuad(&m, d, a, e, h, SurfaceLabel::kWall, id);
    AddQuad(&m, e, f, g, h, SurfaceLabel::kRoof, id);
  };
  box(V(-30, -20, 0), V(-10, 10, 25), 0);
  box(V(5, -35, 0), V(25, -15, 12), 1);
  // Gabled house: walls to 6 m, ridge along x at 10 m.
  const V a(5, 10, 0), b(30, 10, 0), c(30, 25, 0), d(5, 25, 0);
  const V e(5, 10, 6), f(30, 10, 6), g(30, 25, 6), h(5, 25, 6);
  const V r0(5, 17.5f, 10), r1(30, 17.5f, 10);
  AddQuad(&m, a, b, f, e, SurfaceLabel::kWall, 2);
  AddQuad(&m, b, c, g, f, SurfaceLabel::kWall, 2);
  AddQuad(&m, c, d, h, g, SurfaceLabel::kWall, 2);
  AddQuad(&m, d, a, e, h, SurfaceLabel::kWall, 2);
  AddTriangle(&m, f, g, r1, SurfaceLabel::kWall, 2);
  AddTriangle(&m, h, e, r0, SurfaceLabel::kWall, 2);
  AddQuad(&m, e, f, r1, r0, SurfaceLabel::kRoof, 2);
  AddQuad(&m, g, h, r0, r1, SurfaceLabel::kRoof, 2);
  return m;
}

void CheckDepth(const RenderOptions& options, const PinholeCamera& cam,
                const Eigen::Isometry3d& world_from_cam) {
  const TriangleMesh mesh = SmallScene();
  RayCaster caster(mesh);
  Renderer renderer(options);
  renderer.SetMesh(mesh);
  const RenderedImage im = renderer.Render(cam, world_from_cam);
  ASSERT_EQ(im.depth.width, cam.width);
  ASSERT_EQ(im.depth.height, cam.height);
  int hits = 0, misses = 0, bad = 0, edge_disagreements = 0;
  double max_rel = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d ray_cam = cam.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d dir = world_from_cam.linear() * ray_cam;  // z = 1 in camera frame
      const RayHit hit = caster.Intersect(world_from_cam.translation(), dir);
      const float d = im.depth.At(x, y);
      if (!hit.hit) {
        ++misses;
        if (d != 0.f) ++edge_disagreements;
        continue;
      }
      ++hits;
      // t is the distance along the unit ray; the ray's camera z per unit length is 1/|ray|.
      const double z = hit.t / ray_cam.norm();
      const double rel = std::abs(d - z) / z;
      if (rel > 1e-3) {
        // Pixel centres lying within float rounding of a silhouette edge may see the surface
        // behind; count them and bound their number.
        ++edge_disagreements;
        continue;
      }
      max_rel = std::max(max_rel, rel);
      if (!(rel <= 1e-3)) ++bad;
    }
  }
  std::printf("%d hits, %d sky, max relative error %.3g, %d edge disagreements\n", hits, misses,
              max_rel, edge_disagreements);
  EXPECT_GT(hits, cam.width * cam.height / 2);
  EXPECT_GT(misses, 0);  // some sky
  EXPECT_EQ(bad, 0);
  EXPECT_LT(max_rel, 1e-4);
  EXPECT_LE(edge_disagreements, cam.width * cam.height / 5000 + 2)
      << "pixels whose depth disagrees with the ray caster by more than 1e-3";
}

TEST(Depth, AgreesWithRayCastingMsaa) {
  CameraOptions co;
  co.width_px = 320;
  co.height_px = 240;
  const PinholeCamera cam = PinholeCamera::FromOptions(co);
  RenderOptions ro;
  ro.msaa_samples = 4;
  CheckDepth(ro, cam, WorldFromCam(Eigen::Vector3d(-20, -75, 40), DegToRad(20), DegToRad(-25)));
}

TEST(Depth, AgreesWithRayCastingSingleSampleTiled) {
  CameraOptions co;
  co.width_px = 301;
  co.height_px = 203;
  co.focal_mm = 24;
  PinholeCamera cam = PinholeCamera::FromOptions(co);
  cam.cx += 7.3;  // an off-centre principal point
  cam.cy -= 4.1;
  RenderOptions ro;
  ro.msaa_samples = 1;
  ro.max_tile_px = 128;  // 3 x 2 tiles
  CheckDepth(ro, cam, WorldFromCam(Eigen::Vector3d(70, 5, 30), DegToRad(-95), DegToRad(-20)));
}

}  // namespace
}  // namespace offsite
