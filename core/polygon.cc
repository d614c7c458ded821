#include "core/polygon.h"

#include <polyclipping/clipper.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace offsite {
namespace {

constexpr double kClipperScale = 1e4;  // 0.1 mm

double Cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

double PointSegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len_sq = ab.squaredNorm();
  double t = len_sq > 0 ? (p - a).dot(ab) / len_sq : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * ab - p).norm();
}

ClipperLib::Path ToPath(const Ring& ring) {
  ClipperLib::Path path;
  path.reserve(ring.size());
  for (const auto& p : ring)
    path.emplace_back(static_cast<ClipperLib::cInt>(std::llround(p.x() * kClipperScale)),
                      static_cast<ClipperLib::cInt>(std::llround(p.y() * kClipperScale)));
  return path;
}

ClipperLib::Paths ToPaths(const Polygon& poly) {
  ClipperLib::Paths paths;
  paths.push_back(ToPath(poly.outer));
  for (const auto& h : poly.holes) paths.push_back(ToPath(h));
  return paths;
}

Ring FromPath(const ClipperLib::Path& path) {
  Ring ring;
  ring.reserve(path.size());
  for (const auto& p : path) ring.emplace_back(p.X / kClipperScale, p.Y / kClipperScale);
  return ring;
}

std::vector<Polygon> FromPolyTree(const ClipperLib::PolyTree& tree) {
  std::vector<Polygon> out;
  // Outer contours are at even depth; their children are holes.
  std::vector<const ClipperLib::PolyNode*> stack(tree.Childs.begin(), tree.Childs.end());
  while (!stack.empty()) {
    const ClipperLib::PolyNode* node = stack.back();
    stack.pop_back();
    if (node->IsHole()) continue;
    Polygon poly;
    poly.outer = FromPath(node->Contour);
    for (const ClipperLib::PolyNode* child : node->Childs) {
      poly.holes.push_back(FromPath(child->Contour));
      for (const ClipperLib::PolyNode* grand : child->Childs) stack.push_back(grand);
    }
    Normalize(&poly);
    if (poly.outer.size() >= 3) out.push_back(std::move(poly));
  }
  std::sort(out.begin(), out.end(),
            [](const Polygon& a, const Polygon& b) { return Area(a) > Area(b); });
  return out;
}

double BooleanArea(const Polygon& a, const Polygon& b, ClipperLib::ClipType type) {
  ClipperLib::Clipper clipper;
  clipper.AddPaths(ToPaths(a), ClipperLib::ptSubject, true);
  clipper.AddPaths(ToPaths(b), ClipperLib::ptClip, true);
  ClipperLib::Paths result;
  clipper.Execute(type, result, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  double area = 0;
  for (const auto& p : result) area += ClipperLib::Area(p);
  return area / (kClipperScale * kClipperScale);
}

}  // namespace

double SignedArea(const Ring& r) {
  double a = 0;
  for (size_t i = 0, n = r.size(); i < n; ++i) {
    const Vec2& p = r[i];
    const Vec2& q = r[(i + 1) % n];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

double Area(const Polygon& poly) {
  double a = std::abs(SignedArea(poly.outer));
  for (const auto& h : poly.holes) a -= std::abs(SignedArea(h));
  return a;
}

double Perimeter(const Ring& r) {
  double len = 0;
  for (size_t i = 0, n = r.size(); i < n; ++i) len += (r[(i + 1) % n] - r[i]).norm();
  return len;
}

Vec2 Centroid(const Polygon& poly) {
  auto ring_moment = [](const Ring& r, double* area) {
    Vec2 c(0, 0);
    double a = 0;
    for (size_t i = 0, n = r.size(); i < n; ++i) {
      const Vec2& p = r[i];
      const Vec2& q = r[(i + 1) % n];
      const double w = p.x() * q.y() - q.x() * p.y();
      a += w;
      c += (p + q) * w;
    }
    *area = 0.5 * a;
    return Vec2(c / 6.0);
  };
  double a_total = 0;
  Vec2 m(0, 0);
  double a;
  m += ring_moment(poly.outer, &a);
  a_total += a;
  for (const auto& h : poly.holes) {
    m += ring_moment(h, &a);
    a_total += a;
  }
  if (std::abs(a_total) < 1e-12) {
    Vec2 mean(0, 0);
    for (const auto& p : poly.outer) mean += p;
    return poly.outer.empty() ? mean : Vec2(mean / poly.outer.size());
  }
  return m / a_total;
}

void BoundsOf(const Ring& ring, Vec2* min, Vec2* max) {
  *min = Vec2::Constant(std::numeric_limits<double>::infinity());
  *max = -*min;
  for (const auto& p : ring) {
    *min = min->cwiseMin(p);
    *max = max->cwiseMax(p);
  }
}

bool Contains(const Ring& r, const Vec2& p) {
  bool inside = false;
  for (size_t i = 0, n = r.size(), j = n - 1; i < n; j = i++) {
    const Vec2& a = r[i];
    const Vec2& b = r[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

bool Contains(const Polygon& poly, const Vec2& p) {
  if (!Contains(poly.outer, p)) return false;
  for (const auto& h : poly.holes)
    if (Contains(h, p)) return false;
  return true;
}

double DistanceToBoundary(const Polygon& poly, const Vec2& p) {
  double d = std::numeric_limits<double>::infinity();
  auto ring_dist = [&](const Ring& r) {
    for (size_t i = 0, n = r.size(); i < n; ++i)
      d = std::min(d, PointSegmentDistance(p, r[i], r[(i + 1) % n]));
  };
  ring_dist(poly.outer);
  for (const auto& h : poly.holes) ring_dist(h);
  return d;
}

double SignedDistance(const Polygon& poly, const Vec2& p) {
  const double d = DistanceToBoundary(poly, p);
  return Contains(poly, p) ? -d : d;
}

static void DropRepeats(Ring* r) {
  Ring out;
  for (const auto& p : *r)
    if (out.empty() || (p - out.back()).norm() > 1e-9) out.push_back(p);
  while (out.size() > 1 && (out.front() - out.back()).norm() <= 1e-9) out.pop_back();
  *r = std::move(out);
}

void Normalize(Polygon* poly) {
  DropRepeats(&poly->outer);
  if (SignedArea(poly->outer) < 0) std::reverse(poly->outer.begin(), poly->outer.end());
  for (auto& h : poly->holes) {
    DropRepeats(&h);
    if (SignedArea(h) > 0) std::reverse(h.begin(), h.end());
  }
}

static bool SegmentsIntersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const double d1 = Cross(q1, q2, p1), d2 = Cross(q1, q2, p2);
  const double d3 = Cross(p1, p2, q1), d4 = Cross(p1, p2, q2);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  auto on_seg = [](const Vec2& a, const Vec2& b, const Vec2& p, double d) {
    return std::abs(d) < 1e-12 && p.x() >= std::min(a.x(), b.x()) - 1e-12 &&
           p.x() <= std::max(a.x(), b.x()) + 1e-12 && p.y() >= std::min(a.y(), b.y()) - 1e-12 &&
           p.y() <= std::max(a.y(), b.y()) + 1e-12;
  };
  return on_seg(q1, q2, p1, d1) || on_seg(q1, q2, p2, d2) || on_seg(p1, p2, q1, d3) ||
         on_seg(p1, p2, q2, d4);
}

bool IsSimple(const Ring& r) {
  const size_t n = r.size();
  if (n < 3) return false;
  if (std::abs(SignedArea(r)) < 1e-12) return false;
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // adjacent edges share a point
      if (SegmentsIntersect(r[i], r[(i + 1) % n], r[j], r[(j + 1) % n])) return false;
    }
  }
  return true;
}

Ring ConvexHull(const std::vector<Vec2>& input) {
  std::vector<Vec2> pts = input;
  std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  Ring hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], pts[i]) <= 1e-9) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && Cross(hull[k - 2], hull[k - 1], pts[i]) <= 1e-9) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);
  return hull;
}

Ring MinAreaRectangle(const std::vector<Vec2>& points) {
  const Ring hull = ConvexHull(points);
  OFFSITE_CHECK(hull.size() >= 3, "MinAreaRectangle needs 3 non-collinear points, got {}",
                hull.size());
  double best_area = std::numeric_limits<double>::infinity();
  Ring best;
  for (size_t i = 0, n = hull.size(); i < n; ++i) {
    Vec2 e = hull[(i + 1) % n] - hull[i];
    const double len = e.norm();
    if (len < 1e-12) continue;
    e /= len;
    const Vec2 f(-e.y(), e.x());
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const auto& p : hull) {
      const double u = p.dot(e), v = p.dot(f);
      umin = std::min(umin, u);
      umax = std::max(umax, u);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
    }
    const double area = (umax - umin) * (vmax - vmin);
    if (area < best_area) {
      best_area = area;
      best = {umin * e + vmin * f, umax * e + vmin * f, umax * e + vmax * f, umin * e + vmax * f};
    }
  }
  return best;
}

static void DouglasPeucker(const Ring& pts, size_t a, size_t b, double tol,
                           std::vector<bool>* keep) {
  if (b <= a + 1) return;
  double dmax = -1;
  size_t idx = a;
  for (size_t i = a + 1; i < b; ++i) {
    const double d = PointSegmentDistance(pts[i], pts[a], pts[b]);
    if (d > dmax) {
      dmax = d;
      idx = i;
    }
  }
  if (dmax > tol) {
    (*keep)[idx] = true;
    DouglasPeucker(pts, a, idx, tol, keep);
    DouglasPeucker(pts, idx, b, tol, keep);
  }
}

Ring SimplifyRing(const Ring& ring, double tol) {
  const size_t n = ring.size();
  if (n <= 3) return ring;
  // Split the closed ring at the point farthest from point 0 and simplify both halves.
  size_t far = 0;
  double dmax = -1;
  for (size_t i = 1; i < n; ++i) {
    const double d = (ring[i] - ring[0]).squaredNorm();
    if (d > dmax) {
      dmax = d;
      far = i;
    }
  }
  Ring closed = ring;
  closed.push_back(ring[0]);
  std::vector<bool> keep(n + 1, false);
  keep[0] = keep[far] = keep[n] = true;
  DouglasPeucker(closed, 0, far, tol, &keep);
  DouglasPeucker(closed, far, n, tol, &keep);
  Ring out;
  for (size_t i = 0; i < n; ++i)
    if (keep[i]) out.push_back(ring[i]);
  if (out.size() < 3) {
    // Keep the point farthest from the chord so the ring stays a polygon.
    size_t best = 1;
    double bd = -1;
    for (size_t i = 1; i < n; ++i) {
      if (i == far) continue;
      const double d = PointSegmentDistance(ring[i], ring[0], ring[far]);
      if (d > bd) {
        bd = d;
        best = i;
      }
    }
    out = best < far ? Ring{ring[0], ring[best], ring[far]} : Ring{ring[0], ring[far], ring[best]};
  }
  return out;
}

std::vector<Polygon> Offset(const Polygon& poly, double distance_m, double arc_tolerance_m) {
  ClipperLib::ClipperOffset offset(2.0, arc_tolerance_m * kClipperScale);
  Polygon p = poly;
  Normalize(&p);
  offset.AddPaths(ToPaths(p), ClipperLib::jtRound, ClipperLib::etClosedPolygon);
  ClipperLib::PolyTree tree;
  offset.Execute(tree, distance_m * kClipperScale);
  return FromPolyTree(tree);
}

std::vector<Polygon> RepairRing(const Ring& ring) {
  ClipperLib::Paths in{ToPath(ring)}, out;
  ClipperLib::SimplifyPolygons(in, out, ClipperLib::pftNonZero);
  ClipperLib::Clipper clipper;
  clipper.AddPaths(out, ClipperLib::ptSubject, true);
  ClipperLib::PolyTree tree;
  clipper.Execute(ClipperLib::ctUnion, tree, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  return FromPolyTree(tree);
}

std::vector<Polygon> Union(const std::vector<Polygon>& polys) {
  ClipperLib::Clipper clipper;
  for (const auto& p : polys) clipper.AddPaths(ToPaths(p), ClipperLib::ptSubject, true);
  ClipperLib::PolyTree tree;
  clipper.Execute(ClipperLib::ctUnion, tree, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  return FromPolyTree(tree);
}

std::vector<Polygon> Difference(const Polygon& a, const std::vector<Polygon>& b) {
  ClipperLib::Clipper clipper;
  Polygon na = a;
  Normalize(&na);
  clipper.AddPaths(ToPaths(na), ClipperLib::ptSubject, true);
  for (const auto& p : b) {
    Polygon np = p;
    Normalize(&np);
    clipper.AddPaths(ToPaths(np), ClipperLib::ptClip, true);
  }
  ClipperLib::PolyTree tree;
  clipper.Execute(ClipperLib::ctDifference, tree, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  return FromPolyTree(tree);
}

std::vector<Polygon> Intersection(const Polygon& a, const Polygon& b) {
  ClipperLib::Clipper clipper;
  Polygon na = a, nb = b;
  Normalize(&na);
  Normalize(&nb);
  clipper.AddPaths(ToPaths(na), ClipperLib::ptSubject, true);
  clipper.AddPaths(ToPaths(nb), ClipperLib::ptClip, true);
  ClipperLib::PolyTree tree;
  clipper.Execute(ClipperLib::ctIntersection, tree, ClipperLib::pftNonZero,
                  ClipperLib::pftNonZero);
  return FromPolyTree(tree);
}

double IntersectionArea(const Polygon& a, const Polygon& b) {
  Polygon na = a, nb = b;
  Normalize(&na);
  Normalize(&nb);
  return BooleanArea(na, nb, ClipperLib::ctIntersection);
}

double UnionArea(const Polygon& a, const Polygon& b) {
  Polygon na = a, nb = b;
  Normalize(&na);
  Normalize(&nb);
  return BooleanArea(na, nb, ClipperLib::ctUnion);
}

double IoU(const Polygon& a, const Polygon& b) {
  const double u = UnionArea(a, b);
  return u > 0 ? IntersectionArea(a, b) / u : 0.0;
}

// ---------------------------------------------------------------- triangulation

namespace {

bool PointInTriangle(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  const double d1 = Cross(a, b, p), d2 = Cross(b, c, p), d3 = Cross(c, a, p);
  const bool has_neg = d1 < 0 || d2 < 0 || d3 < 0;
  const bool has_pos = d1 > 0 || d2 > 0 || d3 > 0;
  return !(has_neg && has_pos);
}

// Joins each hole into the outer ring with a bridge to a mutually visible vertex.
std::vector<int> BridgeHoles(const std::vector<Vec2>& v, std::vector<int> outer,
                             const std::vector<std::vector<int>>& holes) {
  std::vector<std::vector<int>> sorted = holes;
  // Process holes from right to left (by their rightmost point).
  auto max_x = [&](const std::vector<int>& h) {
    double m = -1e300;
    for (int i : h) m = std::max(m, v[i].x());
    return m;
  };
  std::sort(sorted.begin(), sorted.end(),
            [&](const auto& a, const auto& b) { return max_x(a) > max_x(b); });
  for (const auto& hole : sorted) {
    size_t hi = 0;
    for (size_t i = 1; i < hole.size(); ++i)
      if (v[hole[i]].x() > v[hole[hi]].x()) hi = i;
    const Vec2 m = v[hole[hi]];
    // Find the closest outer vertex whose segment to m crosses no edge.
    size_t best = outer.size();
    double best_d = 1e300;
    for (size_t i = 0; i < outer.size(); ++i) {
      const Vec2& p = v[outer[i]];
      const double d = (p - m).squaredNorm();
      if (d >= best_d) continue;
      bool clear = true;
      auto crosses = [&](const std::vector<int>& ring) {
        for (size_t k = 0, n = ring.size(); k < n && clear; ++k) {
          const Vec2& a = v[ring[k]];
          const Vec2& b = v[ring[(k + 1) % n]];
          if ((a - p).norm() < 1e-12 || (b - p).norm() < 1e-12 || (a - m).norm() < 1e-12 ||
              (b - m).norm() < 1e-12)
            continue;
          if (SegmentsIntersect(p, m, a, b)) clear = false;
        }
      };
      crosses(outer);
      for (const auto& h : holes) crosses(h);
      if (clear) {
        best = i;
        best_d = d;
      }
    }
    if (best == outer.size()) continue;  // no visible vertex: skip hole (degenerate input)
    std::vector<int> merged(outer.begin(), outer.begin() + best + 1);
    for (size_t k = 0; k <= hole.size(); ++k) merged.push_back(hole[(hi + k) % hole.size()]);
    merged.push_back(outer[best]);
    merged.insert(merged.end(), outer.begin() + best + 1, outer.end());
    outer = std::move(merged);
  }
  return outer;
}

}  // namespace

void Triangulate(const Polygon& input, std::vector<Vec2>* vertices_out,
                 std::vector<Eigen::Vector3i>* triangles_out) {
  Polygon poly = input;
  Normalize(&poly);
  std::vector<Vec2>& v = *vertices_out;
  v.clear();
  triangles_out->clear();
  std::vector<int> outer;
  for (const auto& p : poly.outer) {
    outer.push_back(static_cast<int>(v.size()));
    v.push_back(p);
  }
  std::vector<std::vector<int>> holes;
  for (const auto& h : poly.holes) {
    if (h.size() < 3) continue;
    holes.emplace_back();
    for (const auto& p : h) {
      holes.back().push_back(static_cast<int>(v.size()));
      v.push_back(p);
    }
  }
  std::vector<int> ring = BridgeHoles(v, outer, holes);
  // Ear clipping on the (weakly simple) ring.
  size_t guard = 0;
  while (ring.size() > 3 && guard < 10 * v.size() * v.size() + 100) {
    ++guard;
    bool clipped = false;
    const size_t n = ring.size();
    for (size_t i = 0; i < n; ++i) {
      const int ia = ring[(i + n - 1) % n], ib = ring[i], ic = ring[(i + 1) % n];
      const Vec2 &a = v[ia], &b = v[ib], &c = v[ic];
      if (Cross(a, b, c) <= 1e-14) continue;  // reflex or degenerate
      bool empty = true;
      for (size_t k = 0; k < n && empty; ++k) {
        const int ip = ring[k];
        if (ip == ia || ip == ib || ip == ic) continue;
        const Vec2& p = v[ip];
        if ((p - a).norm() < 1e-12 || (p - b).norm() < 1e-12 || (p - c).norm() < 1e-12) continue;
        if (PointInTriangle(p, a, b, c)) empty = false;
      }
      if (!empty) continue;
      triangles_out->emplace_back(ia, ib, ic);
      ring.erase(ring.begin() + i);
      clipped = true;
      break;
    }
    if (!clipped) {
      // Only degenerate (collinear) vertices remain clippable: drop one and go on.
      for (size_t i = 0; i < n; ++i) {
        const Vec2 &a = v[ring[(i + n - 1) % n]], &b = v[ring[i]], &c = v[ring[(i + 1) % n]];
        if (std::abs(Cross(a, b, c)) <= 1e-14) {
          ring.erase(ring.begin() + i);
          clipped = true;
          break;
        }
      }
      if (!clipped) break;
    }
  }
  if (ring.size() == 3 && Cross(v[ring[0]], v[ring[1]], v[ring[2]]) > 0)
    triangles_out->emplace_back(ring[0], ring[1], ring[2]);
}

}  // namespace offsite
