// Projection: known 3D points appear at the pixels the pinhole model projects them to.
// A marker scene: small white squares facing the camera on a black background, unlit and
// untextured; the coverage-weighted centroid of each marker's pixels must sit on the
// projection of its centre.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "render/renderer.h"

namespace offsite {
namespace {

struct Blob {
  double sum = 0, sx = 0, sy = 0;
};

// With MSAA the centroid is of coverage quantised to the sample pattern (a few hundredths
// of a pixel); without, of whole pixels (up to half a pixel). A half-pixel convention error
// or a flipped axis fails both.
void CheckMarkers(const PinholeCamera& cam, const Eigen::Isometry3d& world_from_cam,
                  const RenderOptions& options) {
  const double tolerance_px = options.msaa_samples >= 4 ? 0.15 : 0.5 + 1e-6;
  const Eigen::Isometry3d cam_from_world = world_from_cam.inverse();
  // Markers at asymmetric image positions (a flipped axis would move them) and depths.
  const std::vector<Eigen::Vector3d> uvz = {{0.18, 0.22, 40}, {0.71, 0.15, 55}, {0.43, 0.57, 35},
                                            {0.88, 0.81, 60}, {0.12, 0.74, 48}, {0.63, 0.49, 42}};
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> centres;
  for (const auto& m : uvz) {
    const Eigen::Vector2d uv(m.x() * cam.width, m.y() * cam.height);
    const Eigen::Vector3d centre = world_from_cam * (m.z() * cam.Unproject(uv));
    centres.push_back(centre);
    // A square of 0.6 m facing the camera (spanned by the camera's x and y axes).
    const Eigen::Vector3d ax = world_from_cam.linear().col(0) * 0.3;
    const Eigen::Vector3d ay = world_from_cam.linear().col(1) * 0.3;
    const int base = static_cast<int>(mesh.vertices.size());
    const Eigen::Vector3d corners[4] = {centre - ax - ay, centre + ax - ay, centre + ax + ay,
                                        centre - ax + ay};
    for (const Eigen::Vector3d& c : corners) {
      mesh.vertices.push_back(c.cast<float>());
      mesh.vertex_colors.emplace_back(1.f, 1.f, 1.f);
    }
    mesh.triangles.emplace_back(base, base + 1, base + 2);
    mesh.triangles.emplace_back(base, base + 2, base + 3);
  }
  // A black wall far behind, so the background is black.
  const Eigen::Vector3d far_centre = world_from_cam * Eigen::Vector3d(0, 0, 200);
  const Eigen::Vector3d bx = world_from_cam.linear().col(0) * 400;
  const Eigen::Vector3d by = world_from_cam.linear().col(1) * 400;
  const int base = static_cast<int>(mesh.vertices.size());
  const Eigen::Vector3d corners[4] = {far_centre - bx - by, far_centre + bx - by,
                                      far_centre + bx + by, far_centre - bx + by};
  for (const Eigen::Vector3d& c : corners) {
    mesh.vertices.push_back(c.cast<float>());
    mesh.vertex_colors.emplace_back(0.f, 0.f, 0.f);
  }
  mesh.triangles.emplace_back(base, base + 1, base + 2);
  mesh.triangles.emplace_back(base, base + 2, base + 3);

  Renderer renderer(options);
  renderer.SetMesh(mesh);
  const RenderedImage im = renderer.Render(cam, world_from_cam);

  // Every lit pixel goes to the nearest predicted marker; weights are grey levels.
  std::vector<Eigen::Vector2d> predicted;
  for (const auto& c : centres) predicted.push_back(cam.Project(cam_from_world * c));
  std::vector<Blob> blobs(centres.size());
  int far_pixels = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const double w = im.color.At(x, y)[0] / 255.0;
      if (w < 0.02) continue;
      const Eigen::Vector2d p(x + 0.5, y + 0.5);
      size_t best = 0;
      for (size_t k = 1; k < predicted.size(); ++k)
        if ((predicted[k] - p).norm() < (predicted[best] - p).norm()) best = k;
      if ((predicted[best] - p).norm() > 12) {
        ++far_pixels;
        continue;
      }
      // The resolve averages the samples' stored values: white x coverage.
      blobs[best].sum += w;
      blobs[best].sx += w * p.x();
      blobs[best].sy += w * p.y();
    }
  }
  EXPECT_EQ(far_pixels, 0) << "lit pixels away from every predicted marker";
  double max_error_px = 0;
  for (size_t k = 0; k < centres.size(); ++k) {
    ASSERT_GT(blobs[k].sum, 4.0) << "marker " << k << " not found near its projection";
    const Eigen::Vector2d c(blobs[k].sx / blobs[k].sum, blobs[k].sy / blobs[k].sum);
    max_error_px = std::max(max_error_px, (c - predicted[k]).cwiseAbs().maxCoeff());
    EXPECT_LE((c - predicted[k]).cwiseAbs().maxCoeff(), tolerance_px)
        << "marker " << k << " at " << c.transpose() << ", projected to "
        << predicted[k].transpose();
  }
  std::printf("%d samples: largest centroid error %.3f px\n", options.msaa_samples, max_error_px);
}

RenderOptions Unlit(int samples, int max_tile) {
  RenderOptions o;
  o.lighting = false;
  o.world_texture = false;
  o.msaa_samples = samples;
  o.max_tile_px = max_tile;
  return o;
}

TEST(Projection, MarkersLandOnTheirProjections) {
  CameraOptions co;
  co.width_px = 640;
  co.height_px = 480;
  const PinholeCamera cam = PinholeCamera::FromOptions(co);
  const Eigen::Isometry3d pose =
      WorldFromCam(Eigen::Vector3d(12, -30, 55), DegToRad(35), DegToRad(-40));
  CheckMarkers(cam, pose, Unlit(4, 4096));
}

TEST(Projection, OffCentrePrincipalPointAndTiles) {
  CameraOptions co;
  co.width_px = 500;
  co.height_px = 333;
  co.focal_mm = 24;
  PinholeCamera cam = PinholeCamera::FromOptions(co);
  cam.cx += 21.5;
  cam.cy -= 13.25;
  cam.fy *= 1.01;  // non-square pixels too
  const Eigen::Isometry3d pose =
      WorldFromCam(Eigen::Vector3d(-80, 40, 30), DegToRad(-120), DegToRad(-10));
  CheckMarkers(cam, pose, Unlit(4, 128));  // 4 x 3 tiles
  CheckMarkers(cam, pose, Unlit(1, 200));
}

}  // namespace
}  // namespace offsite
