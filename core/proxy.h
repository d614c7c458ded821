// The 2.5D proxy: buildings as stacks of extruded footprint layers, and its no-fly zone.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/json_io.h"
#include "core/mesh.h"
#include "core/polygon.h"

namespace offsite {

// An axis-aligned region of interest in the local frame (metres).
struct Roi {
  Vec2 min = Vec2::Zero();
  Vec2 max = Vec2::Zero();
  double Area() const { return (max - min).prod(); }
  bool Contains(const Vec2& p) const {
    return p.x() >= min.x() && p.y() >= min.y() && p.x() <= max.x() && p.y() <= max.y();
  }
  bool valid() const { return max.x() > min.x() && max.y() > min.y(); }
};

struct ProxyLayer {
  Polygon footprint;   // counter-clockwise outer ring, clockwise holes
  double z_base_m = 0;  // metres
  double z_top_m = 0;   // metres
};

struct ProxyBuilding {
  int id = 0;
  std::vector<ProxyLayer> layers;  // bottom to top; a layer may sit on the one below
  double true_height_m = 0;        // before noise (for reports); 0 if unknown
  double confidence = 1.0;         // in [0, 1]; e.g. from shadow measurement
  double TopZ() const;
};

struct Proxy {
  std::vector<ProxyBuilding> buildings;
  Roi roi;
  double ground_z_m = 0;
  // How the proxy was made, for reports: "bbox" | "hull" | "detailed" | "footprints".
  std::string detail = "detailed";
  double height_noise = 0;  // E_r of Eq. 10
  uint64_t seed = 0;
  std::string source;       // scene name or footprint file
  int skipped_polygons = 0;  // invalid input polygons skipped (counted, never hidden)

  double MaxTopZ() const;
  size_t NumLayers() const;
};

Json ProxyToJson(const Proxy& proxy);
Proxy ProxyFromJson(const Json& j, const std::string& context);
void WriteProxyJson(const std::string& path, const Proxy& proxy);
Proxy ReadProxyJson(const std::string& path);

// The proxy surface the planner samples and ray-casts: walls (normals outward), roofs
// (up), and the ground of the ROI outside the footprints (up), triangulated exactly.
// Triangle labels say which; building ids are set for walls and roofs.
TriangleMesh ProxySurfaceMesh(const Proxy& proxy);

// The smallest no-fly radius a plan may use, metres: closer than this to a wall is within a
// drone's own size and its position error, so a smaller r_b (0 by a typo) is refused.
inline constexpr double kMinNoFlyRadiusM = 1.0;

// Heights of the no-fly zone (METHOD.md, "No-fly zone").
struct NoFlyOptions {
  double radius_m = 20.0;       // r_b: footprint offset and roof clearance, metres
  // Metres above ground, >= 0; unset (JSON null) means "= radius_m". A negative value is an
  // error, not a default: a typo must not lower the floor the tour keeps.
  std::optional<double> min_altitude_m;
  double max_altitude_m = 0;    // metres above ground, the altitude ceiling; 0 = none
  double MinAltitude() const { return min_altitude_m ? *min_altitude_m : radius_m; }
  bool HasCeiling() const { return max_altitude_m > 0; }
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("radius_m", s.radius_m);
    v("min_altitude_m", s.min_altitude_m);
    v("max_altitude_m", s.max_altitude_m);
  }
  // Radius finite and >= kMinNoFlyRadiusM; a minimum altitude, when set, finite and >= 0; a ceiling, when
  // set, finite and above the minimum altitude.
  bool Check() const;
  // What is wrong, for error messages ("" when Check() holds).
  std::string Problem() const;
  // Resolved values: min_altitude_m as MinAltitude(), max_altitude_m 0 when there is none.
  Json ToJson() const;
  // Reads radius_m, min_altitude_m and max_altitude_m over `defaults` (unknown keys refused).
  static NoFlyOptions FromJson(const Json& j, const std::string& context,
                               const NoFlyOptions& defaults);
};

// The no-fly zone as dilated prisms: each layer's footprint offset by r_b (round joins),
// from the ground up to z_top + r_b; the minimum altitude above ground; and, when set, the
// altitude ceiling (everything above it is no-fly too).
struct NoFlyZone {
  struct Prism {
    Polygon footprint;  // dilated
    double z_top_m = 0;
    int building_id = 0;
  };
  std::vector<Prism> prisms;
  double ground_z_m = 0;
  double min_altitude_m = 0;  // above ground_z_m
  double max_altitude_m = 0;  // above ground_z_m, the ceiling; 0 = none
  NoFlyOptions options;
};
NoFlyZone BuildNoFlyZone(const Proxy& proxy, const NoFlyOptions& options);
// A closed mesh of the prisms, for pictures and for viewers (nofly.ply).
TriangleMesh NoFlyMesh(const NoFlyZone& zone);

}  // namespace offsite
