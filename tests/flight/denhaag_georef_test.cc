// The projected-CRS path on real data: the Hague LoD2 mesh (EPSG:28992, millimetres plus an
// offset) lands in the Hague, and its region keeps its size in WGS84.
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "flight/georef.h"
#include "scenes/scene_loader.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

TEST(DenHaag, SceneCrsGeoreferencesIntoTheHague) {
  const std::string gltf = testing_dirs::DataPath("denhaag/DenHaag_01.gltf");
  ASSERT_TRUE(FileExists(gltf)) << "missing from the checkout: " << gltf;
  const Scene scene = LoadScene("DenHaag");
  ASSERT_EQ(scene.config.crs, "EPSG:28992");
  const Georeference g = Georeference::FromCrs(scene.config.crs, scene.origin);
  // The region's corners: inside the municipality of The Hague (52.0-52.13 N, 4.2-4.4 E).
  const Eigen::Vector3d lo(scene.roi.min.x(), scene.roi.min.y(), 0), hi(scene.roi.max.x(), scene.roi.max.y(), 0);
  for (const Eigen::Vector3d& p : {lo, hi}) {
    const Geodetic q = g.ToGeodetic(p);
    EXPECT_GT(q.lat_deg, 52.0);
    EXPECT_LT(q.lat_deg, 52.13);
    EXPECT_GT(q.lon_deg, 4.2);
    EXPECT_LT(q.lon_deg, 4.4);
    EXPECT_LT((g.ToLocal(q) - p).norm(), 1e-3);
  }
  // Measured on the ellipsoid (a local ENU frame at one corner), the region keeps its size
  // within RD's scale error (under 1e-4 here) and the grid's slight rotation.
  const Geodetic a = g.ToGeodetic(lo), b = g.ToGeodetic(hi);
  const EnuFrame enu(a);
  const Eigen::Vector3d d = enu.ToEnu(b);
  const double grid = (hi - lo).head<2>().norm();
  EXPECT_NEAR(d.head<2>().norm(), grid, 2e-4 * grid);
  // Grid north is west of true north here (west of RD's central meridian, 5.387 E).
  EXPECT_LT(std::remainder(g.TrueHeadingDeg(lo, 0), 360.0), -0.5);
}

}  // namespace
}  // namespace offsite
