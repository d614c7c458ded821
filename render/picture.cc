#include "render/picture.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace offsite {

bool PictureOptions::Check() const {
  return width_px > 0 && height_px > 0 && fov_deg > 1 && fov_deg < 170 && top_fov_deg > 1 &&
         top_fov_deg < 170 && margin >= 0 && margin < 0.45 && frustum_depth_m >= 0 &&
         point_size_px > 0 && line_width_px > 0 && msaa_samples >= 1 &&
         view_pitch_deg >= -90 && view_pitch_deg < 0;
}

Json PictureOptions::ToJson() const {
  return Json{{"width_px", width_px},         {"height_px", height_px},
              {"top_view", top_view},         {"view_yaw_deg", view_yaw_deg},
              {"view_pitch_deg", view_pitch_deg}, {"fov_deg", fov_deg},
              {"top_fov_deg", top_fov_deg},   {"margin", margin},
              {"frustum_depth_m", frustum_depth_m}, {"point_size_px", point_size_px},
              {"line_width_px", line_width_px}, {"show_views", show_views},
              {"show_path", show_path},       {"show_samples", show_samples},
              {"msaa_samples", msaa_samples}};
}

void FramePoints(const std::vector<Eigen::Vector3d>& points, const PictureOptions& options,
                 PinholeCamera* camera, Eigen::Isometry3d* world_from_cam) {
  OFFSITE_REQUIRE(options.Check(), "invalid picture options: {}", options.ToJson().dump());
  OFFSITE_REQUIRE(!points.empty(), "picture: nothing to frame");
  const double fov = DegToRad(options.top_view ? options.top_fov_deg : options.fov_deg);
  PinholeCamera cam;
  cam.width = options.width_px;
  cam.height = options.height_px;
  cam.fx = cam.fy = 0.5 * cam.width / std::tan(0.5 * fov);
  cam.cx = 0.5 * cam.width;
  cam.cy = 0.5 * cam.height;
  const double yaw = options.top_view ? 0.0 : DegToRad(options.view_yaw_deg);
  const double pitch = options.top_view ? -0.5 * kPi : DegToRad(options.view_pitch_deg);
  const Eigen::Matrix3d r = WorldFromCamRotation(yaw, pitch);
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  const Eigen::Vector3d centre = box.center();
  // With the camera at centre - D * axis, a point at camera coordinates (x, y, z) (relative
  // to the centre) lands at x / (z + D) * f: D is the smallest distance that fits them all.
  const double tx = (1.0 - 2.0 * options.margin) * cam.cx / cam.fx;
  const double ty = (1.0 - 2.0 * options.margin) * cam.cy / cam.fy;
  double d = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = r.transpose() * (p - centre);
    d = std::max({d, std::abs(q.x()) / tx - q.z(), std::abs(q.y()) / ty - q.z(), 1e-3 - q.z()});
  }
  d = std::max(d, 1.0);
  // Perspective makes the projected content lopsided: zoom and shift the principal point so
  // that it fills the image up to the margin, centred.
  double x_lo = 1e30, x_hi = -1e30, y_lo = 1e30, y_hi = -1e30;
  for (const auto& p : points) {
    const Eigen::Vector3d q = r.transpose() * (p - centre);
    const double z = q.z() + d;
    x_lo = std::min(x_lo, q.x() / z);
    x_hi = std::max(x_hi, q.x() / z);
    y_lo = std::min(y_lo, q.y() / z);
    y_hi = std::max(y_hi, q.y() / z);
  }
  const double half_x = std::max(0.5 * (x_hi - x_lo), 1e-9);
  const double half_y = std::max(0.5 * (y_hi - y_lo), 1e-9);
  const double f = std::min((1.0 - 2.0 * options.margin) * 0.5 * cam.width / half_x,
                            (1.0 - 2.0 * options.margin) * 0.5 * cam.height / half_y);
  cam.fx = cam.fy = f;
  cam.cx = 0.5 * cam.width - f * 0.5 * (x_lo + x_hi);
  cam.cy = 0.5 * cam.height - f * 0.5 * (y_lo + y_hi);
  *camera = cam;
  world_from_cam->setIdentity();
  world_from_cam->linear() = r;
  world_from_cam->translation() = centre - d * r.col(2);
}

void AddFrustum(const PinholeCamera& camera, const Eigen::Isometry3d& world_from_cam,
                double depth_m, const Rgb8& color, Overlays* overlays) {
  const Eigen::Vector3d apex = world_from_cam.translation();
  Eigen::Vector3d c[4];
  const double u[4] = {0, static_cast<double>(camera.width), static_cast<double>(camera.width), 0};
  const double v[4] = {0, 0, static_cast<double>(camera.height), static_cast<double>(camera.height)};
  for (int i = 0; i < 4; ++i)
    c[i] = world_from_cam * (depth_m * camera.Unproject(Eigen::Vector2d(u[i], v[i])));
  for (int i = 0; i < 4; ++i) {
    overlays->segments.push_back({apex, c[i], color});
    overlays->segments.push_back({c[i], c[(i + 1) % 4], color});
  }
}

ImageRgb8 RenderPicture(const TriangleMesh& mesh, const Overlays& overlays,
                        const PinholeCamera& camera, const Eigen::Isometry3d& world_from_cam,
                        const RenderOptions& options) {
  Renderer renderer(options);
  renderer.SetMesh(mesh);
  renderer.SetOverlays(overlays);
  return renderer.Render(camera, world_from_cam, /*with_depth=*/false).color;
}

PlanPictureResult RenderPlanPicture(const PlanPictureInput& input, const PictureOptions& options) {
  OFFSITE_REQUIRE(input.mesh && !input.mesh->empty(), "picture: no mesh to draw");
  OFFSITE_REQUIRE(options.Check(), "invalid picture options: {}", options.ToJson().dump());
  PlanPictureResult result;
  const Eigen::AlignedBox3d mesh_box = input.mesh->Bounds();
  const double diagonal = mesh_box.diagonal().norm();
  const double frustum_depth =
      options.frustum_depth_m > 0 ? options.frustum_depth_m : 0.015 * diagonal;
  Overlays overlays;
  overlays.point_size_px = options.point_size_px;
  overlays.line_width_px = options.line_width_px;
  std::vector<Eigen::Vector3d> frame;
  for (int i = 0; i < 8; ++i)
    frame.push_back(mesh_box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));

  if (options.show_views) {
    const PinholeCamera drone = PinholeCamera::FromOptions(input.camera);
    const Rgb8 red(200, 30, 30);
    for (const View& v : input.views) {
      AddFrustum(drone, v.WorldFromCam(), frustum_depth, red, &overlays);
      frame.push_back(v.position);
    }
    result.num_views = static_cast<int>(input.views.size());
  }
  if (options.show_path && !input.path.legs.empty()) {
    size_t total = 0;
    for (const auto& leg : input.path.legs) total += leg.waypoints.size() > 1 ? leg.waypoints.size() - 1 : 0;
    size_t k = 0;
    for (const auto& leg : input.path.legs) {
      for (size_t i = 0; i + 1 < leg.waypoints.size(); ++i, ++k) {
        uint8_t rgb[3];
        Colormap(total > 1 ? static_cast<double>(k) / (total - 1) : 0.0, rgb);  // start to end
        overlays.segments.push_back({leg.waypoints[i], leg.waypoints[i + 1], Rgb8(rgb[0], rgb[1], rgb[2])});
        frame.push_back(leg.waypoints[i]);
        frame.push_back(leg.waypoints[i + 1]);
      }
    }
    result.num_path_segments = static_cast<int>(k);
  }
  if (options.show_samples && input.samples.size() > 0) {
    const PointCloud& s = input.samples;
    const bool has_colors = s.colors.size() == s.size();
    const auto rec = s.scalars.find("reconstructability");
    const bool has_scalar = rec != s.scalars.end() && rec->second.size() == s.size();
    float max_rec = 0;
    if (has_scalar)
      for (float x : rec->second) max_rec = std::max(max_rec, x);
    for (size_t i = 0; i < s.size(); ++i) {
      Rgb8 c(235, 235, 235);
      if (has_colors) {
        c = s.colors[i];
      } else if (has_scalar && max_rec > 0) {
        uint8_t rgb[3];
        Colormap(rec->second[i] / max_rec, rgb);
        c = Rgb8(rgb[0], rgb[1], rgb[2]);
      }
      overlays.points.push_back({s.points[i], c});
    }
    result.num_samples = static_cast<int>(s.size());
  }

  FramePoints(frame, options, &result.camera, &result.world_from_cam);
  RenderOptions ro;
  ro.world_texture = false;
  ro.msaa_samples = options.msaa_samples;
  result.image = RenderPicture(*input.mesh, overlays, result.camera, result.world_from_cam, ro);
  return result;
}

}  // namespace offsite
