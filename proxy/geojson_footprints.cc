#include "proxy/geojson_footprints.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>
#include <ogr_api.h>
#include <ogr_srs_api.h>
#include <proj.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/stopwatch.h"
#include "proxy/footprint_extract.h"
#include "proxy/gdal_support.h"

namespace offsite {

// The tallest building stands 828 m; a footprint's height above this is a unit or data error.
constexpr double kMaxBuildingHeight_m = 1000;

// ------------------------------------------------------------------ options

bool GeoJsonOptions::Check() const {
  return !height_property.empty() && std::isfinite(storey_height_m) && storey_height_m > 0 &&
         std::isfinite(default_height_m) && std::isfinite(min_area_m2) && min_area_m2 >= 0 &&
         (detail == "footprints" || detail == "bbox" || detail == "hull") &&
         std::isfinite(height_noise) && height_noise >= 0 && std::isfinite(roi_margin_m) &&
         roi_margin_m >= 0 && std::isfinite(ground_z_m) && std::isfinite(cell_m) && cell_m > 0 &&
         (!origin || origin->allFinite());
}

GeoJsonOptions GeoJsonOptions::FromJson(const Json& j, const std::string& context,
                                        const GeoJsonOptions& defaults) {
  OFFSITE_REQUIRE(j.is_object(), "{}: GeoJSON options must be a JSON object", context);
  const GeoJsonOptions o = ReadFields(j, context, defaults);
  OFFSITE_REQUIRE(o.Check(), "{}: {}", context,
                  OptionsProblem(o,
                                 "detail must be footprints|bbox|hull; storey height and cell "
                                 "size > 0; areas, margins and noise >= 0"));
  return o;
}

Json GeoJsonOptions::ToJson() const { return WriteFields(*this); }

// ------------------------------------------------------------------ frame

struct GeoFrame::Impl {
  PJ_CONTEXT* ctx = nullptr;
  PJ* input_to_local = nullptr;   // geographic input only
  PJ* local_to_lonlat = nullptr;  // local (or projected input) -> CRS84
  std::string crs;
  std::string local_def;
  Vec2 origin = Vec2::Zero();
  bool geographic = false;
  ~Impl() {
    if (input_to_local) proj_destroy(input_to_local);
    if (local_to_lonlat) proj_destroy(local_to_lonlat);
    if (ctx) proj_context_destroy(ctx);
  }
};

namespace {

std::string ProjError(PJ_CONTEXT* ctx) {
  const int e = proj_context_errno(ctx);
  const char* s = proj_context_errno_string(ctx, e);
  return s ? s : "unknown PROJ error";
}

// A crs-to-crs transformation with x = easting / longitude, y = northing / latitude.
PJ* MakeTransform(PJ_CONTEXT* ctx, const std::string& from, const std::string& to) {
  PJ* raw = proj_create_crs_to_crs(ctx, from.c_str(), to.c_str(), nullptr);
  if (!raw) throw Error(fmt::format("PROJ cannot transform \"{}\" to \"{}\": {}", from, to, ProjError(ctx)));
  PJ* norm = proj_normalize_for_visualization(ctx, raw);
  proj_destroy(raw);
  if (!norm) throw Error(fmt::format("PROJ cannot normalise \"{}\" -> \"{}\": {}", from, to, ProjError(ctx)));
  return norm;
}

Vec2 Apply(PJ* p, PJ_DIRECTION dir, const Vec2& v) {
  PJ_COORD c = proj_coord(v.x(), v.y(), 0, 0);
  const PJ_COORD r = proj_trans(p, dir, c);
  return Vec2(r.xy.x, r.xy.y);
}

}  // namespace

std::string CrsAsEsriWkt(const std::string& crs) {
  PJ_CONTEXT* ctx = proj_context_create();
  proj_log_level(ctx, PJ_LOG_NONE);
  PJ* obj = proj_create(ctx, crs.c_str());
  const char* wkt = obj ? proj_as_wkt(ctx, obj, PJ_WKT1_ESRI, nullptr) : nullptr;
  const std::string text = wkt ? wkt : "";
  const std::string error = text.empty() ? ProjError(ctx) : "";
  if (obj) proj_destroy(obj);
  proj_context_destroy(ctx);
  if (text.empty()) throw Error(fmt::format("CRS \"{}\" has no ESRI WKT form: {}", crs, error));
  return text;
}

GeoFrame GeoFrame::Make(const std::string& crs, const Vec2& origin) {
  OFFSITE_REQUIRE(origin.allFinite(), "GeoFrame: origin is not finite");
  auto impl = std::make_shared<Impl>();
  impl->ctx = proj_context_create();
  proj_log_level(impl->ctx, PJ_LOG_NONE);
  impl->crs = crs;
  impl->origin = origin;
  PJ* obj = proj_create(impl->ctx, crs.c_str());
  if (!obj) throw Error(fmt::format("unknown CRS \"{}\": {}", crs, ProjError(impl->ctx)));
  const PJ_TYPE type = proj_get_type(obj);
  proj_destroy(obj);
  impl->geographic = type == PJ_TYPE_GEOGRAPHIC_CRS || type == PJ_TYPE_GEOGRAPHIC_2D_CRS ||
                     type == PJ_TYPE_GEOGRAPHIC_3D_CRS;
  OFFSITE_REQUIRE(impl->geographic || type == PJ_TYPE_PROJECTED_CRS ||
                      type == PJ_TYPE_COMPOUND_CRS || type == PJ_TYPE_BOUND_CRS,
                  "CRS \"{}\" is neither geographic (lon/lat) nor projected", crs);
  if (impl->geographic) {
    OFFSITE_REQUIRE(std::abs(origin.y()) < 89.0 && std::abs(origin.x()) <= 360.0,
                    "GeoFrame: origin ({}, {}) is not a lon/lat position", origin.x(), origin.y());
    impl->local_def = fmt::format(
        "+proj=tmerc +lat_0={:.10f} +lon_0={:.10f} +k=1 +x_0=0 +y_0=0 +datum=WGS84 +units=m "
        "+type=crs",
        origin.y(), origin.x());
    impl->input_to_local = MakeTransform(impl->ctx, crs, impl->local_def);
    impl->local_to_lonlat = MakeTransform(impl->ctx, impl->local_def, "OGC:CRS84");
  } else {
    impl->local_def = fmt::format("{} shifted by ({:.4f}, {:.4f})", crs, origin.x(), origin.y());
    impl->local_to_lonlat = MakeTransform(impl->ctx, crs, "OGC:CRS84");
  }
  GeoFrame f;
  f.impl_ = std::move(impl);
  return f;
}

Vec2 GeoFrame::FromInput(const Vec2& input) const {
  OFFSITE_CHECK(impl_, "GeoFrame not set");
  if (impl_->geographic) return Apply(impl_->input_to_local, PJ_FWD, input);
  return input - impl_->origin;
}

Vec2 GeoFrame::ToInput(const Vec2& local) const {
  OFFSITE_CHECK(impl_, "GeoFrame not set");
  if (impl_->geographic) return Apply(impl_->input_to_local, PJ_INV, local);
  return local + impl_->origin;
}

Vec2 GeoFrame::ToLonLat(const Vec2& local) const {
  OFFSITE_CHECK(impl_, "GeoFrame not set");
  return Apply(impl_->local_to_lonlat, PJ_FWD, impl_->geographic ? local : local + impl_->origin);
}

Vec2 GeoFrame::FromLonLat(const Vec2& lon_lat_deg) const {
  OFFSITE_CHECK(impl_, "GeoFrame not set");
  const Vec2 p = Apply(impl_->local_to_lonlat, PJ_INV, lon_lat_deg);
  return impl_->geographic ? p : p - impl_->origin;
}

bool GeoFrame::geographic() const { return impl_ && impl_->geographic; }
const std::string& GeoFrame::crs() const {
  static const std::string empty;
  return impl_ ? impl_->crs : empty;
}
Vec2 GeoFrame::origin() const { return impl_ ? impl_->origin : Vec2::Zero(); }
std::string GeoFrame::local_definition() const { return impl_ ? impl_->local_def : ""; }

// ------------------------------------------------------------------ reading

namespace {

// "urn:ogc:def:crs:EPSG::32616" and friends are understood by PROJ as they are.
std::string FileCrs(const Json& doc, const std::string& path) {
  if (!doc.contains("crs") || doc["crs"].is_null()) return "";
  const Json& c = doc["crs"];
  OFFSITE_REQUIRE(c.is_object() && c.contains("properties") && c["properties"].is_object() &&
                      c["properties"].contains("name") && c["properties"]["name"].is_string(),
                  "{}: unsupported \"crs\" member (expected {{\"type\": \"name\", "
                  "\"properties\": {{\"name\": ...}}}})",
                  path);
  return c["properties"]["name"].get<std::string>();
}

struct RawPolygon {
  std::vector<Ring> rings;  // input CRS, ring 0 outer; closing point removed
  bool closed_ring = false; // a ring did not repeat its first point (closed here)
};

struct RawFeature {
  int index = -1;
  Json properties;
  std::vector<RawPolygon> polygons;
};

void Note(GeoJsonReadStats* st, const std::string& msg) {
  if (st->messages.size() < 20) st->messages.push_back(msg);
}

// Adds ring k (positions in the input CRS) to a polygon: the repeated closing position is
// removed; a ring of 3 or more positions that does not repeat its first is closed, counted.
void AddRing(Ring r, int feature, size_t k, RawPolygon* out, GeoJsonReadStats* st) {
  if (r.size() >= 2 && r.front() == r.back()) {
    r.pop_back();
  } else if (r.size() >= 3) {
    out->closed_ring = true;
    ++st->closed_rings;
    Note(st, fmt::format("feature {}: ring {} was not closed (closed)", feature, k));
  }
  out->rings.push_back(std::move(r));
}

// Parses one polygon's coordinate array; false (with a message) when it is malformed.
bool ParsePolygon(const Json& coords, int feature, RawPolygon* out, GeoJsonReadStats* st) {
  if (!coords.is_array() || coords.empty()) {
    Note(st, fmt::format("feature {}: polygon without rings", feature));
    return false;
  }
  for (size_t k = 0; k < coords.size(); ++k) {
    const Json& ring = coords[k];
    Ring r;
    bool bad = !ring.is_array();
    if (!bad) {
      for (const Json& p : ring) {
        if (!p.is_array() || p.size() < 2 || !p[0].is_number() || !p[1].is_number()) {
          bad = true;
          break;
        }
        const Vec2 v(p[0].get<double>(), p[1].get<double>());
        if (!v.allFinite()) {
          bad = true;
          break;
        }
        r.push_back(v);
      }
    }
    if (bad) {
      Note(st, fmt::format("feature {}: ring {} has a malformed or non-finite position", feature, k));
      if (k == 0) return false;
      ++st->skipped_holes;
      continue;
    }
    AddRing(std::move(r), feature, k, out, st);
  }
  return true;
}

// Valid simple polygons from a ring set in local metres: rings with fewer than 3 distinct
// points are skipped, self-intersecting rings are split by non-zero fill, holes subtracted.
std::vector<Polygon> RepairPolygon(const std::vector<Ring>& rings, int feature, double min_area_m2,
                                   bool* repaired, GeoJsonReadStats* st) {
  auto distinct = [](Ring r) {
    Polygon p;
    p.outer = std::move(r);
    Normalize(&p);  // drops repeated points
    return p.outer;
  };
  auto pieces_of = [&](const Ring& r, bool* fixed) -> std::vector<Polygon> {
    if (r.size() < 3) return {};
    if (IsSimple(r)) {
      Polygon p;
      p.outer = r;
      Normalize(&p);
      return {p};
    }
    *fixed = true;
    return RepairRing(r);
  };
  const Ring outer = distinct(rings[0]);
  if (outer.size() < 3) {
    Note(st, fmt::format("feature {}: outer ring with {} distinct points", feature, outer.size()));
    return {};
  }
  bool fixed = false;
  std::vector<Polygon> outers = pieces_of(outer, &fixed);
  if (fixed) Note(st, fmt::format("feature {}: self-intersecting outer ring split into {} part(s)",
                                  feature, outers.size()));
  std::vector<Polygon> holes;
  for (size_t k = 1; k < rings.size(); ++k) {
    const Ring h = distinct(rings[k]);
    bool hole_fixed = false;
    std::vector<Polygon> parts = pieces_of(h, &hole_fixed);
    if (parts.empty()) {
      ++st->skipped_holes;
      Note(st, fmt::format("feature {}: hole {} with {} distinct points skipped", feature, k, h.size()));
      continue;
    }
    // A hole must lie inside its shell (RFC 7946); one that reaches outside it (larger
    // than the shell, say) is a bad hole: dropped, the building kept.
    double inside_m2 = 0, area_m2 = 0;
    for (const Polygon& p : parts) {
      area_m2 += Area(p);
      for (const Polygon& o : outers) inside_m2 += IntersectionArea(o, p);
    }
    if (inside_m2 < (1 - 1e-6) * area_m2) {
      ++st->skipped_holes;
      Note(st, fmt::format("feature {}: hole {} reaches outside the outer ring; skipped", feature, k));
      continue;
    }
    fixed |= hole_fixed;
    for (auto& p : parts) {
      p.holes.clear();
      holes.push_back(std::move(p));
    }
  }
  std::vector<Polygon> out;
  for (const Polygon& o : outers) {
    std::vector<Polygon> cut = holes.empty() ? std::vector<Polygon>{o} : Difference(o, holes);
    for (auto& c : cut) {
      if (Area(c) < min_area_m2) {
        if (fixed || !holes.empty()) ++st->dropped_fragments;
        continue;
      }
      out.push_back(std::move(c));
    }
  }
  if (out.empty()) {
    Note(st, fmt::format("feature {}: no part of at least {} m^2 left", feature, min_area_m2));
  }
  *repaired = fixed;
  return out;
}

std::optional<double> NumberProperty(const Json& props, const std::string& key) {
  if (key.empty() || !props.is_object() || !props.contains(key)) return std::nullopt;
  const Json& v = props[key];
  double d = std::numeric_limits<double>::quiet_NaN();
  if (v.is_number()) {
    d = v.get<double>();
  } else if (v.is_string()) {
    const std::string s = v.get<std::string>();
    char* end = nullptr;
    d = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size()) return std::nullopt;
  }
  if (!std::isfinite(d)) return std::nullopt;
  return d;
}

// A length in metres, >= 0: digits with an optional fraction and an optional unit (m, ft,
// ', feet and inches 40'6"); nullopt for anything else.
std::optional<double> ParseLengthM(const std::string& text) {
  const char* s = text.c_str();
  auto skip_space = [&] {
    while (*s == ' ' || *s == '\t') ++s;
  };
  auto number = [&](double* v) {
    // Digits with an optional fraction only: no sign, exponent, "inf" or "nan".
    const char* b = s;
    while (std::isdigit(static_cast<unsigned char>(*s))) ++s;
    if (*s == '.') {
      ++s;
      while (std::isdigit(static_cast<unsigned char>(*s))) ++s;
    }
    if (s == b || (s == b + 1 && *b == '.')) return false;
    *v = std::strtod(std::string(b, s).c_str(), nullptr);
    return true;
  };
  constexpr double kFoot_m = 0.3048, kInch_m = 0.0254;
  skip_space();
  double v = 0;
  if (!number(&v)) return std::nullopt;
  skip_space();
  const std::string unit(s);
  double m = -1;
  if (unit.empty() || unit == "m" || unit == "metre" || unit == "metres" || unit == "meter" ||
      unit == "meters") {
    m = v;
  } else if (unit == "ft" || unit == "feet" || unit == "foot" || unit == "'") {
    m = v * kFoot_m;
  } else if (unit[0] == '\'') {  // 40'6" : feet and inches
    ++s;
    skip_space();
    double inches = 0;
    if (!number(&inches) || std::string(s) != "\"" || inches >= 12) return std::nullopt;
    m = v * kFoot_m + inches * kInch_m;
  }
  if (!(m >= 0) || !std::isfinite(m)) return std::nullopt;
  return m;
}

// A height-like property: absent (no key, null or ""), a value, or present but unusable.
struct PropertyValue {
  bool present = false;
  std::optional<double> value;  // set when present and usable
};

// `length`: metres (ParseLengthM for text); otherwise a plain number (storeys).
PropertyValue ReadProperty(const Json& props, const std::string& key, bool length) {
  PropertyValue p;
  if (key.empty() || !props.is_object() || !props.contains(key)) return p;
  const Json& v = props[key];
  if (v.is_null() || (v.is_string() && v.get<std::string>().empty())) return p;
  p.present = true;
  if (v.is_string() && length) {
    p.value = ParseLengthM(v.get<std::string>());
  } else if (v.is_number() || v.is_string()) {
    p.value = NumberProperty(props, key);
  }
  return p;
}

// The file's features before the local frame: rings in the input CRS.
struct RawInput {
  std::string crs;         // the file's CRS ("" = none given)
  std::string crs_source;  // where it came from, for messages
  std::vector<RawFeature> features;
};

// A feature's polygon parts, each read by `parse` (false: skipped, counted), into `in`; a
// feature with no part left is skipped and counted.
template <class Part, class Parse>
void AddFeature(RawFeature rf, const std::vector<Part>& parts, Parse parse, RawInput* in,
                GeoJsonReadStats* st) {
  for (const Part& p : parts) {
    ++st->polygons;
    RawPolygon rp;
    if (!parse(p, &rp)) {
      ++st->skipped_polygons;
      continue;
    }
    rf.polygons.push_back(std::move(rp));
  }
  if (rf.polygons.empty()) {
    ++st->skipped_features;
    return;
  }
  in->features.push_back(std::move(rf));
}

RawInput ReadGeoJsonFeatures(const std::string& path, GeoJsonReadStats* st) {
  const Json doc = ReadJsonFile(path);
  OFFSITE_REQUIRE(doc.is_object() && doc.value("type", "") == "FeatureCollection",
                  "{}: not a GeoJSON FeatureCollection", path);
  OFFSITE_REQUIRE(doc.contains("features") && doc["features"].is_array(),
                  "{}: FeatureCollection without a \"features\" array", path);
  RawInput in;
  in.crs = FileCrs(doc, path);
  in.crs_source = "its \"crs\" member";
  const Json& features = doc["features"];
  st->features = static_cast<int>(features.size());
  for (size_t i = 0; i < features.size(); ++i) {
    const int fi = static_cast<int>(i);
    const Json& f = features[i];
    RawFeature rf;
    rf.index = fi;
    rf.properties = f.is_object() && f.contains("properties") && f["properties"].is_object()
                        ? f["properties"]
                        : Json::object();
    const Json* g = f.is_object() && f.contains("geometry") ? &f["geometry"] : nullptr;
    const std::string type = g && g->is_object() ? g->value("type", "") : "";
    if (type != "Polygon" && type != "MultiPolygon") {
      ++st->skipped_features;
      Note(st, fmt::format("feature {}: geometry \"{}\" is not a Polygon or MultiPolygon", fi,
                           type.empty() ? "none" : type));
      continue;
    }
    const Json& coords = g->contains("coordinates") ? (*g)["coordinates"] : Json();
    std::vector<const Json*> parts;
    if (type == "Polygon") {
      parts.push_back(&coords);
    } else if (coords.is_array()) {
      for (const Json& p : coords) parts.push_back(&p);
    }
    AddFeature(
        std::move(rf), parts,
        [&](const Json* p, RawPolygon* rp) { return ParsePolygon(*p, fi, rp, st); }, &in, st);
  }
  return in;
}

// ---- OGR

// OSM's other_tags field, an HSTORE text: "key"=>"value","key2"=>"value2" with \" and \\.
void AddHstoreTags(const std::string& text, Json* props) {
  size_t i = 0;
  auto quoted = [&](std::string* out) {
    while (i < text.size() && text[i] != '"') ++i;
    if (i >= text.size()) return false;
    ++i;
    out->clear();
    for (; i < text.size() && text[i] != '"'; ++i) {
      if (text[i] == '\\' && i + 1 < text.size()) ++i;
      out->push_back(text[i]);
    }
    if (i >= text.size()) return false;
    ++i;
    return true;
  };
  std::string key, value;
  while (quoted(&key)) {
    const size_t arrow = text.find("=>", i);
    if (arrow == std::string::npos) return;
    i = arrow + 2;
    if (!quoted(&value)) return;
    (*props)[key] = value;
  }
}

Json FieldJson(OGRFeatureH f, int i) {
  if (OGR_F_IsFieldNull(f, i)) return nullptr;
  OGRFieldDefnH d = OGR_F_GetFieldDefnRef(f, i);
  switch (OGR_Fld_GetType(d)) {
    case OFTInteger:
      if (OGR_Fld_GetSubType(d) == OFSTBoolean) return OGR_F_GetFieldAsInteger(f, i) != 0;
      return OGR_F_GetFieldAsInteger(f, i);
    case OFTInteger64:
      return static_cast<int64_t>(OGR_F_GetFieldAsInteger64(f, i));
    case OFTReal:
      return OGR_F_GetFieldAsDouble(f, i);
    case OFTString:
      if (OGR_Fld_GetSubType(d) == OFSTJSON) {
        Json j = Json::parse(OGR_F_GetFieldAsString(f, i), nullptr, false);
        if (!j.is_discarded()) return j;
      }
      return OGR_F_GetFieldAsString(f, i);
    case OFTIntegerList: {
      int n = 0;
      const int* v = OGR_F_GetFieldAsIntegerList(f, i, &n);
      return Json(std::vector<int>(v, v + n));
    }
    case OFTRealList: {
      int n = 0;
      const double* v = OGR_F_GetFieldAsDoubleList(f, i, &n);
      return Json(std::vector<double>(v, v + n));
    }
    case OFTStringList: {
      Json a = Json::array();
      for (char** s = OGR_F_GetFieldAsStringList(f, i); s && *s; ++s) a.push_back(*s);
      return a;
    }
    default:
      return OGR_F_GetFieldAsString(f, i);
  }
}

// One OGR polygon (outer ring then holes) in the input CRS; false when it has no usable
// outer ring (empty or a non-finite position).
bool OgrPolygon(OGRGeometryH poly, int feature, RawPolygon* out, GeoJsonReadStats* st) {
  const int n = OGR_G_GetGeometryCount(poly);
  if (n == 0) {
    Note(st, fmt::format("feature {}: polygon without rings", feature));
    return false;
  }
  for (int k = 0; k < n; ++k) {
    OGRGeometryH ring = OGR_G_GetGeometryRef(poly, k);
    Ring r;
    bool bad = false;
    for (int p = 0; p < OGR_G_GetPointCount(ring); ++p) {
      const Vec2 v(OGR_G_GetX(ring, p), OGR_G_GetY(ring, p));
      bad |= !v.allFinite();
      r.push_back(v);
    }
    if (bad) {
      Note(st, fmt::format("feature {}: ring {} has a non-finite position", feature, k));
      if (k == 0) return false;
      ++st->skipped_holes;
      continue;
    }
    AddRing(std::move(r), feature, static_cast<size_t>(k), out, st);
  }
  return true;
}

RawInput ReadOgrFeatures(const std::string& path, GeoJsonReadStats* st) {
  QuietGdal quiet;
  GDALDatasetH ds =
      GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR, nullptr,
                 nullptr, nullptr);
  if (!ds)
    ThrowFileError(
        path, fmt::format("GDAL/OGR cannot open it as vector data ({})", QuietGdal::LastMessage()));
  std::unique_ptr<void, void (*)(void*)> close(ds, [](void* d) { GDALClose(d); });
  OFFSITE_REQUIRE(GDALDatasetGetLayerCount(ds) > 0, "{}: no vector layer (GDAL driver {})", path,
                  GDALGetDriverShortName(GDALGetDatasetDriver(ds)));
  const bool osm = std::string(GDALGetDriverShortName(GDALGetDatasetDriver(ds))) == "OSM";
  RawInput in;
  in.crs_source = "its layer's spatial reference";
  OGRSpatialReferenceH crs_srs = nullptr;
  std::string crs_layer;
  // Dataset-level reading: the order the OSM driver needs (it builds multipolygons from
  // relations after their ways), and layer after layer for the others.
  GDALDatasetResetReading(ds);
  int index = 0;
  for (;;) {
    OGRLayerH layer = nullptr;
    OGRFeatureH f = GDALDatasetGetNextFeature(ds, &layer, nullptr, nullptr, nullptr);
    if (!f) break;
    std::unique_ptr<void, void (*)(void*)> feature(f, [](void* p) { OGR_F_Destroy(p); });
    const std::string layer_name = OGR_L_GetName(layer);
    if (osm && layer_name != "multipolygons") continue;
    const int building = OGR_F_GetFieldIndex(f, "building");
    if (osm && (building < 0 || !OGR_F_IsFieldSetAndNotNull(f, building) ||
                std::string(OGR_F_GetFieldAsString(f, building)) == "no"))
      continue;
    const int fi = index++;
    ++st->features;
    RawFeature rf;
    rf.index = fi;
    rf.properties = Json::object();
    // A named FID column (a GeoPackage's "id", say) is an attribute of the data too.
    const char* fid_column = OGR_L_GetFIDColumn(layer);
    if (fid_column && *fid_column && OGR_F_GetFID(f) != OGRNullFID)
      rf.properties[fid_column] = static_cast<int64_t>(OGR_F_GetFID(f));
    for (int i = 0; i < OGR_F_GetFieldCount(f); ++i) {
      if (!OGR_F_IsFieldSet(f, i)) continue;
      const std::string name = OGR_Fld_GetNameRef(OGR_F_GetFieldDefnRef(f, i));
      if (osm && name == "other_tags") {
        if (!OGR_F_IsFieldNull(f, i)) AddHstoreTags(OGR_F_GetFieldAsString(f, i), &rf.properties);
        continue;
      }
      rf.properties[name] = FieldJson(f, i);
    }
    OGRGeometryH g = OGR_F_GetGeometryRef(f);
    OGRwkbGeometryType type = g ? wkbFlatten(OGR_G_GetGeometryType(g)) : wkbNone;
    std::unique_ptr<void, void (*)(void*)> linear(nullptr,
                                                  [](void* p) { OGR_G_DestroyGeometry(p); });
    if (type == wkbCurvePolygon || type == wkbMultiSurface) {  // arcs as segments
      linear.reset(OGR_G_GetLinearGeometry(g, 0, nullptr));
      g = linear.get();
      type = g ? wkbFlatten(OGR_G_GetGeometryType(g)) : wkbNone;
    }
    if (type != wkbPolygon && type != wkbMultiPolygon) {
      ++st->skipped_features;
      Note(st, fmt::format("feature {}: geometry \"{}\" is not a Polygon or MultiPolygon", fi,
                           g ? OGRGeometryTypeToName(type) : "none"));
      continue;
    }
    if (OGRSpatialReferenceH srs = OGR_L_GetSpatialRef(layer)) {
      if (!crs_srs) {
        crs_srs = srs;
        crs_layer = layer_name;
        in.crs = SrsName(srs);
      } else {
        OFFSITE_REQUIRE(OSRIsSame(crs_srs, srs), "{}: layers \"{}\" and \"{}\" have different CRSs",
                        path, crs_layer, layer_name);
      }
    }
    std::vector<OGRGeometryH> parts;
    if (type == wkbPolygon) {
      parts.push_back(g);
    } else {
      for (int i = 0; i < OGR_G_GetGeometryCount(g); ++i)
        parts.push_back(OGR_G_GetGeometryRef(g, i));
    }
    AddFeature(
        std::move(rf), parts,
        [&](OGRGeometryH p, RawPolygon* rp) { return OgrPolygon(p, fi, rp, st); }, &in, st);
  }
  return in;
}

bool IsGeoJsonName(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".geojson" || ext == ".json";
}

}  // namespace

std::optional<double> ParseHeightM(const std::string& text) {
  const std::optional<double> m = ParseLengthM(text);
  if (m && *m > 0) return m;
  return std::nullopt;
}

std::vector<GeoFootprint> ReadFootprintsGeoJson(const std::string& path,
                                                const GeoJsonOptions& options, GeoFrame* frame_out,
                                                GeoJsonReadStats* stats_out) {
  OFFSITE_REQUIRE(options.Check(), "{}: footprint options: {}", path,
                  OptionsProblem(options, "see docs/proxy.md"));
  OFFSITE_REQUIRE(FileExists(path), "{}: no such file", path);
  GeoJsonReadStats st;
  // Pass 1: raw rings in the input CRS.
  const RawInput in =
      IsGeoJsonName(path) ? ReadGeoJsonFeatures(path, &st) : ReadOgrFeatures(path, &st);
  const std::vector<RawFeature>& raw = in.features;
  std::string crs = options.crs.empty() ? in.crs : options.crs;
  if (crs.empty()) crs = "OGC:CRS84";  // RFC 7946
  // Their bounds for the origin.
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const RawFeature& rf : raw)
    for (const RawPolygon& rp : rf.polygons)
      for (const auto& r : rp.rings)
        for (const auto& v : r) {
          lo = lo.cwiseMin(v);
          hi = hi.cwiseMax(v);
        }
  const Vec2 origin = options.origin ? *options.origin
                                     : (raw.empty() ? Vec2::Zero() : Vec2(0.5 * (lo + hi)));
  GeoFrame frame;
  try {
    frame = GeoFrame::Make(crs, origin);
  } catch (const Error& e) {
    ThrowFileError(path, fmt::format("{} (from {})", e.what(),
                                     options.crs.empty() ? in.crs_source : "the crs option"));
  }

  // Pass 2: to the local frame, repaired, with heights.
  std::vector<GeoFootprint> out;
  for (const RawFeature& rf : raw) {
    GeoFootprint fp;
    fp.feature_index = rf.index;
    fp.properties = rf.properties;
    for (const RawPolygon& rp : rf.polygons) {
      std::vector<Ring> rings;
      bool finite = true;
      for (const Ring& r : rp.rings) {
        Ring l;
        l.reserve(r.size());
        for (const Vec2& v : r) {
          const Vec2 p = frame.FromInput(v);
          finite &= p.allFinite() && p.norm() < 1e7;
          l.push_back(p);
        }
        rings.push_back(std::move(l));
      }
      if (!finite) {
        ++st.skipped_polygons;
        Note(&st, fmt::format("feature {}: position outside the CRS's domain", rf.index));
        continue;
      }
      bool repaired = false;
      std::vector<Polygon> polys = RepairPolygon(rings, rf.index, options.min_area_m2, &repaired, &st);
      if (polys.empty()) {
        ++st.skipped_polygons;
        continue;
      }
      if (repaired || rp.closed_ring) {
        ++st.repaired_polygons;
        fp.repaired = true;
      }
      for (auto& p : polys) fp.polygons.push_back(std::move(p));
    }
    if (fp.polygons.empty()) {
      ++st.skipped_features;
      continue;
    }
    // Heights: the height property, else storeys (levels_property, then
    // building_levels_property) x storey height; min_height lifts the base. A value present
    // but unusable makes the feature one without a height (counted), never a guess.
    const PropertyValue height = ReadProperty(rf.properties, options.height_property, true);
    const PropertyValue min_height = ReadProperty(rf.properties, options.min_height_property, true);
    const PropertyValue levels = ReadProperty(rf.properties, options.levels_property, false);
    const PropertyValue osm_levels =
        ReadProperty(rf.properties, options.building_levels_property, false);
    std::string bad, source;
    const PropertyValue* storeys = levels.present ? &levels : &osm_levels;
    const std::string& storeys_key =
        levels.present ? options.levels_property : options.building_levels_property;
    if (height.present) {
      if (height.value && *height.value > 0)
        fp.height_m = *height.value;
      else
        bad = options.height_property;
      source = options.height_property;
    } else if (storeys->present) {
      if (storeys->value && *storeys->value > 0)
        fp.height_m = *storeys->value * options.storey_height_m;
      else
        bad = storeys_key;
      source = storeys_key;
    }
    if (bad.empty() && min_height.present) {
      if (min_height.value && *min_height.value >= 0)
        fp.min_height_m = *min_height.value;
      else
        bad = options.min_height_property;
      if (bad.empty() && fp.height_m && fp.min_height_m >= *fp.height_m)
        bad = options.min_height_property + " at or above the height";
    }
    if (!bad.empty()) {
      ++st.invalid_heights;
      Note(&st, fmt::format("feature {}: unusable {} ({}); read as without a height", rf.index, bad,
                            rf.properties.value(bad.substr(0, bad.find(' ')), Json()).dump()));
      fp.height_m.reset();
      fp.min_height_m = 0;
    }
    if (fp.height_m && *fp.height_m > kMaxBuildingHeight_m)
      ThrowFileError(path, fmt::format("feature {}: a height of {:g} m (\"{}\") is implausible for "
                                       "a building (at most {:g} m; check the property's unit)",
                                       rf.index, *fp.height_m, source, kMaxBuildingHeight_m));
    if (const auto conf = NumberProperty(rf.properties, options.confidence_property))
      fp.confidence = std::clamp(*conf, 0.0, 1.0);
    out.push_back(std::move(fp));
  }
  if (frame_out) *frame_out = frame;
  if (stats_out) *stats_out = st;
  return out;
}

// ------------------------------------------------------------------ writing

void WriteFootprintsGeoJson(const std::string& path, const std::vector<GeoFootprint>& footprints,
                            const GeoFrame& frame) {
  OFFSITE_REQUIRE(frame.valid(), "{}: no geographic frame to write footprints in", path);
  auto ring_json = [&](const Ring& r, bool ccw) {
    Ring q = r;
    if ((SignedArea(q) > 0) != ccw) std::reverse(q.begin(), q.end());
    Json a = Json::array();
    for (const Vec2& p : q) {
      const Vec2 ll = frame.ToLonLat(p);
      a.push_back({ll.x(), ll.y()});
    }
    if (!q.empty()) a.push_back(a.front());
    return a;
  };
  Json features = Json::array();
  for (const GeoFootprint& fp : footprints) {
    Json polys = Json::array();
    for (const Polygon& p : fp.polygons) {
      Json rings = Json::array();
      rings.push_back(ring_json(p.outer, true));  // RFC 7946: exterior counter-clockwise
      for (const Ring& h : p.holes) rings.push_back(ring_json(h, false));
      polys.push_back(rings);
    }
    Json props = fp.properties.is_object() ? fp.properties : Json::object();
    if (fp.height_m) props["height"] = *fp.height_m;
    if (fp.confidence < 1.0) props["confidence"] = fp.confidence;
    Json geom = polys.size() == 1 ? Json{{"type", "Polygon"}, {"coordinates", polys[0]}}
                                  : Json{{"type", "MultiPolygon"}, {"coordinates", polys}};
    features.push_back({{"type", "Feature"}, {"properties", props}, {"geometry", geom}});
  }
  Json doc{{"type", "FeatureCollection"},
           {"crs", {{"type", "name"}, {"properties", {{"name", "urn:ogc:def:crs:OGC:1.3:CRS84"}}}}},
           {"features", features}};
  WriteFileAtomically(path, [&](std::ostream& os) { os << doc.dump() << "\n"; });
}

// ------------------------------------------------------------------ proxy

void SetHeightSource(GeoFootprint* footprint, const std::string& source,
                     const std::string& status) {
  Json& p = footprint->properties;
  if (!p.is_object()) p = Json::object();
  if (p.contains("height")) {
    p["height_input"] = p["height"];
    p.erase("height");
  }
  p["height_source"] = source;
  p["height_status"] = status;
}

ProxyBuildResult ProxyFromGeoJson(const std::string& path, const GeoJsonOptions& options) {
  const Stopwatch start;
  ProxyBuildResult result;
  GeoFrame frame;
  GeoJsonReadStats st;
  const std::vector<GeoFootprint> fps = ReadFootprintsGeoJson(path, options, &frame, &st);
  result.read_s = start.ElapsedS();
  for (const auto& m : st.messages) spdlog::debug("{}: {}", path, m);
  result.features = st.features;
  result.skipped_polygons = st.skipped_polygons;
  result.repaired_polygons = st.repaired_polygons;
  result.invalid_heights = st.invalid_heights;
  result.crs = frame.crs();
  result.local_frame = frame.local_definition();
  result.origin = Eigen::Vector3d(frame.origin().x(), frame.origin().y(), 0.0);

  Proxy& proxy = result.proxy;
  proxy.source = path;
  proxy.detail = options.detail;
  proxy.ground_z_m = options.ground_z_m;
  proxy.skipped_polygons = st.skipped_polygons;
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const GeoFootprint& fp : fps) {
    double height = fp.height_m ? *fp.height_m : options.default_height_m;
    if (!(height > 0)) {
      ++result.skipped_no_height;
      continue;
    }
    ProxyBuilding b;
    b.id = static_cast<int>(proxy.buildings.size());
    b.confidence = fp.confidence;
    b.true_height_m = height;
    for (const Polygon& p : fp.polygons) {
      ProxyLayer l;
      if (options.detail == "footprints") l.footprint = p;
      else l.footprint = FootprintAtDetail(p, ParseFootprintDetail(options.detail), 0.0);
      l.z_base_m = options.ground_z_m + (fp.height_m ? fp.min_height_m : 0.0);
      l.z_top_m = options.ground_z_m + height;
      Vec2 a, c;
      BoundsOf(l.footprint.outer, &a, &c);
      lo = lo.cwiseMin(a);
      hi = hi.cwiseMax(c);
      b.layers.push_back(std::move(l));
    }
    proxy.buildings.push_back(std::move(b));
  }
  OFFSITE_REQUIRE(!proxy.buildings.empty(),
                  "{}: no building with a footprint and a height ({} features, {} without a "
                  "polygon, {} skipped polygons, {} without height)",
                  path, st.features, st.skipped_features, st.skipped_polygons,
                  result.skipped_no_height);
  proxy.roi.min = lo - Vec2::Constant(options.roi_margin_m);
  proxy.roi.max = hi + Vec2::Constant(options.roi_margin_m);
  if (!proxy.roi.valid()) proxy.roi.max = proxy.roi.min + Vec2::Constant(1.0);

  // The footprints filled with their heights (the picture's background), at most 4096 cells a side.
  const Stopwatch t_map;
  const Vec2 extent = proxy.roi.max - proxy.roi.min;
  const double cell = std::max(options.cell_m, extent.maxCoeff() / 4096.0);
  const int w = std::max(1, static_cast<int>(std::ceil(extent.x() / cell)));
  const int h = std::max(1, static_cast<int>(std::ceil(extent.y() / cell)));
  cv::Mat map = cv::Mat::zeros(h, w, CV_32F);
  std::vector<const ProxyBuilding*> order;
  for (const auto& b : proxy.buildings) order.push_back(&b);
  std::stable_sort(order.begin(), order.end(), [](const ProxyBuilding* a, const ProxyBuilding* b) {
    return a->TopZ() < b->TopZ();
  });
  constexpr int kShift = 4;
  for (const ProxyBuilding* b : order) {
    for (const ProxyLayer& l : b->layers) {
      std::vector<std::vector<cv::Point>> rings;
      auto add = [&](const Ring& r) {
        rings.emplace_back();
        for (const Vec2& p : r) {
          const double u = (p.x() - proxy.roi.min.x()) / cell - 0.5;
          const double v = h - (p.y() - proxy.roi.min.y()) / cell - 0.5;
          rings.back().emplace_back(static_cast<int>(std::lround(u * (1 << kShift))),
                                    static_cast<int>(std::lround(v * (1 << kShift))));
        }
      };
      add(l.footprint.outer);
      for (const Ring& hole : l.footprint.holes) add(hole);
      cv::fillPoly(map, rings, cv::Scalar(l.z_top_m - proxy.ground_z_m), cv::LINE_8, kShift);
    }
  }
  result.height_map = ImageF32(w, h, 1, 0.f);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) result.height_map.At(c, r) = map.at<float>(r, c);
  result.map_origin = proxy.roi.min;
  result.cell_m = cell;
  result.raster_s = t_map.ElapsedS();

  result.noise = ApplyHeightNoise(&proxy, options.height_noise, options.seed);
  result.total_s = start.ElapsedS();
  return result;
}

}  // namespace offsite
