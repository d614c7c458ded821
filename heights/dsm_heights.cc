#include "heights/dsm_heights.h"

#include <cpl_string.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/polygon.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "proxy/gdal_support.h"

namespace offsite {

namespace {

using DatasetPtr = std::unique_ptr<void, void (*)(void*)>;

DatasetPtr Own(GDALDatasetH ds) { return DatasetPtr(ds, [](void* d) { GDALClose(d); }); }

}  // namespace

Dsm ReadDsm(const std::string& path, const std::string& crs) {
  QuietGdal quiet;
  GDALDatasetH ds =
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR, nullptr,
                 nullptr, nullptr);
  if (!ds) ThrowFileError(path, fmt::format("GDAL cannot open it as a raster ({})",
                                            QuietGdal::LastMessage()));
  const DatasetPtr close = Own(ds);
  OFFSITE_REQUIRE(GDALGetRasterCount(ds) >= 1, "{}: no raster band", path);
  double gt[6];
  OFFSITE_REQUIRE(GDALGetGeoTransform(ds, gt) == CE_None,
                  "{}: no geotransform (a DSM must be georeferenced)", path);
  Dsm dsm;
  dsm.georef.origin = Vec2(gt[0], gt[3]);
  dsm.georef.pixel_to_crs << gt[1], gt[2], gt[4], gt[5];
  OFFSITE_REQUIRE(std::abs(dsm.georef.pixel_to_crs.determinant()) > 0,
                  "{}: degenerate geotransform", path);
  if (!crs.empty()) {
    dsm.georef.crs = crs;
    dsm.crs_source = "--dsm-crs";
  } else {
    OGRSpatialReferenceH srs = GDALGetSpatialRef(ds);
    OFFSITE_REQUIRE(srs != nullptr, "{}: the raster has no CRS; give --dsm-crs", path);
    dsm.georef.crs = SrsName(srs);
    OFFSITE_REQUIRE(!dsm.georef.crs.empty(), "{}: the raster's CRS cannot be named; give --dsm-crs",
                    path);
    dsm.crs_source = "raster";
  }
  const int w = GDALGetRasterXSize(ds), h = GDALGetRasterYSize(ds);
  OFFSITE_REQUIRE(w > 0 && h > 0 && static_cast<int64_t>(w) * h <= (int64_t{1} << 28),
                  "{}: {} x {} cells (at most 2^28 are read)", path, w, h);
  GDALRasterBandH band = GDALGetRasterBand(ds, 1);
  dsm.z_m = ImageF32(w, h, 1);
  if (GDALRasterIO(band, GF_Read, 0, 0, w, h, dsm.z_m.data.data(), w, h, GDT_Float32, 0, 0) !=
      CE_None)
    ThrowFileError(path, fmt::format("cannot read band 1 ({})", QuietGdal::LastMessage()));
  int has_nodata = 0;
  const double nodata = GDALGetRasterNoDataValue(band, &has_nodata);
  if (has_nodata) dsm.nodata_value = nodata;
  const float nodata_f = static_cast<float>(nodata);
  for (float& z : dsm.z_m.data) {
    if (!std::isfinite(z) || (has_nodata && (z == nodata_f || std::isnan(nodata)))) {
      z = std::numeric_limits<float>::quiet_NaN();
      ++dsm.nodata_cells;
    }
  }
  return dsm;
}

void WriteDsmGeoTiff(const std::string& path, const ImageF32& z_m, const Georef& georef,
                     double nodata_value) {
  OFFSITE_REQUIRE(z_m.channels == 1 && z_m.width > 0 && z_m.height > 0,
                  "{}: a DSM needs one channel and cells", path);
  QuietGdal quiet;
  GDALDriverH driver = GDALGetDriverByName("GTiff");
  OFFSITE_REQUIRE(driver != nullptr, "{}: GDAL has no GTiff driver", path);
  MakeDirectories(std::filesystem::path(path).parent_path().empty()
                      ? "."
                      : std::filesystem::path(path).parent_path().string());
  AtomicFile file(path);
  {
    char** options = nullptr;
    options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
    options = CSLSetNameValue(options, "PREDICTOR", "3");
    GDALDatasetH ds = GDALCreate(driver, file.temp_path().c_str(), z_m.width, z_m.height, 1,
                                 GDT_Float32, options);
    CSLDestroy(options);
    if (!ds) ThrowFileError(path, fmt::format("GDAL cannot create it ({})", QuietGdal::LastMessage()));
    const DatasetPtr close = Own(ds);
    double gt[6] = {georef.origin.x(),         georef.pixel_to_crs(0, 0), georef.pixel_to_crs(0, 1),
                    georef.origin.y(),         georef.pixel_to_crs(1, 0), georef.pixel_to_crs(1, 1)};
    GDALSetGeoTransform(ds, gt);
    if (!georef.crs.empty()) {
      OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
      const bool ok = OSRSetFromUserInput(srs, georef.crs.c_str()) == OGRERR_NONE;
      if (ok) GDALSetSpatialRef(ds, srs);
      OSRDestroySpatialReference(srs);
      OFFSITE_REQUIRE(ok, "{}: unknown CRS \"{}\"", path, georef.crs);
    }
    std::vector<float> data = z_m.data;
    for (float& z : data)
      if (!std::isfinite(z)) z = static_cast<float>(nodata_value);
    GDALRasterBandH band = GDALGetRasterBand(ds, 1);
    GDALSetRasterNoDataValue(band, nodata_value);
    if (GDALRasterIO(band, GF_Write, 0, 0, z_m.width, z_m.height, data.data(), z_m.width,
                     z_m.height, GDT_Float32, 0, 0) != CE_None)
      ThrowFileError(path, fmt::format("cannot write ({})", QuietGdal::LastMessage()));
  }  // closed (flushed) before the rename
  file.Commit();
}

DsmHeightOptions DsmHeightOptions::FromJson(const Json& j, const std::string& context,
                                            const DsmHeightOptions& defaults) {
  return ReadCheckedFields(j, context, defaults,
                           "percentiles in [0, 100], 0 <= ring_inner_m < ring_outer_m <= 1000, "
                           "min_roof_cells >= 1, min_ground_cells >= 1");
}

Json DsmHeightOptions::ToJson() const { return WriteFields(*this); }

Json DsmHeightsRun::CountsJson() const {
  return {{"footprints", features.size()},
          {"measured", measured},
          {"outside_dsm", outside_dsm},
          {"flagged_too_few_roof_cells", too_few_roof_cells},
          {"flagged_too_few_ground_cells", too_few_ground_cells},
          {"partly_outside_dsm", partly_outside}};
}

namespace {

// A footprint's window on the raster and the local frame around it: local metres of a cell
// centre = centre_local + local_from_px * (px - centre_px), the DSM's projection linearised
// at the footprint (exact for an affine relation; over a building's extent the curvature of
// a map projection is far below a cell).
struct Window {
  int col0 = 0, row0 = 0, col1 = 0, row1 = 0;  // unclipped cell range, inclusive
  Vec2 centre_local = Vec2::Zero(), centre_px = Vec2::Zero();
  Eigen::Matrix2d local_from_px = Eigen::Matrix2d::Identity();
  Vec2 Local(int col, int row) const {
    return centre_local + local_from_px * (Vec2(col + 0.5, row + 0.5) - centre_px);
  }
};

Window MakeWindow(const std::vector<Polygon>& polygons, double margin_m, const Georef& georef,
                  const GeoFrame& frame, const CrsTransform& to_dsm) {
  const auto to_px = [&](const Vec2& local) {
    return georef.CrsToPixel(to_dsm.Apply(frame.ToInput(local)));
  };
  Vec2 lo(std::numeric_limits<double>::max(), std::numeric_limits<double>::max());
  Vec2 hi = -lo;
  for (const Polygon& p : polygons) {
    Vec2 a, b;
    BoundsOf(p.outer, &a, &b);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
  }
  Window w;
  w.centre_local = 0.5 * (lo + hi);
  w.centre_px = to_px(w.centre_local);
  Eigen::Matrix2d px_from_local;
  px_from_local.col(0) = to_px(w.centre_local + Vec2(1, 0)) - w.centre_px;
  px_from_local.col(1) = to_px(w.centre_local + Vec2(0, 1)) - w.centre_px;
  w.local_from_px = px_from_local.inverse();
  lo -= Vec2(margin_m, margin_m);
  hi += Vec2(margin_m, margin_m);
  double cmin = 1e300, cmax = -1e300, rmin = 1e300, rmax = -1e300;
  for (const Vec2& c : {lo, hi, Vec2(lo.x(), hi.y()), Vec2(hi.x(), lo.y())}) {
    const Vec2 px = w.centre_px + px_from_local * (c - w.centre_local);
    cmin = std::min(cmin, px.x());
    cmax = std::max(cmax, px.x());
    rmin = std::min(rmin, px.y());
    rmax = std::max(rmax, px.y());
  }
  const auto clamp = [](double v) { return std::max(-1e8, std::min(1e8, v)); };
  w.col0 = static_cast<int>(std::floor(clamp(cmin))) - 1;
  w.col1 = static_cast<int>(std::ceil(clamp(cmax))) + 1;
  w.row0 = static_cast<int>(std::floor(clamp(rmin))) - 1;
  w.row1 = static_cast<int>(std::ceil(clamp(rmax))) + 1;
  return w;
}

bool InsideAny(const std::vector<Polygon>& polygons, const Vec2& p) {
  for (const Polygon& poly : polygons)
    if (Contains(poly, p)) return true;
  return false;
}

double DistanceOutside(const std::vector<Polygon>& polygons, const Vec2& p) {
  double d = std::numeric_limits<double>::max();
  for (const Polygon& poly : polygons) d = std::min(d, DistanceToBoundary(poly, p));
  return d;
}

}  // namespace

DsmHeightsRun RunDsmHeights(const Dsm& dsm, const std::vector<GeoFootprint>& footprints,
                            const GeoFrame& frame, const DsmHeightOptions& options) {
  OFFSITE_CHECK(options.Check(), "invalid DSM height options");
  const Stopwatch start;
  const CrsTransform to_dsm(frame.crs(), dsm.georef.crs);
  const int W = dsm.z_m.width, H = dsm.z_m.height;
  const auto on_raster = [&](int c, int r) { return c >= 0 && r >= 0 && c < W && r < H; };
  DsmHeightsRun run;
  run.cell_feature.assign(static_cast<size_t>(W) * H, -1);
  run.features.resize(footprints.size());

  // Pass 1: the cells inside each footprint (roof), and which footprint a cell belongs to.
  std::vector<Window> windows(footprints.size());
  std::vector<std::vector<double>> roof(footprints.size());
  double cell_area_sum = 0;
  for (size_t f = 0; f < footprints.size(); ++f) {
    const GeoFootprint& fp = footprints[f];
    DsmFeatureHeight& fh = run.features[f];
    fh.feature = static_cast<int>(f);
    Window& w = windows[f];
    w = MakeWindow(fp.polygons, options.ring_outer_m, dsm.georef, frame, to_dsm);
    cell_area_sum += std::abs(w.local_from_px.determinant());
    int on_raster_inside = 0;
    for (int r = w.row0; r <= w.row1; ++r)
      for (int c = w.col0; c <= w.col1; ++c) {
        if (!InsideAny(fp.polygons, w.Local(c, r))) continue;
        if (!on_raster(c, r)) {
          fh.partly_outside = true;
          continue;
        }
        ++on_raster_inside;
        const size_t i = static_cast<size_t>(r) * W + c;
        if (run.cell_feature[i] < 0) run.cell_feature[i] = static_cast<int32_t>(f);
        const float z = dsm.z_m.data[i];
        if (std::isnan(z)) ++fh.nodata_cells;
        else roof[f].push_back(z);
      }
    fh.roof_cells = static_cast<int>(roof[f].size());
    if (on_raster_inside == 0 && fh.partly_outside) fh.status = "outside_dsm";
  }
  run.cell_m = footprints.empty() ? 0 : std::sqrt(cell_area_sum / footprints.size());

  // Pass 2: the ground ring (outside every footprint) and the figures.
  for (size_t f = 0; f < footprints.size(); ++f) {
    const GeoFootprint& fp = footprints[f];
    DsmFeatureHeight& fh = run.features[f];
    const Window& w = windows[f];
    if (fh.status == "outside_dsm") {
      ++run.outside_dsm;
      continue;
    }
    std::vector<double> ground;
    for (int r = w.row0; r <= w.row1; ++r)
      for (int c = w.col0; c <= w.col1; ++c) {
        const Vec2 p = w.Local(c, r);
        if (InsideAny(fp.polygons, p)) continue;
        const double d = DistanceOutside(fp.polygons, p);
        if (d < options.ring_inner_m || d > options.ring_outer_m) continue;
        if (!on_raster(c, r)) {
          fh.partly_outside = true;
          continue;
        }
        const size_t i = static_cast<size_t>(r) * W + c;
        if (run.cell_feature[i] >= 0 || std::isnan(dsm.z_m.data[i])) continue;
        ground.push_back(dsm.z_m.data[i]);
      }
    fh.ground_cells = static_cast<int>(ground.size());
    if (fh.partly_outside) ++run.partly_outside;
    if (fh.roof_cells >= options.min_roof_cells)
      fh.roof_z_m = Percentile(roof[f], options.roof_percentile);
    if (fh.ground_cells >= options.min_ground_cells)
      fh.ground_z_m = Percentile(ground, options.ground_percentile);
    if (fh.roof_cells < options.min_roof_cells) {
      fh.status = "too_few_roof_cells";
      ++run.too_few_roof_cells;
    } else if (fh.ground_cells < options.min_ground_cells) {
      fh.status = "too_few_ground_cells";
      ++run.too_few_ground_cells;
    } else {
      fh.status = "measured";
      fh.measured = true;
      fh.height_m = fh.roof_z_m - fh.ground_z_m;
      ++run.measured;
    }
  }
  run.total_s = start.ElapsedS();
  return run;
}

std::vector<GeoFootprint> FootprintsWithDsmHeights(const std::vector<GeoFootprint>& footprints,
                                                   const DsmHeightsRun& run) {
  std::vector<GeoFootprint> out = footprints;
  for (size_t f = 0; f < out.size(); ++f) {
    GeoFootprint& g = out[f];
    const DsmFeatureHeight& fh = run.features[f];
    SetHeightSource(&g, "dsm", fh.status);
    g.properties["dsm_roof_cells"] = fh.roof_cells;
    g.properties["dsm_ground_cells"] = fh.ground_cells;
    g.properties["dsm_nodata_cells"] = fh.nodata_cells;
    g.properties["dsm_partly_outside"] = fh.partly_outside;
    g.properties.erase("dsm_roof_z_m");
    g.properties.erase("dsm_ground_z_m");
    if (fh.measured) {
      g.height_m = fh.height_m;
      g.properties["dsm_roof_z_m"] = fh.roof_z_m;
      g.properties["dsm_ground_z_m"] = fh.ground_z_m;
    } else {
      g.height_m.reset();
    }
  }
  return out;
}

Json DsmFeatureHeightsJson(const DsmHeightsRun& run) {
  Json arr = Json::array();
  for (const DsmFeatureHeight& fh : run.features) {
    Json j{{"feature", fh.feature},
           {"status", fh.status},
           {"roof_cells", fh.roof_cells},
           {"ground_cells", fh.ground_cells},
           {"nodata_cells", fh.nodata_cells},
           {"partly_outside_dsm", fh.partly_outside}};
    if (fh.measured) {
      j["height_m"] = fh.height_m;
      j["roof_z_m"] = fh.roof_z_m;
      j["ground_z_m"] = fh.ground_z_m;
    }
    arr.push_back(std::move(j));
  }
  return arr;
}

ImageRgb8 RenderDsmPicture(const Dsm& dsm, const DsmHeightsRun& run, int max_side_px) {
  const int W = dsm.z_m.width, H = dsm.z_m.height;
  const int step = std::max(1, (std::max(W, H) + max_side_px - 1) / std::max(1, max_side_px));
  const int w = (W + step - 1) / step, h = (H + step - 1) / step;
  ImageRgb8 img(w, h);
  double max_height = 0;
  for (const DsmFeatureHeight& fh : run.features)
    if (fh.measured) max_height = std::max(max_height, fh.height_m);
  const double cell = run.cell_m > 0 ? run.cell_m * step : dsm.georef.PixelSize() * step;
  const auto z_at = [&](int c, int r) {
    c = std::clamp(c, 0, W - 1);
    r = std::clamp(r, 0, H - 1);
    return dsm.z_m.At(c, r);
  };
  // Hillshade, light from the north-west at 45 degrees.
  const double az = 315.0 * M_PI / 180.0, el = 45.0 * M_PI / 180.0;
  const Eigen::Vector3d light(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el),
                              std::sin(el));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int c = x * step, r = y * step;
      uint8_t* px = img.At(x, y);
      const float z = dsm.z_m.At(c, r);
      if (std::isnan(z)) {
        px[0] = px[1] = 0;
        px[2] = 60;
        continue;
      }
      float zl = z_at(c - step, r), zr = z_at(c + step, r), zu = z_at(c, r - step),
            zd = z_at(c, r + step);
      if (std::isnan(zl)) zl = z;
      if (std::isnan(zr)) zr = z;
      if (std::isnan(zu)) zu = z;
      if (std::isnan(zd)) zd = z;
      const Eigen::Vector3d n =
          Eigen::Vector3d(-(zr - zl) / (2 * cell), (zu - zd) / (2 * cell), 1.0).normalized();
      const double shade = std::clamp(0.2 + 0.8 * std::max(0.0, n.dot(light)), 0.0, 1.0);
      const int32_t f = run.cell_feature[static_cast<size_t>(r) * W + c];
      uint8_t rgb[3] = {200, 200, 200};
      if (f >= 0) {
        const DsmFeatureHeight& fh = run.features[f];
        if (fh.measured) Colormap(max_height > 0 ? fh.height_m / max_height : 0, rgb);
        else rgb[0] = 230, rgb[1] = 30, rgb[2] = 30;
      }
      for (int k = 0; k < 3; ++k)
        px[k] = static_cast<uint8_t>(std::lround(rgb[k] * (f >= 0 ? 0.5 + 0.5 * shade : shade)));
    }
  return img;
}

}  // namespace offsite
