// Scene loading: mesh file round trips, recentring precision, scene.json handling, bad
// inputs (each a clear error naming the file), and the real DenHaag mesh.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/ply_io.h"
#include "scenes/mesh_analysis.h"
#include "scenes/scene_loader.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) { return testing_dirs::FreshTestDir("scene_loader_" + name); }

// Two buildings on a ground quad: labels, building ids, colours.
TriangleMesh SmallMesh() {
  TriangleMesh m;
  AddQuad(&m, {-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}, SurfaceLabel::kGround, -1);
  AddQuad(&m, {0, 0, 0}, {2, 0, 0}, {2, 0, 3}, {0, 0, 3}, SurfaceLabel::kWall, 0);
  AddQuad(&m, {0, 0, 3}, {2, 0, 3}, {2, 2, 3}, {0, 2, 3}, SurfaceLabel::kRoof, 0);
  AddTriangle(&m, {5.125f, 5, 0}, {6, 5, 0}, {6, 5.333333f, 4.5f}, SurfaceLabel::kWall, 1);
  AddTriangle(&m, {5, 7, 4}, {6, 7, 4}, {5.5f, 7.5f, 4.25f}, SurfaceLabel::kRoofDetail, 1);
  for (size_t i = 0; i < m.vertices.size(); ++i)
    m.vertex_colors.emplace_back(0.1f * (i % 10), 0.5f, 1.0f - 0.05f * (i % 20));
  return m;
}

// Triangles as sorted triples of corner positions (order-free, index-free comparison).
std::multiset<std::array<float, 9>> TriangleSet(const TriangleMesh& m) {
  std::multiset<std::array<float, 9>> s;
  for (const auto& f : m.triangles) {
    // Rotate so the smallest corner comes first (keeps the winding).
    int first = 0;
    for (int k = 1; k < 3; ++k) {
      const auto& a = m.vertices[f[k]];
      const auto& b = m.vertices[f[first]];
      if (std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z())) first = k;
    }
    std::array<float, 9> t;
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) t[3 * k + c] = m.vertices[f[(first + k) % 3]][c];
    s.insert(t);
  }
  return s;
}

void ExpectSameTriangles(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.num_triangles(), b.num_triangles());
  EXPECT_EQ(TriangleSet(a), TriangleSet(b));
}

TEST(MeshFiles, PlyRoundTripKeepsTrianglesLabelsAndColours) {
  const fs::path dir = TempDir("ply");
  const TriangleMesh m = SmallMesh();
  const std::string path = (dir / "m.ply").string();
  WriteMeshFile(path, m);
  const TriangleMesh r = ReadMeshFile(path);
  ASSERT_EQ(r.num_vertices(), m.num_vertices());
  ExpectSameTriangles(m, r);
  EXPECT_EQ(r.triangle_labels, m.triangle_labels);
  EXPECT_EQ(r.triangle_building_ids, m.triangle_building_ids);
  ASSERT_EQ(r.vertex_colors.size(), m.vertex_colors.size());
  for (size_t i = 0; i < m.vertex_colors.size(); ++i)
    EXPECT_NEAR((r.vertex_colors[i] - m.vertex_colors[i]).cwiseAbs().maxCoeff(), 0, 1.0 / 255);
  EXPECT_FALSE(fs::exists(dir / "m.partial.ply"));
}

TEST(MeshFiles, ObjRoundTripKeepsTrianglesLabelsBuildingsAndColours) {
  const fs::path dir = TempDir("obj");
  const TriangleMesh m = SmallMesh();
  const std::string path = (dir / "m.obj").string();
  WriteMeshFile(path, m);
  const TriangleMesh r = ReadMeshFile(path);
  ExpectSameTriangles(m, r);
  // Labels and building ids come back through the object names.
  std::map<std::array<float, 3>, std::pair<int, int>> by_centroid_in, by_centroid_out;
  auto key = [](const TriangleMesh& x, size_t t) {
    Eigen::Vector3f c = (x.vertices[x.triangles[t][0]] + x.vertices[x.triangles[t][1]] +
                         x.vertices[x.triangles[t][2]]) / 3;
    return std::array<float, 3>{c.x(), c.y(), c.z()};
  };
  ASSERT_EQ(r.triangle_labels.size(), r.num_triangles());
  ASSERT_EQ(r.triangle_building_ids.size(), r.num_triangles());
  for (size_t t = 0; t < m.num_triangles(); ++t)
    by_centroid_in[key(m, t)] = {static_cast<int>(m.triangle_labels[t]), m.triangle_building_ids[t]};
  for (size_t t = 0; t < r.num_triangles(); ++t)
    by_centroid_out[key(r, t)] = {static_cast<int>(r.triangle_labels[t]), r.triangle_building_ids[t]};
  EXPECT_EQ(by_centroid_in, by_centroid_out);
  ASSERT_EQ(r.vertex_colors.size(), r.num_vertices());
}

TEST(MeshFiles, GlbRoundTripKeepsTriangles) {
  const fs::path dir = TempDir("glb");
  const TriangleMesh m = SmallMesh();
  const std::string path = (dir / "m.glb").string();
  WriteMeshFile(path, m);
  const TriangleMesh r = ReadMeshFile(path);
  ExpectSameTriangles(m, r);
  ASSERT_EQ(r.triangle_labels.size(), r.num_triangles());
  EXPECT_EQ(r.vertex_colors.size(), r.num_vertices());
}

TEST(MeshFiles, UnsupportedExtensionIsAnError) {
  const fs::path dir = TempDir("ext");
  EXPECT_THROW(WriteMeshFile((dir / "m.xyz").string(), SmallMesh()), Error);
}

// Expects an offsite::Error whose message contains `needle` (the file name) and `what`.
template <typename F>
void ExpectErrorNaming(F&& f, const std::string& needle, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no error for " << needle;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(BadInputs, EachIsAClearErrorNamingTheFile) {
  const fs::path dir = TempDir("bad");
  // Missing file.
  ExpectErrorNaming([&] { ReadMeshFile((dir / "missing.obj").string()); }, "missing.obj",
                    "no such file");
  // Empty file.
  { std::ofstream((dir / "empty.obj").string()); }
  ExpectErrorNaming([&] { ReadMeshFile((dir / "empty.obj").string()); }, "empty.obj", "empty");
  { std::ofstream((dir / "empty.ply").string()); }
  ExpectErrorNaming([&] { ReadMeshFile((dir / "empty.ply").string()); }, "empty.ply", "empty");
  // Truncated PLY: a valid file cut in the middle of its face list.
  {
    const std::string full = (dir / "full.ply").string();
    WriteMeshFile(full, SmallMesh());
    std::string bytes = ReadFileToString(full);
    bytes.resize(bytes.size() - 20);
    std::ofstream((dir / "truncated.ply").string(), std::ios::binary) << bytes;
  }
  ExpectErrorNaming([&] { ReadMeshFile((dir / "truncated.ply").string()); }, "truncated.ply", "");
  // NaN vertex, in PLY and OBJ.
  {
    std::ofstream out((dir / "nan.ply").string());
    out << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
           "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
           "0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n";
  }
  ExpectErrorNaming([&] { ReadMeshFile((dir / "nan.ply").string()); }, "nan.ply", "NaN");
  {
    std::ofstream out((dir / "nan.obj").string());
    out << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n";
  }
  ExpectErrorNaming([&] { ReadMeshFile((dir / "nan.obj").string()); }, "nan.obj", "");
  // No faces (points only).
  {
    std::ofstream out((dir / "points.obj").string());
    out << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  }
  ExpectErrorNaming([&] { ReadMeshFile((dir / "points.obj").string()); }, "points.obj", "");
  // Garbage that no importer understands.
  {
    std::ofstream out((dir / "garbage.fbx").string());
    out << "this is not a mesh at all\n";
  }
  ExpectErrorNaming([&] { ReadMeshFile((dir / "garbage.fbx").string()); }, "garbage.fbx", "");
  // Unknown scene.json key.
  {
    WriteMeshFile((dir / "ok.ply").string(), SmallMesh());
    std::ofstream out((dir / "scene.json").string());
    out << R"({"name": "x", "mesh": {"path": "ok.ply"}, "colour": "blue"})";
  }
  ExpectErrorNaming([&] { LoadScene((dir / "scene.json").string()); }, "scene.json", "colour");
  // Unknown generator parameter.
  {
    std::ofstream out((dir / "gen.json").string());
    out << R"({"name": "g", "generator": {"name": "tiny", "params": {"windowz": false}}})";
  }
  ExpectErrorNaming([&] { LoadScene((dir / "gen.json").string()); }, "gen.json", "windowz");
  // Unknown generator.
  {
    std::ofstream out((dir / "gen2.json").string());
    out << R"({"name": "g", "generator": {"name": "atlantis"}})";
  }
  ExpectErrorNaming([&] { LoadScene((dir / "gen2.json").string()); }, "gen2.json", "atlantis");
  // A scene whose mesh file is missing names the mesh.
  {
    std::ofstream out((dir / "nomesh.json").string());
    out << R"({"name": "x", "mesh": {"path": "nothere.glb"}})";
  }
  ExpectErrorNaming([&] { LoadScene((dir / "nomesh.json").string()); }, "nothere.glb", "no such file");
  // Not a scene at all.
  ExpectErrorNaming([&] { LoadScene("no-such-scene-name"); }, "no-such-scene-name", "");
}

TEST(Recentring, KeepsMillimetrePrecisionAtMillionMetreOffsets) {
  const fs::path dir = TempDir("recentre");
  // A PLY with double coordinates near (1e6, 2e6): float alone would round to 0.06-0.25 m.
  const Eigen::Vector3d base(1000000.1234, 2000000.5678, 15.25);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 50; ++i)
    pts.push_back(base + Eigen::Vector3d(0.001 * i * 37, 0.0013 * i * 41, 0.0007 * i));
  {
    std::ofstream out((dir / "utm.ply").string());
    out << "ply\nformat ascii 1.0\nelement vertex " << pts.size()
        << "\nproperty double x\nproperty double y\nproperty double z\nelement face "
        << pts.size() - 2 << "\nproperty list uchar int vertex_indices\nend_header\n";
    out.precision(17);
    for (const auto& p : pts) out << p.x() << " " << p.y() << " " << p.z() << "\n";
    for (size_t i = 0; i + 2 < pts.size(); ++i) out << "3 0 " << i + 1 << " " << i + 2 << "\n";
  }
  const Scene scene = LoadScene((dir / "utm.ply").string());
  EXPECT_GT(scene.origin.norm(), 1e6);
  ASSERT_EQ(scene.mesh.num_vertices(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d back = scene.ToInputFrame(scene.mesh.vertices[i].cast<double>());
    EXPECT_LT((back - pts[i]).cwiseAbs().maxCoeff(), 1e-3) << i;
  }
  // Local coordinates are small; the lowest point is at z = 0.
  EXPECT_LT(scene.mesh.Bounds().max().cwiseAbs().maxCoeff(), 10);
  EXPECT_NEAR(scene.mesh.Bounds().min().z(), 0, 1e-6);

  // Offsets from scene.json on a millimetre mesh (the DenHaag convention): exact to 1 mm.
  TriangleMesh mm;
  AddQuad(&mm, {0, 0, 0}, {787364, 0, 0}, {787364, 671848, 0}, {0, 671848, 0}, SurfaceLabel::kGround);
  AddTriangle(&mm, {123457, 234567, 0}, {123999, 234567, 0}, {123457, 234999, 35018},
              SurfaceLabel::kWall, 0);
  WriteMeshFile((dir / "mm.ply").string(), mm);
  {
    std::ofstream out((dir / "mm.json").string());
    out << R"({"name": "mm", "mesh": {"path": "mm.ply", "unit_scale": 0.001,
               "offset": [1078248.66, 2457604.591, 2.463], "crs": "EPSG:28992"}})";
  }
  const Scene s2 = LoadScene((dir / "mm.json").string());
  const Eigen::Vector3d expect(1078248.66 + 123.999, 2457604.591 + 234.567, 2.463);
  bool found = false;
  for (const auto& v : s2.mesh.vertices) {
    const Eigen::Vector3d back = s2.ToInputFrame(v.cast<double>());
    if ((back - expect).norm() < 1e-3) found = true;
  }
  EXPECT_TRUE(found);
  EXPECT_NEAR(s2.origin.z(), 2.463, 1e-9);
}

TEST(Frames, YUpFilesAreRotatedToZUpAndScaled) {
  const fs::path dir = TempDir("yup");
  TriangleMesh m;
  // A wall 3 units tall along +y (up in the file).
  AddTriangle(&m, {0, 0, 0}, {2, 0, 0}, {0, 3, 0}, SurfaceLabel::kWall, 0);
  // And a ground triangle (the file's x-z plane), reaching file z = -2 (north 4 m).
  AddTriangle(&m, {0, 0, 0}, {0, 0, -2}, {2, 0, 0}, SurfaceLabel::kGround, -1);
  WriteMeshFile((dir / "y.ply").string(), m);
  {
    std::ofstream out((dir / "y.json").string());
    out << R"({"name": "y", "mesh": {"path": "y.ply", "up_axis": "y", "unit_scale": 2.0,
               "offset": [10, 20, 30]}})";
  }
  const Scene s = LoadScene((dir / "y.json").string());
  EXPECT_EQ(s.origin, Eigen::Vector3d::Zero());
  const auto b = s.mesh.Bounds();
  EXPECT_NEAR(b.min().z(), 30, 1e-5);
  EXPECT_NEAR(b.max().z(), 36, 1e-5);  // file y (3) * 2 + 30
  EXPECT_NEAR(b.max().x(), 14, 1e-5);
  EXPECT_NEAR(b.max().y(), 24, 1e-5);  // file -z (2) * 2 + 20
}

TEST(Scenes, RoiFromConfigOrMeshBoundsWithMargin) {
  const fs::path dir = TempDir("roi");
  WriteMeshFile((dir / "m.ply").string(), SmallMesh());
  {
    std::ofstream out((dir / "a.json").string());
    out << R"({"name": "a", "mesh": {"path": "m.ply"}, "roi_margin_m": 5})";
  }
  const Scene a = LoadScene((dir / "a.json").string());
  EXPECT_NEAR(a.roi.min.x(), -15, 1e-9);
  EXPECT_NEAR(a.roi.max.y(), 15, 1e-9);
  EXPECT_NEAR(a.roi.Area(), 900, 1e-6);
  {
    std::ofstream out((dir / "b.json").string());
    out << R"({"name": "b", "mesh": {"path": "m.ply"}, "roi": {"min": [-1, -2], "max": [3, 4]}})";
  }
  const Scene b = LoadScene((dir / "b.json").string());
  EXPECT_NEAR(b.roi.Area(), 24, 1e-9);
  EXPECT_EQ(b.num_buildings, 2);  // the ids stored in the PLY
  // Without stored ids (STL), buildings are the connected components of non-ground faces:
  // the box's wall and roof, the loose wall triangle, the loose detail triangle.
  WriteMeshFile((dir / "m.stl").string(), SmallMesh());
  const Scene c = LoadScene((dir / "m.stl").string());
  EXPECT_EQ(c.num_buildings, 3);
}

TEST(Scenes, LabelsAreInferredWhenAFileHasNone) {
  const fs::path dir = TempDir("infer");
  {
    std::ofstream out((dir / "plain.obj").string());
    out << "v -5 -5 0\nv 5 -5 0\nv 5 5 0\nv -5 5 0\n"   // ground
           "v 0 0 0\nv 1 0 0\nv 1 0 3\nv 0 0 3\n"       // wall
           "v 0 0 3\nv 1 0 3\nv 1 1 4\n"                 // pitched roof
           "f 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\nf 9 10 11\n";
  }
  const Scene s = LoadScene((dir / "plain.obj").string());
  const MeshStats st = ComputeMeshStats(s.mesh);
  EXPECT_NEAR(st.area_by_label_m2.at("ground"), 100, 1e-4);
  EXPECT_NEAR(st.area_by_label_m2.at("wall"), 3, 1e-4);
  EXPECT_GT(st.area_by_label_m2.at("roof"), 0.5);
  EXPECT_EQ(s.num_buildings, 1);
}

// Row houses that share a party wall's vertices: one connected component, but two objects
// of the file (OBJ "o" and "g" names; glTF nodes alike), so two buildings. A file whose
// objects span the scene (a node per material) falls back to components.
TEST(Scenes, BuildingsAreTheFileObjectsWhereItHasThem) {
  const fs::path dir = TempDir("objects");
  const char* houses =
      "v 0 0 0\nv 10 0 0\nv 10 0 6\nv 0 0 6\n"     // house a, front wall
      "v 10 8 0\nv 10 8 6\n"                           // the party wall x = 10 (shared)
      "v 20 0 0\nv 20 0 6\n"                           // house b, front wall
      "v 0 8 6\nv 20 8 6\n";
  const char* faces_a = "f 1 2 3\nf 1 3 4\nf 2 5 6\nf 2 6 3\nf 4 3 6\nf 4 6 9\n";
  const char* faces_b = "f 2 7 8\nf 2 8 3\nf 3 8 10\nf 3 10 6\n";
  for (const char* kw : {"o", "g"}) {
    const fs::path obj = dir / (std::string("rows_") + kw + ".obj");
    {
      std::ofstream out(obj.string());
      out << houses << kw << " house_a\n" << faces_a << kw << " house_b\n" << faces_b;
    }
    const Scene s = LoadScene(obj.string());
    EXPECT_EQ(s.num_buildings, 2) << kw;
    // The party wall belongs to house a, house b's front wall to b.
    EXPECT_NE(s.mesh.triangle_building_ids[2], s.mesh.triangle_building_ids[6]) << kw;
    EXPECT_EQ(s.mesh.triangle_building_ids[0], s.mesh.triangle_building_ids[2]) << kw;
  }
  {
    // The same houses without object names: one component.
    std::ofstream out((dir / "rows_plain.obj").string());
    out << houses << faces_a << faces_b;
  }
  EXPECT_EQ(LoadScene((dir / "rows_plain.obj").string()).num_buildings, 1);
  {
    // Two far-apart houses split by material-like objects spanning both ("walls", "roofs"):
    // not buildings, so the components count.
    std::ofstream out((dir / "materials.obj").string());
    out << "v 0 0 0\nv 10 0 0\nv 10 0 6\nv 0 0 6\nv 0 8 6\nv 10 8 6\n"
           "v 400 0 0\nv 410 0 0\nv 410 0 6\nv 400 0 6\nv 400 8 6\nv 410 8 6\n"
           "o walls\nf 1 2 3\nf 1 3 4\nf 7 8 9\nf 7 9 10\n"
           "o roofs\nf 4 3 6\nf 4 6 5\nf 10 9 12\nf 10 12 11\n";
  }
  EXPECT_EQ(LoadScene((dir / "materials.obj").string()).num_buildings, 2);
}

TEST(DenHaag, LoadsWithHundredsOfBuildings) {
  const fs::path data = testing_dirs::DataPath("denhaag/DenHaag_01.gltf");
  ASSERT_TRUE(fs::exists(data)) << "missing from the checkout: " << data;
  const Scene s = LoadScene("DenHaag");
  EXPECT_EQ(s.config.crs, "EPSG:28992");
  EXPECT_GT(s.mesh.num_triangles(), 40000u);
  EXPECT_GE(s.num_buildings, 300);
  EXPECT_LE(s.num_buildings, 2000);
  // Recentred: the origin is in RD New metres, local coordinates within the 787 x 672 m tile.
  EXPECT_GT(s.origin.x(), 78000);
  EXPECT_GT(s.origin.y(), 457000);
  const auto b = s.mesh.Bounds();
  EXPECT_NEAR(b.max().x() - b.min().x(), 787.364, 0.01);
  EXPECT_NEAR(b.max().y() - b.min().y(), 671.848, 0.01);
  EXPECT_NEAR(b.min().z(), 0, 1e-6);
  EXPECT_NEAR(b.max().z(), 35.018, 0.01);
  // The input frame comes back exactly: the tile's lower corner is the documented offset.
  const Eigen::Vector3d corner = s.ToInputFrame(b.min());
  EXPECT_NEAR(corner.x(), 78248.66, 1e-3);
  EXPECT_NEAR(corner.y(), 457604.591, 1e-3);
  EXPECT_NEAR(corner.z(), 2.463, 1e-3);
  const MeshStats st = ComputeMeshStats(s.mesh);
  EXPECT_GT(st.area_by_label_m2.at("wall"), 1000);
  EXPECT_GT(st.area_by_label_m2.at("roof"), 1000);
  // The TIN terrain (one wall-less sheet over most of the tile) is ground.
  EXPECT_GT(st.area_by_label_m2.at("ground"), 100000);
  for (size_t t = 0; t < s.mesh.num_triangles(); ++t)
    if (s.mesh.triangle_labels[t] == SurfaceLabel::kGround) {
      ASSERT_EQ(s.mesh.triangle_building_ids[t], -1);
    }
}

}  // namespace
}  // namespace offsite
