// What a synthetic satellite image of a scene (heights/satellite_image.h) is checked
// against: the scene's detailed proxy without height noise, and its buildings' footprints
// at ground level as a 2D map without heights would give them. `offsite satellite` writes
// them; bench_heights measures against them.
#pragma once

#include <vector>

#include "core/proxy.h"
#include "core/scene.h"
#include "proxy/geojson_footprints.h"
#include "proxy/proxy_builder.h"

namespace offsite {

// The scene's proxy options (SceneProxyOptions) with detailed footprints and no noise.
ProxyOptions TruthProxyOptions(const Scene& scene);

struct GroundFootprints {
  std::vector<GeoFootprint> footprints;         // feature_index 0, 1, ...; properties {"id"}
  std::vector<const ProxyBuilding*> buildings;  // the building of each footprint
};

// Per building of `proxy`, the footprints of its layers that stand on the ground (a base
// within 0.25 m of it); buildings without one are left out.
GroundFootprints GroundFootprintsOf(const Proxy& proxy);

}  // namespace offsite
