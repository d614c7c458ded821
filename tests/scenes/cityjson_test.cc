// CityJSON reading: a hand-written cube (exact area and triangle count, semantic labels,
// transform, compound CRS, LoD choice), bad files (errors naming the file and the problem,
// exit 1 from the command line), and the real DenHaag CityJSON against its glTF conversion.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/json_io.h"
#include "scenes/cityjson_io.h"
#include "scenes/mesh_analysis.h"
#include "scenes/scene_loader.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

namespace fs = std::filesystem;

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = (fs::path(dir) / name).string();
  std::ofstream(p) << text;
  return p;
}

// A 10 m cube in millimetre integers (scale 0.001) at RD New (85000, 446000, 0), CCW from
// outside; its roof has a 2 x 2 m square hole. Area by hand: 5 x 100 + (100 - 4) = 596 m^2.
// Triangles: 5 quads x 2 + the holed roof (8 points, one hole: 8 + 2*1 - 2 = 8) = 18.
// The Building has no geometry of its own; its BuildingPart has the cube at LoD 2.2 and a
// lone 10 x 10 m LoD1 roof square at z = 10 m (2 triangles, 100 m^2).
Json CubeJson() {
  return Json::parse(R"({
    "type": "CityJSON", "version": "2.0",
    "transform": {"scale": [0.001, 0.001, 0.001], "translate": [85000, 446000, 0]},
    "metadata": {"referenceSystem": "https://www.opengis.net/def/crs/EPSG/0/7415"},
    "vertices": [[0,0,0],[10000,0,0],[10000,10000,0],[0,10000,0],
                 [0,0,10000],[10000,0,10000],[10000,10000,10000],[0,10000,10000],
                 [4000,4000,10000],[6000,4000,10000],[6000,6000,10000],[4000,6000,10000]],
    "CityObjects": {
      "cube": {"type": "Building", "children": ["part"]},
      "part": {"type": "BuildingPart", "parents": ["cube"],
        "geometry": [
          {"type": "MultiSurface", "lod": "1", "boundaries": [[[4,5,6,7]]]},
          {"type": "Solid", "lod": "2.2",
           "boundaries": [[ [[0,3,2,1]], [[4,5,6,7],[8,11,10,9]],
                            [[0,1,5,4]], [[1,2,6,5]], [[2,3,7,6]], [[3,0,4,7]] ]],
           "semantics": {"surfaces": [{"type": "GroundSurface"}, {"type": "RoofSurface"},
                                      {"type": "WallSurface"}],
                         "values": [[0, 1, 2, 2, 2, 2]]}}]}
    }
  })");
}

std::string CubeFile(const std::string& dir, const Json& j = CubeJson(),
                     const std::string& name = "cube.city.json") {
  return Write(dir, name, j.dump());
}

double AreaOfLabel(const TriangleMesh& m, SurfaceLabel l) {
  double a = 0;
  for (size_t t = 0; t < m.num_triangles(); ++t)
    if (m.triangle_labels[t] == l) a += m.TriangleArea(t);
  return a;
}

TEST(CityJson, CubeWithHoleHasTheAreaAndTrianglesWorkedOutByHand) {
  const std::string dir = testing_dirs::FreshTestDir("cityjson_cube");
  const std::string path = CubeFile(dir);
  ASSERT_TRUE(IsCityJsonFile(path));
  const CityJsonMesh c = ReadCityJson(path);
  EXPECT_EQ(c.version, "2.0");
  EXPECT_EQ(c.crs, "EPSG:28992");  // the horizontal part of 7415 (RD New + NAP heights)
  EXPECT_EQ(c.num_city_objects, 2);
  EXPECT_EQ(c.num_top_level, 1);
  EXPECT_EQ(c.num_buildings, 1);
  EXPECT_EQ(c.skipped_other_lod, 1u);  // the LoD1 square: 2.2 is the part's highest
  ASSERT_EQ(c.mesh.num_triangles(), 18u);
  EXPECT_EQ(c.num_surfaces, 6u);
  // Local copy about the cube's corner: exact areas.
  TriangleMesh m = c.mesh;
  for (size_t i = 0; i < m.num_vertices(); ++i)
    m.vertices[i] = (c.positions[i] - Eigen::Vector3d(85000, 446000, 0)).cast<float>();
  EXPECT_NEAR(m.SurfaceArea(), 596.0, 1e-4);
  EXPECT_NEAR(AreaOfLabel(m, SurfaceLabel::kRoof), 96.0, 1e-4);
  EXPECT_NEAR(AreaOfLabel(m, SurfaceLabel::kWall), 400.0, 1e-4);
  EXPECT_NEAR(AreaOfLabel(m, SurfaceLabel::kUnknown), 100.0, 1e-4);  // the GroundSurface
  EXPECT_EQ(c.semantic_triangles, 18u);
  // Outward: every triangle's normal points away from the cube's centre; no roof triangle
  // covers the hole.
  const Eigen::Vector3d centre(5, 5, 5);
  for (size_t t = 0; t < m.num_triangles(); ++t) {
    Eigen::Vector3d mid = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) mid += m.vertices[m.triangles[t][k]].cast<double>() / 3;
    EXPECT_GT(m.TriangleNormal(t).dot(mid - centre), 0) << "triangle " << t;
    if (m.triangle_labels[t] == SurfaceLabel::kRoof) {
      EXPECT_FALSE(mid.x() > 4 && mid.x() < 6 && mid.y() > 4 && mid.y() < 6) << "in the hole";
    }
  }
  // The transform in double: metres in the file's CRS.
  ASSERT_EQ(c.positions.size(), c.mesh.num_vertices());
  Eigen::AlignedBox3d box;
  for (const auto& p : c.positions) box.extend(p);
  EXPECT_EQ(box.min(), Eigen::Vector3d(85000, 446000, 0));
  EXPECT_NEAR(box.max().x(), 85010, 1e-9);
  EXPECT_NEAR(box.max().y(), 446010, 1e-9);
  EXPECT_NEAR(box.max().z(), 10, 1e-12);
  // Other spellings of the reference system; one that names no EPSG code gives no CRS.
  Json j = CubeJson();
  j["metadata"]["referenceSystem"] = "EPSG:7415";
  EXPECT_EQ(ReadCityJson(CubeFile(dir, j, "short.json")).crs, "EPSG:28992");
  j["metadata"]["referenceSystem"] = "urn:ogc:def:crs:EPSG::28992";
  EXPECT_EQ(ReadCityJson(CubeFile(dir, j, "urn.json")).crs, "EPSG:28992");
  j["metadata"]["referenceSystem"] = "local grid";
  EXPECT_EQ(ReadCityJson(CubeFile(dir, j, "local.json")).crs, "");
  // A scene.json that mentions "CityJSON" in a value is still a scene.json.
  EXPECT_FALSE(IsCityJsonFile(
      Write(dir, "scene.json", R"({"name": "CityJSON", "mesh": {"path": "cube.city.json"}})")));
}

TEST(CityJson, LodChoice) {
  const std::string dir = testing_dirs::FreshTestDir("cityjson_lod");
  const std::string path = CubeFile(dir);
  const CityJsonMesh lod1 = ReadCityJson(path, "1");
  EXPECT_EQ(lod1.mesh.num_triangles(), 2u);
  EXPECT_EQ(lod1.skipped_other_lod, 1u);
  EXPECT_EQ(ReadCityJson(path, "2.2").mesh.num_triangles(), 18u);
  EXPECT_EQ(ReadCityJson(path, "2.20").mesh.num_triangles(), 18u);  // compared as numbers
  try {
    ReadCityJson(path, "3");
    FAIL() << "LoD 3 is not in the file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no surfaces at LoD 3"), std::string::npos) << e.what();
  }
  // Through scene.json: mesh.lod as a string or a number.
  for (const char* lod : {"\"1\"", "1"}) {
    Write(
        dir, "scene.json",
        std::string(R"({"name": "cube", "mesh": {"path": "cube.city.json", "lod": )") + lod + "}}");
    const Scene s = LoadScene((fs::path(dir) / "scene.json").string());
    EXPECT_EQ(s.mesh.num_triangles(), 2u) << lod;
    EXPECT_EQ(s.config.lod, "1");
  }
  // mesh.lod on a mesh that is not CityJSON is an error naming the scene.
  Write(dir, "scene.json", R"({"name": "x", "mesh": {"path": "no.ply", "lod": "2"}})");
  EXPECT_THROW(LoadScene((fs::path(dir) / "scene.json").string()), Error);
}

TEST(CityJson, SceneLoaderTakesTheFileCrsAndMetres) {
  const std::string dir = testing_dirs::FreshTestDir("cityjson_scene");
  const std::string path = CubeFile(dir);
  // A bare CityJSON path is a mesh, not a scene.json.
  const Scene s = LoadScene(path);
  EXPECT_EQ(s.config.crs, "EPSG:28992");
  EXPECT_EQ(s.num_buildings, 1);
  // Recentred to the whole-metre centre and the lowest z; the input frame is exact.
  EXPECT_EQ(s.origin, Eigen::Vector3d(85005, 446005, 0));
  const auto b = s.mesh.Bounds();
  EXPECT_NEAR(b.min().x(), -5, 1e-6);
  EXPECT_NEAR(b.max().z(), 10, 1e-6);
  EXPECT_NEAR(s.mesh.SurfaceArea(), 596.0, 1e-3);
  // The semantic labels are kept, not re-inferred (inference would make the floor plate at
  // local z = 0 ground).
  const MeshStats st = ComputeMeshStats(s.mesh);
  EXPECT_EQ(st.area_by_label_m2.count("ground"), 0u);
  EXPECT_NEAR(st.area_by_label_m2.at("unknown"), 100.0, 1e-3);
  EXPECT_NEAR(st.area_by_label_m2.at("roof"), 96.0, 1e-3);
  // A CRS in scene.json wins over the file's.
  Write(dir, "scene.json",
        R"({"name": "cube", "mesh": {"path": "cube.city.json", "crs": "EPSG:7415"}})");
  EXPECT_EQ(LoadScene((fs::path(dir) / "scene.json").string()).config.crs, "EPSG:7415");
}

TEST(CityJson, ChildrenFoldIntoTheirTopLevelObject) {
  const std::string dir = testing_dirs::FreshTestDir("cityjson_children");
  // Two Buildings, each made of two BuildingParts that do not touch: the file's objects give
  // two buildings where connected components would give four. Version 1.1, EPSG as a URN.
  Json j = Json::parse(R"({
    "type": "CityJSON", "version": "1.1",
    "transform": {"scale": [0.01, 0.01, 0.01], "translate": [0, 0, 0]},
    "metadata": {"referenceSystem": "urn:ogc:def:crs:EPSG::28992"},
    "vertices": [], "CityObjects": {}})");
  int next = 0;
  auto box = [&](double x0, double y0) {
    // A closed 4 x 4 x 6 m box as a MultiSurface at (x0, y0), no semantics.
    const int b = next;
    for (int z : {0, 600})
      for (auto xy : {std::pair<int, int>{0, 0}, {400, 0}, {400, 400}, {0, 400}})
        j["vertices"].push_back(
            {static_cast<int>(x0 * 100) + xy.first, static_cast<int>(y0 * 100) + xy.second, z});
    next += 8;
    return Json::parse(fmt::format(
        R"({{"type": "MultiSurface", "lod": 2, "boundaries": [[[{0},{3},{2},{1}]], [[{4},{5},{6},{7}]],
           [[{0},{1},{5},{4}]], [[{1},{2},{6},{5}]], [[{2},{3},{7},{6}]], [[{3},{0},{4},{7}]]]}})",
        b, b + 1, b + 2, b + 3, b + 4, b + 5, b + 6, b + 7));
  };
  j["CityObjects"]["A"] = {{"type", "Building"}, {"children", {"A1", "A2"}}};
  j["CityObjects"]["A1"] = {
      {"type", "BuildingPart"}, {"parents", {"A"}}, {"geometry", {box(0, 0)}}};
  j["CityObjects"]["A2"] = {
      {"type", "BuildingPart"}, {"parents", {"A"}}, {"geometry", {box(10, 0)}}};
  j["CityObjects"]["B"] = {{"type", "Building"}, {"geometry", {box(0, 30)}}};
  j["CityObjects"]["B1"] = {
      {"type", "BuildingInstallation"}, {"parents", {"B"}}, {"geometry", {box(10, 30)}}};
  const std::string path = CubeFile(dir, j, "two.json");
  const CityJsonMesh c = ReadCityJson(path);
  EXPECT_EQ(c.crs, "EPSG:28992");
  EXPECT_EQ(c.num_buildings, 2);
  EXPECT_EQ(c.objects.names.size(), 2u);
  EXPECT_TRUE(c.mesh.triangle_labels.empty());  // no semantics: the loader infers them
  const Scene s = LoadScene(path);
  EXPECT_EQ(s.num_buildings, 2);
  std::set<int32_t> ids(s.mesh.triangle_building_ids.begin(), s.mesh.triangle_building_ids.end());
  ids.erase(-1);
  EXPECT_EQ(ids.size(), 2u);
}

// Each bad file is an error naming the file and the problem.
void ExpectError(const std::string& path, const std::string& what) {
  try {
    ReadCityJson(path);
    FAIL() << "no error for " << what;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(CityJson, BadFilesAreErrorsNamingTheFileAndProblem) {
  const std::string dir = testing_dirs::FreshTestDir("cityjson_bad");
  Json j = CubeJson();
  j["CityObjects"]["part"]["geometry"][1]["boundaries"][0][2][0][1] = 12;
  ExpectError(CubeFile(dir, j, "index.json"),
              "vertex index 12 out of range (the file has 12 vertices)");
  j = CubeJson();
  j["CityObjects"]["part"]["geometry"][1]["type"] = "Solidd";
  ExpectError(CubeFile(dir, j, "type.json"), "unknown geometry type 'Solidd'");
  j = CubeJson();
  j["vertices"] = Json::array();
  ExpectError(CubeFile(dir, j, "novertices.json"), "has no vertices");
  j = CubeJson();
  j["version"] = "3.0";
  ExpectError(CubeFile(dir, j, "version.json"), "version '3.0'");
  ExpectError(Write(dir, "broken.json", "{\"type\": \"CityJSON\", "), "is not valid JSON");
  // GeometryInstance and points are skipped and counted, not errors.
  j = CubeJson();
  j["CityObjects"]["part"]["geometry"].push_back(
      {{"type", "GeometryInstance"}, {"template", 0}, {"boundaries", {0}}});
  const CityJsonMesh c = ReadCityJson(CubeFile(dir, j, "instance.json"));
  EXPECT_EQ(c.skipped_instances, 1u);
  EXPECT_EQ(c.mesh.num_triangles(), 18u);
}

TEST(CityJson, CommandLineExitsOneNamingTheFile) {
  const std::string exe = std::string(OFFSITE_BINARY_DIR) + "/offsite";
  if (!fs::exists(exe)) GTEST_SKIP() << exe << " is not built";
  const std::string dir = testing_dirs::FreshTestDir("cityjson_cli");
  Json j = CubeJson();
  j["CityObjects"]["part"]["geometry"][1]["type"] = "Solidd";
  const std::string path = CubeFile(dir, j, "bad.city.json");
  const std::string log = dir + "/stderr.txt";
  const int rc = std::system((exe + " scene info " + path + " > /dev/null 2> " + log).c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 1);
  std::ifstream in(log);
  const std::string err((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(err.find("error: "), std::string::npos) << err;
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_NE(err.find("unknown geometry type 'Solidd'"), std::string::npos) << err;
}

// `offsite proxy` and `offsite plan` run on a bare CityJSON file: one building, a tour.
TEST(CityJson, ProxyAndPlanRunOnABareFile) {
  const std::string exe = std::string(OFFSITE_BINARY_DIR) + "/offsite";
  if (!fs::exists(exe)) GTEST_SKIP() << exe << " is not built";
  const std::string dir = testing_dirs::FreshTestDir("cityjson_e2e");
  const std::string path = CubeFile(dir);
  auto run = [&](const std::string& args, const std::string& name) {
    const std::string out = dir + "/" + name + ".json";
    const int rc =
        std::system((exe + " " + args + " > " + out + " 2> " + dir + "/log.txt").c_str());
    EXPECT_EQ(rc, 0) << args;
    return ReadJsonFile(out);
  };
  const Json proxy = run("proxy " + path + " --out " + dir + "/proxy", "proxy");
  EXPECT_EQ(proxy.at("buildings").get<int>(), 1);
  const Json plan =
      run("plan " + path + " --proxy " + dir + "/proxy --out " + dir + "/plan", "plan");
  EXPECT_GT(plan.at("views").get<int>(), 0);
  EXPECT_TRUE(plan.at("safety_ok").get<bool>());
  EXPECT_TRUE(fs::exists(dir + "/plan/path.json"));
}

// The real CityJSON of data/denhaag (CityJSON 0.8, the source of DenHaag_01.gltf): the
// same tile as the glTF scene, its 844 Buildings, the same surface area.
TEST(CityJson, DenHaagMatchesItsGltfConversion) {
  const std::string path = testing_dirs::DataPath("denhaag/DenHaag_01.json");
  ASSERT_TRUE(fs::exists(path)) << "missing from the checkout: " << path;
  const CityJsonMesh c = ReadCityJson(path);
  EXPECT_EQ(c.version, "0.8");
  EXPECT_EQ(c.num_city_objects, 2498);
  EXPECT_EQ(c.num_buildings, 844);
  EXPECT_EQ(c.crs, "");  // the file names no reference system (scene.json may)
  // Every building triangle has a semantic label; the rest are the TINRelief's 5,595
  // triangles (labelled ground by the object type).
  EXPECT_EQ(c.semantic_triangles + 5595, c.mesh.num_triangles());
  const Scene s = LoadScene(path);
  const Scene g = LoadScene("DenHaag");
  // The metadata's geographicalExtent, in metres, with unit_scale 1 and offset 0.
  const auto b = s.mesh.Bounds();
  const Eigen::Vector3d lo = s.ToInputFrame(b.min()), hi = s.ToInputFrame(b.max());
  EXPECT_NEAR(lo.x(), 78248.66, 1e-3);
  EXPECT_NEAR(lo.y(), 457604.591, 1e-3);
  EXPECT_NEAR(lo.z(), 2.463, 1e-3);
  EXPECT_NEAR(hi.x(), 79036.024, 1e-3);
  EXPECT_NEAR(hi.y(), 458276.439, 1e-3);
  EXPECT_NEAR(hi.z(), 37.481, 1e-3);
  const auto gb = g.mesh.Bounds();
  EXPECT_LT((s.ToInputFrame(b.min()) - g.ToInputFrame(gb.min())).norm(), 1e-3);
  EXPECT_LT((s.ToInputFrame(b.max()) - g.ToInputFrame(gb.max())).norm(), 1e-3);
  // Buildings: the file's Buildings (844, each with its parts); the glTF's objects give 806.
  EXPECT_EQ(s.num_buildings, 844);
  EXPECT_NEAR(s.num_buildings, g.num_buildings, 0.06 * g.num_buildings);
  EXPECT_NEAR(s.mesh.SurfaceArea(), g.mesh.SurfaceArea(), 0.01 * g.mesh.SurfaceArea());
  // Semantic labels: the ground is exactly the TINRelief's triangles; floors (GroundSurfaces)
  // are `unknown` and match the glTF's down-facing faces (inferred floors); and ground faces
  // are in no building.
  const MeshStats st = ComputeMeshStats(s.mesh), gt = ComputeMeshStats(g.mesh);
  EXPECT_EQ(st.triangles_by_label.at("ground"), 5595u);
  EXPECT_NEAR(st.area_by_label_m2.at("unknown"), gt.area_by_label_m2.at("unknown"),
              0.01 * gt.area_by_label_m2.at("unknown"));
  EXPECT_EQ(st.triangles_by_label.at("roof") + st.triangles_by_label.at("wall") +
                st.triangles_by_label.at("unknown"),
            c.semantic_triangles);
  size_t ground_in_building = 0;
  for (size_t t = 0; t < s.mesh.num_triangles(); ++t)
    ground_in_building +=
        s.mesh.triangle_labels[t] == SurfaceLabel::kGround && s.mesh.triangle_building_ids[t] >= 0;
  EXPECT_EQ(ground_in_building, 0u);
}

}  // namespace
}  // namespace offsite
