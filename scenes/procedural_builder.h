// A small builder for procedural city geometry: extruded footprint prisms with facades
// (recessed windows), flat roofs with parapets, gable and hip roofs with overhanging eaves,
// boxes and cylinders for roof structures, and the ground of the region of interest with
// the building footprints cut out. Every triangle gets a label, a building id and a vertex
// colour (base albedo); the renderer adds the fine world-space texture.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/mesh.h"
#include "core/polygon.h"
#include "core/proxy.h"
#include "core/random.h"

namespace offsite {
namespace procedural {

using Rgb = Eigen::Vector3f;
using Vec3 = Eigen::Vector3d;

// An oriented rectangle in plan: centre, unit axis `u` (the long / ridge direction),
// half length along u and half width across it.
struct Rect {
  Vec2 centre = Vec2::Zero();
  Vec2 u = Vec2(1, 0);
  double half_len_m = 1;  // metres, along u
  double half_wid_m = 1;  // metres, across u
  Vec2 v() const { return Vec2(-u.y(), u.x()); }
  Vec2 At(double s, double t) const { return centre + s * u + t * v(); }  // s along, t across
  Polygon ToPolygon() const;  // counter-clockwise
  Rect Grown(double margin_m) const;
};

// Windows laid out in bays and storeys on a wall.
struct FacadeStyle {
  bool enabled = true;
  double storey_m = 3.2;     // metres per storey
  double bay_m = 3.0;        // metres per window bay
  double window_w_m = 1.4;   // metres
  double window_h_m = 1.6;   // metres
  double sill_m = 0.9;       // metres from the storey floor to the window
  double recess_m = 0.15;    // metres the glass sits behind the wall
  double min_z_m = 0.0;      // metres above z0 before the first window storey
  Rgb glass = Rgb(0.18f, 0.22f, 0.27f);
};

// Material colours of one building.
struct Palette {
  Rgb wall = Rgb(0.7f, 0.68f, 0.62f);
  Rgb roof = Rgb(0.45f, 0.3f, 0.25f);
  Rgb detail = Rgb(0.55f, 0.55f, 0.55f);
};

// A random pleasant palette (brick, plaster, concrete, glass-and-steel...).
Palette RandomPalette(Random* rng);
// Jitters a colour by up to +-amount per channel.
Rgb Jitter(const Rgb& c, float amount, Random* rng);

class MeshBuilder {
 public:
  MeshBuilder() = default;

  // Registers a new building and returns its id (0, 1, 2, ...).
  int NewBuilding() { return num_buildings_++; }
  int num_buildings() const { return num_buildings_; }

  // Triangles and quads oriented to face `facing` (flipped when their winding disagrees).
  void Tri(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& facing, SurfaceLabel label,
           int building, const Rgb& color);
  void Quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const Vec3& facing,
            SurfaceLabel label, int building, const Rgb& color);

  // A horizontal polygon (with holes) at height z, facing up or down.
  void Cap(const Polygon& poly, double z, bool up, SurfaceLabel label, int building,
           const Rgb& color);
  // Vertical walls along every ring of `poly` from z0 to z1, facing out of the solid (or
  // into the polygon when `inward`, e.g. the inner side of a parapet). With a facade
  // style, walls get recessed windows.
  void Walls(const Polygon& poly, double z0, double z1, SurfaceLabel label, int building,
             const Rgb& color, const FacadeStyle* facade = nullptr, bool inward = false);
  // One wall from a to b (outside on the right of a->b), z0 to z1.
  void WallSegment(const Vec2& a, const Vec2& b, double z0, double z1, SurfaceLabel label,
                   int building, const Rgb& color, const FacadeStyle* facade = nullptr);

  // An extruded prism: walls z0..z1 and a flat top (bottom too when `bottom`, for parts
  // that float, e.g. a bridge deck). Registers the footprint for the ground cut-out when
  // z0 is at the ground.
  void Prism(const Polygon& poly, double z0, double z1, SurfaceLabel wall_label,
             SurfaceLabel top_label, int building, const Rgb& wall, const Rgb& top,
             const FacadeStyle* facade = nullptr, bool bottom = false);
  // A flat roof at z with a parapet of height h and thickness t along the edge (h = 0: none).
  // The building walls must reach z + h (the parapet's outside is the facade).
  // `exclude` (optional) is a footprint standing on this roof (the next tier of a tower),
  // left out of the roof surface; it must lie inside the parapet.
  void FlatRoof(const Polygon& poly, double z, double parapet_h_m, double parapet_t_m,
                int building, const Rgb& roof, const Rgb& parapet,
                const Polygon* exclude = nullptr);
  // A gable roof over `r` (ridge along r.u): `z_eave` is the roof surface height above the
  // wall line, `rise_m` the ridge height above it; eaves overhang by `overhang_m`, the roof
  // slab is `thickness_m` thick. Also builds the gable-end wall triangles (wall_color).
  // Returns the ridge height. The walls below must reach z_eave - thickness_m.
  double GableRoof(const Rect& r, double z_eave, double rise_m, double overhang_m,
                   double thickness_m, int building, const Rgb& roof, const Rgb& wall_color);
  // A hip roof over `r` (all four faces at the same pitch; ridge along r.u, shorter by the
  // width at each end). Same conventions as GableRoof.
  double HipRoof(const Rect& r, double z_eave, double rise_m, double overhang_m,
                 double thickness_m, int building, const Rgb& roof);
  // An oriented box (walls and top, no bottom) from z0 to z1.
  void Box(const Rect& r, double z0, double z1, SurfaceLabel label, int building,
           const Rgb& color);
  // A vertical cylinder (n sides, walls and top) from z0 to z1.
  void Cylinder(const Vec2& centre, double radius_m, double z0, double z1, int sides,
                SurfaceLabel label, int building, const Rgb& color);

  // Footprints standing on the ground, cut out of the ground by Ground().
  void AddGroundFootprint(const Polygon& poly) { footprints_.push_back(poly); }
  // The ground of the ROI at z = ground_z, with registered footprints removed, triangulated
  // in tiles of tile_m (keeps ear clipping fast and triangles reasonably shaped).
  void Ground(const Roi& roi, double ground_z, double tile_m, const Rgb& color);

  TriangleMesh& mesh() { return mesh_; }
  TriangleMesh Take() { return std::move(mesh_); }

 private:
  void PushVertex(const Vec3& p, const Rgb& color);
  TriangleMesh mesh_;
  std::vector<Polygon> footprints_;
  int num_buildings_ = 0;
};

// Polygon helpers for footprints (counter-clockwise rings).
Polygon RectPolygon(double x0, double y0, double x1, double y1);
// Transforms local (x along u, y across) points by a rotation and translation.
Polygon Placed(const Ring& local, const Vec2& origin, double yaw_rad);
// An L-, U- or T-shaped outline in a w x d box (local frame, origin at the box centre).
Ring LShape(double w, double d, double arm_w, double arm_d);
Ring UShape(double w, double d, double arm_w, double base_d);
// A polygon shrunk by `inset_m` (largest piece; empty outer ring if it vanishes).
Polygon Inset(const Polygon& poly, double inset_m);

}  // namespace procedural
}  // namespace offsite
