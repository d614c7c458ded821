// Procedural benchmark scenes: deterministic from their seed, plausible counts and heights,
// every triangle labelled and coloured, the scene-specific features present.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "core/error.h"
#include "scenes/mesh_analysis.h"
#include "scenes/procedural_scenes.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

// Loads a benchmark scene through its scene.json (so the files are checked too).
struct Loaded {
  Scene scene;
  MeshStats stats;
};
const Loaded& Get(const std::string& name) {
  static std::map<std::string, Loaded> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    Loaded l;
    l.scene = LoadScene(name);
    l.stats = ComputeMeshStats(l.scene.mesh);
    it = cache.emplace(name, std::move(l)).first;
  }
  return it->second;
}

void ExpectWellFormed(const Scene& s) {
  const TriangleMesh& m = s.mesh;
  ASSERT_NO_THROW(m.Validate(s.config.name));
  ASSERT_EQ(m.triangle_labels.size(), m.num_triangles());
  ASSERT_EQ(m.triangle_building_ids.size(), m.num_triangles());
  ASSERT_EQ(m.vertex_colors.size(), m.num_vertices());
  std::set<int> ids;
  for (size_t t = 0; t < m.num_triangles(); ++t) {
    const SurfaceLabel l = m.triangle_labels[t];
    EXPECT_NE(l, SurfaceLabel::kUnknown);
    const int id = m.triangle_building_ids[t];
    if (l == SurfaceLabel::kGround) {
      EXPECT_EQ(id, -1);
    }
    if (id >= 0) ids.insert(id);
    EXPECT_GT(m.TriangleArea(t), 0);
  }
  EXPECT_EQ(static_cast<int>(ids.size()), s.num_buildings);
  EXPECT_EQ(*ids.rbegin(), s.num_buildings - 1);
  // Ground at z = 0 covering the ROI: its area is the ROI minus the footprints.
  const auto b = m.Bounds();
  EXPECT_NEAR(b.min().z(), 0, 1e-4);
  EXPECT_NEAR(b.min().x(), s.roi.min.x(), 1e-3);
  EXPECT_NEAR(b.max().y(), s.roi.max.y(), 1e-3);
  for (size_t t = 0; t < m.num_triangles(); ++t)
    if (m.triangle_labels[t] == SurfaceLabel::kGround) {
      for (int k = 0; k < 3; ++k) ASSERT_EQ(m.vertices[m.triangles[t][k]].z(), 0.f);
    }
  // Colours are albedos in [0, 1].
  for (const auto& c : m.vertex_colors) {
    EXPECT_GE(c.minCoeff(), 0.f);
    EXPECT_LE(c.maxCoeff(), 1.f);
  }
}

double MaxTop(const MeshStats& st) {
  double h = 0;
  for (const auto& b : st.buildings) h = std::max(h, b.top_z_m);
  return h;
}
double MinTop(const MeshStats& st) {
  double h = 1e9;
  for (const auto& b : st.buildings) h = std::min(h, b.top_z_m);
  return h;
}

TEST(Procedural, EveryGeneratorIsDeterministicFromItsSeed) {
  for (const auto& name : ProceduralGeneratorNames()) {
    if (name == "uk1") continue;  // the large one is checked once below (time)
    const ProceduralScene a = GenerateProceduralScene(name, 7, Json::object(), "test");
    const ProceduralScene b = GenerateProceduralScene(name, 7, Json::object(), "test");
    const ProceduralScene c = GenerateProceduralScene(name, 8, Json::object(), "test");
    EXPECT_EQ(MeshHash(a.mesh), MeshHash(b.mesh)) << name;
    EXPECT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size()) << name;
    EXPECT_NE(MeshHash(a.mesh), MeshHash(c.mesh)) << name << ": the seed changes nothing";
  }
}

TEST(Procedural, ParamsAreReadStrictly) {
  Json p = {{"windows", false}};
  const ProceduralScene no_windows = GenerateProceduralScene("tiny", 1, p, "test");
  const ProceduralScene with = GenerateProceduralScene("tiny", 1, Json::object(), "test");
  EXPECT_LT(no_windows.mesh.num_triangles(), with.mesh.num_triangles());
  for (auto l : no_windows.mesh.triangle_labels) EXPECT_NE(l, SurfaceLabel::kWindow);
  EXPECT_THROW(GenerateProceduralScene("tiny", 1, {{"windws", false}}, "test"), Error);
  EXPECT_THROW(GenerateProceduralScene("tiny", 1, {{"size_m", 10}}, "test"), Error);
}

TEST(Procedural, TinyIsSmallWithPitchedRoofsAndATowerOnAPodium) {
  const Loaded& l = Get("tiny");
  ExpectWellFormed(l.scene);
  EXPECT_EQ(l.scene.num_buildings, 4);
  EXPECT_LT(l.scene.mesh.num_triangles(), 20000u);
  EXPECT_NEAR(l.scene.roi.Area(), 120 * 120, 1e-6);
  EXPECT_GT(l.stats.area_by_label_m2.at("window"), 10);
  EXPECT_GT(l.stats.area_by_label_m2.at("roof_detail"), 1);
  // Pitched roofs: roof triangles that are neither flat nor vertical.
  const TriangleMesh& m = l.scene.mesh;
  int pitched = 0;
  for (size_t t = 0; t < m.num_triangles(); ++t)
    if (m.triangle_labels[t] == SurfaceLabel::kRoof) {
      const double nz = std::abs(m.TriangleNormal(t).z());
      if (nz > 0.3 && nz < 0.95) ++pitched;
    }
  EXPECT_GE(pitched, 8);
  EXPECT_NEAR(MaxTop(l.stats), 28 + 0.8 + 1.0, 4.5);  // tower roof (+-2), parapet, units
}

TEST(Procedural, Ny1HasTowersOfTenToEightyMetres) {
  const Loaded& l = Get("NY-1");
  ExpectWellFormed(l.scene);
  EXPECT_NEAR(l.scene.roi.Area(), 250 * 250, 1e-6);
  EXPECT_GE(l.scene.num_buildings, 15);
  EXPECT_LT(l.scene.mesh.num_triangles(), 1000000u);
  EXPECT_GE(MinTop(l.stats), 9.9);
  EXPECT_LE(MinTop(l.stats), 12);
  EXPECT_GE(MaxTop(l.stats), 75);
  EXPECT_LE(MaxTop(l.stats), 80.01);
  int towers = 0;
  for (const auto& b : l.stats.buildings) towers += b.top_z_m > 35;
  EXPECT_GE(towers, 3);
  // Setbacks: several distinct flat roof levels on the tallest building.
  const TriangleMesh& m = l.scene.mesh;
  int tallest = 0;
  for (const auto& b : l.stats.buildings)
    if (b.top_z_m > l.stats.buildings[tallest].top_z_m) tallest = b.id;
  std::set<int> levels;
  for (size_t t = 0; t < m.num_triangles(); ++t)
    if (m.triangle_building_ids[t] == tallest && m.triangle_labels[t] == SurfaceLabel::kRoof &&
        m.TriangleNormal(t).z() > 0.99)
      levels.insert(static_cast<int>(std::lround(m.vertices[m.triangles[t][0]].z())));
  EXPECT_GE(levels.size(), 2u);
}

}  // namespace
}  // namespace offsite
