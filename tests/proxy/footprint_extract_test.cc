// Footprints extracted from ground-truth meshes of known shapes (built in code as extruded
// polygons over a ground plane): outlines, areas, heights and layers against the exact truth.
#include <gtest/gtest.h>

#include <cmath>

#include "core/proxy.h"
#include "proxy/footprint_extract.h"
#include "proxy/proxy_builder.h"

namespace offsite {
namespace {

constexpr double kCell = 0.5;

Ring Rotated(const Ring& r, double deg, const Vec2& about) {
  const double a = deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  Ring out;
  for (const auto& p : r) {
    const Vec2 d = p - about;
    out.push_back(about + Vec2(c * d.x() - s * d.y(), s * d.x() + c * d.y()));
  }
  return out;
}

Ring Rect(double x0, double y0, double x1, double y1) {
  return {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
}

// A ground-truth mesh: the proxy surface of exact buildings over a 120 m ROI.
struct Truth {
  Proxy proxy;
  TriangleMesh mesh;
  Roi roi;
};

Truth MakeTruth(const std::vector<ProxyBuilding>& buildings) {
  Truth t;
  t.roi.min = Vec2(-60, -60);
  t.roi.max = Vec2(60, 60);
  t.proxy.roi = t.roi;
  t.proxy.buildings = buildings;
  for (auto& b : t.proxy.buildings)
    for (auto& l : b.layers) Normalize(&l.footprint);
  t.mesh = ProxySurfaceMesh(t.proxy);
  return t;
}

ProxyBuilding Building(const Polygon& footprint, double height, double base = 0) {
  ProxyBuilding b;
  b.layers.push_back({footprint, base, height});
  return b;
}

ProxyBuildResult Extract(const Truth& t, const std::string& detail) {
  ProxyOptions o;
  o.detail = detail;
  o.cell_m = kCell;
  return BuildProxyFromMesh(t.mesh, t.roi, 0.0, o);
}

std::vector<Vec2> AllPoints(const Polygon& p) { return p.outer; }

// Checks the three detail levels of a one-layer building against the exact footprint.
void CheckShape(const Polygon& truth, double height, size_t expect_holes) {
  Polygon exact = truth;
  Normalize(&exact);
  const Truth t = MakeTruth({Building(exact, height)});
  const ProxyBuildResult detailed = Extract(t, "detailed");
  ASSERT_EQ(detailed.num_buildings(), 1);
  ASSERT_EQ(detailed.proxy.buildings[0].layers.size(), 1u);
  const ProxyLayer& l = detailed.proxy.buildings[0].layers[0];
  EXPECT_GE(IoU(l.footprint, exact), 0.95);
  EXPECT_EQ(l.footprint.holes.size(), expect_holes);
  EXPECT_NEAR(Area(l.footprint), Area(exact), 0.02 * Area(exact));
  EXPECT_NEAR(l.z_top_m, height, kCell);
  EXPECT_DOUBLE_EQ(l.z_base_m, 0.0);
  // Few vertices: simplified, not a staircase.
  EXPECT_LT(l.footprint.outer.size(), 4 * exact.outer.size());

  const ProxyBuildResult hull = Extract(t, "hull");
  ASSERT_EQ(hull.num_buildings(), 1);
  const double hull_exact = std::abs(SignedArea(ConvexHull(AllPoints(exact))));
  EXPECT_NEAR(Area(hull.proxy.buildings[0].layers[0].footprint), hull_exact, 0.02 * hull_exact);
  EXPECT_TRUE(hull.proxy.buildings[0].layers[0].footprint.holes.empty());

  const ProxyBuildResult bbox = Extract(t, "bbox");
  ASSERT_EQ(bbox.num_buildings(), 1);
  const Polygon& rect = bbox.proxy.buildings[0].layers[0].footprint;
  EXPECT_EQ(rect.outer.size(), 4u);
  const double bbox_exact = std::abs(SignedArea(MinAreaRectangle(AllPoints(exact))));
  EXPECT_NEAR(Area(rect), bbox_exact, 0.02 * bbox_exact);
  EXPECT_GT(SignedArea(rect.outer), 0);  // counter-clockwise
}

TEST(FootprintExtract, RotatedBox) {
  Polygon box;
  box.outer = Rotated(Rect(-10, -15, 10, 15), 30.0, Vec2(0, 0));
  CheckShape(box, 15.0, 0);
}

TEST(FootprintExtract, AxisAlignedBoxAreaIsUnbiased) {
  // Edges off the cell grid by a quarter cell: the cells' area is exact on average, and the
  // half-cell correction must not shrink the outline to the boundary cell centres.
  Polygon box;
  box.outer = Rect(-10.13, -7.38, 12.37, 8.12);
  const Truth t = MakeTruth({Building(box, 9.0)});
  const ProxyBuildResult r = Extract(t, "detailed");
  ASSERT_EQ(r.num_buildings(), 1);
  const double a = Area(r.proxy.buildings[0].layers[0].footprint);
  EXPECT_NEAR(a, Area(box), 0.01 * Area(box));
  // Without the correction the area would be about (22.5 - 0.5) * (15.5 - 0.5) = 330 m^2.
  EXPECT_GT(a, 340.0);
}

TEST(FootprintExtract, LShape) {
  Polygon l;
  l.outer = Rotated({Vec2(0, 0), Vec2(30, 0), Vec2(30, 10), Vec2(10, 10), Vec2(10, 25), Vec2(0, 25)},
                    12.0, Vec2(15, 12));
  for (auto& p : l.outer) p -= Vec2(15, 12);
  CheckShape(l, 12.0, 0);
}

TEST(FootprintExtract, UShape) {
  Polygon u;
  u.outer = {Vec2(-20, -15), Vec2(20, -15), Vec2(20, 15), Vec2(10, 15), Vec2(10, -5),
             Vec2(-10, -5),  Vec2(-10, 15), Vec2(-20, 15)};
  CheckShape(u, 18.0, 0);
}

TEST(FootprintExtract, CourtyardIsAHole) {
  Polygon c;
  c.outer = Rotated(Rect(-20, -16, 20, 16), 20.0, Vec2(0, 0));
  c.holes.push_back(Rotated(Rect(-10, -7, 10, 7), 20.0, Vec2(0, 0)));
  CheckShape(c, 20.0, 1);
}

TEST(FootprintExtract, TowerOnPodiumGivesTwoLayers) {
  ProxyBuilding b;
  Polygon podium, tower, chimney;
  podium.outer = Rect(-20, -20, 20, 20);
  tower.outer = Rect(-13, -8, 3, 8);
  chimney.outer = Rect(12, 12, 13, 13);  // roof detail: too small for a layer
  b.layers.push_back({podium, 0.0, 10.0});
  b.layers.push_back({tower, 10.0, 42.0});
  b.layers.push_back({chimney, 10.0, 13.0});
  const Truth t = MakeTruth({b});
  for (const std::string detail : {"detailed", "hull", "bbox"}) {
    SCOPED_TRACE(detail);
    const ProxyBuildResult r = Extract(t, detail);
    ASSERT_EQ(r.num_buildings(), 1);
    const auto& layers = r.proxy.buildings[0].layers;
    ASSERT_EQ(layers.size(), 2u);
    EXPECT_NEAR(layers[0].z_base_m, 0.0, 1e-9);
    EXPECT_NEAR(layers[0].z_top_m, 10.0, kCell);
    EXPECT_DOUBLE_EQ(layers[1].z_base_m, layers[0].z_top_m);  // stacked exactly
    EXPECT_NEAR(layers[1].z_top_m, 42.0, kCell);
    EXPECT_GE(IoU(layers[0].footprint, podium), 0.95);
    EXPECT_GE(IoU(layers[1].footprint, tower), 0.95);
    EXPECT_NEAR(r.proxy.buildings[0].true_height_m, 42.0, kCell);
  }
}

TEST(FootprintExtract, SetbackTowerGivesThreeLayersAndTwoTowersTwoUpperLayers) {
  ProxyBuilding setback;
  Polygon base, mid, top;
  base.outer = Rect(-25, -25, 25, 25);
  mid.outer = Rect(-15, -15, 15, 15);
  top.outer = Rect(-8, -8, 8, 8);
  setback.layers = {{base, 0, 12}, {mid, 12, 30}, {top, 30, 55}};
  const ProxyBuildResult r = Extract(MakeTruth({setback}), "detailed");
  ASSERT_EQ(r.num_buildings(), 1);
  ASSERT_EQ(r.proxy.buildings[0].layers.size(), 3u);
  EXPECT_NEAR(r.proxy.buildings[0].layers[1].z_top_m, 30, kCell);
  EXPECT_NEAR(r.proxy.buildings[0].layers[2].z_top_m, 55, kCell);

  ProxyBuilding twin;
  Polygon a, b;
  a.outer = Rect(-20, -10, -8, 10);
  b.outer = Rect(8, -10, 20, 10);
  twin.layers = {{base, 0, 8}, {a, 8, 30}, {b, 8, 45}};
  const ProxyBuildResult t = Extract(MakeTruth({twin}), "detailed");
  ASSERT_EQ(t.num_buildings(), 1);
  const auto& ls = t.proxy.buildings[0].layers;
  ASSERT_EQ(ls.size(), 3u);
  EXPECT_NEAR(ls[0].z_top_m, 8, kCell);
  EXPECT_NEAR(std::min(ls[1].z_top_m, ls[2].z_top_m), 30, kCell);
  EXPECT_NEAR(std::max(ls[1].z_top_m, ls[2].z_top_m), 45, kCell);
}

// A gable roof: heights spread evenly from eave to ridge, no plateau gap, so one layer.
TEST(FootprintExtract, PitchedRoofStaysOneLayer) {
  TriangleMesh mesh;
  Proxy ground;
  ground.roi.min = Vec2(-60, -60);
  ground.roi.max = Vec2(60, 60);
  mesh = ProxySurfaceMesh(ground);  // ground only
  const float x0 = -15, x1 = 15, y0 = -6, y1 = 6, eave = 6, ridge = 14;
  using V = Eigen::Vector3f;
  AddQuad(&mesh, V(x0, y0, eave), V(x1, y0, eave), V(x1, 0, ridge), V(x0, 0, ridge), SurfaceLabel::kRoof);
  AddQuad(&mesh, V(x0, 0, ridge), V(x1, 0, ridge), V(x1, y1, eave), V(x0, y1, eave), SurfaceLabel::kRoof);
  AddQuad(&mesh, V(x0, y0, 0), V(x1, y0, 0), V(x1, y0, eave), V(x0, y0, eave), SurfaceLabel::kWall);
  AddQuad(&mesh, V(x1, y1, 0), V(x0, y1, 0), V(x0, y1, eave), V(x1, y1, eave), SurfaceLabel::kWall);
  ProxyOptions o;
  const ProxyBuildResult r = BuildProxyFromMesh(mesh, ground.roi, 0.0, o);
  ASSERT_EQ(r.num_buildings(), 1);
  EXPECT_EQ(r.proxy.buildings[0].layers.size(), 1u);
  EXPECT_NEAR(r.proxy.buildings[0].layers[0].z_top_m, ridge, 0.6);
  Polygon rect;
  rect.outer = Rect(x0, y0, x1, y1);
  EXPECT_GE(IoU(r.proxy.buildings[0].layers[0].footprint, rect), 0.95);
}

TEST(FootprintExtract, SmallRegionsAndLowObjectsAreDroppedAndCounted) {
  Polygon big, shed, wall;
  big.outer = Rect(-20, -20, 0, 0);
  shed.outer = Rect(20, 20, 22, 22);        // 4 m^2 < min_area_m2 = 20
  wall.outer = Rect(10, -30, 40, -29.4);    // 0.6 m thick fence: removed by the opening
  Polygon low;
  low.outer = Rect(-40, 20, -20, 40);       // 2 m high: ground, not a building
  const Truth t = MakeTruth({Building(big, 10), Building(shed, 5), Building(wall, 4), Building(low, 2)});
  const ProxyBuildResult r = Extract(t, "detailed");
  EXPECT_EQ(r.num_buildings(), 1);
  EXPECT_EQ(r.skipped_small_regions, 1);
  EXPECT_NEAR(r.skipped_small_area_m2, 4.0, 2.0);
  EXPECT_EQ(r.num_regions, 2);
  EXPECT_EQ(r.empty_cells, 0);
}

TEST(FootprintExtract, TouchingBuildingsFollowBuildingIds) {
  // Two row houses sharing a wall: with the mesh's building ids they stay two buildings whose
  // footprints meet on the shared wall; without, one region split into two height layers.
  Polygon a, b;
  a.outer = Rect(-20, -10, 0, 10);
  b.outer = Rect(0, -10, 15, 10);
  Polygon annex;  // 12 m^2 with an id of its own, against a's west wall: merged into a
  annex.outer = Rect(-23, -2, -20, 2);
  ProxyBuilding ba = Building(a, 10), bb = Building(b, 20), bc = Building(annex, 4);
  ba.id = 1;
  bb.id = 2;
  bc.id = 3;
  const Truth t = MakeTruth({ba, bb, bc});
  ProxyOptions o;
  const ProxyBuildResult with_ids = BuildProxyFromMesh(t.mesh, t.roi, 0.0, o);
  EXPECT_TRUE(with_ids.used_building_ids);
  EXPECT_EQ(with_ids.merged_small_regions, 1);
  EXPECT_EQ(with_ids.skipped_small_regions, 0);
  ASSERT_EQ(with_ids.num_buildings(), 2);
  EXPECT_EQ(with_ids.num_layers(), 2);
  const Polygon& fa = with_ids.proxy.buildings[0].layers[0].footprint;
  const Polygon& fb = with_ids.proxy.buildings[1].layers[0].footprint;
  Polygon a_annex;
  a_annex.outer = {Vec2(-20, -10), Vec2(0, -10), Vec2(0, 10), Vec2(-20, 10), Vec2(-20, 2),
                   Vec2(-23, 2), Vec2(-23, -2), Vec2(-20, -2)};
  EXPECT_GE(std::max(IoU(fa, a_annex), IoU(fa, b)), 0.95);
  EXPECT_GE(std::max(IoU(fb, a_annex), IoU(fb, b)), 0.95);
  EXPECT_LT(IntersectionArea(fa, fb), 1.0);  // they meet, they do not overlap
  o.split_by_building_id = false;
  const ProxyBuildResult merged = BuildProxyFromMesh(t.mesh, t.roi, 0.0, o);
  EXPECT_FALSE(merged.used_building_ids);
  ASSERT_EQ(merged.num_buildings(), 1);
  ASSERT_EQ(merged.num_layers(), 2);
  EXPECT_NEAR(merged.proxy.buildings[0].layers[0].z_top_m, 10, kCell);
  EXPECT_NEAR(merged.proxy.buildings[0].layers[1].z_top_m, 20, kCell);
  EXPECT_GE(IoU(merged.proxy.buildings[0].layers[1].footprint, b), 0.95);
  EXPECT_EQ(merged.merged_small_regions, 0);
}

TEST(FootprintExtract, TerrainGroundKeepsRaisedGroundOutOfBuildings) {
  // A 6 m high plaza (ground-labelled) with an 8 m building on it: measured from the terrain
  // the plaza is ground; measured from the plane it would be one more building.
  Polygon house;
  house.outer = Rect(-10, -10, 10, 5);
  ProxyBuilding b = Building(house, 14.0, 6.0);
  Truth t = MakeTruth({b});
  using V = Eigen::Vector3f;
  AddQuad(&t.mesh, V(-40, -40, 6), V(40, -40, 6), V(40, 40, 6), V(-40, 40, 6), SurfaceLabel::kGround);
  ProxyOptions o;
  const ProxyBuildResult r = BuildProxyFromMesh(t.mesh, t.roi, 0.0, o);
  EXPECT_EQ(r.ground_model, "terrain");
  ASSERT_EQ(r.num_buildings(), 1);
  ASSERT_EQ(r.num_layers(), 1);
  EXPECT_GE(IoU(r.proxy.buildings[0].layers[0].footprint, house), 0.95);
  EXPECT_NEAR(r.proxy.buildings[0].layers[0].z_top_m, 14.0, kCell);  // absolute top
  EXPECT_DOUBLE_EQ(r.proxy.buildings[0].layers[0].z_base_m, 0.0);    // down to the proxy ground
  EXPECT_NEAR(r.terrain_max_z_m, 6.0, 1e-4);
  o.ground = "plane";
  o.split_by_building_id = false;
  const ProxyBuildResult p = BuildProxyFromMesh(t.mesh, t.roi, 0.0, o);
  EXPECT_EQ(p.ground_model, "plane");
  ASSERT_EQ(p.num_buildings(), 1);
  EXPECT_GT(Area(p.proxy.buildings[0].layers[0].footprint), 6000.0);  // the plaza
}

TEST(FootprintExtract, DeterministicAndThreadIndependent) {
  Polygon a, b;
  a.outer = Rotated(Rect(-30, -30, -5, -10), 17, Vec2(0, 0));
  b.outer = Rect(5, 5, 35, 40);
  const Truth t = MakeTruth({Building(a, 14), Building(b, 33)});
  ProxyOptions o;
  o.threads = 1;
  const Json one = ProxyToJson(BuildProxyFromMesh(t.mesh, t.roi, 0.0, o).proxy);
  o.threads = 2;
  const Json two = ProxyToJson(BuildProxyFromMesh(t.mesh, t.roi, 0.0, o).proxy);
  EXPECT_EQ(one.dump(), two.dump());
}

TEST(FootprintExtract, HeightNoiseThroughOptionsIsSeeded) {
  Polygon a;
  a.outer = Rect(-10, -10, 10, 10);
  const Truth t = MakeTruth({Building(a, 30)});
  ProxyOptions o;
  o.height_noise = 0.15;
  o.seed = 7;
  const ProxyBuildResult r1 = BuildProxyFromMesh(t.mesh, t.roi, 0.0, o);
  const ProxyBuildResult r2 = BuildProxyFromMesh(t.mesh, t.roi, 0.0, o);
  ASSERT_EQ(r1.num_buildings(), 1);
  EXPECT_EQ(r1.proxy.buildings[0].layers[0].z_top_m, r2.proxy.buildings[0].layers[0].z_top_m);
  EXPECT_NEAR(r1.proxy.buildings[0].true_height_m, 30, kCell);
  EXPECT_NE(r1.proxy.buildings[0].layers[0].z_top_m, r1.proxy.buildings[0].true_height_m);
  EXPECT_EQ(r1.proxy.seed, 7u);
  EXPECT_DOUBLE_EQ(r1.proxy.height_noise, 0.15);
}

TEST(ProxyOptions, StrictJson) {
  const ProxyOptions d;
  const ProxyOptions o = ProxyOptions::FromJson(
      Json{{"detail", "hull"}, {"cell_m", 0.25}, {"ground_z_m", 3.5}}, "test", d);
  EXPECT_EQ(o.detail, "hull");
  EXPECT_DOUBLE_EQ(o.cell_m, 0.25);
  ASSERT_TRUE(o.ground_z_m.has_value());
  EXPECT_DOUBLE_EQ(*o.ground_z_m, 3.5);
  EXPECT_DOUBLE_EQ(o.min_height_m, d.min_height_m);
  EXPECT_THROW(ProxyOptions::FromJson(Json{{"cel_m", 0.25}}, "test", d), Error);
  EXPECT_THROW(ProxyOptions::FromJson(Json{{"detail", "fancy"}}, "test", d), Error);
  EXPECT_THROW(ProxyOptions::FromJson(Json{{"cell_m", -1}}, "test", d), Error);
  EXPECT_THROW(ProxyOptions::FromJson(Json{{"cell_m", "big"}}, "test", d), Error);
  // Round trip of the resolved options.
  const ProxyOptions back = ProxyOptions::FromJson(o.ToJson(), "test", d);
  EXPECT_EQ(back.ToJson().dump(), o.ToJson().dump());
}

TEST(ProxyOptions, BadInputsAreErrors) {
  ProxyOptions o;
  TriangleMesh empty;
  Roi roi;
  roi.max = Vec2(10, 10);
  EXPECT_THROW(BuildProxyFromMesh(empty, roi, 0.0, o), Error);
  Polygon a;
  a.outer = Rect(-10, -10, 10, 10);
  const Truth t = MakeTruth({Building(a, 30)});
  EXPECT_THROW(BuildProxyFromMesh(t.mesh, Roi{}, 0.0, o), Error);
  EXPECT_THROW(BuildProxyFromMesh(t.mesh, t.roi, std::nan(""), o), Error);
  o.cell_m = 0.0;
  EXPECT_THROW(BuildProxyFromMesh(t.mesh, t.roi, 0.0, o), Error);
}

TEST(TraceMaskOutlines, CellAreaAndHoles) {
  HeightMap map;
  map.cell_m = 1.0;
  map.z_m = ImageF32(20, 20, 1, 0.f);
  CellMask m(20, 20);
  for (int r = 2; r < 12; ++r)
    for (int c = 3; c < 15; ++c) m.At(c, r) = 1;
  for (int r = 5; r < 8; ++r)
    for (int c = 6; c < 10; ++c) m.At(c, r) = 0;  // 12-cell hole
  m.At(12, 9) = 0;                               // 1-cell hole: filled
  TraceStats st;
  const std::vector<Polygon> p = TraceMaskOutlines(m, map, 2.0, &st);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].holes.size(), 1u);
  EXPECT_EQ(st.dropped_holes, 1);
  EXPECT_NEAR(Area(p[0]), 120.0 - 12.0, 0.5);
  // Cells x in [3, 15), rows 2..11 from the top of a 20-row map: y in [8, 18).
  Polygon truth;
  truth.outer = Rect(3, 8, 15, 18);
  truth.holes.push_back({Vec2(6, 12), Vec2(6, 15), Vec2(10, 15), Vec2(10, 12)});
  EXPECT_GE(IoU(p[0], truth), 0.99);
}

}  // namespace
}  // namespace offsite
