// Heights from a DSM: a synthetic surface model made here (flat ground at 2 m, a box 12 m and
// one 20 m high, in UTM 32N, written as a GeoTIFF through GDAL) measured with footprints in
// CRS84 lon/lat; nodata cells, a footprint off the raster, the ground ring outside other
// footprints; and `offsite heights --dsm` end to end with its bad inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "heights/dsm_heights.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

namespace fs = std::filesystem;

constexpr double kCell = 0.5;                     // metres
const Vec2 kUpperLeft(500000.0, 5500000.0);       // UTM 32N (EPSG:32632)
constexpr int kSide = 200;                        // cells: 100 m x 100 m
constexpr double kGround = 2.0, kLowTop = 14.0, kHighTop = 22.0;

// A UTM rectangle [x0, x1] x [y0, y1], metres east / north of the raster's south-west corner.
struct Box {
  double x0, y0, x1, y1, top;
};
const Box kLow{20, 20, 32, 30, kLowTop};    // 12 m high
const Box kHigh{36, 20, 44, 36, kHighTop};  // 20 m high, 4 m east of kLow
const Box kEmpty{60, 60, 70, 70, 0};        // all nodata (top unused)
const Box kFar{5000, 5000, 5010, 5010, 0};  // off the raster

Vec2 Utm(double east, double north) {
  return Vec2(kUpperLeft.x() + east, kUpperLeft.y() - kSide * kCell + north);
}

// The DSM: ground 2 m, the boxes, nodata over kEmpty and over kLow's roof but a 1 m strip
// (so that reading nodata as a value would give a roof of -9999).
ImageF32 MakeDsm() {
  ImageF32 z(kSide, kSide, 1, static_cast<float>(kGround));
  for (int r = 0; r < kSide; ++r)
    for (int c = 0; c < kSide; ++c) {
      const double e = (c + 0.5) * kCell, n = (kSide - r - 0.5) * kCell;
      const auto in = [&](const Box& b) { return e > b.x0 && e < b.x1 && n > b.y0 && n < b.y1; };
      if (in(kLow)) z.At(c, r) = static_cast<float>(e < 31 ? std::numeric_limits<float>::quiet_NaN()
                                                            : kLowTop);
      if (in(kHigh)) z.At(c, r) = static_cast<float>(kHighTop);
      if (in(kEmpty)) z.At(c, r) = std::numeric_limits<float>::quiet_NaN();
    }
  return z;
}

Georef DsmGeoref(const std::string& crs) { return Georef::NorthUp(kUpperLeft, kCell, kCell, crs); }

// The boxes as a CRS84 GeoJSON FeatureCollection (lon/lat through PROJ).
void WriteFootprints(const std::string& path, const std::vector<Box>& boxes) {
  const CrsTransform to_lonlat("EPSG:32632", "OGC:CRS84");
  Json features = Json::array();
  int id = 0;
  for (const Box& b : boxes) {
    Json ring = Json::array();
    for (const Vec2& p : {Utm(b.x0, b.y0), Utm(b.x1, b.y0), Utm(b.x1, b.y1), Utm(b.x0, b.y1),
                          Utm(b.x0, b.y0)}) {
      const Vec2 ll = to_lonlat.Apply(p);
      ring.push_back({ll.x(), ll.y()});
    }
    features.push_back({{"type", "Feature"},
                        {"properties", {{"id", id++}}},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", {ring}}}}});
  }
  WriteJsonFile(path, Json{{"type", "FeatureCollection"}, {"features", features}});
}

struct Fixture {
  std::string dir, dsm, footprints;
};

Fixture MakeFixture(const std::string& name, const std::string& crs = "EPSG:32632") {
  Fixture f;
  f.dir = testing_dirs::FreshTestDir(name);
  f.dsm = f.dir + "/dsm.tif";
  f.footprints = f.dir + "/footprints.geojson";
  WriteDsmGeoTiff(f.dsm, MakeDsm(), DsmGeoref(crs));
  WriteFootprints(f.footprints, {kLow, kHigh, kEmpty, kFar});
  return f;
}

DsmHeightsRun Measure(const Fixture& f, const DsmHeightOptions& options,
                      std::vector<GeoFootprint>* footprints_out = nullptr) {
  GeoFrame frame;
  GeoJsonOptions gj;
  gj.min_area_m2 = 0.5;
  const std::vector<GeoFootprint> footprints = ReadFootprintsGeoJson(f.footprints, gj, &frame);
  if (footprints_out) *footprints_out = footprints;
  return RunDsmHeights(ReadDsm(f.dsm), footprints, frame, options);
}

TEST(DsmHeights, BoxesInUtmFromLonLatFootprints) {
  const Fixture f = MakeFixture("dsm_heights_boxes");
  const Dsm dsm = ReadDsm(f.dsm);
  EXPECT_EQ(dsm.georef.crs, "EPSG:32632");
  EXPECT_EQ(dsm.crs_source, "raster");
  ASSERT_TRUE(dsm.nodata_value.has_value());
  EXPECT_EQ(*dsm.nodata_value, -9999.0);
  EXPECT_EQ(dsm.z_m.width, kSide);
  EXPECT_GT(dsm.nodata_cells, 400);  // kEmpty's 400 cells and most of kLow's roof
  EXPECT_NEAR((dsm.georef.PixelToCrs(Vec2(0, 0)) - kUpperLeft).norm(), 0, 1e-6);

  const DsmHeightsRun run = Measure(f, DsmHeightOptions());
  ASSERT_EQ(run.features.size(), 4u);
  const DsmFeatureHeight& low = run.features[0];
  const DsmFeatureHeight& high = run.features[1];
  ASSERT_TRUE(low.measured) << low.status;
  ASSERT_TRUE(high.measured) << high.status;
  // Exact cells (no noise): the heights within a hundredth of the cell quantisation.
  EXPECT_NEAR(low.height_m, 12.0, 0.01);
  EXPECT_NEAR(high.height_m, 20.0, 0.01);
  EXPECT_NEAR(low.ground_z_m, kGround, 0.01);
  EXPECT_NEAR(high.roof_z_m, kHighTop, 0.01);
  // kLow: 24 x 20 cells inside, 22 x 20 of them nodata (ignored, counted: read as values,
  // the 90th percentile of the roof would be the nodata value).
  EXPECT_EQ(low.roof_cells, 2 * 20);
  EXPECT_EQ(low.nodata_cells, 22 * 20);
  EXPECT_EQ(high.roof_cells, 16 * 32);
  EXPECT_EQ(high.nodata_cells, 0);
  // All nodata: flagged, no height; off the raster: flagged.
  EXPECT_EQ(run.features[2].status, "too_few_roof_cells");
  EXPECT_FALSE(run.features[2].measured);
  EXPECT_EQ(run.features[3].status, "outside_dsm");
  EXPECT_EQ(run.measured, 2);
  EXPECT_EQ(run.too_few_roof_cells, 1);
  EXPECT_EQ(run.outside_dsm, 1);
  EXPECT_NEAR(run.cell_m, kCell, 1e-3);

  // The ground ring leaves out cells inside other footprints: kHigh lies 4 m east of kLow,
  // inside kLow's ring. With the median of the ring as ground, keeping kHigh's cells would
  // still give 2 m here, so the counts show it: the ring without kHigh is larger.
  GeoFrame frame;
  GeoJsonOptions gj;
  gj.min_area_m2 = 0.5;
  std::vector<GeoFootprint> all = ReadFootprintsGeoJson(f.footprints, gj, &frame);
  const std::vector<GeoFootprint> only_low = {all[0]};
  const DsmHeightsRun alone = RunDsmHeights(dsm, only_low, frame, DsmHeightOptions());
  EXPECT_LT(low.ground_cells, alone.features[0].ground_cells);
  EXPECT_GT(alone.features[0].ground_cells - low.ground_cells, 50);

  // A ground ring with too few cells is flagged, never guessed.
  DsmHeightOptions strict;
  strict.min_ground_cells = 100000;
  const DsmHeightsRun none = Measure(f, strict);
  EXPECT_EQ(none.features[0].status, "too_few_ground_cells");
  EXPECT_EQ(none.measured, 0);

  // The outputs: heights on measured footprints only, the figures as properties.
  std::vector<GeoFootprint> footprints;
  const DsmHeightsRun again = Measure(f, DsmHeightOptions(), &footprints);
  const std::vector<GeoFootprint> with = FootprintsWithDsmHeights(footprints, again);
  ASSERT_TRUE(with[1].height_m.has_value());
  EXPECT_NEAR(*with[1].height_m, 20.0, 0.01);
  EXPECT_EQ(with[1].properties.at("height_source"), "dsm");
  EXPECT_NEAR(with[1].properties.at("dsm_roof_z_m").get<double>(), kHighTop, 0.01);
  EXPECT_FALSE(with[3].height_m.has_value());
  EXPECT_EQ(with[3].properties.at("height_status"), "outside_dsm");
  const ImageRgb8 picture = RenderDsmPicture(dsm, again);
  EXPECT_EQ(picture.width, kSide);
}

TEST(DsmHeights, NoiseStaysWithinItsPercentiles) {
  // 0.15 m Gaussian noise per cell: the 90th / 10th percentiles move by about 1.3 sigma each.
  const Fixture f = MakeFixture("dsm_heights_noise");
  ImageF32 z = MakeDsm();
  uint64_t s = 7;
  for (float& v : z.data) {
    if (std::isnan(v)) continue;
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u1 = ((s >> 11) + 1.0) / 9007199254740993.0;
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u2 = (s >> 11) / 9007199254740992.0;
    v += static_cast<float>(0.15 * std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2));
  }
  WriteDsmGeoTiff(f.dsm, z, DsmGeoref("EPSG:32632"));
  const DsmHeightsRun run = Measure(f, DsmHeightOptions());
  ASSERT_TRUE(run.features[1].measured);
  EXPECT_NEAR(run.features[1].height_m, 20.0 + 2 * 1.28 * 0.15, 0.15);
}

TEST(DsmHeights, BadInput) {
  const std::string dir = testing_dirs::FreshTestDir("dsm_heights_bad");
  const std::string text = dir + "/not_a_raster.tif";
  WriteFileAtomically(text, [](std::ostream& o) { o << "hello\n"; });
  try {
    ReadDsm(text);
    FAIL() << "a text file read as a DSM";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
  // No CRS in the raster: refused unless one is given.
  const std::string no_crs = dir + "/no_crs.tif";
  WriteDsmGeoTiff(no_crs, MakeDsm(), DsmGeoref(""));
  try {
    ReadDsm(no_crs);
    FAIL() << "a DSM without CRS read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--dsm-crs"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadDsm(no_crs, "EPSG:32632").crs_source, "--dsm-crs");
  // Options: strict keys, checked values naming the key.
  try {
    DsmHeightOptions::FromJson(Json{{"ring_inner_m", 9}}, "opts.json", DsmHeightOptions());
    FAIL() << "ring_inner_m > ring_outer_m accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ring_inner_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DsmHeightOptions::FromJson(Json{{"roof_pct", 90}}, "opts.json", DsmHeightOptions()),
               Error);
  EXPECT_THROW(
      DsmHeightOptions::FromJson(Json{{"roof_percentile", 101}}, "opts.json", DsmHeightOptions()),
      Error);
}

// ---- `offsite heights --dsm`

std::string Binary() { return std::string(OFFSITE_BINARY_DIR) + "/offsite"; }

int Offsite(const std::string& args, const std::string& log) {
  const std::string cmd = Binary() + " " + args + " > " + log + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(DsmHeightsCommand, WritesHeightsTheProxyLiftsAndRefusesBadInput) {
  if (!FileExists(Binary())) GTEST_SKIP() << "build the offsite executable first: " << Binary();
  const Fixture f = MakeFixture("dsm_heights_command");
  const std::string out = f.dir + "/out", log = f.dir + "/log.txt";
  const std::string common = "heights --dsm " + f.dsm + " --footprints " + f.footprints;
  ASSERT_EQ(Offsite(common + " --out " + out, log), 0) << ReadFileToString(log);
  const Json summary = ReadJsonFile(out + "/heights.json");
  EXPECT_EQ(summary.at("height_source"), "dsm");
  EXPECT_EQ(summary.at("counts").at("measured"), 2);
  EXPECT_EQ(summary.at("counts").at("outside_dsm"), 1);
  EXPECT_EQ(summary.at("counts").at("flagged_too_few_roof_cells"), 1);
  EXPECT_EQ(summary.at("options").at("dsm").at("roof_percentile"), 90.0);
  EXPECT_EQ(summary.at("input").at("dsm_crs"), "EPSG:32632");
  EXPECT_TRUE(FileExists(out + "/dsm_heights.png"));
  const Json fc = ReadJsonFile(out + "/footprints_with_heights.geojson");
  ASSERT_EQ(fc.at("features").size(), 4u);
  EXPECT_NEAR(fc["features"][1]["properties"]["height"].get<double>(), 20.0, 0.01);
  EXPECT_EQ(fc["features"][1]["properties"]["height_source"], "dsm");

  // The proxy lifts the measured footprints (the two without a height are skipped).
  ASSERT_EQ(Offsite("proxy --footprints " + out + "/footprints_with_heights.geojson --out " +
                        f.dir + "/proxy",
                    log),
            0)
      << ReadFileToString(log);
  EXPECT_EQ(ReadJsonFile(f.dir + "/proxy/proxy.json").at("buildings").size(), 2u);

  // Flags are options keys: checked like the options file, naming the flag.
  ASSERT_EQ(Offsite(common + " --roof-percentile 95 --ring-outer-m 6 --out " + f.dir + "/o95",
                    log),
            0)
      << ReadFileToString(log);
  EXPECT_EQ(ReadJsonFile(f.dir + "/o95/heights.json").at("options").at("dsm").at("ring_outer_m"),
            6.0);

  // Bad input: "error: <file or flag>: ...", exit 1 or 2, nothing written.
  struct Bad {
    std::string args, names;
  };
  const std::string text = f.dir + "/not_a_raster.tif";
  WriteFileAtomically(text, [](std::ostream& o) { o << "not a raster\n"; });
  const std::string no_crs = f.dir + "/no_crs.tif";
  WriteDsmGeoTiff(no_crs, MakeDsm(), DsmGeoref(""));
  const std::string opts = f.dir + "/opts.json";
  WriteJsonFile(opts, Json{{"dsm", {{"roof_pct", 90}}}});
  const std::vector<Bad> bad = {
      {"heights --dsm " + text + " --footprints " + f.footprints, text},
      {"heights --dsm " + no_crs + " --footprints " + f.footprints, "--dsm-crs"},
      {common + " --roof-percentile 150", "--roof-percentile"},
      {common + " --ring-inner-m 9", "--ring-inner-m"},
      {common + " --min-roof-cells 0", "--min-roof-cells"},
      {common + " --min-ground-cells 2.5", "--min-ground-cells"},
      {common + " --options " + opts, "roof_pct"},
      {common + " --image " + f.dsm, "--image"},
      {common + " --sun-elevation-deg 40", "--sun-elevation-deg"},
      {"heights --dsm " + f.dsm + " --footprints " + f.dir + "/missing.geojson",
       "missing.geojson"},
  };
  for (const Bad& b : bad) {
    const std::string dest = f.dir + "/bad_out";
    const int rc = Offsite(b.args + " --out " + dest, log);
    const std::string msg = ReadFileToString(log);
    EXPECT_TRUE(rc == 1 || rc == 2) << b.args << " -> " << rc << ": " << msg;
    EXPECT_NE(msg.find("error: "), std::string::npos) << b.args << ": " << msg;
    EXPECT_NE(msg.find(b.names), std::string::npos) << b.args << ": " << msg;
    EXPECT_FALSE(fs::exists(dest)) << b.args;
  }
  // With --dsm-crs the raster without one is read.
  ASSERT_EQ(Offsite("heights --dsm " + no_crs + " --dsm-crs EPSG:32632 --footprints " +
                        f.footprints + " --out " + f.dir + "/given_crs",
                    log),
            0)
      << ReadFileToString(log);
  EXPECT_EQ(ReadJsonFile(f.dir + "/given_crs/heights.json").at("input").at("dsm_crs_source"),
            "--dsm-crs");
}

// `offsite scene dsm`: a procedural scene's mesh rasterised, with and without noise.
TEST(DsmHeightsCommand, SceneDsmWritesTheMeshSurface) {
  if (!FileExists(Binary())) GTEST_SKIP() << "build the offsite executable first: " << Binary();
  const std::string dir = testing_dirs::FreshTestDir("dsm_heights_scene");
  const std::string log = dir + "/log.txt";
  ASSERT_EQ(Offsite("scene dsm tiny --cell-m 1 --out " + dir + "/tiny.tif", log), 0)
      << ReadFileToString(log);
  const Dsm dsm = ReadDsm(dir + "/tiny.tif", "EPSG:32632");
  EXPECT_NEAR(dsm.georef.PixelSize(), 1.0, 1e-9);
  float lo = 1e9f, hi = -1e9f;
  for (float z : dsm.z_m.data)
    if (!std::isnan(z)) lo = std::min(lo, z), hi = std::max(hi, z);
  EXPECT_GT(hi - lo, 5.f);  // buildings stand above the ground
  ASSERT_EQ(Offsite("scene dsm tiny --cell-m 1 --noise-m 0.15 --out " + dir + "/noisy.tif", log),
            0)
      << ReadFileToString(log);
  const Dsm noisy = ReadDsm(dir + "/noisy.tif", "EPSG:32632");
  ASSERT_EQ(noisy.z_m.data.size(), dsm.z_m.data.size());
  double sum_sq = 0;
  int n = 0;
  for (size_t i = 0; i < dsm.z_m.data.size(); ++i)
    if (!std::isnan(dsm.z_m.data[i])) {
      const double d = noisy.z_m.data[i] - dsm.z_m.data[i];
      sum_sq += d * d;
      ++n;
    }
  ASSERT_GT(n, 100);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.15, 0.02);
  EXPECT_NE(Offsite("scene dsm tiny --cell-m 0 --out " + dir + "/bad.tif", log), 0);
  EXPECT_FALSE(FileExists(dir + "/bad.tif"));
}

}  // namespace
}  // namespace offsite
