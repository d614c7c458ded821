// Battery-sized sorties: the tour cut into consecutive pieces that each fit one battery
// (with a reserve), each flown from the home point and back. Legs to and from home climb
// over the no-fly zone in the home column, cross at a transit altitude clear of every
// dilated prism they pass, and descend in the target's column (the zone is made of prisms
// standing on the ground, so the columns above home and above a safe view are clear).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/flight_time.h"
#include "core/json_io.h"
#include "core/plan_io.h"
#include "core/proxy.h"

namespace offsite {

struct SortieOptions {
  double battery_min = 25.0;        // minutes of flight on one battery
  double reserve_fraction = 0.2;    // share of the battery kept unused, in [0, 1)
  double transit_margin_m = 5.0;    // m, clearance kept above a prism when crossing it
  double home_clearance_m = 5.0;    // m, a default home point keeps this far outside the zone
  double home_step_m = 2.0;         // m, spacing of candidate home points on the ROI edge
  double home_search_m = 200.0;     // m, how far outside the ROI edge a default home may lie
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("battery_min", s.battery_min);
    v("reserve_fraction", s.reserve_fraction);
    v("transit_margin_m", s.transit_margin_m);
    v("home_clearance_m", s.home_clearance_m);
    v("home_step_m", s.home_step_m);
    v("home_search_m", s.home_search_m);
  }
  bool Check() const;
  double BudgetS() const { return battery_min * 60.0 * (1.0 - reserve_fraction); }
  static SortieOptions FromJson(const Json& j, const std::string& context, const SortieOptions& defaults);
  Json ToJson() const;  // the fields and budget_s
};

// A point of a flown mission in the local frame.
struct MissionPoint {
  enum class Kind { kTakeoff, kTransit, kPath, kView, kLand };
  Kind kind = Kind::kPath;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  int view_id = -1;                   // kView
  double yaw_rad = 0, pitch_rad = 0;  // kView: the camera
};
const char* MissionPointKindName(MissionPoint::Kind kind);

struct Sortie {
  int index = 0;                       // 1-based
  std::vector<int> view_ids;           // flight order
  std::vector<MissionPoint> points;    // take-off at home ... landing at home
  double floor_z_m = 0;                // local z of the minimum altitude
  double transit_out_z_m = 0;          // local z of the crossing to the first view
  double transit_back_z_m = 0;         // local z of the crossing home
  double out_s = 0, tour_s = 0, back_s = 0, time_s = 0;  // s, estimated
  double length_m = 0;                 // m, the whole route
  // The route as legs for the independent check: home -> first view (from -1), the tour's
  // legs, last view -> home (to -1); the take-off and landing columns below the minimum
  // altitude are left out (they are checked against the prisms alone).
  FlightPath AirRoute() const;
};

struct SortiePlan {
  Eigen::Vector3d home = Eigen::Vector3d::Zero();  // local, on the ground
  std::vector<Sortie> sorties;
  double budget_s = 0;           // s, usable time per battery
  double total_s = 0;            // s, all sorties
  double tour_s = 0;             // s, the tour alone (no transits), for comparison
  int rotated_to_view = -1;      // closed tour: the view the cut tour starts with
  Json ToJson() const;
};

// The tour as an open sequence: views in flight order and the leg between each consecutive
// pair. A closed tour is cut at its longest leg (by flight time), which sorties replace by
// the trips home. Throws naming a missing view or a leg that does not join its views.
void OpenTour(const std::vector<View>& views, const FlightPath& path,
              const FlightTimeOptions& time, std::vector<View>* ordered,
              std::vector<PathLeg>* legs, int* rotated_to_view);

// The route from `home` (on the ground) to `target`: up to the transit altitude, across, and
// down. Transit altitude: the lowest z >= max(target z, minimum altitude) that clears, by
// margin_m, every dilated prism whose footprint the crossing passes within r_b + margin_m.
std::vector<Eigen::Vector3d> TransitRoute(const Eigen::Vector3d& home, const Eigen::Vector3d& target,
                                          const Proxy& proxy, const NoFlyOptions& nofly,
                                          double margin_m, double* transit_z_m = nullptr);

// A default home point: on the ROI edge (sampled every home_step_m), at least
// home_clearance_m outside every dilated footprint, nearest the centroid of the views. Where
// buildings crowd the edge, the edge of the ROI grown by one step at a time (up to
// home_search_m) is searched; `outside_roi_m` receives how far out. Throws when none qualifies.
Eigen::Vector3d DefaultHome(const Proxy& proxy, const NoFlyOptions& nofly,
                            const std::vector<View>& views, const SortieOptions& options,
                            double* outside_roi_m = nullptr);

// Cuts the open tour into the fewest sorties that each fit the budget (dynamic programming
// over cut points; ties broken by total time). Throws naming a view that cannot be flown
// within one battery even alone.
SortiePlan PlanSorties(const std::vector<View>& ordered, const std::vector<PathLeg>& legs,
                       const Eigen::Vector3d& home, const Proxy& proxy, const NoFlyOptions& nofly,
                       const FlightTimeOptions& time, const SortieOptions& options);

}  // namespace offsite
