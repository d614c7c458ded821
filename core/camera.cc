#include "core/camera.h"

#include <cmath>

namespace offsite {

bool CameraOptions::Check() const {
  return focal_mm > 0 && sensor_width_mm > 0 && width_px > 0 && height_px > 0 &&
         std::isfinite(focal_mm) && std::isfinite(sensor_width_mm);
}

CameraOptions CameraOptions::FromJson(const Json& j, const std::string& context,
                                      const CameraOptions& defaults) {
  return ReadCheckedFields(j, context, defaults,
                           "camera needs positive focal_mm, sensor_width_mm, width_px, height_px");
}

CameraOptions CameraOptions::FromJson(const Json& j, const std::string& context) {
  return FromJson(j, context, CameraOptions());
}

Json CameraOptions::ToJson() const { return WriteFields(*this); }

PinholeCamera PinholeCamera::FromOptions(const CameraOptions& o) {
  PinholeCamera c;
  c.width = o.width_px;
  c.height = o.height_px;
  c.fx = c.fy = o.focal_mm / o.sensor_width_mm * o.width_px;  // square pixels
  c.cx = 0.5 * o.width_px;
  c.cy = 0.5 * o.height_px;
  return c;
}

double PinholeCamera::HorizontalFovRad() const { return 2.0 * std::atan(0.5 * width / fx); }
double PinholeCamera::VerticalFovRad() const { return 2.0 * std::atan(0.5 * height / fy); }

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& p) const {
  return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
}

Eigen::Vector3d PinholeCamera::Unproject(const Eigen::Vector2d& uv) const {
  return Eigen::Vector3d((uv.x() - cx) / fx, (uv.y() - cy) / fy, 1.0);
}

Eigen::Vector3d ViewDirection(double yaw, double pitch) {
  return Eigen::Vector3d(std::cos(pitch) * std::sin(yaw), std::cos(pitch) * std::cos(yaw),
                         std::sin(pitch));
}

void YawPitchFromDirection(const Eigen::Vector3d& d, double* yaw, double* pitch) {
  const double h = std::hypot(d.x(), d.y());
  *pitch = std::atan2(d.z(), h);
  *yaw = h > 1e-12 * d.norm() ? std::atan2(d.x(), d.y()) : 0.0;
}

Eigen::Matrix3d WorldFromCamRotation(double yaw, double pitch) {
  const Eigen::Vector3d z = ViewDirection(yaw, pitch);
  const Eigen::Vector3d x(std::cos(yaw), -std::sin(yaw), 0.0);  // right, no roll
  const Eigen::Vector3d y = z.cross(x);                         // down in the image
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return r;
}

Eigen::Isometry3d WorldFromCam(const Eigen::Vector3d& position, double yaw, double pitch) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = WorldFromCamRotation(yaw, pitch);
  t.translation() = position;
  return t;
}

}  // namespace offsite
