#include "heights/satellite_truth.h"

namespace offsite {

ProxyOptions TruthProxyOptions(const Scene& scene) {
  ProxyOptions options = SceneProxyOptions(scene);
  options.detail = "detailed";
  options.height_noise = 0;
  return options;
}

GroundFootprints GroundFootprintsOf(const Proxy& proxy) {
  GroundFootprints out;
  for (const ProxyBuilding& b : proxy.buildings) {
    GeoFootprint f;
    f.feature_index = static_cast<int>(out.footprints.size());
    f.properties = {{"id", b.id}};
    for (const ProxyLayer& l : b.layers)
      if (l.z_base_m <= proxy.ground_z_m + 0.25) f.polygons.push_back(l.footprint);
    if (f.polygons.empty()) continue;
    out.footprints.push_back(std::move(f));
    out.buildings.push_back(&b);
  }
  return out;
}

}  // namespace offsite
