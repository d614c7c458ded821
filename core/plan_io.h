// The planner's outputs as plain data, readable by every later stage without the planner:
// views.json (the selected views) and path.json (the tour and its legs).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "core/json_io.h"

namespace offsite {

struct View {
  int id = 0;                       // stable id, unique within a plan
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // metres, local frame
  double yaw_rad = 0;               // compass heading of the optical axis (see camera.h)
  double pitch_rad = 0;             // elevation of the optical axis; -pi/2 = nadir
  int sample_id = -1;               // the sample this view was made for; -1 for grid planners
  double redundancy = 0;            // r(v) when known
  Eigen::Isometry3d WorldFromCam() const;
  Eigen::Vector3d Direction() const;
};

struct PathLeg {
  int from_view = 0, to_view = 0;         // view ids
  std::vector<Eigen::Vector3d> waypoints;  // from position ... to position (>= 2)
  double length_m = 0;
};

struct FlightPath {
  std::vector<int> order;    // view ids in flight order
  std::vector<PathLeg> legs;  // order.size() - 1 legs (open path); closed tours add one
  bool closed = false;
  double Length() const;
};

// views.json: {"format_version":1, "views":[{id, position, yaw_deg, pitch_deg,
// world_from_cam (4x4 row-major), sample_id, redundancy}]}. `extra` is merged at top level.
void WriteViewsJson(const std::string& path, const std::vector<View>& views,
                    const Json& extra = Json::object());
std::vector<View> ReadViewsJson(const std::string& path);

void WritePathJson(const std::string& path, const FlightPath& flight,
                   const Json& extra = Json::object());
FlightPath ReadPathJson(const std::string& path);

// Views in flight order (path.json order when present, else views.json order).
std::vector<View> ViewsInFlightOrder(const std::vector<View>& views, const FlightPath& path);

}  // namespace offsite
