#include "scenes/procedural_builder.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace offsite {
namespace procedural {

Polygon Rect::ToPolygon() const {
  Polygon p;
  p.outer = {At(-half_len_m, -half_wid_m), At(half_len_m, -half_wid_m),
             At(half_len_m, half_wid_m), At(-half_len_m, half_wid_m)};
  if (SignedArea(p.outer) < 0) std::reverse(p.outer.begin(), p.outer.end());
  return p;
}

Rect Rect::Grown(double margin_m) const {
  Rect r = *this;
  r.half_len_m += margin_m;
  r.half_wid_m += margin_m;
  return r;
}

Rgb Jitter(const Rgb& c, float amount, Random* rng) {
  Rgb out;
  for (int k = 0; k < 3; ++k)
    out[k] = std::clamp(c[k] + static_cast<float>(rng->Uniform(-amount, amount)), 0.02f, 0.98f);
  return out;
}

Palette RandomPalette(Random* rng) {
  // Facade families: brick, plaster, sandstone, concrete, dark glass-and-steel, white.
  static const Rgb kWalls[] = {{0.55f, 0.27f, 0.2f}, {0.85f, 0.8f, 0.7f}, {0.76f, 0.65f, 0.48f},
                               {0.6f, 0.6f, 0.58f},  {0.3f, 0.35f, 0.4f}, {0.9f, 0.9f, 0.88f},
                               {0.68f, 0.45f, 0.32f}, {0.5f, 0.55f, 0.6f}};
  static const Rgb kRoofs[] = {{0.42f, 0.2f, 0.15f}, {0.3f, 0.3f, 0.32f}, {0.5f, 0.48f, 0.45f},
                               {0.25f, 0.27f, 0.3f}, {0.55f, 0.35f, 0.25f}, {0.4f, 0.42f, 0.38f}};
  Palette p;
  p.wall = Jitter(kWalls[rng->UniformInt(0, 7)], 0.06f, rng);
  p.roof = Jitter(kRoofs[rng->UniformInt(0, 5)], 0.05f, rng);
  p.detail = Jitter(Rgb(0.58f, 0.57f, 0.55f), 0.08f, rng);
  return p;
}

void MeshBuilder::PushVertex(const Vec3& p, const Rgb& color) {
  mesh_.vertices.push_back(p.cast<float>());
  mesh_.vertex_colors.push_back(color);
}

void MeshBuilder::Tri(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& facing,
                      SurfaceLabel label, int building, const Rgb& color) {
  const Vec3 n = (b - a).cross(c - a);
  if (n.squaredNorm() < 1e-16) return;  // degenerate: nothing to see
  const int base = static_cast<int>(mesh_.vertices.size());
  PushVertex(a, color);
  PushVertex(b, color);
  PushVertex(c, color);
  if (n.dot(facing) >= 0)
    mesh_.triangles.emplace_back(base, base + 1, base + 2);
  else
    mesh_.triangles.emplace_back(base, base + 2, base + 1);
  mesh_.triangle_labels.push_back(label);
  mesh_.triangle_building_ids.push_back(building);
}

void MeshBuilder::Quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d,
                       const Vec3& facing, SurfaceLabel label, int building, const Rgb& color) {
  Tri(a, b, c, facing, label, building, color);
  Tri(a, c, d, facing, label, building, color);
}

void MeshBuilder::Cap(const Polygon& poly, double z, bool up, SurfaceLabel label, int building,
                      const Rgb& color) {
  if (poly.outer.size() < 3) return;
  std::vector<Vec2> v;
  std::vector<Eigen::Vector3i> tris;
  Triangulate(poly, &v, &tris);
  const Vec3 facing(0, 0, up ? 1 : -1);
  for (const auto& t : tris)
    Tri(Vec3(v[t[0]].x(), v[t[0]].y(), z), Vec3(v[t[1]].x(), v[t[1]].y(), z),
        Vec3(v[t[2]].x(), v[t[2]].y(), z), facing, label, building, color);
}

void MeshBuilder::Walls(const Polygon& poly, double z0, double z1, SurfaceLabel label,
                        int building, const Rgb& color, const FacadeStyle* facade, bool inward) {
  Polygon p = poly;
  Normalize(&p);
  auto ring_walls = [&](const Ring& ring) {
    const size_t n = ring.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec2& a = ring[i];
      const Vec2& b = ring[(i + 1) % n];
      if (inward)
        WallSegment(b, a, z0, z1, label, building, color, facade);
      else
        WallSegment(a, b, z0, z1, label, building, color, facade);
    }
  };
  // Counter-clockwise outer: outside is on the right of each edge; clockwise holes: the
  // hole (outside of the solid) is on the right too.
  ring_walls(p.outer);
  for (const auto& h : p.holes) ring_walls(h);
}

void MeshBuilder::WallSegment(const Vec2& a2, const Vec2& b2, double z0, double z1,
                              SurfaceLabel label, int building, const Rgb& color,
                              const FacadeStyle* facade) {
  const Vec2 d2 = b2 - a2;
  const double len = d2.norm();
  if (len < 1e-6 || z1 <= z0) return;
  const Vec2 t2 = d2 / len;
  const Vec3 t(t2.x(), t2.y(), 0), n(t2.y(), -t2.x(), 0);
  const Vec3 a(a2.x(), a2.y(), 0);
  auto P = [&](double u, double z, double depth) { return Vec3(a + t * u + n * depth + Vec3(0, 0, z)); };
  auto wall = [&](double u0, double u1, double za, double zb) {
    if (u1 - u0 < 1e-6 || zb - za < 1e-6) return;
    Quad(P(u0, za, 0), P(u1, za, 0), P(u1, zb, 0), P(u0, zb, 0), n, label, building, color);
  };
  const bool windows = facade && facade->enabled && len >= facade->bay_m * 0.8;
  const int bays = windows ? std::max(1, static_cast<int>(std::floor(len / facade->bay_m))) : 0;
  const double zw0 = z0 + (windows ? facade->min_z_m : 0);
  const int storeys =
      windows ? static_cast<int>(std::floor((z1 - zw0) / facade->storey_m + 1e-9)) : 0;
  if (bays == 0 || storeys <= 0) {
    wall(0, len, z0, z1);
    return;
  }
  const double bay = len / bays;
  const double ww = std::min(facade->window_w_m, 0.8 * bay);
  const double wh = std::min(facade->window_h_m, 0.8 * facade->storey_m);
  const double sill = std::min(facade->sill_m, facade->storey_m - wh - 0.1);
  const double r = facade->recess_m;
  wall(0, len, z0, zw0);  // plinth below the first window storey
  for (int s = 0; s < storeys; ++s) {
    const double zs = zw0 + s * facade->storey_m;
    const double wz0 = zs + std::max(0.1, sill), wz1 = wz0 + wh;
    const double ze = zs + facade->storey_m;
    wall(0, len, zs, wz0);
    wall(0, len, wz1, ze);
    double u_prev = 0;
    for (int k = 0; k < bays; ++k) {
      const double uc = (k + 0.5) * bay;
      const double wu0 = uc - ww / 2, wu1 = uc + ww / 2;
      wall(u_prev, wu0, wz0, wz1);
      u_prev = wu1;
      // Recessed glass and its four reveals.
      Quad(P(wu0, wz0, -r), P(wu1, wz0, -r), P(wu1, wz1, -r), P(wu0, wz1, -r), n,
           SurfaceLabel::kWindow, building, facade->glass);
      Quad(P(wu0, wz0, 0), P(wu1, wz0, 0), P(wu1, wz0, -r), P(wu0, wz0, -r), Vec3(0, 0, 1), label,
           building, color);
      Quad(P(wu0, wz1, 0), P(wu1, wz1, 0), P(wu1, wz1, -r), P(wu0, wz1, -r), Vec3(0, 0, -1), label,
           building, color);
      Quad(P(wu0, wz0, 0), P(wu0, wz1, 0), P(wu0, wz1, -r), P(wu0, wz0, -r), t, label, building,
           color);
      Quad(P(wu1, wz0, 0), P(wu1, wz1, 0), P(wu1, wz1, -r), P(wu1, wz0, -r), -t, label, building,
           color);
    }
    wall(u_prev, len, wz0, wz1);
  }
  wall(0, len, zw0 + storeys * facade->storey_m, z1);  // band above the last storey
}

void MeshBuilder::Prism(const Polygon& poly, double z0, double z1, SurfaceLabel wall_label,
                        SurfaceLabel top_label, int building, const Rgb& wall, const Rgb& top,
                        const FacadeStyle* facade, bool bottom) {
  Walls(poly, z0, z1, wall_label, building, wall, facade);
  Cap(poly, z1, true, top_label, building, top);
  if (bottom) Cap(poly, z0, false, wall_label, building, wall);
}

Polygon Inset(const Polygon& poly, double inset_m) {
  std::vector<Polygon> parts = Offset(poly, -inset_m, 0.05);
  Polygon best;
  double best_area = 0;
  for (auto& p : parts) {
    const double a = Area(p);
    if (a > best_area) {
      best_area = a;
      best = std::move(p);
    }
  }
  return best;
}

void MeshBuilder::FlatRoof(const Polygon& poly, double z, double parapet_h_m, double parapet_t_m,
                           int building, const Rgb& roof, const Rgb& parapet,
                           const Polygon* exclude) {
  auto roof_cap = [&](const Polygon& area, double zr) {
    if (!exclude) {
      Cap(area, zr, true, SurfaceLabel::kRoof, building, roof);
      return;
    }
    for (const auto& piece : Difference(area, {*exclude}))
      Cap(piece, zr, true, SurfaceLabel::kRoof, building, roof);
  };
  if (parapet_h_m <= 0 || parapet_t_m <= 0) {
    roof_cap(poly, z);
    return;
  }
  const Polygon inner = Inset(poly, parapet_t_m);
  if (inner.outer.size() < 3) {
    roof_cap(poly, z + parapet_h_m);
    return;
  }
  roof_cap(inner, z);
  Walls(inner, z, z + parapet_h_m, SurfaceLabel::kRoofDetail, building, parapet, nullptr, true);
  for (const auto& ring : Difference(poly, {inner}))
    Cap(ring, z + parapet_h_m, true, SurfaceLabel::kRoofDetail, building, parapet);
}

double MeshBuilder::GableRoof(const Rect& r, double z_eave, double rise_m, double overhang_m,
                              double th, int building, const Rgb& roof, const Rgb& wall_color) {
  const double L = r.half_len_m, W = r.half_wid_m, o = overhang_m;
  const double slope = rise_m / W;
  const double z_ridge = z_eave + rise_m;
  auto top = [&](double s, double t) {  // roof surface point (t signed across)
    const Vec2 p = r.At(s, t);
    return Vec3(p.x(), p.y(), z_ridge - slope * std::abs(t));
  };
  auto under = [&](double s, double t) { return Vec3(top(s, t) - Vec3(0, 0, th)); };
  const Vec2 v2 = r.v(), u2 = r.u;
  for (int side = -1; side <= 1; side += 2) {
    const double te = side * (W + o), tw = side * W;
    const Vec3 up_n(side * v2.x() * slope, side * v2.y() * slope, 1);  // outward-up normal
    Quad(top(-L - o, 0), top(L + o, 0), top(L + o, te), top(-L - o, te), up_n,
         SurfaceLabel::kRoof, building, roof);
    // Undersides of the overhangs: along the eave and beyond both gable walls.
    Quad(under(-L - o, tw), under(L + o, tw), under(L + o, te), under(-L - o, te), -up_n,
         SurfaceLabel::kRoof, building, roof);
    Quad(under(-L - o, 0), under(-L, 0), under(-L, tw), under(-L - o, tw), -up_n,
         SurfaceLabel::kRoof, building, roof);
    Quad(under(L, 0), under(L + o, 0), under(L + o, tw), under(L, tw), -up_n, SurfaceLabel::kRoof,
         building, roof);
    // Fascia along the eave and barge boards at the ends.
    const Vec3 out_n(side * v2.x(), side * v2.y(), 0);
    Quad(top(-L - o, te), top(L + o, te), under(L + o, te), under(-L - o, te), out_n,
         SurfaceLabel::kRoof, building, roof);
    for (int end = -1; end <= 1; end += 2) {
      const double se = end * (L + o);
      const Vec3 end_n(end * u2.x(), end * u2.y(), 0);
      Quad(top(se, 0), top(se, te), under(se, te), under(se, 0), end_n, SurfaceLabel::kRoof,
           building, roof);
      // Gable-end wall triangle under the roof slab, in the end wall's plane.
      if (side == 1) {
        const double sw = end * L;
        Tri(under(sw, -W), under(sw, W), under(sw, 0), end_n, SurfaceLabel::kWall, building,
            wall_color);
      }
    }
  }
  return z_ridge;
}

double MeshBuilder::HipRoof(const Rect& r, double z_eave, double rise_m, double overhang_m,
                            double th, int building, const Rgb& roof) {
  const double W = r.half_wid_m, o = overhang_m;
  const double L = std::max(r.half_len_m, W);
  const double slope = rise_m / W;
  const double z_ridge = z_eave + rise_m;
  const double ridge_half = L - W;
  // Height of the roof surface above a plan point (s, t): distance to the nearest eave.
  auto top = [&](double s, double t) {
    const Vec2 p = r.At(s, t);
    const double d = std::min(L - std::abs(s), W - std::abs(t));  // >= -o on the overhang
    return Vec3(p.x(), p.y(), z_eave + slope * d);
  };
  auto under = [&](double s, double t) { return Vec3(top(s, t) - Vec3(0, 0, th)); };
  const double Lo = L + o, Wo = W + o;
  const Vec2 u2 = r.u, v2 = r.v();
  // Long faces (trapezoids) and end faces (triangles), each with its overhang soffit and fascia.
  for (int side = -1; side <= 1; side += 2) {
    const Vec3 n_side(side * v2.x() * slope, side * v2.y() * slope, 1);
    Quad(top(-Lo, side * Wo), top(Lo, side * Wo), top(ridge_half, 0), top(-ridge_half, 0), n_side,
         SurfaceLabel::kRoof, building, roof);
    Quad(under(-Lo, side * Wo), under(Lo, side * Wo), under(L, side * W), under(-L, side * W),
         -n_side, SurfaceLabel::kRoof, building, roof);
    Quad(top(-Lo, side * Wo), top(Lo, side * Wo), under(Lo, side * Wo), under(-Lo, side * Wo),
         Vec3(side * v2.x(), side * v2.y(), 0), SurfaceLabel::kRoof, building, roof);
    const Vec3 n_end(side * u2.x() * slope, side * u2.y() * slope, 1);
    Tri(top(side * Lo, -Wo), top(side * Lo, Wo), top(side * ridge_half, 0), n_end,
        SurfaceLabel::kRoof, building, roof);
    Quad(under(side * Lo, -Wo), under(side * Lo, Wo), under(side * L, W), under(side * L, -W),
         -n_end, SurfaceLabel::kRoof, building, roof);
    Quad(top(side * Lo, -Wo), top(side * Lo, Wo), under(side * Lo, Wo), under(side * Lo, -Wo),
         Vec3(side * u2.x(), side * u2.y(), 0), SurfaceLabel::kRoof, building, roof);
  }
  return z_ridge;
}

void MeshBuilder::Box(const Rect& r, double z0, double z1, SurfaceLabel label, int building,
                      const Rgb& color) {
  const Polygon p = r.ToPolygon();
  Walls(p, z0, z1, label, building, color);
  Cap(p, z1, true, label, building, color);
}

void MeshBuilder::Cylinder(const Vec2& c, double radius_m, double z0, double z1, int sides,
                           SurfaceLabel label, int building, const Rgb& color) {
  Polygon p;
  for (int i = 0; i < sides; ++i) {
    const double a = 2 * 3.14159265358979323846 * i / sides;
    p.outer.push_back(c + radius_m * Vec2(std::cos(a), std::sin(a)));
  }
  Walls(p, z0, z1, label, building, color);
  Cap(p, z1, true, label, building, color);
}

void MeshBuilder::Ground(const Roi& roi, double ground_z, double tile_m, const Rgb& color) {
  OFFSITE_CHECK(roi.valid() && tile_m > 0, "ground needs a valid roi");
  const int nx = std::max(1, static_cast<int>(std::ceil((roi.max.x() - roi.min.x()) / tile_m)));
  const int ny = std::max(1, static_cast<int>(std::ceil((roi.max.y() - roi.min.y()) / tile_m)));
  const double dx = (roi.max.x() - roi.min.x()) / nx, dy = (roi.max.y() - roi.min.y()) / ny;
  std::vector<Vec2> fmin(footprints_.size()), fmax(footprints_.size());
  for (size_t i = 0; i < footprints_.size(); ++i) BoundsOf(footprints_[i].outer, &fmin[i], &fmax[i]);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x0 = roi.min.x() + i * dx, y0 = roi.min.y() + j * dy;
      const double x1 = i + 1 == nx ? roi.max.x() : x0 + dx;
      const double y1 = j + 1 == ny ? roi.max.y() : y0 + dy;
      const Polygon tile = RectPolygon(x0, y0, x1, y1);
      std::vector<Polygon> cut;
      for (size_t f = 0; f < footprints_.size(); ++f) {
        if (fmax[f].x() <= x0 || fmin[f].x() >= x1 || fmax[f].y() <= y0 || fmin[f].y() >= y1) continue;
        cut.push_back(footprints_[f]);
      }
      if (cut.empty()) {
        Cap(tile, ground_z, true, SurfaceLabel::kGround, -1, color);
        continue;
      }
      for (const auto& piece : Difference(tile, cut))
        Cap(piece, ground_z, true, SurfaceLabel::kGround, -1, color);
    }
  }
}

Polygon RectPolygon(double x0, double y0, double x1, double y1) {
  Polygon p;
  p.outer = {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
  return p;
}

Polygon Placed(const Ring& local, const Vec2& origin, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  Polygon p;
  for (const auto& q : local) p.outer.push_back(origin + Vec2(c * q.x() - s * q.y(), s * q.x() + c * q.y()));
  Normalize(&p);
  return p;
}

Ring LShape(double w, double d, double arm_w, double arm_d) {
  // Full width along the bottom (depth arm_d), a vertical arm of width arm_w on the left.
  const double x0 = -w / 2, y0 = -d / 2, x1 = w / 2, y1 = d / 2;
  return {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y0 + arm_d), Vec2(x0 + arm_w, y0 + arm_d),
          Vec2(x0 + arm_w, y1), Vec2(x0, y1)};
}

Ring UShape(double w, double d, double arm_w, double base_d) {
  // Base along the bottom, two arms up; the opening faces +y.
  const double x0 = -w / 2, y0 = -d / 2, x1 = w / 2, y1 = d / 2;
  return {Vec2(x0, y0),          Vec2(x1, y0),          Vec2(x1, y1),
          Vec2(x1 - arm_w, y1),  Vec2(x1 - arm_w, y0 + base_d), Vec2(x0 + arm_w, y0 + base_d),
          Vec2(x0 + arm_w, y1),  Vec2(x0, y1)};
}

}  // namespace procedural
}  // namespace offsite
