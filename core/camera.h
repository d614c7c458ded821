// Pinhole cameras (no distortion) and drone poses (yaw and pitch, no roll).
//
// Camera frame as in COLMAP/OpenCV: x right, y down, z along the optical axis.
// yaw is the compass heading of the optical axis: radians clockwise from north (+y)
// towards east (+x). pitch is the elevation of the optical axis above the horizon:
// -pi/2 looks straight down (nadir), 0 level, the gimbal allows [-90, +30] deg.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/json_io.h"

namespace offsite {

struct CameraOptions {
  double focal_mm = 30.0;         // mm, lens focal length (paper's benchmark: 30)
  double sensor_width_mm = 36.0;  // mm, sensor width (full frame)
  int width_px = 6000;            // px
  int height_px = 4000;           // px
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("focal_mm", s.focal_mm);
    v("sensor_width_mm", s.sensor_width_mm);
    v("width_px", s.width_px);
    v("height_px", s.height_px);
  }
  bool Check() const;
  // Fields absent from `j` keep the values of `defaults`.
  static CameraOptions FromJson(const Json& j, const std::string& context,
                                const CameraOptions& defaults);
  static CameraOptions FromJson(const Json& j, const std::string& context);
  Json ToJson() const;
};

struct PinholeCamera {
  int width = 0, height = 0;           // px
  double fx = 0, fy = 0, cx = 0, cy = 0;  // px; pixel centres at integer + 0.5

  static PinholeCamera FromOptions(const CameraOptions& o);
  double HorizontalFovRad() const;
  double VerticalFovRad() const;
  // Ground sample distance (m/px) at distance_m along the axis.
  double GsdAt(double distance_m) const { return distance_m / fx; }
  // Pixel (u, v) of a point in the camera frame (z > 0). Continuous: pixel i covers [i, i+1).
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const;
  // Unit-depth ray (z = 1) through pixel coordinates.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& uv) const;
  bool InImage(const Eigen::Vector2d& uv) const {
    return uv.x() >= 0 && uv.y() >= 0 && uv.x() < width && uv.y() < height;
  }
};

// Optical axis direction in the world for a yaw/pitch.
Eigen::Vector3d ViewDirection(double yaw_rad, double pitch_rad);
// yaw/pitch of a direction (need not be unit). For a vertical direction yaw is 0.
void YawPitchFromDirection(const Eigen::Vector3d& dir, double* yaw_rad, double* pitch_rad);
// Rotation whose columns are the camera's x (right), y (down), z (axis) in world coordinates.
Eigen::Matrix3d WorldFromCamRotation(double yaw_rad, double pitch_rad);
Eigen::Isometry3d WorldFromCam(const Eigen::Vector3d& position, double yaw_rad, double pitch_rad);

constexpr double kPi = 3.14159265358979323846;
inline double DegToRad(double d) { return d * kPi / 180.0; }
inline double RadToDeg(double r) { return r * 180.0 / kPi; }

}  // namespace offsite
