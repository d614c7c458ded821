// How long a drone takes to fly a plan: every straight run between stops is a trapezoidal
// speed profile (accelerate, cruise, brake) limited by the cruise speed and by the climb
// and descent rates; the drone stops at every view and at every corner sharper than a few
// degrees; each photo costs a hover; yaw and gimbal changes run at their rates, overlapping
// with the motion (as DJI's smoothTransition heading, Litchi's interpolated gimbal and PX4's
// waypoint yaw do) unless told not to. Dependency-free: the planner and the exporter share it.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/json_io.h"
#include "core/plan_io.h"

namespace offsite {

struct FlightTimeOptions {
  double speed_mps = 5.0;          // m/s, cruise speed along a leg
  double accel_mps2 = 2.0;         // m/s^2, acceleration and braking limit
  double climb_mps = 3.0;          // m/s, maximum climb rate
  double descent_mps = 2.0;        // m/s, maximum descent rate
  double hover_s = 2.0;            // s, hover per photo (settle and shutter)
  double yaw_rate_dps = 60.0;      // deg/s, aircraft yaw rate
  double gimbal_rate_dps = 60.0;   // deg/s, gimbal pitch rate
  double corner_straight_deg = 10.0;  // deg, turns below this are flown through without a stop
  bool rotate_while_moving = true;    // yaw and gimbal changes overlap the leg's motion
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("speed_mps", s.speed_mps);
    v("accel_mps2", s.accel_mps2);
    v("climb_mps", s.climb_mps);
    v("descent_mps", s.descent_mps);
    v("hover_s", s.hover_s);
    v("yaw_rate_dps", s.yaw_rate_dps);
    v("gimbal_rate_dps", s.gimbal_rate_dps);
    v("corner_straight_deg", s.corner_straight_deg);
    v("rotate_while_moving", s.rotate_while_moving);
  }
  bool Check() const;
  // Fields absent from `j` keep the values of `defaults`; unknown keys are errors.
  static FlightTimeOptions FromJson(const Json& j, const std::string& context,
                                    const FlightTimeOptions& defaults);
  static FlightTimeOptions FromJson(const Json& j, const std::string& context);
  Json ToJson() const;
};

// Rest-to-rest time over a straight run of length_m with speed and acceleration limits:
// L / v + v / a when the cruise speed is reached (L >= v^2 / a), else 2 sqrt(L / a).
double TrapezoidTime(double length_m, double speed_mps, double accel_mps2);

// Motion time along a polyline that starts and ends at rest: consecutive segments joined at
// a turn below corner_straight_deg form one run (flown at the lowest speed limit of its
// segments); every sharper corner is a stop. `stops` receives the number of runs.
double PolylineTime(const std::vector<Eigen::Vector3d>& waypoints, const FlightTimeOptions& o,
                    int* stops = nullptr);

// Time to turn from one attitude to another: yaw (shortest way) and gimbal pitch move at the
// same time, so the slower of the two.
double RotationTime(double yaw0_rad, double pitch0_rad, double yaw1_rad, double pitch1_rad,
                    const FlightTimeOptions& o);

struct LegTime {
  int from_view = -1, to_view = -1;
  double length_m = 0;
  int stops = 0;          // straight runs flown rest to rest
  double motion_s = 0;    // s, the speed profiles
  double rotation_s = 0;  // s, yaw/gimbal change from the start view to the end view
  double time_s = 0;      // s, the leg: max(motion, rotation) when overlapping, else the sum
};

struct FlightTimeResult {
  std::vector<LegTime> legs;  // in path order
  int num_photos = 0;         // views photographed (each hovers once)
  double hover_s = 0;         // s, all hovers
  double motion_s = 0;        // s, sum of legs' motion
  double legs_s = 0;          // s, sum of legs' times
  double total_s = 0;         // s, legs + hovers
  double length_m = 0;        // m, sum of leg lengths
  Json ToJson(bool with_legs = false) const;
};

// Time to fly `path` (every leg, in order, including a closed tour's return leg) over the
// views it names, hovering once per view in the order. Throws naming a leg whose view is
// missing from `views`.
FlightTimeResult EstimateFlightTime(const std::vector<View>& views, const FlightPath& path,
                                    const FlightTimeOptions& options = FlightTimeOptions());

}  // namespace offsite
