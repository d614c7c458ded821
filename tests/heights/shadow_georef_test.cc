// Georeferencing for heights from shadows: world files and georef JSON round trips, GeoTIFF
// tags of the real Atlanta tile (data/atlanta-satellite), azimuths in a UTM image
// (grid convergence) and bad files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "heights/georef_image.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

std::string TempDir() { return testing_dirs::FreshTestDir("shadow_georef"); }

std::string AtlantaDir() { return testing_dirs::DataPath("atlanta-satellite"); }

TEST(ShadowGeoref, WorldFileRoundTripUsesPixelCentres) {
  const Georef g = Georef::NorthUp(Vec2(733601.0, 3725139.0), 0.5, 0.5, "EPSG:32616");
  const std::string path = TempDir() + "/tile.tfw";
  WriteWorldFile(path, g);
  // The world file names the centre of the upper-left pixel.
  std::ifstream in(path);
  double v[6];
  for (double& x : v) in >> x;
  EXPECT_DOUBLE_EQ(v[0], 0.5);
  EXPECT_DOUBLE_EQ(v[3], -0.5);
  EXPECT_DOUBLE_EQ(v[4], 733601.25);
  EXPECT_DOUBLE_EQ(v[5], 3725138.75);
  const Georef r = ReadWorldFile(path, "EPSG:32616");
  EXPECT_NEAR((r.origin - g.origin).norm(), 0.0, 1e-6);
  EXPECT_NEAR((r.pixel_to_crs - g.pixel_to_crs).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r.CrsToPixel(Vec2(733651.0, 3725089.0)) - Vec2(100, 100)).norm(), 0.0, 1e-6);
}

TEST(ShadowGeoref, JsonRoundTripAndStrictness) {
  Georef g = Georef::NorthUp(Vec2(-10.0, 20.0), 0.25, 0.3, "");
  const std::string path = TempDir() + "/georef.json";
  WriteGeorefJson(path, g);
  const Georef r = ReadGeorefJson(path);
  EXPECT_NEAR((r.origin - g.origin).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r.pixel_to_crs - g.pixel_to_crs).norm(), 0.0, 1e-12);
  EXPECT_EQ(r.crs, "");
  WriteFileAtomically(path, [](std::ostream& o) {
    o << R"({"format_version": 1, "upper_left": [0, 0], "pixel_size": [1, 1], "pixle": 2})";
  });
  EXPECT_THROW(ReadGeorefJson(path), Error);
  WriteFileAtomically(path, [](std::ostream& o) {
    o << R"({"format_version": 1, "upper_left": [0, 0], "pixel_size": [0, 1]})";
  });
  EXPECT_THROW(ReadGeorefJson(path), Error);
  WriteFileAtomically(path + ".tfw", [](std::ostream& o) { o << "0.5\n0\n0\n-0.5\n100\n"; });
  EXPECT_THROW(ReadWorldFile(path + ".tfw", ""), Error);
  EXPECT_THROW(ReadGeoTiffGeoref(path), Error);  // not a TIFF
  EXPECT_THROW(ReadRasterImage(TempDir() + "/missing.png"), Error);
}

TEST(ShadowGeoref, AzimuthsInAUtmImageIncludeGridConvergence) {
  // Atlanta in UTM 16N (central meridian 87 W): true north is rotated anticlockwise from grid
  // north by about atan(tan(2.52 deg) sin(33.65 deg)) = 1.40 deg.
  const Georef g = Georef::NorthUp(Vec2(733601.0, 3725139.0), 0.5, 0.5, "EPSG:32616");
  const Vec2 centre(450, 450);
  const double north = TrueNorthToImageUpDeg(g, centre);
  EXPECT_NEAR(north, -1.40, 0.03);
  for (double az : {0.0, 37.0, 135.0, 250.0}) {
    const Vec2 d = AzimuthToPixelDirection(g, centre, az);
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
    EXPECT_NEAR(std::remainder(PixelDirectionToAzimuth(g, centre, d) - az, 360.0), 0.0, 1e-3);
  }
  // A pixel is 0.5 grid metres; UTM's scale factor there is about 0.99994.
  EXPECT_NEAR(GroundMetresPerPixel(g, centre, 90.0), 0.5, 0.001);
  // Without a CRS the frame is local and metric: north is up.
  const Georef local = Georef::NorthUp(Vec2(0, 0), 1.0, 1.0, "");
  EXPECT_NEAR(TrueNorthToImageUpDeg(local, Vec2(5, 5)), 0.0, 1e-12);
  EXPECT_NEAR((AzimuthToPixelDirection(local, Vec2(5, 5), 90.0) - Vec2(1, 0)).norm(), 0.0, 1e-12);
}

TEST(ShadowGeoref, AtlantaGeoTiff) {
  const std::string tif = AtlantaDir() + "/sample_geotiff.tif";
  ASSERT_TRUE(std::filesystem::exists(tif)) << "missing from the checkout: " << tif;
  ASSERT_TRUE(HasGeoTiffGeoref(tif));
  const Georef g = ReadGeoTiffGeoref(tif);
  EXPECT_EQ(g.crs, "EPSG:32616");
  EXPECT_NEAR(g.origin.x(), 733601.0, 1e-6);
  EXPECT_NEAR(g.origin.y(), 3725139.0, 1e-6);
  EXPECT_NEAR(g.PixelSize(), 0.5, 1e-9);
  const RasterImage img = ReadRasterImage(tif);
  EXPECT_EQ(img.pixels.width, 900);
  EXPECT_EQ(img.pixels.height, 900);
  EXPECT_EQ(img.pixels.channels, 1);
  EXPECT_EQ(img.bits_per_sample, 16);
  float mx = 0;
  for (float v : img.pixels.data) mx = std::max(mx, v);
  EXPECT_GT(mx, 255.f);  // really 16-bit samples
}

TEST(ShadowGeoref, CrsTransformRoundTrip) {
  CrsTransform to_ll("EPSG:32616", "OGC:CRS84");
  CrsTransform to_utm("OGC:CRS84", "EPSG:32616");
  const Vec2 p(733826.0, 3724914.0);
  const Vec2 ll = to_ll.Apply(p);
  EXPECT_NEAR(ll.x(), -84.479, 0.005);  // lon first
  EXPECT_NEAR(ll.y(), 33.65, 0.02);
  EXPECT_NEAR((to_utm.Apply(ll) - p).norm(), 0.0, 1e-4);
  EXPECT_THROW(CrsTransform("EPSG:32616", "EPSG:999999"), Error);
  EXPECT_TRUE(CrsTransform("EPSG:32616", "EPSG:32616").identity());
}

}  // namespace
}  // namespace offsite
