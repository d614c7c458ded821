// Planar polygons for building footprints: rings, holes, hulls, rectangles,
// simplification, offsets, boolean areas and triangulation.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace offsite {

using Vec2 = Eigen::Vector2d;
// A closed ring without the repeated first point.
using Ring = std::vector<Vec2>;

// A simple polygon: outer ring counter-clockwise, holes clockwise.
struct Polygon {
  Ring outer;
  std::vector<Ring> holes;
};

double SignedArea(const Ring& ring);  // > 0 counter-clockwise
double Area(const Polygon& poly);     // outer minus holes
double Perimeter(const Ring& ring);
Vec2 Centroid(const Polygon& poly);
void BoundsOf(const Ring& ring, Vec2* min, Vec2* max);

bool Contains(const Ring& ring, const Vec2& p);     // even-odd; boundary is unspecified
bool Contains(const Polygon& poly, const Vec2& p);  // inside outer and outside holes
// Distance from p to the polygon's boundary (outer and holes).
double DistanceToBoundary(const Polygon& poly, const Vec2& p);
// Negative inside, positive outside; |value| is the distance to the boundary.
double SignedDistance(const Polygon& poly, const Vec2& p);

// Makes the outer ring counter-clockwise and holes clockwise; drops repeated points.
void Normalize(Polygon* poly);

// True when no two non-adjacent edges of the ring touch or cross and it has >= 3 points.
bool IsSimple(const Ring& ring);

Ring ConvexHull(const std::vector<Vec2>& points);  // counter-clockwise
// Minimum-area enclosing rectangle (rotating calipers over the hull), counter-clockwise.
Ring MinAreaRectangle(const std::vector<Vec2>& points);
// Douglas-Peucker on a closed ring with tolerance tol_m; keeps at least 3 points.
Ring SimplifyRing(const Ring& ring, double tol_m);

// Boolean geometry through Clipper (coordinates quantised to 0.1 mm).
// Offsets outward by distance_m (negative shrinks) with round joins.
std::vector<Polygon> Offset(const Polygon& poly, double distance_m, double arc_tolerance_m = 0.05);
// Splits a self-intersecting or oddly wound ring into simple polygons (non-zero fill).
std::vector<Polygon> RepairRing(const Ring& ring);
double IntersectionArea(const Polygon& a, const Polygon& b);
double UnionArea(const Polygon& a, const Polygon& b);
double IoU(const Polygon& a, const Polygon& b);
std::vector<Polygon> Union(const std::vector<Polygon>& polys);
// a minus the union of b.
std::vector<Polygon> Difference(const Polygon& a, const std::vector<Polygon>& b);
// a intersected with b.
std::vector<Polygon> Intersection(const Polygon& a, const Polygon& b);

// Triangulates a polygon with holes (ear clipping after bridging holes).
// Returns index triples into `vertices_out`, which receives outer then hole points.
void Triangulate(const Polygon& poly, std::vector<Vec2>* vertices_out,
                 std::vector<Eigen::Vector3i>* triangles_out);

}  // namespace offsite
