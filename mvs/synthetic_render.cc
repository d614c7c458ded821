#include "mvs/synthetic_render.h"

#include <algorithm>
#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/ray_caster.h"

namespace offsite {

namespace {

void AddBox(TriangleMesh* m, double x0, double y0, double x1, double y1, double h, int id) {
  using V = Eigen::Vector3f;
  const float a = static_cast<float>(x0), b = static_cast<float>(y0);
  const float c = static_cast<float>(x1), d = static_cast<float>(y1);
  const float z = static_cast<float>(h);
  AddQuad(m, V(a, b, z), V(c, b, z), V(c, d, z), V(a, d, z), SurfaceLabel::kRoof, id);
  AddQuad(m, V(a, b, 0), V(c, b, 0), V(c, b, z), V(a, b, z), SurfaceLabel::kWall, id);  // -y
  AddQuad(m, V(c, b, 0), V(c, d, 0), V(c, d, z), V(c, b, z), SurfaceLabel::kWall, id);  // +x
  AddQuad(m, V(c, d, 0), V(a, d, 0), V(a, d, z), V(c, d, z), SurfaceLabel::kWall, id);  // +y
  AddQuad(m, V(a, d, 0), V(a, b, 0), V(a, b, z), V(a, d, z), SurfaceLabel::kWall, id);  // -x
}

// Value noise on an integer lattice, trilinear with smoothstep, in [0, 1].
double ValueNoise(const Eigen::Vector3d& p, uint64_t seed) {
  const Eigen::Vector3d f = p.array().floor();
  const Eigen::Vector3d t = p - f;
  const long ix = static_cast<long>(f.x()), iy = static_cast<long>(f.y()), iz = static_cast<long>(f.z());
  auto lattice = [&](long x, long y, long z) {
    const uint64_t key = (static_cast<uint64_t>(x) * 0x9E3779B1ULL) ^
                         (static_cast<uint64_t>(y) * 0x85EBCA77ULL << 1) ^
                         (static_cast<uint64_t>(z) * 0xC2B2AE3DULL << 2);
    return static_cast<double>(Random::Derive(seed, key) >> 11) * (1.0 / 9007199254740992.0);
  };
  auto s = [](double v) { return v * v * (3 - 2 * v); };
  const double sx = s(t.x()), sy = s(t.y()), sz = s(t.z());
  double v = 0;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const double w = (dx ? sx : 1 - sx) * (dy ? sy : 1 - sy) * (dz ? sz : 1 - sz);
        v += w * lattice(ix + dx, iy + dy, iz + dz);
      }
  return v;
}

Eigen::Vector3d SurfaceColour(const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                              SurfaceLabel label, const SyntheticRenderOptions& o) {
  double v = 0, amp = 0.5, total = 0;
  double cell = o.texture_cell_m;
  for (int oct = 0; oct < 4; ++oct) {
    v += amp * ValueNoise(p / cell, o.seed + oct);
    total += amp;
    amp *= 0.6;
    cell *= 2.7;
  }
  v /= total;
  Eigen::Vector3d base;
  switch (label) {
    case SurfaceLabel::kGround: base = Eigen::Vector3d(0.55, 0.50, 0.42); break;
    case SurfaceLabel::kRoof: base = Eigen::Vector3d(0.70, 0.42, 0.35); break;
    default: base = Eigen::Vector3d(0.75, 0.72, 0.66); break;
  }
  const Eigen::Vector3d sun = Eigen::Vector3d(0.4, -0.3, 0.87).normalized();
  const double shade = 0.45 + 0.55 * std::max(0.0, n.dot(sun));
  return (base * (0.25 + 1.5 * v) * shade).cwiseMax(0.0).cwiseMin(1.0);
}

}  // namespace

TriangleMesh SyntheticScene() {
  TriangleMesh m;
  using V = Eigen::Vector3f;
  AddQuad(&m, V(-30, -30, 0), V(30, -30, 0), V(30, 30, 0), V(-30, 30, 0), SurfaceLabel::kGround);
  AddBox(&m, -15, -12, -5, -4, 8, 0);
  AddBox(&m, 4, -12, 12, 0, 14, 1);
  AddBox(&m, -12, 4, 0, 11, 5, 2);
  AddBox(&m, 6, 6, 12, 12, 20, 3);
  return m;
}

ColmapModel SyntheticCameras(const SyntheticRenderOptions& o) {
  ColmapModel model;
  PinholeCamera& cam = model.camera;
  cam.width = o.width_px;
  cam.height = o.height_px;
  cam.fx = cam.fy = 0.5 * o.width_px / std::tan(DegToRad(o.hfov_deg) / 2);
  cam.cx = 0.5 * o.width_px;
  cam.cy = 0.5 * o.height_px;
  const Eigen::Vector3d target(0, 0, 3);
  int id = 0;
  for (int r = 0; r < o.grid_rows; ++r)
    for (int c = 0; c < o.grid_cols; ++c) {
      const Eigen::Vector3d pos((c - 0.5 * (o.grid_cols - 1)) * o.spacing_m,
                                o.offset_y_m + (r - 0.5 * (o.grid_rows - 1)) * o.spacing_m,
                                o.height_m);
      double yaw, pitch;
      YawPitchFromDirection(target - pos, &yaw, &pitch);
      char name[32];
      std::snprintf(name, sizeof(name), "%05d.%s", id, o.image_ext.c_str());
      model.images.push_back(ColmapImage::FromWorldFromCam(id + 1, name, WorldFromCam(pos, yaw, pitch)));
      ++id;
    }
  return model;
}

ColmapModel WriteSyntheticRender(const std::string& dir, const SyntheticRenderOptions& o,
                                 const TriangleMesh* scene) {
  OFFSITE_CHECK(o.width_px > 0 && o.height_px > 0 && o.supersampling >= 1, "bad options");
  const TriangleMesh mesh = scene ? *scene : SyntheticScene();
  OFFSITE_CHECK(mesh.triangle_labels.size() == mesh.triangles.size(), "the mesh needs labels");
  const RayCaster caster(mesh);
  const ColmapModel model = SyntheticCameras(o);
  const PinholeCamera& cam = model.camera;
  MakeDirectories(dir + "/images");
  MakeDirectories(dir + "/depth");
  const int ss = o.supersampling;
  for (const ColmapImage& im : model.images) {
    const Eigen::Isometry3d world_from_cam = im.CamFromWorld().inverse();
    const Eigen::Matrix3d rot = world_from_cam.linear();
    const Eigen::Vector3d origin = world_from_cam.translation();
    ImageRgb8 img(cam.width, cam.height);
    ImageF32 depth(cam.width, cam.height, 1, 0.f);
    ParallelFor(static_cast<size_t>(cam.height), 0, 8, [&](size_t begin, size_t end) {
      for (int y = static_cast<int>(begin); y < static_cast<int>(end); ++y)
        for (int x = 0; x < cam.width; ++x) {
          Eigen::Vector3d sum = Eigen::Vector3d::Zero();
          for (int sy = 0; sy < ss; ++sy)
            for (int sx = 0; sx < ss; ++sx) {
              const Eigen::Vector2d uv(x + (sx + 0.5) / ss, y + (sy + 0.5) / ss);
              const Eigen::Vector3d dir_cam = cam.Unproject(uv);
              const Eigen::Vector3d dir = rot * dir_cam;
              const RayHit hit = caster.Intersect(origin, dir.normalized());
              if (!hit.hit) {
                sum += Eigen::Vector3d(0.62, 0.75, 0.92);  // sky
                continue;
              }
              const Eigen::Vector3d p = origin + hit.t * dir.normalized();
              Eigen::Vector3d n = hit.normal;
              if (n.dot(dir) > 0) n = -n;
              sum += SurfaceColour(p, n, mesh.triangle_labels[hit.triangle], o);
            }
          sum /= ss * ss;
          for (int k = 0; k < 3; ++k)
            img.At(x, y)[k] = static_cast<uint8_t>(std::lround(std::clamp(sum[k], 0.0, 1.0) * 255));
          // Exact depth along the optical axis at the pixel centre.
          const Eigen::Vector3d dir_cam = cam.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5));
          const Eigen::Vector3d dir = rot * dir_cam;
          const RayHit hit = caster.Intersect(origin, dir.normalized());
          if (hit.hit) depth.At(x, y) = static_cast<float>(hit.t / dir_cam.norm());
        }
    });
    const std::string stem = im.name.substr(0, im.name.find('.'));
    WriteImage(dir + "/images/" + im.name, img);
    WritePfm(dir + "/depth/" + stem + ".pfm", depth);
  }
  WriteColmapTextModel(dir + "/sparse", model);
  const Eigen::AlignedBox3d box = mesh.Bounds();
  Json j = Provenance(1);
  j["generator"] = "offsite mvs synthetic scene";
  j["width_px"] = cam.width;
  j["height_px"] = cam.height;
  j["num_images"] = model.images.size();
  j["scene_bounds"] = {{"min", {box.min().x(), box.min().y(), box.min().z()}},
                       {"max", {box.max().x(), box.max().y(), box.max().z()}}};
  WriteJsonFile(dir + "/render.json", j);
  return model;
}

}  // namespace offsite
