// GeoTIFF georeferencing through libtiff / libgeotiff (kept apart from OpenCV, whose
// int64 typedef collides with libtiff's deprecated one).
#include <fmt/format.h>
#include <geotiff/geotiffio.h>
#include <geotiff/xtiffio.h>

#include <cstdarg>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "heights/georef_image.h"

namespace offsite {

// ---------------------------------------------------------------------------------------
// GeoTIFF

namespace {

struct TiffCloser {
  TIFF* tif = nullptr;
  GTIF* gtif = nullptr;
  ~TiffCloser() {
    if (gtif) GTIFFree(gtif);
    if (tif) XTIFFClose(tif);
  }
};

// libtiff prints warnings for unknown private tags; keep them off stderr.
void SilentTiffHandler(const char*, const char*, va_list) {}

bool IsTiffFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[4] = {0, 0, 0, 0};
  f.read(magic, 4);
  return f.gcount() == 4 && ((magic[0] == 'I' && magic[1] == 'I' && magic[2] == 42) ||
                             (magic[0] == 'M' && magic[1] == 'M' && magic[3] == 42));
}

}  // namespace

bool HasGeoTiffGeoref(const std::string& path) {
  if (!IsTiffFile(path)) return false;
  TIFFErrorHandler old_warn = TIFFSetWarningHandler(SilentTiffHandler);
  TiffCloser c;
  c.tif = XTIFFOpen(path.c_str(), "r");
  TIFFSetWarningHandler(old_warn);
  if (!c.tif) return false;
  uint16_t count = 0;
  double* data = nullptr;
  return TIFFGetField(c.tif, TIFFTAG_GEOTIEPOINTS, &count, &data) ||
         TIFFGetField(c.tif, TIFFTAG_GEOTRANSMATRIX, &count, &data);
}

Georef ReadGeoTiffGeoref(const std::string& path) {
  OFFSITE_REQUIRE(FileExists(path), "{}: no such file", path);
  OFFSITE_REQUIRE(IsTiffFile(path), "{}: not a TIFF file (no GeoTIFF tags to read)", path);
  TIFFErrorHandler old_warn = TIFFSetWarningHandler(SilentTiffHandler);
  TiffCloser c;
  c.tif = XTIFFOpen(path.c_str(), "r");
  TIFFSetWarningHandler(old_warn);
  OFFSITE_REQUIRE(c.tif != nullptr, "{}: libtiff cannot open this TIFF", path);
  c.gtif = GTIFNew(c.tif);
  OFFSITE_REQUIRE(c.gtif != nullptr, "{}: libgeotiff cannot read the GeoKey directory", path);

  unsigned short raster_type = RasterPixelIsArea;
  GTIFKeyGet(c.gtif, GTRasterTypeGeoKey, &raster_type, 0, 1);
  unsigned short pcs = 0, gcs = 0, model = 0;
  GTIFKeyGet(c.gtif, GTModelTypeGeoKey, &model, 0, 1);
  GTIFKeyGet(c.gtif, ProjectedCSTypeGeoKey, &pcs, 0, 1);
  GTIFKeyGet(c.gtif, GeographicTypeGeoKey, &gcs, 0, 1);

  Georef g;
  if (model == ModelTypeProjected && pcs > 0 && pcs != KvUserDefined) {
    g.crs = fmt::format("EPSG:{}", pcs);
  } else if (model == ModelTypeGeographic && gcs > 0 && gcs != KvUserDefined) {
    g.crs = fmt::format("EPSG:{}", gcs);
  } else if (pcs > 0 && pcs != KvUserDefined) {
    g.crs = fmt::format("EPSG:{}", pcs);
  }

  uint16_t count = 0;
  double* data = nullptr;
  if (TIFFGetField(c.tif, TIFFTAG_GEOTRANSMATRIX, &count, &data) && count >= 16) {
    // 4x4 row-major: x = m0 * I + m1 * J + m3, y = m4 * I + m5 * J + m7.
    g.pixel_to_crs << data[0], data[1], data[4], data[5];
    g.origin = Vec2(data[3], data[7]);
  } else {
    double* tie = nullptr;
    uint16_t tie_count = 0;
    OFFSITE_REQUIRE(TIFFGetField(c.tif, TIFFTAG_GEOTIEPOINTS, &tie_count, &tie) && tie_count >= 6,
                    "{}: no GeoTIFF georeferencing (neither ModelTransformation nor "
                    "ModelTiepoint); pass --georef or --world-file",
                    path);
    OFFSITE_REQUIRE(TIFFGetField(c.tif, TIFFTAG_GEOPIXELSCALE, &count, &data) && count >= 2,
                    "{}: a ModelTiepoint without ModelPixelScale; pass --georef or --world-file",
                    path);
    if (tie_count > 6) {
      throw Error(fmt::format("{}: {} tie points (a warped image); only one tie point with a pixel "
                              "scale is supported; pass --georef or --world-file",
                              path, tie_count / 6));
    }
    g.pixel_to_crs << data[0], 0, 0, -data[1];
    // Tie point (I, J) -> (X, Y).
    g.origin = Vec2(tie[3], tie[4]) - g.pixel_to_crs * Vec2(tie[0], tie[1]);
  }
  // PixelIsPoint: raster coordinates name pixel centres, i.e. our (i + 0.5, j + 0.5).
  if (raster_type == RasterPixelIsPoint) g.origin -= g.pixel_to_crs * Vec2(0.5, 0.5);
  OFFSITE_REQUIRE(g.valid(), "{}: degenerate GeoTIFF georeferencing", path);
  return g;
}

}  // namespace offsite
