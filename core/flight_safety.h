// An independent check of flight safety: every view and every path leg must stay outside
// the no-fly zone (each building layer dilated by r_b, its top raised by r_b), above the
// minimum altitude and under the altitude ceiling when one is set. It measures distances to the proxy's own footprints directly and samples
// every leg densely, sharing no code with the planner's safe-zone geometry.
#pragma once

#include <string>
#include <vector>

#include "core/plan_io.h"
#include "core/proxy.h"

namespace offsite {

struct SafetyOptions {
  double sample_step_m = 0.25;  // metres between samples along a leg
  double tolerance_m = 1e-3;    // metres; clearance above -tolerance counts as clear
  bool Check() const { return sample_step_m > 0 && tolerance_m >= 0; }
};

struct SafetyViolation {
  std::string what;  // "view" or "leg"
  int view_id = -1;  // the view, or the leg's start view
  int leg_index = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double clearance_m = 0;  // < 0: how far inside the zone
  std::string reason;  // "no-fly zone of building N", "below minimum altitude", "above altitude ceiling"
};

struct SafetyReport {
  size_t views_checked = 0, legs_checked = 0, samples_checked = 0;
  double min_clearance_m = 1e300;  // over all samples; > 0 means outside the zone
  std::vector<SafetyViolation> violations;
  bool ok() const { return violations.empty(); }
  Json ToJson() const;
};

// Signed clearance of p from the no-fly zone: > 0 outside (the distance to the nearest
// point of the zone, or to the minimum-altitude or ceiling plane), < 0 inside. `building_id`
// receives the building responsible (kBelowFloor, kAboveCeiling for the altitude limits).
constexpr int kBelowFloor = -1, kAboveCeiling = -2, kNoBuilding = -3;
double NoFlyClearance(const Proxy& proxy, const NoFlyOptions& nofly, const Eigen::Vector3d& p,
                      int* building_id = nullptr);
// The same for the dilated prisms alone (no altitude limits: a take-off and landing column
// is below the floor by design); +inf without buildings, building_id kNoBuilding then.
double PrismClearance(const Proxy& proxy, const NoFlyOptions& nofly, const Eigen::Vector3d& p,
                      int* building_id = nullptr);

SafetyReport CheckFlightSafety(const Proxy& proxy, const NoFlyOptions& nofly,
                               const std::vector<View>& views, const FlightPath& path,
                               const SafetyOptions& options = SafetyOptions());

}  // namespace offsite
