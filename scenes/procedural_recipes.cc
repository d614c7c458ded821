#include "scenes/procedural_recipes.h"

#include <algorithm>
#include <cmath>

namespace offsite {
namespace procedural {

void ReadCommonParams(StrictJson* r, CommonParams* p) {
  r->Get("windows", &p->windows);
  r->Get("ground_tile_m", &p->ground_tile_m);
  OFFSITE_REQUIRE(p->Check(), "{}: ground_tile_m must be > 1", r->context());
}

int RoofClutter(MeshBuilder* b, const Polygon& area, double z, int count, double margin_m,
                int building, const Rgb& color, Random* rng) {
  if (count <= 0) return 0;
  const Polygon inner = Inset(area, margin_m);
  if (inner.outer.size() < 3) return 0;
  Vec2 lo, hi;
  BoundsOf(inner.outer, &lo, &hi);
  int placed = 0;
  for (int attempt = 0; attempt < count * 8 && placed < count; ++attempt) {
    Rect r;
    const double cx = rng->Uniform(lo.x(), hi.x());
    r.centre = Vec2(cx, rng->Uniform(lo.y(), hi.y()));
    const double kind = rng->Uniform();
    double h;
    if (kind < 0.6) {  // AC unit
      r.half_len_m = rng->Uniform(0.6, 1.4);
      r.half_wid_m = rng->Uniform(0.5, 1.0);
      h = rng->Uniform(1.0, 1.8);
    } else {  // stair / lift housing
      r.half_len_m = rng->Uniform(1.5, 3.0);
      r.half_wid_m = rng->Uniform(1.2, 2.2);
      h = rng->Uniform(2.5, 3.5);
    }
    bool inside = true;
    for (const auto& c : r.ToPolygon().outer) inside = inside && Contains(inner, c);
    if (!inside) continue;
    b->Box(r, z, z + h, SurfaceLabel::kRoofDetail, building, Jitter(color, 0.05f, rng));
    ++placed;
  }
  return placed;
}

void TieredBlock(MeshBuilder* b, const std::vector<Tier>& tiers, double parapet_m,
                 bool terrace_parapets, int clutter, int building, const Palette& pal,
                 const FacadeStyle& facade, Random* rng) {
  double z0 = 0;
  const double t = 0.3;  // parapet thickness, metres
  for (size_t k = 0; k < tiers.size(); ++k) {
    const Tier& tier = tiers[k];
    const bool last = k + 1 == tiers.size();
    const Polygon* up = last ? nullptr : &tiers[k + 1].footprint;
    b->Walls(tier.footprint, z0, tier.top_z_m, SurfaceLabel::kWall, building, pal.wall, &facade);
    if (last || terrace_parapets) {
      if (parapet_m > 0)
        b->Walls(tier.footprint, tier.top_z_m, tier.top_z_m + parapet_m, SurfaceLabel::kWall,
                 building, pal.wall);
      b->FlatRoof(tier.footprint, tier.top_z_m, parapet_m, t, building, pal.roof, pal.wall, up);
    } else {
      for (const auto& terrace : Difference(tier.footprint, {*up}))
        b->Cap(terrace, tier.top_z_m, true, SurfaceLabel::kRoof, building, pal.roof);
    }
    if (last) {
      RoofClutter(b, tier.footprint, tier.top_z_m, clutter, t + 1.0, building, pal.detail, rng);
    } else {
      for (const auto& ceiling : Difference(*up, {tier.footprint}))
        b->Cap(ceiling, tier.top_z_m, false, SurfaceLabel::kWall, building, pal.wall);
    }
    z0 = tier.top_z_m;
  }
  if (!tiers.empty()) b->AddGroundFootprint(tiers.front().footprint);
}

void FlatBlock(MeshBuilder* b, const Polygon& footprint, double top_z, double parapet_m,
               int clutter, int building, const Palette& pal, const FacadeStyle& facade,
               Random* rng) {
  TieredBlock(b, {{footprint, top_z}}, parapet_m, false, clutter, building, pal, facade, rng);
}

void House(MeshBuilder* b, const Rect& r, double wall_h, double rise_m, bool hip, bool chimney,
           int building, const Palette& pal, const FacadeStyle& facade, Random* rng) {
  const double th = 0.25, o = rng->Uniform(0.35, 0.7);
  const Polygon fp = r.ToPolygon();
  b->Walls(fp, 0, wall_h - th, SurfaceLabel::kWall, building, pal.wall, &facade);
  b->AddGroundFootprint(fp);
  double ridge;
  if (hip)
    ridge = b->HipRoof(r, wall_h, rise_m, o, th, building, pal.roof);
  else
    ridge = b->GableRoof(r, wall_h, rise_m, o, th, building, pal.roof, pal.wall);
  if (chimney) {
    // On one slope, near an end, rising above the ridge.
    Rect c;
    const double along = rng->Uniform(0.3, 0.7) * (r.half_len_m - 1.0);
    const double s = rng->Uniform() < 0.5 ? -along : along;
    const double tpos = rng->Uniform(0.2, 0.5) * r.half_wid_m;
    c.centre = r.At(s, tpos);
    c.u = r.u;
    c.half_len_m = 0.4;
    c.half_wid_m = 0.3;
    const double slope = rise_m / r.half_wid_m;
    const double z_roof_low = ridge - slope * (tpos + c.half_wid_m) - th;
    b->Box(c, z_roof_low, ridge + rng->Uniform(0.6, 1.2), SurfaceLabel::kRoofDetail, building,
           Rgb(0.5f, 0.25f, 0.2f));
  }
}

void TerraceRow(MeshBuilder* b, const Rect& r, int count, double wall_h, double rise_m,
                int building, const Palette& pal, const FacadeStyle& facade, Random* rng) {
  const double th = 0.25, o = 0.4;
  const double L = r.half_len_m, W = r.half_wid_m;
  const double house_w = 2 * L / count;
  // Front (t = -W) and back (t = +W) walls house by house, each in its own colour.
  std::vector<Rgb> colors(count);
  for (auto& c : colors) c = Jitter(pal.wall, 0.08f, rng);
  for (int k = 0; k < count; ++k) {
    const double s0 = -L + k * house_w, s1 = s0 + house_w;
    b->WallSegment(r.At(s0, -W), r.At(s1, -W), 0, wall_h - th, SurfaceLabel::kWall, building,
                   colors[k], &facade);
    b->WallSegment(r.At(s1, W), r.At(s0, W), 0, wall_h - th, SurfaceLabel::kWall, building,
                   colors[k], &facade);
  }
  // End walls (plain: windowless party walls).
  b->WallSegment(r.At(L, -W), r.At(L, W), 0, wall_h - th, SurfaceLabel::kWall, building, colors.back());
  b->WallSegment(r.At(-L, W), r.At(-L, -W), 0, wall_h - th, SurfaceLabel::kWall, building,
                 colors.front());
  b->AddGroundFootprint(r.ToPolygon());
  const double ridge = b->GableRoof(r, wall_h, rise_m, o, th, building, pal.roof, colors.front());
  // Chimney stacks straddling the ridge on party walls (every other one), and at the ends.
  const double slope = rise_m / W;
  for (int k = 0; k <= count; k += 2) {
    Rect c;
    const double s = std::clamp(-L + k * house_w, -L + 0.5, L - 0.5);
    c.centre = r.At(s, 0);
    c.u = r.u;
    c.half_len_m = 0.35;
    c.half_wid_m = rng->Uniform(0.5, 0.8);
    const double top = ridge + rng->Uniform(0.7, 1.3);
    b->Box(c, ridge - slope * c.half_wid_m - th, top, SurfaceLabel::kRoofDetail, building,
           Rgb(0.52f, 0.27f, 0.2f));
    // Chimney pots.
    const int pots = rng->UniformInt(1, 3);
    for (int p = 0; p < pots; ++p) {
      const double tp = -c.half_wid_m + (p + 0.5) * 2 * c.half_wid_m / pots;
      b->Cylinder(r.At(s, tp), 0.12, top - 0.05, top + 0.35, 6, SurfaceLabel::kRoofDetail,
                  building, Rgb(0.6f, 0.35f, 0.25f));
    }
  }
}

int Surroundings(MeshBuilder* b, const Roi& roi, const std::vector<Polygon>& keep_out,
                 double grid_m, double max_top_m, double fill, const FacadeStyle& facade,
                 Random* rng) {
  const double margin = 5;
  const int nx = static_cast<int>(std::floor((roi.max.x() - roi.min.x() - 2 * margin) / grid_m));
  const int ny = static_cast<int>(std::floor((roi.max.y() - roi.min.y() - 2 * margin) / grid_m));
  const double ox = roi.min.x() + 0.5 * (roi.max.x() - roi.min.x() - nx * grid_m);
  const double oy = roi.min.y() + 0.5 * (roi.max.y() - roi.min.y() - ny * grid_m);
  int placed = 0;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double kind = rng->Uniform();
      const bool fills = rng->Uniform() < fill;
      const Polygon cell = RectPolygon(ox + i * grid_m, oy + j * grid_m, ox + (i + 1) * grid_m,
                                       oy + (j + 1) * grid_m);
      bool clear = fills;
      for (const auto& k : keep_out) {
        if (!clear) break;
        for (const auto& grown : Offset(k, 6.0))
          if (IntersectionArea(cell, grown) > 0) clear = false;
      }
      if (!clear) continue;
      Rect r;
      const double cx = ox + (i + 0.5) * grid_m + rng->Uniform(-1.5, 1.5);
      r.centre = Vec2(cx, oy + (j + 0.5) * grid_m + rng->Uniform(-1.5, 1.5));
      const double yaw = rng->Uniform() < 0.5 ? 0.0 : 1.5707963267948966;
      r.u = Vec2(std::cos(yaw), std::sin(yaw));
      const double room = grid_m / 2 - 4.0;  // half cell minus street and jitter
      r.half_len_m = rng->Uniform(0.6, 1.0) * room;
      r.half_wid_m = std::min(r.half_len_m * rng->Uniform(0.55, 0.85), room);
      const Palette pal = RandomPalette(rng);
      const int id = b->NewBuilding();
      if (kind < 0.65 || max_top_m < 9) {
        const double wall_h = std::min(rng->Uniform(5.5, 7.5), max_top_m - 3.0);
        const double rise = std::min(rng->Uniform(2.2, 3.8), max_top_m - wall_h - 0.6);
        House(b, r, wall_h, rise, kind < 0.3, rng->Uniform() < 0.7, id, pal, facade, rng);
      } else {
        const double top = rng->Uniform(8.0, std::max(8.5, max_top_m - 2.5));
        FlatBlock(b, r.ToPolygon(), top, 0.8, rng->UniformInt(1, 3), id, pal, facade, rng);
      }
      ++placed;
    }
  }
  return placed;
}

}  // namespace procedural
}  // namespace offsite
