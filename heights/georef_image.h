// Georeferenced images: the affine map between pixel positions and a CRS, read from GeoTIFF
// tags (libgeotiff), an ESRI world file (.tfw/.pgw/.wld) or a small JSON file, and written
// back as a world file and JSON; map projections between CRSs through PROJ.
//
// Pixel convention: continuous positions (col, row) with (0, 0) at the upper-left corner of
// the upper-left pixel and pixel (i, j) covering [i, i + 1) x [j, j + 1); its centre is
// (i + 0.5, j + 0.5). A world file names the centre of the upper-left pixel; a GeoTIFF
// tie point names its corner (PixelIsArea) or its centre (PixelIsPoint): both are converted.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>

#include "core/image.h"
#include "core/json_io.h"
#include "core/polygon.h"

namespace offsite {

struct Georef {
  // crs = A * (col, row) + t; for a north-up image A = [[px, 0], [0, -py]].
  Eigen::Matrix2d pixel_to_crs = Eigen::Matrix2d::Identity();
  Vec2 origin = Vec2::Zero();  // CRS coordinates of pixel position (0, 0), the UL corner
  std::string crs;             // "EPSG:32616", a PROJ string, or "" (same frame as the vectors)

  Vec2 PixelToCrs(const Vec2& px) const { return origin + pixel_to_crs * px; }
  Vec2 CrsToPixel(const Vec2& crs_xy) const;
  // Mean ground size of a pixel, CRS units (metres for projected CRSs).
  double PixelSize() const;
  bool valid() const;

  // North-up georef: UL corner (x0, y0), square or rectangular pixels.
  static Georef NorthUp(const Vec2& upper_left, double pixel_size_x, double pixel_size_y,
                        std::string crs);
};

// {"format_version": 1, "crs": "...", "upper_left": [x, y], "pixel_size": [sx, sy],
//  "rotation": [rx, ry] (optional, world-file terms B and D)}; unknown keys are errors.
Georef ReadGeorefJson(const std::string& path);
void WriteGeorefJson(const std::string& path, const Georef& georef);
Json GeorefToJson(const Georef& georef);

// Six-line world file (A, D, B, E, C, F); `crs` is recorded as given (a world file has none).
Georef ReadWorldFile(const std::string& path, const std::string& crs);
void WriteWorldFile(const std::string& path, const Georef& georef);

// GeoTIFF tags: ModelTiepoint + ModelPixelScale or ModelTransformation, the raster type
// and the projected (or geographic) EPSG code. Throws naming the file when it is not a TIFF
// or has no georeferencing.
Georef ReadGeoTiffGeoref(const std::string& path);
// True when the file is a TIFF carrying GeoTIFF georeferencing tags.
bool HasGeoTiffGeoref(const std::string& path);

// An image with its original sample values as float (1 or 3 channels, RGB order), from
// PNG/JPEG/TIFF (8 or 16 bit) through OpenCV. Throws naming the file when unreadable.
struct RasterImage {
  ImageF32 pixels;
  int bits_per_sample = 8;
  std::string path;
};
RasterImage ReadRasterImage(const std::string& path);

// Point transformation between two CRSs (PROJ, axis order normalised to x/east, y/north,
// lon/lat for geographic CRSs). Identity when both names are equal. Throws naming both.
class CrsTransform {
 public:
  CrsTransform(const std::string& from_crs, const std::string& to_crs);
  ~CrsTransform();
  CrsTransform(const CrsTransform&) = delete;
  CrsTransform& operator=(const CrsTransform&) = delete;
  Vec2 Apply(const Vec2& p) const;  // throws when PROJ cannot transform p
  bool identity() const { return impl_ == nullptr; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Angle (degrees, clockwise) from the image's "up" (decreasing row) to true north at
// pixel position `px`: add it to a true azimuth to get an image azimuth. 0 for images
// without a CRS; includes the projection's grid convergence (about 1.4 deg in Atlanta,
// UTM 16N) and any rotation of the georef.
double TrueNorthToImageUpDeg(const Georef& georef, const Vec2& px);

// The direction (unit, pixel units: +x = right, +y = down) of a compass azimuth (degrees
// clockwise from true north) at pixel position px.
Vec2 AzimuthToPixelDirection(const Georef& georef, const Vec2& px, double azimuth_deg);
// Ground metres covered by one pixel along a compass azimuth at pixel px (CRS units for a
// georef without CRS).
double GroundMetresPerPixel(const Georef& georef, const Vec2& px, double azimuth_deg);
// The inverse: the compass azimuth of a pixel-frame direction.
double PixelDirectionToAzimuth(const Georef& georef, const Vec2& px, const Vec2& dir);

}  // namespace offsite
