// Small synthetic proxies for the planner's tests.
#pragma once

#include "core/proxy.h"

namespace offsite {
namespace testing {

inline ProxyLayer BoxLayer(double x0, double y0, double x1, double y1, double z0, double z1) {
  ProxyLayer l;
  l.footprint.outer = {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
  l.z_base_m = z0;
  l.z_top_m = z1;
  return l;
}

inline ProxyBuilding Building(int id, std::vector<ProxyLayer> layers) {
  ProxyBuilding b;
  b.id = id;
  b.layers = std::move(layers);
  b.true_height_m = b.TopZ();
  return b;
}

inline Proxy EmptyProxy(double half_extent_m) {
  Proxy p;
  p.roi.min = Vec2(-half_extent_m, -half_extent_m);
  p.roi.max = Vec2(half_extent_m, half_extent_m);
  p.source = "test";
  return p;
}

// A small town: a box, an L-shaped building and a tower on a podium.
inline Proxy SmallTown() {
  Proxy p = EmptyProxy(80);
  p.buildings.push_back(Building(1, {BoxLayer(-50, -50, -30, -30, 0, 15)}));
  ProxyLayer l;
  l.footprint.outer = {Vec2(10, -50), Vec2(50, -50), Vec2(50, -35), Vec2(25, -35), Vec2(25, -10),
                       Vec2(10, -10)};
  l.z_base_m = 0;
  l.z_top_m = 12;
  p.buildings.push_back(Building(2, {l}));
  p.buildings.push_back(
      Building(3, {BoxLayer(-20, 10, 20, 45, 0, 10), BoxLayer(-8, 20, 8, 36, 10, 40)}));
  return p;
}

}  // namespace testing
}  // namespace offsite
