// The world-space texture: the shader and its CPU twin agree pixel by pixel; a mesh with no
// texture information still renders textured; the texture does not repeat; meshes with
// their own vertex colours or image textures use them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/mesh.h"
#include "render/renderer.h"
#include "render/world_texture.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

// A square plane of side `side_m` through `centre` with unit normal `n` (counter-clockwise
// seen from the side n points to).
TriangleMesh Plane(const Eigen::Vector3d& centre, const Eigen::Vector3d& n, SurfaceLabel label,
                   int building, double side_m = 80) {
  Eigen::Vector3d t = std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ().cross(n)
                                            : Eigen::Vector3d::UnitX();
  t = (t - n * n.dot(t)).normalized();
  const Eigen::Vector3d b = n.cross(t);
  t *= side_m / 2;
  const Eigen::Vector3d bb = b * (side_m / 2);
  TriangleMesh m;
  AddQuad(&m, (centre - t - bb).cast<float>(), (centre + t - bb).cast<float>(),
          (centre + t + bb).cast<float>(), (centre - t + bb).cast<float>(), label, building);
  return m;
}

uint8_t ToByte(float v) {
  return static_cast<uint8_t>(std::lround(std::min(std::max(v, 0.f), 1.f) * 255.f));
}

struct Case {
  SurfaceLabel label;
  int building;
  Eigen::Vector3d normal;
  const char* what;
  double side = 1;  // -1: seen from behind (the shader turns the normal to the camera)
};

struct TwinComparison {
  int checked = 0, off_by_more_than_2 = 0, worst = 0;
};

// Compares a grid of pixels of `im` (the plane of case c through `centre`, seen from `pose`)
// with the CPU twin's colour of the surface point each pixel centre sees; depth too.
TwinComparison CompareWithTwin(const RenderedImage& im, const PinholeCamera& cam,
                               const Eigen::Isometry3d& pose, const Eigen::Vector3d& centre,
                               const Case& c, const RenderOptions& ro, int step = 23,
                               double twin_footprint_scale = 1) {
  const Eigen::Vector3d n = c.normal.normalized();
  const Eigen::Vector3d eye = pose.translation();
  const Eigen::Vector3f sun = SunDirection(ro.sun_azimuth_deg, ro.sun_elevation_deg);
  TextureParams params;
  params.scale = static_cast<float>(ro.texture_scale);
  params.contrast = static_cast<float>(ro.texture_contrast);
  TwinComparison out;
  for (int y = 5; y < cam.height; y += step) {
    for (int x = 7; x < cam.width; x += step + 6) {
      const Eigen::Vector3d ray = pose.linear() * cam.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5));
      const double t = n.dot(centre - eye) / n.dot(ray);
      EXPECT_GT(t, 0) << c.what;
      if (!(t > 0) || !(im.depth.At(x, y) > 0)) continue;  // off the plane
      const Eigen::Vector3d p = eye + t * ray;  // ray has camera z = 1: t is the depth
      EXPECT_NEAR(im.depth.At(x, y), t, 1e-4 * t) << c.what;
      const Eigen::Vector3d to_cam = eye - p;
      const Eigen::Vector3d nn = n.dot(to_cam) < 0 ? -n : n;
      const double cos_inc = std::abs(nn.dot(to_cam)) / to_cam.norm();
      const float footprint =
          static_cast<float>(twin_footprint_scale * t / std::sqrt(cam.fx * cam.fy) /
                             std::max(cos_inc, 0.25));
      const Eigen::Vector3f albedo =
          WorldTextureAlbedo(p.cast<float>(), nn.cast<float>(), c.label, c.building,
                             DefaultAlbedo(c.label), footprint, params);
      const Eigen::Vector3f rgb = EncodeColor(
          ShadeDiffuse(albedo, nn.cast<float>(), sun, static_cast<float>(ro.sun_intensity),
                       static_cast<float>(ro.ambient_intensity)));
      for (int k = 0; k < 3; ++k) {
        const int d = std::abs(static_cast<int>(im.color.At(x, y)[k]) - ToByte(rgb[k]));
        out.worst = std::max(out.worst, d);
        if (d > 2) ++out.off_by_more_than_2;
      }
      ++out.checked;
    }
  }
  return out;
}

TEST(WorldTexture, ShaderMatchesCpuTwin) {
  CameraOptions co;
  co.width_px = 320;
  co.height_px = 240;
  const PinholeCamera cam = PinholeCamera::FromOptions(co);
  const Eigen::Vector3d centre(3.7, -2.1, 1.3);
  const std::vector<Case> cases = {
      {SurfaceLabel::kGround, -1, Eigen::Vector3d::UnitZ(), "ground"},
      {SurfaceLabel::kWall, 0, Eigen::Vector3d(0.6, -0.8, 0), "brick wall"},
      {SurfaceLabel::kWall, 1, Eigen::Vector3d(-0.8, -0.6, 0), "wall"},
      {SurfaceLabel::kWall, 2, Eigen::Vector3d(0, -1, 0), "wall"},
      {SurfaceLabel::kRoof, 3, Eigen::Vector3d::UnitZ(), "flat roof"},
      {SurfaceLabel::kRoof, 4, Eigen::Vector3d(0, -0.5, 0.866), "sloped roof"},
      {SurfaceLabel::kWindow, 5, Eigen::Vector3d(0, -1, 0), "window"},
      {SurfaceLabel::kVegetation, -1, Eigen::Vector3d(0.1, 0, 0.995), "vegetation"},
      {SurfaceLabel::kUnknown, -1, Eigen::Vector3d(0.3, -0.7, 0.648), "unlabelled"},
      {SurfaceLabel::kWall, 0, Eigen::Vector3d(0.6, -0.8, 0), "brick wall from behind", -1},
      {SurfaceLabel::kRoof, 4, Eigen::Vector3d(0, -0.5, 0.866), "roof from below", -1},
  };
  for (const int samples : {1, 4}) {
    RenderOptions ro;
    ro.msaa_samples = samples;
    ro.texture_scale = 0.7;
    ro.texture_contrast = 1.3;
    Renderer renderer(ro);
    for (const Case& c : cases) {
      const Eigen::Vector3d n = c.normal.normalized();
      renderer.SetMesh(Plane(centre, n, c.label, c.building));
      // Look at the plane from 9 to 25 m, obliquely, so footprints vary across the image.
      const Eigen::Vector3d eye = centre + c.side * 14.0 * n + Eigen::Vector3d(2.0, -3.0, 1.5);
      double yaw, pitch;
      YawPitchFromDirection(centre - eye, &yaw, &pitch);
      const Eigen::Isometry3d pose = WorldFromCam(eye, yaw, pitch);
      const RenderedImage im = renderer.Render(cam, pose);
      const TwinComparison r = CompareWithTwin(im, cam, pose, centre, c, ro);
      EXPECT_GT(r.checked, 50);
      EXPECT_EQ(r.off_by_more_than_2, 0) << c.what << " (" << samples << " samples)";
      std::printf("%-22s %d samples: %d pixels, largest difference %d/255\n", c.what, samples,
                  r.checked, r.worst);
    }
  }
}

// The renderer compiles each draw batch's program with only the noise octaves its nearest
// point can need (WorldTextureOctaves); the CPU twin evaluates them all. A ground plane
// seen straight down from a height where the finest octave still shown is half faded
// in makes that bound tight, so an octave too few would show at most pixels.
TEST(WorldTexture, ShaderEvaluatesEveryOctaveThePixelsNeed) {
  CameraOptions co;
  co.width_px = 320;
  co.height_px = 240;
  const PinholeCamera cam = PinholeCamera::FromOptions(co);
  const Case ground{SurfaceLabel::kGround, -1, Eigen::Vector3d::UnitZ(), "ground"};
  const float coarsest =
      WorldTextureFaceOf(Eigen::Vector3f::UnitZ(), SurfaceLabel::kGround, -1).coarsest_m;
  const float lacunarity = 2.6f;
  // Octave 3's wavelength is three footprints at the image centre: its weight there is 0.5.
  const double footprint = coarsest / std::pow(lacunarity, 3.0f) / 3.0;
  const double height = footprint * std::sqrt(cam.fx * cam.fy);
  ASSERT_EQ(WorldTextureOctaves(coarsest, static_cast<float>(footprint), TextureParams()), 4);
  RenderOptions ro;
  Renderer renderer(ro);
  const Eigen::Vector3d centre(12.3, -4.5, 0.0);
  // Larger than the view (no silhouette for the edge smoothing), and every point of it is at
  // the same depth, so the batch's nearest point gives the footprint at the image centre.
  renderer.SetMesh(Plane(centre, Eigen::Vector3d::UnitZ(), ground.label, -1, 3 * height));
  const Eigen::Isometry3d nadir =
      WorldFromCam(centre + Eigen::Vector3d(0.0, 0.0, height), 0.3, -0.5 * 3.14159265358979);
  const RenderedImage im = renderer.Render(cam, nadir);
  const TwinComparison r = CompareWithTwin(im, cam, nadir, centre, ground, ro, 7);
  EXPECT_GT(r.checked, 300);
  EXPECT_EQ(r.off_by_more_than_2, 0);
  // The check would see a missing octave: the twin without octave 3 (a footprint 1.6 times
  // larger fades it out and leaves octaves 0-2 at full weight) is off at most pixels.
  ASSERT_EQ(WorldTextureOctaves(coarsest, static_cast<float>(footprint * 1.6), TextureParams()), 3);
  const TwinComparison without = CompareWithTwin(im, cam, nadir, centre, ground, ro, 7, 1.6);
  EXPECT_GT(without.off_by_more_than_2, without.checked / 2);
  std::printf("without octave 3: %d colour values of %d pixels off by more than 2/255\n",
              without.off_by_more_than_2, without.checked);
  std::printf("nadir ground at %.1f m: %d pixels, largest difference %d/255\n", height,
              r.checked, r.worst);
}

// Standard deviations of grey levels in 8 x 8 blocks that lie on a surface.
std::vector<double> BlockContrast(const RenderedImage& im) {
  std::vector<double> out;
  for (int by = 0; by + 8 <= im.color.height; by += 8) {
    for (int bx = 0; bx + 8 <= im.color.width; bx += 8) {
      double s = 0, s2 = 0;
      bool surface = true;
      for (int y = by; y < by + 8; ++y) {
        for (int x = bx; x < bx + 8; ++x) {
          surface = surface && im.depth.At(x, y) > 0;
          const uint8_t* p = im.color.At(x, y);
          const double g = (p[0] + p[1] + p[2]) / 3.0;
          s += g;
          s2 += g * g;
        }
      }
      if (!surface) continue;
      out.push_back(std::sqrt(std::max(0.0, s2 / 64 - (s / 64) * (s / 64))));
    }
  }
  return out;
}

TEST(WorldTexture, MeshWithoutTextureInformationRendersTextured) {
  // Geometry only: no labels, colours, UVs or materials; a ground plane and a tall box.
  TriangleMesh m;
  using V = Eigen::Vector3f;
  AddQuad(&m, V(-50, -50, 0), V(50, -50, 0), V(50, 50, 0), V(-50, 50, 0), SurfaceLabel::kUnknown);
  AddQuad(&m, V(-5, -5, 0), V(5, -5, 0), V(5, -5, 20), V(-5, -5, 20), SurfaceLabel::kUnknown);
  AddQuad(&m, V(5, -5, 0), V(5, 5, 0), V(5, 5, 20), V(5, -5, 20), SurfaceLabel::kUnknown);
  m.triangle_labels.clear();
  m.triangle_building_ids.clear();
  ASSERT_TRUE(m.vertex_colors.empty() && m.vertex_uvs.empty() && m.materials.empty());
  CameraOptions co;
  co.width_px = 400;
  co.height_px = 300;
  const PinholeCamera cam = PinholeCamera::FromOptions(co);
  const Eigen::Isometry3d pose = WorldFromCam(Eigen::Vector3d(25, -40, 30), DegToRad(-30), DegToRad(-35));
  RenderOptions textured;
  RenderOptions plain;
  plain.world_texture = false;
  Renderer renderer(textured);
  renderer.SetMesh(m);
  const std::vector<double> with = BlockContrast(renderer.Render(cam, pose));
  renderer.set_options(plain);
  const std::vector<double> without = BlockContrast(renderer.Render(cam, pose));
  ASSERT_GT(with.size(), 500u);
  int textured_blocks = 0, flat_blocks = 0;
  for (double s : with) textured_blocks += s > 1.5;
  for (double s : without) flat_blocks += s < 0.75;
  std::printf("blocks with grey-level std > 1.5: %d of %zu textured; %d of %zu flat without\n",
              textured_blocks, with.size(), flat_blocks, without.size());
  EXPECT_GT(textured_blocks, 0.9 * with.size());
  // The untextured control is flat (only blocks on an edge between faces vary).
  EXPECT_GT(flat_blocks, 0.9 * without.size());
}

double Ncc(const std::vector<float>& a, const std::vector<float>& b) {
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= a.size();
  mb /= b.size();
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb + 1e-30);
}

TEST(WorldTexture, NeverRepeats) {
  // A 24 x 24 patch of ground texture at 2 cm per sample, compared with patches shifted by
  // powers of two (where a lattice hash with a short period would repeat) and other offsets.
  const auto patch = [](double x0, double y0, SurfaceLabel label) {
    std::vector<float> v;
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i)
        v.push_back(WorldTextureAlbedo(Eigen::Vector3f(x0 + 0.02 * i, y0 + 0.02 * j, 0),
                                       Eigen::Vector3f::UnitZ(), label, -1,
                                       Eigen::Vector3f(0.4f, 0.4f, 0.4f), 0.005f)
                        .x());
    return v;
  };
  for (SurfaceLabel label : {SurfaceLabel::kGround, SurfaceLabel::kRoof, SurfaceLabel::kUnknown}) {
    const std::vector<float> ref = patch(13.37, -7.11, label);
    double worst = 0;
    for (int k = 0; k <= 14; ++k) {
      const double shift = std::ldexp(1.0, k) * 0.25;  // 0.25 m .. 4096 m
      for (const Eigen::Vector2d& d : {Eigen::Vector2d(shift, 0), Eigen::Vector2d(0, shift),
                                      Eigen::Vector2d(shift, shift)}) {
        worst = std::max(worst, Ncc(ref, patch(13.37 + d.x(), -7.11 + d.y(), label)));
      }
    }
    std::printf("label %d: largest correlation with shifted patches %.2f\n",
                static_cast<int>(label), worst);
    EXPECT_LT(worst, 0.8);
  }
}

TEST(WorldTexture, MeshColoursAndImageTexturesAreUsed) {
  const std::string dir = testing_dirs::FreshTestDir("render_texture");
  // A 64 x 64 texture: red top-left, green top-right, blue bottom-left, yellow bottom-right.
  ImageRgb8 tex(64, 64);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      const bool right = x >= 32, bottom = y >= 32;
      const uint8_t rgb[4][3] = {{220, 30, 30}, {30, 200, 40}, {40, 60, 220}, {230, 220, 40}};
      const uint8_t* c = rgb[(bottom ? 2 : 0) + (right ? 1 : 0)];
      for (int k = 0; k < 3; ++k) tex.At(x, y)[k] = c[k];
    }
  }
  WriteImage(dir + "/quadrants.png", tex);

  // A vertical 20 x 20 m quad facing -y: its left half carries the texture (UV v = 0 at the
  // bottom, as assimp gives them), its right half a vertex colour.
  TriangleMesh m;
  const auto vertex = [&](float x, float z, float u, float v, Eigen::Vector3f color) {
    m.vertices.emplace_back(x, 0.f, z);
    m.vertex_uvs.emplace_back(u, v);
    m.vertex_colors.push_back(color);
  };
  const Eigen::Vector3f white(1, 1, 1), teal(0.1f, 0.5f, 0.45f);
  vertex(-10, 0, 0, 0, white);
  vertex(0, 0, 1, 0, white);
  vertex(0, 20, 1, 1, white);
  vertex(-10, 20, 0, 1, white);
  vertex(0, 0, 0, 0, teal);
  vertex(10, 0, 0, 0, teal);
  vertex(10, 20, 0, 0, teal);
  vertex(0, 20, 0, 0, teal);
  for (int q = 0; q < 2; ++q) {
    m.triangles.emplace_back(4 * q, 4 * q + 1, 4 * q + 2);
    m.triangles.emplace_back(4 * q, 4 * q + 2, 4 * q + 3);
  }
  m.triangle_labels.assign(4, SurfaceLabel::kWall);
  TriangleMesh::Material textured;
  textured.texture_path = dir + "/quadrants.png";
  m.materials = {textured, TriangleMesh::Material()};
  m.triangle_materials = {0, 0, 1, 1};

  CameraOptions co;
  co.width_px = 200;
  co.height_px = 200;
  co.focal_mm = 18;  // 90 deg: the 20 m quad fits at 12 m distance
  const PinholeCamera cam = PinholeCamera::FromOptions(co);
  const Eigen::Isometry3d pose = WorldFromCam(Eigen::Vector3d(0, -12, 10), 0.0, 0.0);
  RenderOptions ro;
  ro.lighting = false;
  Renderer renderer(ro);
  renderer.SetMesh(m);
  EXPECT_EQ(renderer.num_textures(), 1);
  const RenderedImage im = renderer.Render(cam, pose);
  const auto project = [&](double x, double z) {
    const Eigen::Vector2d uv = cam.Project(pose.inverse() * Eigen::Vector3d(x, 0, z));
    return im.color.At(static_cast<int>(uv.x()), static_cast<int>(uv.y()));
  };
  // Texture quadrants where they belong (image rows top first, UV v up).
  const struct {
    double x, z;
    int r, g, b;
  } expect[] = {{-7.5, 15, 220, 30, 30}, {-2.5, 15, 30, 200, 40}, {-7.5, 5, 40, 60, 220},
                {-2.5, 5, 230, 220, 40}};
  for (const auto& e : expect) {
    const uint8_t* p = project(e.x, e.z);
    EXPECT_NEAR(p[0], e.r, 3) << e.x << "," << e.z;
    EXPECT_NEAR(p[1], e.g, 3) << e.x << "," << e.z;
    EXPECT_NEAR(p[2], e.b, 3) << e.x << "," << e.z;
  }
  // The vertex-coloured half: textured around its colour (mean close, not flat).
  double mean[3] = {0, 0, 0}, var = 0;
  int n = 0;
  for (double x = 1; x < 9; x += 0.25) {
    for (double z = 1; z < 19; z += 0.25) {
      const uint8_t* p = project(x, z);
      for (int k = 0; k < 3; ++k) mean[k] += p[k];
      ++n;
    }
  }
  for (double& v : mean) v /= n;
  for (double x = 1; x < 9; x += 0.25)
    for (double z = 1; z < 19; z += 0.25) var += std::pow(project(x, z)[1] - mean[1], 2);
  const Eigen::Vector3f expected = EncodeColor(teal) * 255.f;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mean[k], expected[k], 0.12 * expected[k] + 3);
  EXPECT_GT(std::sqrt(var / n), 2.0);
}

}  // namespace
}  // namespace offsite
