// The baselines users pick instead of offsite planning: lawnmower grids at one altitude.
//  - oblique (DJI Terra style "oblique photography"): one nadir grid and four oblique grids
//    with the camera tilted (45 deg below the horizon by default) facing N, E, S and W;
//  - nadir: a single nadir grid (the first flight of two-pass methods).
// Flight lines run east-west and step north-south. Shot spacing along a line is
// (1 - forward_overlap) times the image extent along the line, line spacing (1 -
// side_overlap) times the extent across it, both at the distance along the optical axis to
// the ground (height above ground / sin(tilt)). Nadir grids cover the ROI; an oblique grid is
// shifted against its facing direction so that its image centres cover the ROI.
#pragma once

#include <string>
#include <vector>

#include "core/camera.h"
#include "core/json_io.h"
#include "core/plan_io.h"
#include "core/proxy.h"
#include "planner/safe_zone.h"

namespace offsite {

struct GridOptions {
  double forward_overlap = 0.8;  // unitless, along a flight line
  double side_overlap = 0.7;     // unitless, between neighbouring lines
  double tilt_deg = 45;          // deg below the horizon of the oblique cameras
  double altitude_m = -1;        // metres (absolute z); < 0: tallest building + clearance
  double clearance_m = -1;       // metres above the tallest building; < 0: r_b + 10 m
  bool oblique = true;           // false: the nadir grid only
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("forward_overlap", s.forward_overlap);
    v("side_overlap", s.side_overlap);
    v("tilt_deg", s.tilt_deg);
    v("altitude_m", s.altitude_m);
    v("clearance_m", s.clearance_m);
    v("oblique", s.oblique);
  }
  bool Check() const;
  static GridOptions FromJson(const Json& j, const std::string& context, const GridOptions& defaults);
  Json ToJson() const;
};

struct GridPlan {
  std::vector<View> views;  // ids from 0, sample_id = -1, in lawnmower order per pass
  double altitude_m = 0;    // absolute z of the flight
  double height_above_ground_m = 0;
  double gsd_nadir_m = 0;   // ground sample distance of the nadir images
  int passes = 0;
  std::vector<size_t> views_per_pass;
  size_t dropped_in_nofly = 0;  // grid points inside the no-fly zone (none at a safe altitude)
  Json ToJson() const;
};

GridPlan PlanGrid(const Proxy& proxy, const CameraOptions& camera, const NoFlyOptions& nofly,
                  const SafeZone& zone, const GridOptions& options);

}  // namespace offsite
