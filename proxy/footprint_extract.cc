#include "proxy/footprint_extract.h"

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>
#include <polyclipping/clipper.hpp>

#include <algorithm>
#include <climits>
#include <cmath>

#include "core/error.h"

namespace offsite {

int64_t CellMask::Count() const {
  int64_t n = 0;
  for (uint8_t v : data) n += v != 0;
  return n;
}

FootprintDetail ParseFootprintDetail(const std::string& name) {
  if (name == "bbox") return FootprintDetail::kBBox;
  if (name == "hull") return FootprintDetail::kHull;
  if (name == "detailed") return FootprintDetail::kDetailed;
  throw Error(fmt::format("unknown footprint detail \"{}\" (expected bbox, hull or detailed)", name));
}

const char* FootprintDetailName(FootprintDetail detail) {
  switch (detail) {
    case FootprintDetail::kBBox: return "bbox";
    case FootprintDetail::kHull: return "hull";
    case FootprintDetail::kDetailed: return "detailed";
  }
  return "?";
}

namespace {


// Outward offset with mitred joins: the boundary-cell-centre contour of an axis-aligned
// staircase moves exactly onto the cells' outer edges (core Offset rounds corners, which
// would cut every building corner). Returns the largest piece (an outward offset of a
// connected outline is one piece); false if nothing is left.
bool MiterOffset(const Polygon& poly, double distance_m, Polygon* out) {
  constexpr double kScale = 1e4;  // 0.1 mm, as core/polygon.cc
  auto to_path = [&](const Ring& r) {
    ClipperLib::Path path;
    for (const auto& p : r)
      path.emplace_back(static_cast<ClipperLib::cInt>(std::llround(p.x() * kScale)),
                        static_cast<ClipperLib::cInt>(std::llround(p.y() * kScale)));
    return path;
  };
  auto from_path = [&](const ClipperLib::Path& path) {
    Ring r;
    for (const auto& p : path) r.emplace_back(p.X / kScale, p.Y / kScale);
    return r;
  };
  ClipperLib::ClipperOffset offset(2.0);
  offset.AddPath(to_path(poly.outer), ClipperLib::jtMiter, ClipperLib::etClosedPolygon);
  for (const auto& h : poly.holes)
    offset.AddPath(to_path(h), ClipperLib::jtMiter, ClipperLib::etClosedPolygon);
  ClipperLib::PolyTree tree;
  offset.Execute(tree, distance_m * kScale);
  double best_area = 0;
  bool found = false;
  for (const ClipperLib::PolyNode* node : tree.Childs) {
    if (node->IsHole()) continue;
    Polygon p;
    p.outer = from_path(node->Contour);
    for (const ClipperLib::PolyNode* child : node->Childs) p.holes.push_back(from_path(child->Contour));
    Normalize(&p);
    const double a = Area(p);
    if (p.outer.size() >= 3 && a > best_area) {
      best_area = a;
      *out = std::move(p);
      found = true;
    }
  }
  return found;
}

}  // namespace

std::vector<Polygon> TraceMaskOutlines(const CellMask& mask, const HeightMap& map,
                                       double min_hole_area_m2, TraceStats* stats) {
  OFFSITE_CHECK(mask.width == map.width() && mask.height == map.height(),
                "mask {}x{} does not match the map {}x{}", mask.width, mask.height, map.width(),
                map.height());
  TraceStats local;
  std::vector<Polygon> out;
  if (mask.width == 0 || mask.height == 0) return out;
  const double cell = map.cell_m;
  const double cell_sq = cell * cell;
  // Pad by one cell so that components touching the map's edge get closed contours.
  cv::Mat m = cv::Mat::zeros(mask.height + 2, mask.width + 2, CV_8U);
  for (int r = 0; r < mask.height; ++r)
    for (int c = 0; c < mask.width; ++c) m.at<uint8_t>(r + 1, c + 1) = mask.At(c, r) ? 1 : 0;

  auto to_ring = [&](const std::vector<cv::Point>& contour) {
    Ring ring;
    ring.reserve(contour.size());
    // Padded pixel (x, y) is the centre of cell (x - 1, y - 1).
    for (const auto& p : contour) ring.push_back(map.ImageToLocal(p.x - 0.5, p.y - 0.5));
    return ring;
  };
  // Cells on or inside a contour (its own cells and everything it encloses).
  auto filled = [&](const std::vector<cv::Point>& contour) {
    const cv::Rect box = cv::boundingRect(contour);
    cv::Mat f = cv::Mat::zeros(box.size(), CV_8U);
    cv::drawContours(f, std::vector<std::vector<cv::Point>>{contour}, 0, cv::Scalar(1),
                     cv::FILLED, cv::LINE_8, cv::noArray(), INT_MAX, -box.tl());
    return std::make_pair(box, f);
  };
  // The background cells of a hole contour (which runs through the set cells around it).
  auto hole_cells = [&](const std::vector<cv::Point>& contour) {
    auto [box, f] = filled(contour);
    f.setTo(0, m(box) != 0);
    return std::make_pair(box, f);
  };
  // A ring through boundary cell centres offset outward so that it follows the cells' outer
  // edges: half a cell is exact for axis-aligned edges, a staircase at an angle needs less,
  // so one Newton step on the area (dA/dd = perimeter) makes the area equal the cells'.
  auto cell_edge_ring = [&](const std::vector<cv::Point>& contour, double target_m2, Ring* out_ring) {
    Polygon centre;
    centre.outer = to_ring(contour);
    Normalize(&centre);
    Polygon grown;
    if (!MiterOffset(centre, 0.5 * cell, &grown)) return false;
    const double per = Perimeter(grown.outer);
    if (per > 0) {
      const double d = std::clamp(0.5 * cell + (target_m2 - Area(grown)) / per, 0.25 * cell,
                                  0.75 * cell);
      Polygon corrected;
      if (std::abs(d - 0.5 * cell) > 1e-4 * cell && MiterOffset(centre, d, &corrected))
        grown = std::move(corrected);
    }
    *out_ring = std::move(grown.outer);
    return true;
  };

  // 1. Fill holes below the minimum area.
  {
    std::vector<std::vector<cv::Point>> contours;
    std::vector<cv::Vec4i> hierarchy;
    cv::findContours(m.clone(), contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
    for (size_t i = 0; i < contours.size(); ++i) {
      if (hierarchy[i][3] < 0) continue;  // outer
      auto [box, f] = hole_cells(contours[i]);
      const double area_m2 = cv::countNonZero(f) * cell_sq;
      if (area_m2 < min_hole_area_m2) {
        m(box).setTo(1, f);
        ++local.dropped_holes;
        local.dropped_hole_area_m2 += area_m2;
      }
    }
  }

  // 2. Outer contours (8-connected components) and their holes. Each hole is traced as the
  // outline of its own cells, so that both sides of a courtyard wall land on cell edges.
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(m.clone(), contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
  for (size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] >= 0) continue;
    Polygon poly;
    if (!cell_edge_ring(contours[i], cv::countNonZero(filled(contours[i]).second) * cell_sq,
                        &poly.outer))
      continue;
    std::vector<Polygon> holes;
    for (int h = hierarchy[i][2]; h >= 0; h = hierarchy[h][0]) {
      auto [box, f] = hole_cells(contours[h]);
      std::vector<std::vector<cv::Point>> hc;
      cv::findContours(f, hc, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, box.tl());
      for (const auto& c : hc) {
        Polygon hole;
        if (cell_edge_ring(c, cv::countNonZero(filled(c).second) * cell_sq, &hole.outer))
          holes.push_back(std::move(hole));
      }
    }
    if (!holes.empty()) {
      const std::vector<Polygon> pieces = Difference(poly, holes);
      if (pieces.empty()) continue;
      poly = pieces.front();  // largest; a hole touching the outline diagonally may split it
    }
    Normalize(&poly);
    out.push_back(std::move(poly));
  }
  if (stats) {
    stats->dropped_holes += local.dropped_holes;
    stats->dropped_hole_area_m2 += local.dropped_hole_area_m2;
  }
  return out;
}

namespace {

// Simplifies each ring with `tol` and rebuilds the polygon through Clipper; empty when the
// simplification broke it (a self-intersection, a hole crossing the outer ring or a split).
// Douglas-Peucker keeps existing vertices, and at a corner of a traced staircase the kept
// vertex is the step that sticks out most. Refit each simplified edge as the total-least-
// squares line of the stretch of `dense` it replaces (uniform density along the stretch:
// the line through the staircase's middle) and put each vertex where its two lines meet;
// a vertex stays where it was when its lines are nearly parallel or would meet far away.
Ring RefitCorners(const Ring& dense, const Ring& simplified, double tol) {
  const size_t n = simplified.size(), m = dense.size();
  if (n < 3 || m <= n) return simplified;
  std::vector<size_t> idx;
  idx.reserve(n);
  for (size_t i = 0, k = 0; i < m && k < n; ++i)
    if (dense[i] == simplified[k]) {
      idx.push_back(i);
      ++k;
    }
  if (idx.size() != n) return simplified;
  struct Line {
    Vec2 point, dir;
  };
  std::vector<Line> lines(n);
  for (size_t j = 0; j < n; ++j) {
    const size_t a = idx[j], b = idx[(j + 1) % n];
    double len = 0;
    Vec2 first = Vec2::Zero();
    Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
    for (size_t i = a; i != b; i = (i + 1) % m) {
      const Vec2& p = dense[i];
      const Vec2& q = dense[(i + 1) % m];
      const double l = (q - p).norm();
      len += l;
      first += l * 0.5 * (p + q);
      second += l * ((p * p.transpose() + q * q.transpose()) / 3.0 +
                     (p * q.transpose() + q * p.transpose()) / 6.0);
    }
    const Vec2 chord = simplified[(j + 1) % n] - simplified[j];
    if (len <= 0 || chord.norm() <= 0) return simplified;
    const Vec2 mean = first / len;
    const Eigen::Matrix2d cov = second / len - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    Vec2 dir = eig.eigenvectors().col(1);
    if (dir.dot(chord) < 0) dir = -dir;
    lines[j] = {mean, dir};
  }
  Ring out(n);
  for (size_t j = 0; j < n; ++j) {
    const Line& l0 = lines[(j + n - 1) % n];
    const Line& l1 = lines[j];
    const double cross = l0.dir.x() * l1.dir.y() - l0.dir.y() * l1.dir.x();
    out[j] = simplified[j];
    if (std::abs(cross) < std::sin(10.0 * M_PI / 180.0)) continue;
    const Vec2 d = l1.point - l0.point;
    const double t = (d.x() * l1.dir.y() - d.y() * l1.dir.x()) / cross;
    const Vec2 x = l0.point + t * l0.dir;
    if ((x - simplified[j]).norm() <= 2.0 * tol) out[j] = x;
  }
  return out;
}

bool SimplifyPolygon(const Polygon& outline, double tol, Polygon* out) {
  Polygon s;
  s.outer = RefitCorners(outline.outer, SimplifyRing(outline.outer, tol), tol);
  if (!IsSimple(s.outer)) return false;
  for (const auto& h : outline.holes) {
    Ring sh = RefitCorners(h, SimplifyRing(h, tol), tol);
    if (sh.size() < 3 || std::abs(SignedArea(sh)) < 1e-9) continue;  // collapsed hole
    if (!IsSimple(sh)) return false;
    s.holes.push_back(std::move(sh));
  }
  Normalize(&s);
  if (s.holes.empty()) {
    *out = std::move(s);
    return true;
  }
  Polygon outer_only;
  outer_only.outer = s.outer;
  std::vector<Polygon> hole_polys(s.holes.size());
  for (size_t k = 0; k < s.holes.size(); ++k) hole_polys[k].outer = s.holes[k];
  const std::vector<Polygon> pieces = Difference(outer_only, hole_polys);
  if (pieces.size() != 1 || pieces[0].holes.size() != s.holes.size()) return false;
  *out = pieces[0];
  return true;
}

}  // namespace

Polygon FootprintAtDetail(const Polygon& outline, FootprintDetail detail, double tolerance_m) {
  OFFSITE_CHECK(outline.outer.size() >= 3, "footprint outline has {} points",
                outline.outer.size());
  // Douglas-Peucker can make a ring cross itself on narrow parts: halve the tolerance until
  // the result is simple; the unsimplified outline always is.
  Polygon detailed = outline;
  if (tolerance_m > 0) {
    for (double tol = tolerance_m; tol > 0.01 * tolerance_m; tol *= 0.5)
      if (SimplifyPolygon(outline, tol, &detailed)) break;
  }
  Normalize(&detailed);
  if (detail == FootprintDetail::kDetailed) return detailed;
  // Hull and rectangle of the simplified ring: a traced staircase's outer corners stand
  // out of the true edge, the simplified line runs through its middle.
  Polygon out;
  out.outer = detail == FootprintDetail::kBBox ? MinAreaRectangle(detailed.outer)
                                               : ConvexHull(detailed.outer);
  Normalize(&out);
  return out;
}

}  // namespace offsite
