#include "flight/geodesy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/camera.h"
#include "flight/georef.h"

namespace offsite {
namespace {

TEST(Geodesy, EcefOfKnownPoints) {
  Eigen::Vector3d e = EcefFromGeodetic({0, 0, 0});
  EXPECT_NEAR(e.x(), kWgs84A, 1e-9);
  EXPECT_NEAR(e.y(), 0, 1e-9);
  EXPECT_NEAR(e.z(), 0, 1e-9);
  e = EcefFromGeodetic({0, 90, 100});
  EXPECT_NEAR(e.y(), kWgs84A + 100, 1e-8);
  // The pole sits at the semi-minor axis b = a (1 - f).
  e = EcefFromGeodetic({90, 0, 0});
  EXPECT_NEAR(e.z(), kWgs84A * (1 - kWgs84F), 1e-8);
  EXPECT_NEAR(std::hypot(e.x(), e.y()), 0, 1e-8);
}

TEST(Geodesy, GeodeticEcefRoundTripAtManyLatitudes) {
  for (double lat : {-89.999, -60.0, -33.87, -1e-7, 0.0, 12.5, 45.0, 52.08, 78.2, 89.99999}) {
    for (double lon : {-179.9, -74.0, 0.0, 4.3, 139.7}) {
      for (double h : {-50.0, 0.0, 120.0, 9000.0}) {
        const Geodetic g = GeodeticFromEcef(EcefFromGeodetic({lat, lon, h}));
        EXPECT_NEAR(g.lat_deg, lat, 1e-11) << lat << " " << lon << " " << h;
        EXPECT_NEAR(std::remainder(g.lon_deg - lon, 360.0), 0, 1e-11);
        EXPECT_NEAR(g.h_m, h, 1e-6);
      }
    }
  }
}

TEST(Geodesy, EnuRoundTripAndLocalGeometry) {
  for (double lat : {-45.0, 0.0, 40.71, 51.5, 70.0}) {
    const EnuFrame f({lat, 10.0, 30.0});
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1500, -800, 120),
                                     Eigen::Vector3d(-3000, 2500, 5), Eigen::Vector3d(0.01, 0, 0)}) {
      const Eigen::Vector3d back = f.ToEnu(f.ToGeodetic(p));
      EXPECT_LT((back - p).norm(), 1e-6) << lat;
    }
    // 1 km north: latitude grows by about 1000 / M (meridian radius), longitude stays.
    const Geodetic n = f.ToGeodetic({0, 1000, 0});
    const double s = std::sin(DegToRad(lat));
    const double m = kWgs84A * (1 - kWgs84E2) / std::pow(1 - kWgs84E2 * s * s, 1.5);
    EXPECT_NEAR(n.lat_deg - lat, RadToDeg(1000.0 / m), 1e-6);
    EXPECT_NEAR(n.lon_deg, 10.0, 1e-9);
    // The tangent plane leaves the ellipsoid: 1 km away it is about d^2 / 2R above it.
    EXPECT_NEAR(n.h_m - 30.0, 1000.0 * 1000.0 / (2 * m), 0.01);
    // Up is up.
    EXPECT_NEAR(f.ToGeodetic({0, 0, 55}).h_m, 85.0, 1e-6);
  }
}

TEST(Georeference, EnuHeadingsAreTrueNorth) {
  const Georeference g = Georeference::FromGeodeticOrigin({40.7, -74.0, 10});
  EXPECT_NEAR(g.TrueHeadingDeg({0, 0, 0}, DegToRad(90)), 90.0, 1e-6);
  // 2 km east the local north differs from the meridian by about dlon * sin(lat).
  const double conv = RadToDeg(2000.0 / (6378137 * std::cos(DegToRad(40.7)))) * std::sin(DegToRad(40.7));
  // East of the origin the meridians lean west towards the pole: local +y points east of true north.
  EXPECT_NEAR(std::remainder(g.TrueHeadingDeg({2000, 0, 0}, 0), 360.0), conv, 2e-3);
  const Eigen::Vector3d p(300, -700, 40);
  EXPECT_NEAR(g.LocalYawRad(p, g.TrueHeadingDeg(p, 1.234)), 1.234, 1e-9);
}

TEST(Georeference, ProjectedCrsThroughProj) {
  // RD New (EPSG:28992): the Amersfoort base point (155000, 463000) is at about 52.1552 N,
  // 5.3872 E in WGS84 (datum shift included; allow a few metres for the chosen operation).
  const Eigen::Vector3d origin(155000, 463000, 0);
  const Georeference g = Georeference::FromCrs("EPSG:28992", origin);
  EXPECT_EQ(g.method(), "crs");
  const Geodetic o = g.ToGeodetic({0, 0, 12});
  EXPECT_NEAR(o.lat_deg, 52.15517, 5e-5);
  EXPECT_NEAR(o.lon_deg, 5.38721, 5e-5);
  EXPECT_NEAR(o.h_m, 12.0, 1e-9);
  // Round trip to a millimetre across a few kilometres (PROJ inverts the datum shift iteratively).
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(2500, -1800, 40), Eigen::Vector3d(-900, 3100, 0)}) {
    EXPECT_LT((g.ToLocal(g.ToGeodetic(p)) - p).norm(), 1e-3);
  }
  // The grid is not true north away from the central meridian (5.387 E): at the Hague
  // (about 4.3 E) grid north lies (4.3 - 5.387) * sin(52.08) = -0.86 deg from true north.
  const Georeference h = Georeference::FromCrs("EPSG:28992", Eigen::Vector3d(80000, 455000, 0));
  const double grid_north_heading = h.TrueHeadingDeg({0, 0, 0}, 0);
  EXPECT_NEAR(std::remainder(grid_north_heading, 360.0), -0.86, 0.1);
  EXPECT_THROW(Georeference::FromCrs("EPSG:999999", origin), Error);
  EXPECT_THROW(Georeference::FromGeodeticOrigin({95, 0, 0}), Error);
}

}  // namespace
}  // namespace offsite
