#include "core/flight_time.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/camera.h"
#include "core/error.h"

namespace offsite {

bool FlightTimeOptions::Check() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  return pos(speed_mps) && pos(accel_mps2) && pos(climb_mps) && pos(descent_mps) &&
         pos(yaw_rate_dps) && pos(gimbal_rate_dps) && std::isfinite(hover_s) && hover_s >= 0 &&
         std::isfinite(corner_straight_deg) && corner_straight_deg >= 0 &&
         corner_straight_deg < 180;
}

FlightTimeOptions FlightTimeOptions::FromJson(const Json& j, const std::string& context,
                                              const FlightTimeOptions& defaults) {
  return ReadCheckedFields(j, context, defaults,
                           "flight-time options need speed, acceleration, climb, descent, yaw and "
                           "gimbal rates > 0, hover_s >= 0 and corner_straight_deg in [0, 180)");
}

FlightTimeOptions FlightTimeOptions::FromJson(const Json& j, const std::string& context) {
  return FromJson(j, context, FlightTimeOptions());
}

Json FlightTimeOptions::ToJson() const { return WriteFields(*this); }

double TrapezoidTime(double length_m, double speed_mps, double accel_mps2) {
  if (length_m <= 0) return 0;
  const double ramp_m = speed_mps * speed_mps / accel_mps2;  // accelerate + brake distance
  if (length_m >= ramp_m) return length_m / speed_mps + speed_mps / accel_mps2;
  return 2.0 * std::sqrt(length_m / accel_mps2);
}

// Highest speed along direction d (unit) allowed by the cruise speed and the vertical rates.
static double SpeedLimit(const Eigen::Vector3d& d, const FlightTimeOptions& o) {
  double v = o.speed_mps;
  if (d.z() > 1e-12) v = std::min(v, o.climb_mps / d.z());
  if (d.z() < -1e-12) v = std::min(v, o.descent_mps / -d.z());
  return v;
}

double PolylineTime(const std::vector<Eigen::Vector3d>& waypoints, const FlightTimeOptions& o,
                    int* stops) {
  // Drop zero-length segments: they neither take time nor make a corner.
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : waypoints)
    if (pts.empty() || (p - pts.back()).norm() > 1e-9) pts.push_back(p);
  int runs = 0;
  double t = 0;
  const double straight_cos = std::cos(DegToRad(o.corner_straight_deg));
  size_t k = 0;
  while (k + 1 < pts.size()) {
    double run_m = 0, run_v = std::numeric_limits<double>::infinity();
    Eigen::Vector3d prev_dir = Eigen::Vector3d::Zero();
    size_t m = k;
    for (; m + 1 < pts.size(); ++m) {
      const Eigen::Vector3d seg = pts[m + 1] - pts[m];
      const Eigen::Vector3d dir = seg.normalized();
      if (m > k && prev_dir.dot(dir) < straight_cos) break;  // a corner: stop here
      run_m += seg.norm();
      run_v = std::min(run_v, SpeedLimit(dir, o));
      prev_dir = dir;
    }
    t += TrapezoidTime(run_m, run_v, o.accel_mps2);
    ++runs;
    k = m;
  }
  if (stops) *stops = runs;
  return t;
}

double RotationTime(double yaw0_rad, double pitch0_rad, double yaw1_rad, double pitch1_rad,
                    const FlightTimeOptions& o) {
  double dyaw = std::remainder(yaw1_rad - yaw0_rad, 2.0 * kPi);  // in [-pi, pi]
  const double yaw_s = std::abs(RadToDeg(dyaw)) / o.yaw_rate_dps;
  const double pitch_s = std::abs(RadToDeg(pitch1_rad - pitch0_rad)) / o.gimbal_rate_dps;
  return std::max(yaw_s, pitch_s);
}

Json FlightTimeResult::ToJson(bool with_legs) const {
  Json j{{"total_s", total_s},     {"total_min", total_s / 60.0}, {"legs_s", legs_s},
         {"motion_s", motion_s},   {"hover_s", hover_s},          {"num_photos", num_photos},
         {"num_legs", legs.size()}, {"length_m", length_m}};
  if (with_legs) {
    Json arr = Json::array();
    for (const auto& l : legs)
      arr.push_back({{"from", l.from_view}, {"to", l.to_view}, {"length_m", l.length_m},
                     {"stops", l.stops}, {"motion_s", l.motion_s}, {"rotation_s", l.rotation_s},
                     {"time_s", l.time_s}});
    j["legs"] = arr;
  }
  return j;
}

FlightTimeResult EstimateFlightTime(const std::vector<View>& views, const FlightPath& path,
                                    const FlightTimeOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "flight time: invalid options {}", options.ToJson().dump());
  std::map<int, const View*> by_id;
  for (const auto& v : views) by_id[v.id] = &v;
  auto view_of = [&](int id, size_t leg) -> const View& {
    auto it = by_id.find(id);
    OFFSITE_REQUIRE(it != by_id.end(), "flight time: leg {} names view {} which is not in the plan",
                    leg, id);
    return *it->second;
  };
  FlightTimeResult r;
  for (size_t i = 0; i < path.legs.size(); ++i) {
    const PathLeg& leg = path.legs[i];
    const View& a = view_of(leg.from_view, i);
    const View& b = view_of(leg.to_view, i);
    LegTime lt;
    lt.from_view = leg.from_view;
    lt.to_view = leg.to_view;
    for (size_t k = 0; k + 1 < leg.waypoints.size(); ++k)
      lt.length_m += (leg.waypoints[k + 1] - leg.waypoints[k]).norm();
    lt.motion_s = PolylineTime(leg.waypoints, options, &lt.stops);
    lt.rotation_s = RotationTime(a.yaw_rad, a.pitch_rad, b.yaw_rad, b.pitch_rad, options);
    lt.time_s = options.rotate_while_moving ? std::max(lt.motion_s, lt.rotation_s)
                                            : lt.motion_s + lt.rotation_s;
    r.motion_s += lt.motion_s;
    r.legs_s += lt.time_s;
    r.length_m += lt.length_m;
    r.legs.push_back(lt);
  }
  if (!path.order.empty()) {
    for (int id : path.order)
      OFFSITE_REQUIRE(by_id.count(id), "flight time: the tour names view {} which is not in the plan", id);
    r.num_photos = static_cast<int>(path.order.size());
  } else {
    r.num_photos = static_cast<int>(views.size());
  }
  r.hover_s = options.hover_s * r.num_photos;
  r.total_s = r.legs_s + r.hover_s;
  return r;
}

}  // namespace offsite
