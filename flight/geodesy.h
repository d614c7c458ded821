// WGS84 geodesy in double precision: geodetic <-> ECEF <-> a local east-north-up frame.
#pragma once

#include <Eigen/Core>

namespace offsite {

// WGS84 ellipsoid.
constexpr double kWgs84A = 6378137.0;                    // m, semi-major axis
constexpr double kWgs84F = 1.0 / 298.257223563;          // flattening
constexpr double kWgs84E2 = kWgs84F * (2.0 - kWgs84F);   // first eccentricity squared

struct Geodetic {
  double lat_deg = 0;  // degrees, north positive
  double lon_deg = 0;  // degrees, east positive
  double h_m = 0;      // metres above the ellipsoid (or the CRS's vertical datum)
};

Eigen::Vector3d EcefFromGeodetic(const Geodetic& g);
// Inverse, iterated to full double precision (the fixed point of
// lat = atan2(z + e^2 N(lat) sin(lat), p) contracts by e^2 per step; stable at the poles).
Geodetic GeodeticFromEcef(const Eigen::Vector3d& ecef);

// Rotation whose columns are the local east, north and up axes in ECEF at (lat, lon).
Eigen::Matrix3d EcefFromEnuRotation(double lat_deg, double lon_deg);

// A local tangent-plane frame (x east, y north, z up, metres) at a geodetic origin.
class EnuFrame {
 public:
  explicit EnuFrame(const Geodetic& origin);
  Geodetic ToGeodetic(const Eigen::Vector3d& enu) const;
  Eigen::Vector3d ToEnu(const Geodetic& g) const;
  const Geodetic& origin() const { return origin_; }

 private:
  Geodetic origin_;
  Eigen::Vector3d origin_ecef_;
  Eigen::Matrix3d ecef_from_enu_;
};

}  // namespace offsite
