#include "flight/geodesy.h"

#include <cmath>

#include "core/camera.h"

namespace offsite {

static double PrimeVerticalRadius(double sin_lat) {
  return kWgs84A / std::sqrt(1.0 - kWgs84E2 * sin_lat * sin_lat);
}

Eigen::Vector3d EcefFromGeodetic(const Geodetic& g) {
  const double lat = DegToRad(g.lat_deg), lon = DegToRad(g.lon_deg);
  const double n = PrimeVerticalRadius(std::sin(lat));
  return Eigen::Vector3d((n + g.h_m) * std::cos(lat) * std::cos(lon),
                         (n + g.h_m) * std::cos(lat) * std::sin(lon),
                         (n * (1.0 - kWgs84E2) + g.h_m) * std::sin(lat));
}

Geodetic GeodeticFromEcef(const Eigen::Vector3d& e) {
  const double p = std::hypot(e.x(), e.y());
  const double lon = std::atan2(e.y(), e.x());
  double lat = std::atan2(e.z(), p * (1.0 - kWgs84E2));
  for (int i = 0; i < 12; ++i) {
    const double s = std::sin(lat);
    const double next = std::atan2(e.z() + kWgs84E2 * PrimeVerticalRadius(s) * s, p);
    if (next == lat) break;
    lat = next;
  }
  const double s = std::sin(lat), c = std::cos(lat);
  const double n = PrimeVerticalRadius(s);
  // Well conditioned at every latitude (no division by cos(lat)).
  const double h = p * c + e.z() * s - n * (1.0 - kWgs84E2 * s * s);
  return Geodetic{RadToDeg(lat), RadToDeg(lon), h};
}

Eigen::Matrix3d EcefFromEnuRotation(double lat_deg, double lon_deg) {
  const double lat = DegToRad(lat_deg), lon = DegToRad(lon_deg);
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(-so, co, 0);                // east
  r.col(1) = Eigen::Vector3d(-sl * co, -sl * so, cl);    // north
  r.col(2) = Eigen::Vector3d(cl * co, cl * so, sl);      // up
  return r;
}

EnuFrame::EnuFrame(const Geodetic& origin)
    : origin_(origin),
      origin_ecef_(EcefFromGeodetic(origin)),
      ecef_from_enu_(EcefFromEnuRotation(origin.lat_deg, origin.lon_deg)) {}

Geodetic EnuFrame::ToGeodetic(const Eigen::Vector3d& enu) const {
  return GeodeticFromEcef(origin_ecef_ + ecef_from_enu_ * enu);
}

Eigen::Vector3d EnuFrame::ToEnu(const Geodetic& g) const {
  return ecef_from_enu_.transpose() * (EcefFromGeodetic(g) - origin_ecef_);
}

}  // namespace offsite
