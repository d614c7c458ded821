#include "core/flight_safety.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace offsite {

double PrismClearance(const Proxy& proxy, const NoFlyOptions& nofly, const Eigen::Vector3d& p,
                      int* building_id) {
  const double r = nofly.radius_m;
  double best = std::numeric_limits<double>::infinity();
  int who = kNoBuilding;
  for (const auto& b : proxy.buildings) {
    for (const auto& l : b.layers) {
      // The zone of a layer: points within r of its footprint horizontally (outer ring:
      // courtyards count as inside), from the ground up to z_top + r. Distance from p to
      // that prism, signed.
      Polygon outer_only;
      outer_only.outer = l.footprint.outer;
      const double horiz = SignedDistance(outer_only, Vec2(p.x(), p.y())) - r;  // < 0 inside
      const double vert = p.z() - (l.z_top_m + r);                               // < 0 below top
      double clearance;
      if (horiz < 0 && vert < 0) {
        clearance = std::max(horiz, vert);  // inside: distance to the nearest face, negative
      } else {
        clearance = std::hypot(std::max(horiz, 0.0), std::max(vert, 0.0));
      }
      if (clearance < best) {
        best = clearance;
        who = b.id;
      }
    }
  }
  if (building_id) *building_id = who;
  return best;
}

double NoFlyClearance(const Proxy& proxy, const NoFlyOptions& nofly, const Eigen::Vector3d& p,
                      int* building_id) {
  int who = kBelowFloor;
  double best = p.z() - (proxy.ground_z_m + nofly.MinAltitude());
  if (nofly.HasCeiling() && proxy.ground_z_m + nofly.max_altitude_m - p.z() < best) {
    best = proxy.ground_z_m + nofly.max_altitude_m - p.z();
    who = kAboveCeiling;
  }
  int building;
  const double prisms = PrismClearance(proxy, nofly, p, &building);
  if (prisms < best) {
    best = prisms;
    who = building;
  }
  if (building_id) *building_id = who;
  return best;
}

SafetyReport CheckFlightSafety(const Proxy& proxy, const NoFlyOptions& nofly,
                               const std::vector<View>& views, const FlightPath& path,
                               const SafetyOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "safety check: sample_step_m must be > 0");
  SafetyReport report;
  auto reason_of = [](int building) {
    if (building == kBelowFloor) return std::string("below minimum altitude");
    if (building == kAboveCeiling) return std::string("above altitude ceiling");
    return fmt::format("no-fly zone of building {}", building);
  };
  for (const auto& v : views) {
    int who;
    const double c = NoFlyClearance(proxy, nofly, v.position, &who);
    ++report.views_checked;
    ++report.samples_checked;
    report.min_clearance_m = std::min(report.min_clearance_m, c);
    if (c < -options.tolerance_m)
      report.violations.push_back({"view", v.id, -1, v.position, c, reason_of(who)});
  }
  for (size_t li = 0; li < path.legs.size(); ++li) {
    const PathLeg& leg = path.legs[li];
    ++report.legs_checked;
    double worst = std::numeric_limits<double>::infinity();
    Eigen::Vector3d worst_p = Eigen::Vector3d::Zero();
    int worst_who = -1;
    for (size_t k = 0; k + 1 < leg.waypoints.size(); ++k) {
      const Eigen::Vector3d a = leg.waypoints[k], b = leg.waypoints[k + 1];
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / options.sample_step_m)));
      for (int s = 0; s <= n; ++s) {
        const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(s) / n);
        int who;
        const double c = NoFlyClearance(proxy, nofly, p, &who);
        ++report.samples_checked;
        if (c < worst) {
          worst = c;
          worst_p = p;
          worst_who = who;
        }
      }
    }
    report.min_clearance_m = std::min(report.min_clearance_m, worst);
    if (worst < -options.tolerance_m)
      report.violations.push_back(
          {"leg", leg.from_view, static_cast<int>(li), worst_p, worst, reason_of(worst_who)});
  }
  return report;
}

Json SafetyReport::ToJson() const {
  Json v = Json::array();
  for (const auto& x : violations)
    v.push_back({{"what", x.what},
                 {"view_id", x.view_id},
                 {"leg_index", x.leg_index},
                 {"point", {x.point.x(), x.point.y(), x.point.z()}},
                 {"clearance_m", x.clearance_m},
                 {"reason", x.reason}});
  return Json{{"ok", ok()},
              {"views_checked", views_checked},
              {"legs_checked", legs_checked},
              {"samples_checked", samples_checked},
              {"min_clearance_m", min_clearance_m},
              {"violations", v}};
}

}  // namespace offsite
