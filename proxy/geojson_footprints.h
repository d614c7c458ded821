// Real 2D building footprints from a map file, converted with PROJ to a local metric frame
// (x east, y north, metres) and lifted into a 2.5D proxy. GeoJSON (.geojson, .json: a
// FeatureCollection of Polygon / MultiPolygon with holes, in CRS84 lon/lat by default or the
// CRS of its "crs" member) is read here; every other vector format GDAL/OGR opens
// (Shapefile, GeoPackage, FlatGeobuf, OpenStreetMap XML / PBF, ...) is read through OGR,
// with the layer's spatial reference as the CRS. Both feed the same ring repair.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/json_eigen.h"
#include "core/json_io.h"
#include "core/polygon.h"
#include "proxy/proxy_builder.h"

namespace offsite {

struct GeoJsonOptions {
  std::string crs;                            // input CRS, e.g. "EPSG:32616"; "" = the file's
                                              // (GeoJSON "crs" member, OGR layer spatial
                                              // reference), else CRS84 lon/lat
  std::optional<Vec2> origin;                 // input-CRS coordinates of the local origin
                                              // (lon/lat degrees for geographic input);
                                              // unset = centre of the data's bounding box
  std::string height_property = "height";     // metres (a number, or text with m / ft / ')
  std::string min_height_property = "min_height";  // metres, base of a part above the ground
  std::string levels_property = "levels";     // storeys, used when the height is absent
  // Storeys (OSM), used when the height and levels_property are absent.
  std::string building_levels_property = "building:levels";
  double storey_height_m = 3.0;               // metres per storey
  double default_height_m = -1;               // metres for buildings with neither; < 0 = skip
  std::string confidence_property = "confidence";  // in [0, 1]; absent = 1
  double min_area_m2 = 1.0;                   // m^2; smaller polygons are skipped (counted)
  std::string detail = "footprints";          // "footprints" (as given) | "bbox" | "hull"
  double height_noise = 0.0;                  // E_r of Eq. 10
  uint64_t seed = 1;                          // seed of the height noise
  double roi_margin_m = 20.0;                 // metres; ROI = footprint bounds grown by this
  double ground_z_m = 0.0;                    // metres, local frame
  double cell_m = 0.5;                        // metres per cell of the picture's height map

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("crs", s.crs);
    v("origin", s.origin);  // [x, y], or null for the centre of the data
    v("height_property", s.height_property);
    v("min_height_property", s.min_height_property);
    v("levels_property", s.levels_property);
    v("building_levels_property", s.building_levels_property);
    v("storey_height_m", s.storey_height_m);
    v("default_height_m", s.default_height_m);
    v("confidence_property", s.confidence_property);
    v("min_area_m2", s.min_area_m2);
    v("detail", s.detail);
    v("height_noise", s.height_noise);
    v("seed", s.seed);
    v("roi_margin_m", s.roi_margin_m);
    v("ground_z_m", s.ground_z_m);
    v("cell_m", s.cell_m);
  }
  bool Check() const;
  static GeoJsonOptions FromJson(const Json& j, const std::string& context,
                                 const GeoJsonOptions& defaults);
  Json ToJson() const;
};

// `crs` (anything PROJ reads: "EPSG:32616", a PROJ string, WKT) as ESRI WKT, the text of
// the .prj file GIS tools read beside a world file. Throws naming the CRS when unknown.
std::string CrsAsEsriWkt(const std::string& crs);

// The map between the local metric frame and a GeoJSON file's CRS. Geographic input gets a
// transverse Mercator (k = 1) centred on the origin; projected input is shifted by the
// origin (local = projected - origin). Copies share the PROJ objects (not thread-safe).
class GeoFrame {
 public:
  GeoFrame() = default;
  // crs: any PROJ-understood name ("OGC:CRS84", "EPSG:4326", "EPSG:32616", a PROJ string);
  // origin in that CRS (lon, lat order for geographic CRSs). Throws naming the CRS.
  static GeoFrame Make(const std::string& crs, const Vec2& origin);

  Vec2 FromInput(const Vec2& input) const;  // input CRS -> local metres
  Vec2 ToInput(const Vec2& local) const;    // local metres -> input CRS
  Vec2 ToLonLat(const Vec2& local) const;   // local metres -> (lon_deg, lat_deg), WGS84
  Vec2 FromLonLat(const Vec2& lon_lat_deg) const;

  bool valid() const { return impl_ != nullptr; }
  bool geographic() const;          // input CRS is lon/lat
  const std::string& crs() const;   // as given
  Vec2 origin() const;              // input-CRS coordinates of the local origin
  std::string local_definition() const;  // PROJ string of the local frame

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

// One feature's footprint.
struct GeoFootprint {
  int feature_index = -1;            // position in the FeatureCollection
  Json properties = Json::object();  // the feature's properties, verbatim
  std::vector<Polygon> polygons;     // local metres, simple, normalised (MultiPolygon: several)
  std::optional<double> height_m;    // height property, or levels x storey height (top,
                                     // metres above the ground)
  double min_height_m = 0;           // min_height property: metres from the ground to the
                                     // part's base (0 = standing on the ground)
  double confidence = 1.0;           // confidence property, clamped to [0, 1]
  bool repaired = false;             // a ring was closed or a self-intersection split
};

// What reading found; every skip is counted, the first few are described.
struct GeoJsonReadStats {
  int features = 0;            // features in the collection
  int polygons = 0;            // polygon parts read (a MultiPolygon counts each part)
  int repaired_polygons = 0;   // self-intersections split or rings closed
  int closed_rings = 0;        // rings whose last point did not repeat the first
  int skipped_polygons = 0;    // fewer than 3 points, NaN, zero or tiny area after repair
  int skipped_holes = 0;       // hole rings that were invalid or outside their polygon
  int skipped_features = 0;    // no usable polygon (or not a polygon geometry)
  int dropped_fragments = 0;   // pieces of a repaired polygon below min_area_m2
  int invalid_heights = 0;     // a height, min_height or levels value that is no length /
                               // number (or min_height >= height): read as without a height
  std::vector<std::string> messages;  // "feature 12: ring with 2 points", at most 20
};

// A height as OpenStreetMap writes it, in metres: a number ("12", "12.5") in metres, or with
// a unit: "12 m", "12m", "40 ft", "40'", "40'6\"" (feet and inches). nullopt for anything
// else ("tall", "12;15", "12 storeys", "", "-3", "inf"): never guessed.
std::optional<double> ParseHeightM(const std::string& text);

// Reads footprints (heights optional) from a map file: GeoJSON (.geojson / .json) by this
// file's reader, any other vector format through GDAL/OGR (every layer's Polygon and
// MultiPolygon features; for OpenStreetMap files the `multipolygons` layer's features with a
// `building` tag other than "no", their other tags as properties). `frame` (if not null)
// receives the local frame; `stats` the counts. Throws naming the file for an unreadable
// file, invalid JSON, a non-FeatureCollection, a file GDAL cannot open as vector data, no
// vector layer, or an unknown CRS; invalid polygons are repaired when unambiguous (closing
// a ring, splitting self-intersections by non-zero fill) or skipped and counted, never
// thrown.
std::vector<GeoFootprint> ReadFootprintsGeoJson(const std::string& path,
                                                const GeoJsonOptions& options,
                                                GeoFrame* frame = nullptr,
                                                GeoJsonReadStats* stats = nullptr);

// Writes footprints as a CRS84 lon/lat FeatureCollection, each feature with its properties
// (and "height" set from height_m, "confidence" from confidence when below 1), atomically.
// Each footprint's polygons become a Polygon (one) or a MultiPolygon (several).
void WriteFootprintsGeoJson(const std::string& path, const std::vector<GeoFootprint>& footprints,
                            const GeoFrame& frame);

// Marks a footprint's height as measured by `source` ("shadow", "dsm") with `status`: the
// properties "height_source" and "height_status" are set and an input "height" property is
// kept as "height_input" (the written "height" is then the measured one, or absent).
void SetHeightSource(GeoFootprint* footprint, const std::string& source,
                     const std::string& status);

// The proxy of a footprint file (any format ReadFootprintsGeoJson reads): each feature with
// a height becomes a building (a MultiPolygon's parts are layers of one building, from the
// ground or from its min_height up to its height); buildings without
// one are skipped and counted unless options.default_height_m >= 0. Height noise applied
// when options.height_noise > 0.
ProxyBuildResult ProxyFromGeoJson(const std::string& path, const GeoJsonOptions& options);

}  // namespace offsite
