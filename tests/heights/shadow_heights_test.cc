// Heights from shadows on synthetic images built in code: boxes with their exact shadows
// (the swept footprint), a known sun, and the whole chain of heights/shadow_pipeline.h.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "core/random.h"
#include "heights/shadow_pipeline.h"

namespace offsite {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Box {
  Polygon footprint;  // local metres, x east, y north
  double height_m;
};

Polygon Rect(double x0, double y0, double x1, double y1) {
  Polygon p;
  p.outer = {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
  return p;
}

// A 100 x 100 m scene at 0.5 m per pixel: textured ground, bright roofs, each box's shadow
// (its footprint swept by L = H / tan(elevation) along the shadow azimuth) darker.
ImageF32 RenderBoxes(const std::vector<Box>& boxes, double sun_az_deg, double sun_el_deg,
                     const Georef& georef, int size_px, bool with_shadows = true) {
  const double shadow_az = (sun_az_deg + 180.0) * kPi / 180.0;
  const Vec2 d(std::sin(shadow_az), std::cos(shadow_az));
  std::vector<Ring> shadows;
  for (const Box& b : boxes) {
    const double len = b.height_m / std::tan(sun_el_deg * kPi / 180.0);
    std::vector<Vec2> pts = b.footprint.outer;
    for (const Vec2& p : b.footprint.outer) pts.push_back(p + len * d);
    shadows.push_back(ConvexHull(pts));
  }
  ImageF32 img(size_px, size_px, 1);
  Random rng(7);
  const int ss = 4;
  for (int y = 0; y < size_px; ++y) {
    for (int x = 0; x < size_px; ++x) {
      double sum = 0;
      for (int sy = 0; sy < ss; ++sy) {
        for (int sx = 0; sx < ss; ++sx) {
          const Vec2 p = georef.PixelToCrs(Vec2(x + (sx + 0.5) / ss, y + (sy + 0.5) / ss));
          double v = 1800;  // ground, 16-bit-like sample values
          bool roof = false;
          for (const Box& b : boxes) roof |= Contains(b.footprint, p);
          if (roof) {
            v = 2600;
          } else if (with_shadows) {
            for (const Ring& s : shadows)
              if (Contains(s, p)) v = 700;
          }
          sum += v;
        }
      }
      img.At(x, y) = static_cast<float>(sum / (ss * ss) + rng.Normal(0, 40));
    }
  }
  return img;
}

std::vector<GeoFootprint> Footprints(const std::vector<Box>& boxes) {
  std::vector<GeoFootprint> out;
  for (size_t i = 0; i < boxes.size(); ++i) {
    GeoFootprint g;
    g.feature_index = static_cast<int>(i);
    g.polygons = {boxes[i].footprint};
    out.push_back(g);
  }
  return out;
}

const Georef kGeoref = Georef::NorthUp(Vec2(-50, 50), 0.5, 0.5, "");
constexpr int kSize = 200;

TEST(ShadowHeights, BoxHeightWithinAPixel) {
  const std::vector<Box> boxes = {{Rect(-20, -18, 0, -2), 15.0}};
  const double az = 210, el = 40;  // sun from the south-south-west: shadow to the NNE
  const ImageF32 img = RenderBoxes(boxes, az, el, kGeoref, kSize);
  SunInput sun;
  sun.sun_azimuth_deg = az;
  sun.sun_elevation_deg = el;
  const ShadowHeightsRun run =
      RunShadowHeights(img, kGeoref, Footprints(boxes), GeoFrame(), sun, HeightsOptions{}, "boxes");
  ASSERT_EQ(run.features.size(), 1u);
  const FeatureHeight& f = run.features[0];
  ASSERT_TRUE(f.measured) << f.status;
  // One pixel of shadow length is 0.5 m * tan(40 deg) = 0.42 m of height.
  const double pixel_worth_m = 0.5 * std::tan(el * kPi / 180.0);
  EXPECT_NEAR(f.height_m, 15.0, pixel_worth_m);
  EXPECT_NEAR(f.shadow_length_m, 15.0 / std::tan(el * kPi / 180.0), 0.5);
  EXPECT_GT(f.confidence, 0.7);
  EXPECT_FALSE(f.cut_by_building);
  EXPECT_FALSE(f.leaves_image);
  EXPECT_NEAR(run.shadow_azimuth_deg, 30.0, 1e-9);
  // The mask covers the true shadow (footprint swept, minus the roof) and little else.
  const double shadow_area_m2 = 0.25 * run.mask.shadow_pixels;
  const double len = 15.0 / std::tan(el * kPi / 180.0);
  const double true_area_m2 = len * (20 * std::cos(30 * kPi / 180) + 16 * std::sin(30 * kPi / 180));
  EXPECT_NEAR(shadow_area_m2, true_area_m2, 0.1 * true_area_m2);
}

TEST(ShadowHeights, HoughFindsTheShadowDirectionAndTheDateGivesTheElevation) {
  // Atlanta-like place and date; the sun at 15:10 UTC.
  const double lat = 33.75, lon = -84.39;
  const UtcDateTime when = WithUtcTime(ParseUtcDate("2018-10-02"), "15:10");
  const SolarPosition s = ComputeSolarPosition(when, lat, lon);
  const std::vector<Box> boxes = {{Rect(-35, -30, -15, -15), 12.0},
                                  {Rect(5, -35, 25, -20), 18.0},
                                  {Rect(-30, 5, -10, 20), 9.0}};
  const ImageF32 img = RenderBoxes(boxes, s.azimuth_deg, s.elevation_deg, kGeoref, kSize);
  SunInput sun;
  sun.date = ParseUtcDate("2018-10-02");
  sun.lat_deg = lat;
  sun.lon_deg = lon;
  const ShadowHeightsRun run =
      RunShadowHeights(img, kGeoref, Footprints(boxes), GeoFrame(), sun, HeightsOptions{}, "boxes");
  EXPECT_EQ(run.azimuth_source, "hough");
  ASSERT_TRUE(run.directions.has_value());
  ASSERT_FALSE(run.candidates.empty());
  EXPECT_NEAR(WrapDeg180(run.sun_azimuth_deg - s.azimuth_deg), 0.0, 1.5);
  EXPECT_NEAR(run.sun_elevation_deg, s.elevation_deg, 1.0);
  ASSERT_TRUE(run.search.has_value());
  EXPECT_NEAR((JulianDay(run.search->chosen.time) - JulianDay(when)) * 1440.0, 0.0, 10.0);
  for (size_t i = 0; i < boxes.size(); ++i) {
    ASSERT_TRUE(run.features[i].measured) << i;
    EXPECT_NEAR(run.features[i].height_m, boxes[i].height_m, 0.1 * boxes[i].height_m) << i;
  }
}

TEST(ShadowHeights, ShadowCutByAnotherBuildingIsFlagged) {
  // The tall box's shadow runs into the low box to its north-east.
  const std::vector<Box> boxes = {{Rect(-30, -30, -10, -10), 30.0}, {Rect(0, 0, 20, 20), 6.0}};
  const double az = 225, el = 45;  // shadow to the north-east, 30 m long
  const ImageF32 img = RenderBoxes(boxes, az, el, kGeoref, kSize);
  SunInput sun;
  sun.sun_azimuth_deg = az;
  sun.sun_elevation_deg = el;
  const ShadowHeightsRun run =
      RunShadowHeights(img, kGeoref, Footprints(boxes), GeoFrame(), sun, HeightsOptions{}, "boxes");
  EXPECT_TRUE(run.features[0].cut_by_building);
  ASSERT_EQ(run.features[0].cut_by_features.size(), 1u);
  EXPECT_EQ(run.features[0].cut_by_features[0], 1);
  EXPECT_FALSE(run.features[1].cut_by_building);
  ASSERT_TRUE(run.features[1].measured);
  EXPECT_NEAR(run.features[1].height_m, 6.0, 0.5);
  EXPECT_EQ(run.features_cut_by_building, 1);
}

TEST(ShadowHeights, FootprintsOutsideTheImageAreAClearError) {
  const std::vector<Box> boxes = {{Rect(-20, -18, 0, -2), 15.0}};
  const ImageF32 img = RenderBoxes(boxes, 210, 40, kGeoref, kSize);
  std::vector<Box> far = {{Rect(500, 500, 520, 520), 10.0}};
  SunInput sun;
  sun.sun_azimuth_deg = 210;
  sun.sun_elevation_deg = 40;
  try {
    RunShadowHeights(img, kGeoref, Footprints(far), GeoFrame(), sun, HeightsOptions{}, "boxes.png");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none of the 1 footprints overlaps the image"),
              std::string::npos)
        << e.what();
  }
}

TEST(ShadowHeights, AnImageWithoutShadowsIsAClearError) {
  const std::vector<Box> boxes = {{Rect(-20, -18, 0, -2), 15.0}};
  const ImageF32 img = RenderBoxes(boxes, 210, 40, kGeoref, kSize, /*with_shadows=*/false);
  SunInput sun;
  sun.sun_azimuth_deg = 210;
  sun.sun_elevation_deg = 40;
  try {
    RunShadowHeights(img, kGeoref, Footprints(boxes), GeoFrame(), sun, HeightsOptions{}, "flat.png");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("no shadows detected") != std::string::npos ||
                what.find("no building could be measured") != std::string::npos)
        << what;
  }
  ImageF32 constant(64, 64, 1, 1000.f);
  EXPECT_THROW(RunShadowHeights(constant, kGeoref, Footprints(boxes), GeoFrame(), sun,
                                HeightsOptions{}, "constant.png"),
               Error);
}

TEST(ShadowHeights, ImpossibleSunInputsAreClearErrors) {
  const std::vector<Box> boxes = {{Rect(-20, -18, 0, -2), 15.0}};
  const ImageF32 img = RenderBoxes(boxes, 210, 40, kGeoref, kSize);
  // Shadows pointing north-north-east need the sun in the south-south-west; in December at
  // 40 N the sun is in the south all day, so it works; at 40 S in December the noon sun is
  // in the north, and a shadow to the NNE (sun at 210 deg) is never reached.
  SunInput sun;
  sun.date = ParseUtcDate("2020-12-21");
  sun.lat_deg = -40.0;
  sun.lon_deg = 145.0;
  sun.sun_azimuth_deg = 210.0;
  try {
    RunShadowHeights(img, kGeoref, Footprints(boxes), GeoFrame(), sun, HeightsOptions{}, "boxes");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("never reaches azimuth"), std::string::npos) << e.what();
  }
  SunInput none;
  EXPECT_THROW(RunShadowHeights(img, kGeoref, Footprints(boxes), GeoFrame(), none,
                                HeightsOptions{}, "boxes"),
               Error);
  SunInput only_azimuth;
  only_azimuth.sun_azimuth_deg = 210.0;
  EXPECT_THROW(RunShadowHeights(img, kGeoref, Footprints(boxes), GeoFrame(), only_azimuth,
                                HeightsOptions{}, "boxes"),
               Error);
}

TEST(ShadowHeights, OptionsAreStrict) {
  const Json j = Json::parse(R"({"detection": {"vote_fraction": 0.6}, "heights": {"min_rays": 5}})");
  const HeightsOptions o = HeightsOptions::FromJson(j, "test");
  EXPECT_DOUBLE_EQ(o.detection.vote_fraction, 0.6);
  EXPECT_EQ(o.heights.min_rays, 5);
  EXPECT_DOUBLE_EQ(o.detection.vote_likelihood, 0.2);  // the paper's default stays
  EXPECT_THROW(HeightsOptions::FromJson(Json::parse(R"({"detection": {"votes": 1}})"), "test"), Error);
  EXPECT_THROW(HeightsOptions::FromJson(Json::parse(R"({"detektion": {}})"), "test"), Error);
  EXPECT_THROW(HeightsOptions::FromJson(Json::parse(R"({"detection": {"vote_fraction": 2}})"), "test"),
               Error);
}

}  // namespace
}  // namespace offsite
