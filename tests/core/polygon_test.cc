#include "core/polygon.h"

#include <gtest/gtest.h>

#include <cmath>

namespace offsite {
namespace {

Polygon Square(double s) {
  Polygon p;
  p.outer = {Vec2(0, 0), Vec2(s, 0), Vec2(s, s), Vec2(0, s)};
  return p;
}

TEST(Polygon, AreaCentroidAndOrientation) {
  Polygon p = Square(10);
  EXPECT_DOUBLE_EQ(Area(p), 100);
  EXPECT_NEAR((Centroid(p) - Vec2(5, 5)).norm(), 0, 1e-12);
  std::reverse(p.outer.begin(), p.outer.end());
  EXPECT_LT(SignedArea(p.outer), 0);
  Normalize(&p);
  EXPECT_GT(SignedArea(p.outer), 0);
  p.holes.push_back({Vec2(2, 2), Vec2(4, 2), Vec2(4, 4), Vec2(2, 4)});
  Normalize(&p);
  EXPECT_LT(SignedArea(p.holes[0]), 0);
  EXPECT_DOUBLE_EQ(Area(p), 96);
  EXPECT_FALSE(Contains(p, Vec2(3, 3)));
  EXPECT_TRUE(Contains(p, Vec2(1, 1)));
  EXPECT_NEAR(SignedDistance(p, Vec2(3, 3)), 1.0, 1e-12);
  EXPECT_NEAR(SignedDistance(p, Vec2(13, 5)), 3.0, 1e-12);
}

TEST(Polygon, HullAndMinAreaRectangleOfRotatedRectangle) {
  const double a = 0.3;
  const Vec2 e(std::cos(a), std::sin(a)), f(-std::sin(a), std::cos(a));
  std::vector<Vec2> pts;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 5; ++j) pts.push_back(e * (i * 1.0) + f * (j * 1.0));  // 20 x 5
  const Ring hull = ConvexHull(pts);
  EXPECT_EQ(hull.size(), 4u);
  EXPECT_NEAR(SignedArea(hull), 100, 1e-9);
  const Ring rect = MinAreaRectangle(pts);
  EXPECT_NEAR(SignedArea(rect), 100, 1e-9);
}

TEST(Polygon, SimplifyKeepsCorners) {
  Ring r;
  for (int i = 0; i < 10; ++i) r.push_back(Vec2(i, 0.01 * (i % 2)));
  for (int i = 0; i < 10; ++i) r.push_back(Vec2(10, i));
  for (int i = 10; i > 0; --i) r.push_back(Vec2(i, 10));
  for (int i = 10; i > 0; --i) r.push_back(Vec2(0, i));
  const Ring s = SimplifyRing(r, 0.1);
  EXPECT_EQ(s.size(), 4u);
  EXPECT_NEAR(std::abs(SignedArea(s)), 100, 1.0);
}

TEST(Polygon, OffsetOfSquareMatchesMinkowskiArea) {
  // Square of side 10 grown by 2 with round corners: 100 + 4*10*2 + pi*4.
  const auto out = Offset(Square(10), 2.0, 0.001);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(Area(out[0]), 100 + 80 + 3.14159265358979 * 4, 0.05);
}

TEST(Polygon, BooleanAreasAndIoU) {
  Polygon a = Square(10), b = Square(10);
  for (auto& p : b.outer) p.x() += 5;
  EXPECT_NEAR(IntersectionArea(a, b), 50, 1e-6);
  EXPECT_NEAR(UnionArea(a, b), 150, 1e-6);
  EXPECT_NEAR(IoU(a, b), 1.0 / 3.0, 1e-6);
  const auto diff = Difference(a, {b});
  ASSERT_EQ(diff.size(), 1u);
  EXPECT_NEAR(Area(diff[0]), 50, 1e-6);
}

TEST(Polygon, RepairSplitsBowTie) {
  const Ring bow = {Vec2(0, 0), Vec2(2, 2), Vec2(2, 0), Vec2(0, 2)};
  EXPECT_FALSE(IsSimple(bow));
  EXPECT_TRUE(IsSimple(Square(1).outer));
  const auto parts = RepairRing(bow);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_NEAR(Area(parts[0]) + Area(parts[1]), 2.0, 1e-6);
}

TEST(Polygon, TriangulationCoversAreaWithHolesAndConcavity) {
  Polygon u;  // a U shape with a square hole in its base
  u.outer = {Vec2(0, 0), Vec2(30, 0), Vec2(30, 20), Vec2(20, 20),
             Vec2(20, 8), Vec2(10, 8), Vec2(10, 20), Vec2(0, 20)};
  u.holes.push_back({Vec2(2, 2), Vec2(2, 5), Vec2(5, 5), Vec2(5, 2)});
  Normalize(&u);
  std::vector<Vec2> v;
  std::vector<Eigen::Vector3i> t;
  Triangulate(u, &v, &t);
  double area = 0;
  for (const auto& tri : t) {
    const double a = 0.5 * ((v[tri[1]] - v[tri[0]]).x() * (v[tri[2]] - v[tri[0]]).y() -
                            (v[tri[1]] - v[tri[0]]).y() * (v[tri[2]] - v[tri[0]]).x());
    EXPECT_GT(a, 0);  // counter-clockwise
    area += a;
  }
  EXPECT_NEAR(area, Area(u), 1e-9);
  EXPECT_NEAR(area, 600 - 120 - 9, 1e-9);
}

}  // namespace
}  // namespace offsite
