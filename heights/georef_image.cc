#include "heights/georef_image.h"

#include <Eigen/LU>
#include <fmt/format.h>
#include <proj.h>

#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace offsite {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

// ---------------------------------------------------------------------------------------
// Georef

Vec2 Georef::CrsToPixel(const Vec2& crs_xy) const {
  return pixel_to_crs.inverse() * (crs_xy - origin);
}

double Georef::PixelSize() const { return std::sqrt(std::abs(pixel_to_crs.determinant())); }

bool Georef::valid() const {
  return pixel_to_crs.allFinite() && origin.allFinite() &&
         std::abs(pixel_to_crs.determinant()) > 1e-30;
}

Georef Georef::NorthUp(const Vec2& upper_left, double pixel_size_x, double pixel_size_y,
                       std::string crs) {
  Georef g;
  g.origin = upper_left;
  g.pixel_to_crs << pixel_size_x, 0, 0, -pixel_size_y;
  g.crs = std::move(crs);
  return g;
}

Json GeorefToJson(const Georef& g) {
  Json j = Provenance(1);
  j["crs"] = g.crs;
  j["upper_left"] = {g.origin.x(), g.origin.y()};
  // World-file terms: A = x size, E = -(y size) for north up; B, D rotation.
  j["pixel_size"] = {g.pixel_to_crs(0, 0), -g.pixel_to_crs(1, 1)};
  if (g.pixel_to_crs(0, 1) != 0 || g.pixel_to_crs(1, 0) != 0)
    j["rotation"] = {g.pixel_to_crs(0, 1), g.pixel_to_crs(1, 0)};
  return j;
}

void WriteGeorefJson(const std::string& path, const Georef& g) { WriteJsonFile(path, GeorefToJson(g)); }

Georef ReadGeorefJson(const std::string& path) {
  const Json j = ReadJsonFile(path);
  OFFSITE_REQUIRE(j.is_object(), "{}: a georef JSON must be an object", path);
  StrictJson r(j, path);
  int version = 0;
  std::string revision;
  r.Require("format_version", &version);
  r.Get("offsite_revision", &revision);
  if (r.Has("git_revision")) r.Raw("git_revision");
  OFFSITE_REQUIRE(version == 1, "{}: unsupported format_version {}", path, version);
  Georef g;
  std::vector<double> ul, size, rot;
  r.Get("crs", &g.crs);
  r.Require("upper_left", &ul);
  r.Require("pixel_size", &size);
  r.Get("rotation", &rot);
  r.Finish();
  OFFSITE_REQUIRE(ul.size() == 2 && size.size() == 2,
                  "{}: upper_left and pixel_size must have two numbers each", path);
  OFFSITE_REQUIRE(rot.empty() || rot.size() == 2, "{}: rotation must have two numbers", path);
  OFFSITE_REQUIRE(std::isfinite(size[0]) && std::isfinite(size[1]) && size[0] > 0 && size[1] > 0,
                  "{}: pixel_size must be positive (x east, y south per row)", path);
  g.origin = Vec2(ul[0], ul[1]);
  g.pixel_to_crs << size[0], rot.empty() ? 0.0 : rot[0], rot.empty() ? 0.0 : rot[1], -size[1];
  OFFSITE_REQUIRE(g.valid(), "{}: degenerate georeferencing", path);
  return g;
}

void WriteWorldFile(const std::string& path, const Georef& g) {
  // The world file names the centre of the upper-left pixel.
  const Vec2 centre = g.PixelToCrs(Vec2(0.5, 0.5));
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << fmt::format("{:.10f}\n{:.10f}\n{:.10f}\n{:.10f}\n{:.10f}\n{:.10f}\n",
                       g.pixel_to_crs(0, 0), g.pixel_to_crs(1, 0), g.pixel_to_crs(0, 1),
                       g.pixel_to_crs(1, 1), centre.x(), centre.y());
  });
}

Georef ReadWorldFile(const std::string& path, const std::string& crs) {
  std::istringstream in(ReadFileToString(path));
  double v[6];
  for (int i = 0; i < 6; ++i) {
    OFFSITE_REQUIRE(static_cast<bool>(in >> v[i]) && std::isfinite(v[i]),
                    "{}: a world file needs six numbers (A D B E C F); line {} is not one", path,
                    i + 1);
  }
  std::string extra;
  OFFSITE_REQUIRE(!(in >> extra), "{}: unexpected text after the six world-file numbers: '{}'",
                  path, extra);
  Georef g;
  g.pixel_to_crs << v[0], v[2], v[1], v[3];
  g.crs = crs;
  OFFSITE_REQUIRE(g.valid(), "{}: degenerate world file (zero pixel size)", path);
  g.origin = Vec2(v[4], v[5]) - g.pixel_to_crs * Vec2(0.5, 0.5);
  return g;
}

// ---------------------------------------------------------------------------------------
// Images

RasterImage ReadRasterImage(const std::string& path) {
  OFFSITE_REQUIRE(FileExists(path), "{}: no such image file", path);
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  OFFSITE_REQUIRE(!m.empty(), "{}: OpenCV cannot read this image (corrupt or unsupported format)",
                  path);
  OFFSITE_REQUIRE(m.channels() == 1 || m.channels() == 3 || m.channels() == 4,
                  "{}: {} channels; expected 1 (panchromatic), 3 (RGB) or 4 (RGBA)", path,
                  m.channels());
  RasterImage out;
  out.path = path;
  switch (m.depth()) {
    case CV_8U: out.bits_per_sample = 8; break;
    case CV_16U: out.bits_per_sample = 16; break;
    case CV_16S: out.bits_per_sample = 16; break;
    case CV_32F: out.bits_per_sample = 32; break;
    default:
      throw Error(fmt::format("{}: unsupported sample type (OpenCV depth {})", path, m.depth()));
  }
  const int channels = m.channels() == 1 ? 1 : 3;
  out.pixels = ImageF32(m.cols, m.rows, channels);
  cv::Mat f;
  m.convertTo(f, CV_MAKETYPE(CV_32F, m.channels()));
  for (int y = 0; y < m.rows; ++y) {
    const float* row = f.ptr<float>(y);
    for (int x = 0; x < m.cols; ++x) {
      if (channels == 1) {
        out.pixels.At(x, y) = row[x];
      } else {
        const float* p = row + x * m.channels();  // OpenCV stores BGR(A)
        out.pixels.At(x, y, 0) = p[2];
        out.pixels.At(x, y, 1) = p[1];
        out.pixels.At(x, y, 2) = p[0];
      }
    }
  }
  for (float v : out.pixels.data)
    OFFSITE_REQUIRE(std::isfinite(v), "{}: the image holds NaN or infinite samples", path);
  return out;
}

// ---------------------------------------------------------------------------------------
// CRS transforms

struct CrsTransform::Impl {
  PJ_CONTEXT* ctx = nullptr;
  PJ* pj = nullptr;
  std::string from, to;
  ~Impl() {
    if (pj) proj_destroy(pj);
    if (ctx) proj_context_destroy(ctx);
  }
};

CrsTransform::CrsTransform(const std::string& from_crs, const std::string& to_crs) {
  if (from_crs == to_crs) return;
  OFFSITE_REQUIRE(!from_crs.empty() && !to_crs.empty(),
                  "cannot relate a frame without a CRS to '{}': give both the same CRS",
                  from_crs.empty() ? to_crs : from_crs);
  impl_ = std::make_unique<Impl>();
  impl_->from = from_crs;
  impl_->to = to_crs;
  impl_->ctx = proj_context_create();
  proj_log_level(impl_->ctx, PJ_LOG_NONE);
  PJ* raw = proj_create_crs_to_crs(impl_->ctx, from_crs.c_str(), to_crs.c_str(), nullptr);
  OFFSITE_REQUIRE(raw != nullptr, "PROJ cannot transform from '{}' to '{}'", from_crs, to_crs);
  impl_->pj = proj_normalize_for_visualization(impl_->ctx, raw);
  proj_destroy(raw);
  OFFSITE_REQUIRE(impl_->pj != nullptr, "PROJ cannot normalise the transform '{}' -> '{}'",
                  from_crs, to_crs);
}

CrsTransform::~CrsTransform() = default;

Vec2 CrsTransform::Apply(const Vec2& p) const {
  if (!impl_) return p;
  PJ_COORD c = proj_coord(p.x(), p.y(), 0, 0);
  PJ_COORD r = proj_trans(impl_->pj, PJ_FWD, c);
  OFFSITE_REQUIRE(std::isfinite(r.xy.x) && std::isfinite(r.xy.y),
                  "PROJ could not transform ({}, {}) from '{}' to '{}'", p.x(), p.y(), impl_->from,
                  impl_->to);
  return Vec2(r.xy.x, r.xy.y);
}

// ---------------------------------------------------------------------------------------
// Azimuths in the image frame

namespace {
// PROJ transforms between a CRS and lon/lat, made once per thread and CRS (creating one
// reads PROJ's database, which takes tens of milliseconds).
struct LonLatTransforms {
  std::unique_ptr<CrsTransform> to_ll, from_ll;
};
const LonLatTransforms& LonLatFor(const std::string& crs) {
  thread_local std::map<std::string, LonLatTransforms> cache;
  auto it = cache.find(crs);
  if (it == cache.end()) {
    LonLatTransforms t;
    t.to_ll = std::make_unique<CrsTransform>(crs, "OGC:CRS84");
    t.from_ll = std::make_unique<CrsTransform>("OGC:CRS84", crs);
    it = cache.emplace(crs, std::move(t)).first;
  }
  return it->second;
}

// Pixel displacement of a step of step_m metres along a compass azimuth at pixel px.
Vec2 PixelStep(const Georef& georef, const Vec2& px, double azimuth_deg, double step_m) {
  const double az = azimuth_deg * kPi / 180.0;
  Vec2 crs_step = step_m * Vec2(std::sin(az), std::cos(az));  // a local metric CRS: y north
  if (!georef.crs.empty()) {
    // Step along the azimuth on the WGS84 ellipsoid's tangent plane (meridional radius M,
    // prime-vertical radius N), through lon/lat.
    const LonLatTransforms& t = LonLatFor(georef.crs);
    const Vec2 p_crs = georef.PixelToCrs(px);
    const Vec2 ll = t.to_ll->Apply(p_crs);
    const double a = 6378137.0, e2 = 6.69437999014e-3;
    const double sphi = std::sin(ll.y() * kPi / 180.0), cphi = std::cos(ll.y() * kPi / 180.0);
    const double w = 1.0 - e2 * sphi * sphi;
    const double m = a * (1 - e2) / (w * std::sqrt(w)), n = a / std::sqrt(w);
    const double dlat = step_m * std::cos(az) / m * 180.0 / kPi;
    const double dlon = step_m * std::sin(az) / (n * cphi) * 180.0 / kPi;
    crs_step = t.from_ll->Apply(ll + Vec2(dlon, dlat)) - p_crs;
  }
  const Vec2 d = georef.pixel_to_crs.inverse() * crs_step;
  OFFSITE_REQUIRE(d.norm() > 0 && d.allFinite(), "azimuth {} deg has no image direction",
                  azimuth_deg);
  return d;
}
}  // namespace

Vec2 AzimuthToPixelDirection(const Georef& georef, const Vec2& px, double azimuth_deg) {
  return PixelStep(georef, px, azimuth_deg, 10.0).normalized();
}

double GroundMetresPerPixel(const Georef& georef, const Vec2& px, double azimuth_deg) {
  return 10.0 / PixelStep(georef, px, azimuth_deg, 10.0).norm();
}

double TrueNorthToImageUpDeg(const Georef& georef, const Vec2& px) {
  const Vec2 d = AzimuthToPixelDirection(georef, px, 0.0);  // true north in pixels
  // Image azimuth of that direction (clockwise from up = -y).
  return std::atan2(d.x(), -d.y()) * 180.0 / kPi;
}

double PixelDirectionToAzimuth(const Georef& georef, const Vec2& px, const Vec2& dir) {
  // Solve dir = a * north + b * east in pixels (a conformal map keeps angles locally).
  const Vec2 north = AzimuthToPixelDirection(georef, px, 0.0);
  const Vec2 east = AzimuthToPixelDirection(georef, px, 90.0);
  Eigen::Matrix2d basis;
  basis.col(0) = north;
  basis.col(1) = east;
  const Vec2 ab = basis.inverse() * dir;
  double az = std::atan2(ab.y(), ab.x()) * 180.0 / kPi;
  if (az < 0) az += 360.0;
  return az;
}

}  // namespace offsite
