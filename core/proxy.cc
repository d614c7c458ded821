#include "core/proxy.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace offsite {
namespace {

Json RingToJson(const Ring& r) {
  Json a = Json::array();
  for (const auto& p : r) a.push_back({p.x(), p.y()});
  return a;
}

Ring RingFromJson(const Json& j, const std::string& ctx) {
  OFFSITE_REQUIRE(j.is_array(), "{}: a ring must be an array of [x, y]", ctx);
  Ring r;
  for (const auto& p : j) {
    OFFSITE_REQUIRE(p.is_array() && p.size() >= 2 && p[0].is_number() && p[1].is_number(),
                    "{}: a ring point must be [x, y]", ctx);
    Vec2 v(p[0].get<double>(), p[1].get<double>());
    OFFSITE_REQUIRE(v.allFinite(), "{}: NaN or infinite footprint coordinate", ctx);
    r.push_back(v);
  }
  return r;
}

}  // namespace

double ProxyBuilding::TopZ() const {
  double z = -1e300;
  for (const auto& l : layers) z = std::max(z, l.z_top_m);
  return layers.empty() ? 0.0 : z;
}

double Proxy::MaxTopZ() const {
  double z = ground_z_m;
  for (const auto& b : buildings) z = std::max(z, b.TopZ());
  return z;
}

size_t Proxy::NumLayers() const {
  size_t n = 0;
  for (const auto& b : buildings) n += b.layers.size();
  return n;
}

Json ProxyToJson(const Proxy& p) {
  Json j = Provenance(1);
  j["source"] = p.source;
  j["detail"] = p.detail;
  j["height_noise"] = p.height_noise;
  j["seed"] = p.seed;
  j["ground_z_m"] = p.ground_z_m;
  j["roi"] = {{"min", {p.roi.min.x(), p.roi.min.y()}}, {"max", {p.roi.max.x(), p.roi.max.y()}}};
  j["skipped_polygons"] = p.skipped_polygons;
  Json bs = Json::array();
  for (const auto& b : p.buildings) {
    Json jb{{"id", b.id}, {"true_height_m", b.true_height_m}, {"confidence", b.confidence}};
    Json ls = Json::array();
    for (const auto& l : b.layers) {
      Json holes = Json::array();
      for (const auto& h : l.footprint.holes) holes.push_back(RingToJson(h));
      ls.push_back({{"z_base_m", l.z_base_m},
                    {"z_top_m", l.z_top_m},
                    {"footprint", RingToJson(l.footprint.outer)},
                    {"holes", holes}});
    }
    jb["layers"] = ls;
    bs.push_back(jb);
  }
  j["buildings"] = bs;
  return j;
}

Proxy ProxyFromJson(const Json& j, const std::string& ctx) {
  StrictJson r(j, ctx);
  Proxy p;
  r.Get("source", &p.source);
  r.Get("detail", &p.detail);
  r.Get("height_noise", &p.height_noise);
  r.Get("seed", &p.seed);
  r.Get("ground_z_m", &p.ground_z_m);
  r.Get("skipped_polygons", &p.skipped_polygons);
  {
    StrictJson roi = r.Child("roi");
    std::vector<double> mn, mx;
    roi.Require("min", &mn);
    roi.Require("max", &mx);
    roi.Finish();
    OFFSITE_REQUIRE(mn.size() == 2 && mx.size() == 2, "{}: roi min/max must be [x, y]", ctx);
    p.roi.min = Vec2(mn[0], mn[1]);
    p.roi.max = Vec2(mx[0], mx[1]);
    OFFSITE_REQUIRE(p.roi.valid() && p.roi.min.allFinite() && p.roi.max.allFinite(),
                    "{}: roi must have min < max", ctx);
  }
  const Json& bs = r.Raw("buildings");
  OFFSITE_REQUIRE(bs.is_array(), "{}: buildings must be an array", ctx);
  for (size_t i = 0; i < bs.size(); ++i) {
    const std::string bctx = fmt::format("{}: buildings[{}]", ctx, i);
    StrictJson rb(bs[i], bctx);
    ProxyBuilding b;
    rb.Require("id", &b.id);
    rb.Get("true_height_m", &b.true_height_m);
    rb.Get("confidence", &b.confidence);
    const Json& ls = rb.Raw("layers");
    OFFSITE_REQUIRE(ls.is_array() && !ls.empty(), "{}: layers must be a non-empty array", bctx);
    for (size_t k = 0; k < ls.size(); ++k) {
      const std::string lctx = fmt::format("{}: layers[{}]", bctx, k);
      StrictJson rl(ls[k], lctx);
      ProxyLayer l;
      rl.Require("z_base_m", &l.z_base_m);
      rl.Require("z_top_m", &l.z_top_m);
      l.footprint.outer = RingFromJson(rl.Raw("footprint"), lctx);
      if (rl.Has("holes"))
        for (const auto& h : rl.Raw("holes")) l.footprint.holes.push_back(RingFromJson(h, lctx));
      rl.Finish();
      OFFSITE_REQUIRE(std::isfinite(l.z_base_m) && std::isfinite(l.z_top_m) && l.z_top_m > l.z_base_m,
                      "{}: needs finite z_base_m < z_top_m", lctx);
      OFFSITE_REQUIRE(l.footprint.outer.size() >= 3, "{}: footprint has fewer than 3 points", lctx);
      Normalize(&l.footprint);
      b.layers.push_back(std::move(l));
    }
    rb.Finish();
    p.buildings.push_back(std::move(b));
  }
  r.Finish();
  return p;
}

void WriteProxyJson(const std::string& path, const Proxy& proxy) {
  WriteJsonFile(path, ProxyToJson(proxy));
}

Proxy ReadProxyJson(const std::string& path) { return ProxyFromJson(ReadJsonFile(path), path); }

namespace {

void AddPolygonFace(TriangleMesh* mesh, const Polygon& poly, double z, bool up,
                    SurfaceLabel label, int building) {
  std::vector<Vec2> v;
  std::vector<Eigen::Vector3i> tris;
  Triangulate(poly, &v, &tris);
  const int base = static_cast<int>(mesh->vertices.size());
  for (const auto& p : v) mesh->vertices.emplace_back(p.x(), p.y(), static_cast<float>(z));
  for (const auto& t : tris) {
    mesh->triangles.push_back(up ? Eigen::Vector3i(base + t[0], base + t[1], base + t[2])
                                 : Eigen::Vector3i(base + t[0], base + t[2], base + t[1]));
    mesh->triangle_labels.push_back(label);
    mesh->triangle_building_ids.push_back(building);
  }
}

void AddWalls(TriangleMesh* mesh, const Ring& ring, double z0, double z1, int building) {
  // Outer rings are counter-clockwise: the outward normal of edge a->b is (dy, -dx).
  // Hole rings are clockwise, so the same rule points into the courtyard: also outward.
  for (size_t i = 0, n = ring.size(); i < n; ++i) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[(i + 1) % n];
    if ((b - a).norm() < 1e-9) continue;
    const float fz0 = static_cast<float>(z0), fz1 = static_cast<float>(z1);
    AddQuad(mesh, Eigen::Vector3f(a.x(), a.y(), fz0), Eigen::Vector3f(b.x(), b.y(), fz0),
            Eigen::Vector3f(b.x(), b.y(), fz1), Eigen::Vector3f(a.x(), a.y(), fz1),
            SurfaceLabel::kWall, building);
  }
}

}  // namespace

TriangleMesh ProxySurfaceMesh(const Proxy& proxy) {
  TriangleMesh mesh;
  std::vector<Polygon> ground_footprints;
  for (const auto& b : proxy.buildings) {
    for (size_t k = 0; k < b.layers.size(); ++k) {
      const ProxyLayer& l = b.layers[k];
      AddWalls(&mesh, l.footprint.outer, l.z_base_m, l.z_top_m, b.id);
      for (const auto& h : l.footprint.holes) AddWalls(&mesh, h, l.z_base_m, l.z_top_m, b.id);
      // Roof: the footprint minus the layers that stand on this one.
      std::vector<Polygon> above;
      for (size_t m = 0; m < b.layers.size(); ++m)
        if (m != k && std::abs(b.layers[m].z_base_m - l.z_top_m) < 0.25)
          above.push_back(b.layers[m].footprint);
      const std::vector<Polygon> roofs =
          above.empty() ? std::vector<Polygon>{l.footprint} : Difference(l.footprint, above);
      for (const auto& roof : roofs) AddPolygonFace(&mesh, roof, l.z_top_m, true, SurfaceLabel::kRoof, b.id);
      if (l.z_base_m <= proxy.ground_z_m + 0.25) ground_footprints.push_back(l.footprint);
    }
  }
  // Ground of the ROI outside the footprints, in tiles so each clip stays small.
  const double tile = 50.0;
  const Roi& roi = proxy.roi;
  std::vector<Vec2> fmin(ground_footprints.size()), fmax(ground_footprints.size());
  for (size_t i = 0; i < ground_footprints.size(); ++i)
    BoundsOf(ground_footprints[i].outer, &fmin[i], &fmax[i]);
  for (double x0 = roi.min.x(); x0 < roi.max.x() - 1e-9; x0 += tile) {
    for (double y0 = roi.min.y(); y0 < roi.max.y() - 1e-9; y0 += tile) {
      const double x1 = std::min(x0 + tile, roi.max.x()), y1 = std::min(y0 + tile, roi.max.y());
      Polygon cell;
      cell.outer = {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
      std::vector<Polygon> cut;
      for (size_t i = 0; i < ground_footprints.size(); ++i)
        if (fmax[i].x() > x0 && fmin[i].x() < x1 && fmax[i].y() > y0 && fmin[i].y() < y1)
          cut.push_back(ground_footprints[i]);
      const std::vector<Polygon> parts =
          cut.empty() ? std::vector<Polygon>{cell} : Difference(cell, cut);
      for (const auto& part : parts)
        AddPolygonFace(&mesh, part, proxy.ground_z_m, true, SurfaceLabel::kGround, -1);
    }
  }
  return mesh;
}

std::string NoFlyOptions::Problem() const {
  if (!(radius_m >= kMinNoFlyRadiusM && std::isfinite(radius_m)))
    return fmt::format("no-fly radius must be finite and >= {} m (a drone's own size and "
                       "position error), got {}", kMinNoFlyRadiusM, radius_m);
  if (min_altitude_m && !(*min_altitude_m >= 0 && std::isfinite(*min_altitude_m)))
    return fmt::format("minimum altitude must be finite and >= 0 (null = the no-fly radius), got {}",
                       *min_altitude_m);
  if (!(max_altitude_m >= 0 && std::isfinite(max_altitude_m)))
    return fmt::format("altitude ceiling must be finite and >= 0 (0 = none), got {}", max_altitude_m);
  if (HasCeiling() && max_altitude_m <= MinAltitude())
    return fmt::format("altitude ceiling {} m must lie above the minimum altitude {} m",
                       max_altitude_m, MinAltitude());
  return "";
}

bool NoFlyOptions::Check() const { return Problem().empty(); }

Json NoFlyOptions::ToJson() const {
  NoFlyOptions resolved = *this;
  resolved.min_altitude_m = MinAltitude();
  resolved.max_altitude_m = HasCeiling() ? max_altitude_m : 0.0;
  return WriteFields(resolved);
}

NoFlyOptions NoFlyOptions::FromJson(const Json& j, const std::string& context,
                                    const NoFlyOptions& defaults) {
  NoFlyOptions o = ReadFields(j, context, defaults);
  OFFSITE_REQUIRE(o.Check(), "{}: {}", context, o.Problem());
  return o;
}

NoFlyZone BuildNoFlyZone(const Proxy& proxy, const NoFlyOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "no-fly zone: {}", options.Problem());
  NoFlyZone zone;
  zone.options = options;
  zone.ground_z_m = proxy.ground_z_m;
  zone.min_altitude_m = options.MinAltitude();
  zone.max_altitude_m = options.HasCeiling() ? options.max_altitude_m : 0.0;
  for (const auto& b : proxy.buildings) {
    for (const auto& l : b.layers) {
      // A prism reaches the ground: the space under an upper layer is no safer to fly.
      Polygon outer_only;
      outer_only.outer = l.footprint.outer;  // courtyards are not flown into
      // Round joins are approximated by chords inside the true arc; growing the offset by
      // the arc tolerance makes the prism contain the exact Minkowski sum (conservative).
      constexpr double kArcTolerance = 0.05;
      const std::vector<Polygon> dilated =
          options.radius_m > 0 ? Offset(outer_only, options.radius_m + kArcTolerance, kArcTolerance)
                               : std::vector<Polygon>{outer_only};
      for (const auto& d : dilated)
        zone.prisms.push_back({d, l.z_top_m + options.radius_m, b.id});
    }
  }
  return zone;
}

TriangleMesh NoFlyMesh(const NoFlyZone& zone) {
  TriangleMesh mesh;
  for (const auto& p : zone.prisms) {
    AddWalls(&mesh, p.footprint.outer, zone.ground_z_m, p.z_top_m, p.building_id);
    AddPolygonFace(&mesh, p.footprint, p.z_top_m, true, SurfaceLabel::kRoof, p.building_id);
    AddPolygonFace(&mesh, p.footprint, zone.ground_z_m, false, SurfaceLabel::kGround,
                   p.building_id);
  }
  return mesh;
}

}  // namespace offsite
