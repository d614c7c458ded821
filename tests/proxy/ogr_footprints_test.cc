// Footprints through GDAL/OGR: the Kawasaki buildings as GeoJSON, Shapefile, GeoPackage and
// FlatGeobuf give the same buildings; OpenStreetMap heights (height with units, min_height,
// building:levels) from a real Monaco extract and from an OSM XML document written here;
// files OGR cannot read are errors naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include "core/atomic_file.h"
#include "proxy/geojson_footprints.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = testing_dirs::TestPath("ogr_" + name);
  std::ofstream(path) << text;
  return path;
}

TEST(OgrFootprints, ParseHeightReadsMetresAndFeetRefusesTheRest) {
  EXPECT_DOUBLE_EQ(*ParseHeightM("12"), 12.0);
  EXPECT_DOUBLE_EQ(*ParseHeightM("12.5"), 12.5);
  EXPECT_DOUBLE_EQ(*ParseHeightM("12 m"), 12.0);
  EXPECT_DOUBLE_EQ(*ParseHeightM("12m"), 12.0);
  EXPECT_DOUBLE_EQ(*ParseHeightM("40'"), 40 * 0.3048);
  EXPECT_DOUBLE_EQ(*ParseHeightM("40 ft"), 40 * 0.3048);
  EXPECT_DOUBLE_EQ(*ParseHeightM("40'6\""), 40 * 0.3048 + 6 * 0.0254);
  for (const char* bad : {"", "tall", "12;15", "12 storeys", "-3", "0", "inf", "nan", "1e3",
                          "12 m tall", "40'13\"", "m", "."})
    EXPECT_FALSE(ParseHeightM(bad).has_value()) << bad;
}

// The same 1,374 buildings, converted with ogr2ogr (data/README.md): the same features,
// polygons (areas to 1e-6 relative, in the same local frame) and heights as the GeoJSON.
TEST(OgrFootprints, KawasakiIsTheSameInEveryFormat) {
  const std::string json = testing_dirs::DataPath("kawasaki-footprints/bd_demo.json");
  GeoFrame ref_frame;
  GeoJsonReadStats ref_st;
  const auto ref = ReadFootprintsGeoJson(json, GeoJsonOptions{}, &ref_frame, &ref_st);
  ASSERT_EQ(ref_st.features, 1374);
  const ProxyBuildResult ref_proxy = ProxyFromGeoJson(json, GeoJsonOptions{});
  for (const char* ext : {"shp", "gpkg", "fgb"}) {
    SCOPED_TRACE(ext);
    const std::string path =
        testing_dirs::DataPath(std::string("kawasaki-footprints/bd_demo.") + ext);
    ASSERT_TRUE(FileExists(path)) << "missing from the checkout: " << path;
    GeoFrame frame;
    GeoJsonReadStats st;
    const auto fps = ReadFootprintsGeoJson(path, GeoJsonOptions{}, &frame, &st);
    EXPECT_EQ(st.features, ref_st.features);
    EXPECT_EQ(st.polygons, ref_st.polygons);
    EXPECT_EQ(st.skipped_polygons, ref_st.skipped_polygons);
    EXPECT_EQ(st.repaired_polygons, ref_st.repaired_polygons);
    EXPECT_TRUE(frame.geographic());  // the layer's EPSG:4326, lon/lat order
    EXPECT_NEAR(frame.origin().x(), ref_frame.origin().x(), 1e-9);
    EXPECT_NEAR(frame.origin().y(), ref_frame.origin().y(), 1e-9);
    ASSERT_EQ(fps.size(), ref.size());
    for (size_t i = 0; i < fps.size(); ++i) {
      ASSERT_EQ(fps[i].feature_index, ref[i].feature_index);
      ASSERT_EQ(fps[i].polygons.size(), ref[i].polygons.size());
      for (size_t k = 0; k < fps[i].polygons.size(); ++k) {
        const double a = Area(fps[i].polygons[k]), b = Area(ref[i].polygons[k]);
        EXPECT_NEAR(a, b, 1e-6 * b) << "feature " << fps[i].feature_index;
        EXPECT_LT((Centroid(fps[i].polygons[k]) - Centroid(ref[i].polygons[k])).norm(), 1e-6);
      }
      ASSERT_EQ(fps[i].height_m.has_value(), ref[i].height_m.has_value());
      if (ref[i].height_m) {
        EXPECT_DOUBLE_EQ(*fps[i].height_m, *ref[i].height_m);
      }
      EXPECT_EQ(fps[i].properties.value("id", -1), ref[i].properties.value("id", -2));
    }
    const ProxyBuildResult r = ProxyFromGeoJson(path, GeoJsonOptions{});
    EXPECT_EQ(r.num_buildings(), ref_proxy.num_buildings());
    EXPECT_EQ(r.skipped_no_height, ref_proxy.skipped_no_height);
    EXPECT_EQ(r.crs, "EPSG:4326");
  }
}

// An OSM document written here (not real data): closed ways and a multipolygon relation
// with a courtyard; heights in metres, with units, from levels, with min_height, and
// garbage that must be counted rather than guessed.
std::string OsmFixture() {
  std::string s =
      "<?xml version='1.0' encoding='UTF-8'?>\n<osm version=\"0.6\" generator=\"offsite test\">\n";
  const double d = 0.0002;  // degrees: about 16 x 22 m
  int node = 1;
  auto square = [&](double lon, double lat, double side) {
    std::string nds;
    const double xs[4] = {lon, lon + side, lon + side, lon},
                 ys[4] = {lat, lat, lat + side, lat + side};
    const int first = node;
    for (int k = 0; k < 4; ++k) {
      s += fmt::format("  <node id=\"{}\" lat=\"{:.7f}\" lon=\"{:.7f}\"/>\n", node, ys[k], xs[k]);
      nds += fmt::format("<nd ref=\"{}\"/>", node++);
    }
    return nds + fmt::format("<nd ref=\"{}\"/>", first);
  };
  struct Way {
    int id;
    std::string tags;
  };
  const std::vector<Way> ways = {
      {101, R"(<tag k="building" v="yes"/><tag k="height" v="12"/>)"},
      {102, R"(<tag k="building" v="yes"/><tag k="height" v="12 m"/>)"},
      {103, R"(<tag k="building" v="yes"/><tag k="height" v="40'"/>)"},
      {104, R"(<tag k="building" v="apartments"/><tag k="building:levels" v="4"/>)"},
      {105, R"(<tag k="building" v="yes"/><tag k="height" v="20"/><tag k="min_height" v="8"/>)"},
      {106, R"(<tag k="building" v="yes"/><tag k="height" v="tall"/>)"},
      {107, R"(<tag k="building" v="yes"/><tag k="building:levels" v="3;4"/>)"},
      {108, R"(<tag k="building" v="yes"/><tag k="height" v="10"/><tag k="min_height" v="12"/>)"},
      {109, R"(<tag k="landuse" v="grass"/>)"},
      {110, R"(<tag k="building" v="no"/><tag k="height" v="5"/>)"},
      {111, R"(<tag k="building" v="yes"/>)"},
      {112,
       R"(<tag k="building" v="yes"/><tag k="height" v="40'6&quot;"/><tag k="name" v="Feet &amp; inches"/><tag k="description" v="a &quot;quoted&quot;, =&gt; \ value"/>)"},
  };
  std::string way_xml;
  for (size_t i = 0; i < ways.size(); ++i) {
    const std::string nds = square(7.43 + 0.0005 * i, 43.74, d);
    way_xml += fmt::format("  <way id=\"{}\">{}{}</way>\n", ways[i].id, nds, ways[i].tags);
  }
  // A multipolygon relation: 3d x 3d outer with a d x d courtyard in its middle.
  way_xml += fmt::format("  <way id=\"201\">{}</way>\n", square(7.43, 43.745, 3 * d));
  way_xml += fmt::format("  <way id=\"202\">{}</way>\n", square(7.43 + d, 43.745 + d, d));
  s += way_xml;
  s += "  <relation id=\"301\"><member type=\"way\" ref=\"201\" role=\"outer\"/>"
       "<member type=\"way\" ref=\"202\" role=\"inner\"/><tag k=\"type\" v=\"multipolygon\"/>"
       "<tag k=\"building\" v=\"yes\"/><tag k=\"height\" v=\"15\"/></relation>\n";
  return s + "</osm>\n";
}

TEST(OgrFootprints, OsmHeightTagsUnitsMinHeightAndGarbage) {
  const std::string path = WriteTemp("tags.osm", OsmFixture());
  GeoFrame frame;
  GeoJsonReadStats st;
  const auto fps = ReadFootprintsGeoJson(path, GeoJsonOptions{}, &frame, &st);
  EXPECT_TRUE(frame.geographic());
  EXPECT_EQ(st.features, 11);  // 10 building ways and the relation; not landuse, not building=no
  ASSERT_EQ(fps.size(), 11u);
  EXPECT_EQ(st.invalid_heights, 3);  // "tall", "3;4", min_height above height
  std::map<std::string, const GeoFootprint*> by_way;
  const GeoFootprint* relation = nullptr;
  for (const auto& f : fps) {
    if (f.properties.contains("osm_way_id") && f.properties["osm_way_id"].is_string())
      by_way[f.properties["osm_way_id"].get<std::string>()] = &f;
    if (f.properties.contains("osm_id") && f.properties["osm_id"] == "301") relation = &f;
  }
  ASSERT_EQ(by_way.size(), 10u);
  auto h = [&](const char* id) { return by_way.at(id)->height_m; };
  EXPECT_DOUBLE_EQ(*h("101"), 12.0);
  EXPECT_DOUBLE_EQ(*h("102"), 12.0);
  EXPECT_DOUBLE_EQ(*h("103"), 40 * 0.3048);
  EXPECT_DOUBLE_EQ(*h("104"), 4 * 3.0);  // building:levels x the 3 m storey
  EXPECT_DOUBLE_EQ(*h("105"), 20.0);
  EXPECT_DOUBLE_EQ(by_way.at("105")->min_height_m, 8.0);
  EXPECT_FALSE(h("106").has_value());
  EXPECT_FALSE(h("107").has_value());
  EXPECT_FALSE(h("108").has_value());
  EXPECT_EQ(by_way.at("108")->min_height_m, 0.0);
  EXPECT_FALSE(h("111").has_value());
  EXPECT_NEAR(*h("112"), 40 * 0.3048 + 6 * 0.0254, 1e-12);
  EXPECT_EQ(by_way.at("112")->properties.value("name", ""), "Feet & inches");
  // OSM's other_tags (HSTORE text) unescaped: quotes, separators and a backslash in a value.
  EXPECT_EQ(by_way.at("112")->properties.value("description", ""), "a \"quoted\", => \\ value");
  EXPECT_EQ(by_way.at("104")->properties.value("building", ""), "apartments");
  // The relation: one polygon with its courtyard, 8/9 of the outer square's area.
  ASSERT_NE(relation, nullptr);
  EXPECT_DOUBLE_EQ(*relation->height_m, 15.0);
  ASSERT_EQ(relation->polygons.size(), 1u);
  ASSERT_EQ(relation->polygons[0].holes.size(), 1u);
  const double way_area = Area(by_way.at("101")->polygons[0]);
  EXPECT_NEAR(Area(relation->polygons[0]), 8 * way_area, 0.01 * way_area);  // same latitude band
  EXPECT_GT(way_area, 300);
  EXPECT_LT(way_area, 400);  // 0.0002 deg: 16.1 m east x 22.2 m north at 43.74 N

  // The proxy: min_height is the layer's base; the four without a height are skipped.
  GeoJsonOptions o;
  o.storey_height_m = 3.5;
  const ProxyBuildResult r = ProxyFromGeoJson(path, o);
  EXPECT_EQ(r.num_buildings(), 7);
  EXPECT_EQ(r.skipped_no_height, 4);
  EXPECT_EQ(r.invalid_heights, 3);
  int based = 0;
  for (const auto& b : r.proxy.buildings)
    for (const auto& l : b.layers)
      if (l.z_base_m > 0) {
        ++based;
        EXPECT_DOUBLE_EQ(l.z_base_m, 8.0);
        EXPECT_DOUBLE_EQ(l.z_top_m, 20.0);
      }
  EXPECT_EQ(based, 1);
  double levels_top = 0;
  for (const auto& b : r.proxy.buildings)
    if (std::abs(b.TopZ() - 14.0) < 1e-9) ++levels_top;
  EXPECT_EQ(levels_top, 1);  // 4 levels x 3.5 m
}

// A real OpenStreetMap extract (data/osm-monaco, ODbL): 646 buildings, 34 with a height tag
// and 22 more with building:levels only; the XML and the PBF give the same.
TEST(OgrFootprints, MonacoExtractXmlAndPbf) {
  for (const char* name :
       {"osm-monaco/monaco_buildings.osm", "osm-monaco/monaco_buildings.osm.pbf"}) {
    SCOPED_TRACE(name);
    const std::string path = testing_dirs::DataPath(name);
    ASSERT_TRUE(FileExists(path)) << "missing from the checkout: " << path;
    GeoJsonReadStats st;
    const auto fps = ReadFootprintsGeoJson(path, GeoJsonOptions{}, nullptr, &st);
    EXPECT_EQ(st.features, 646);
    EXPECT_EQ(st.invalid_heights, 0);
    int with_height = 0;
    std::map<std::string, double> named;
    for (const auto& f : fps) {
      if (f.height_m) ++with_height;
      if (f.height_m && f.properties.contains("name") && f.properties["name"].is_string())
        named[f.properties["name"].get<std::string>()] = *f.height_m;
    }
    EXPECT_EQ(st.skipped_features, 0);
    EXPECT_EQ(with_height, 34 + 22);
    EXPECT_DOUBLE_EQ(named.at("L'Annonciade"), 111.0);     // height=111 (and 35 levels)
    EXPECT_DOUBLE_EQ(named.at("Château Périgord"), 90.0);  // building:levels=30 x 3 m
    const ProxyBuildResult r = ProxyFromGeoJson(path, GeoJsonOptions{});
    EXPECT_EQ(r.num_buildings(), with_height);
    EXPECT_EQ(r.num_buildings() + r.skipped_no_height, 646);
  }
}

TEST(OgrFootprints, FilesOgrCannotReadNameTheFile) {
  auto message = [](const std::string& path) {
    try {
      ReadFootprintsGeoJson(path, GeoJsonOptions{});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string garbage = WriteTemp("garbage.gpkg", "this is not a GeoPackage\n");
  const std::string m1 = message(garbage);
  EXPECT_EQ(m1.rfind(garbage + ": ", 0), 0u) << m1;
  EXPECT_NE(m1.find("vector"), std::string::npos) << m1;
  // A raster (GeoTIFF) is no vector data.
  const std::string tif = testing_dirs::DataPath("atlanta-satellite/sample_geotiff.tif");
  const std::string m2 = message(tif);
  EXPECT_EQ(m2.rfind(tif + ": ", 0), 0u) << m2;
  const std::string unknown = WriteTemp("notes.xyz", "hello\n");
  EXPECT_EQ(message(unknown).rfind(unknown + ": ", 0), 0u);
  EXPECT_THROW(ProxyFromGeoJson(garbage, GeoJsonOptions{}), Error);
}

}  // namespace
}  // namespace offsite
