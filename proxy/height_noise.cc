#include "proxy/height_noise.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/random.h"

namespace offsite {

HeightNoiseStats ApplyHeightNoise(Proxy* proxy, double e_r, uint64_t seed) {
  OFFSITE_CHECK(proxy != nullptr, "ApplyHeightNoise: null proxy");
  OFFSITE_REQUIRE(std::isfinite(e_r) && e_r >= 0,
                  "height noise E_r must be finite and >= 0 (got {})", e_r);
  HeightNoiseStats stats;
  proxy->height_noise = e_r;
  proxy->seed = seed;
  const double ground = proxy->ground_z_m;
  double sum = 0, sum_sq = 0;
  for (ProxyBuilding& b : proxy->buildings) {
    if (b.layers.empty()) continue;
    const double h = b.TopZ() - ground;  // H_b
    if (b.true_height_m == 0) b.true_height_m = h;
    if (e_r == 0 || !(h > 0)) continue;
    Random rng(Random::Derive(seed, static_cast<uint64_t>(static_cast<int64_t>(b.id))));
    const double delta = rng.Normal(0.0, h * e_r);
    // Scale about the ground so the top moves by exactly D; every layer's z_top stays above
    // its z_base as long as the scale is positive. Keep at least 10% of the height, and
    // every layer at least 1 cm thick (a layer standing on another keeps its base).
    double scale = (h + delta) / h;
    bool clamped = false;
    if (scale < 0.1) {
      scale = 0.1;
      clamped = true;
    }
    for (ProxyLayer& l : b.layers) {
      const double base = ground + (l.z_base_m - ground) * scale;
      const double top = ground + (l.z_top_m - ground) * scale;
      l.z_base_m = base;
      l.z_top_m = std::max(top, base + 0.01);
    }
    const double applied = b.TopZ() - ground - h;
    if (clamped) ++stats.clamped;
    ++stats.buildings;
    sum += applied;
    sum_sq += applied * applied;
  }
  if (stats.buildings > 0) {
    stats.mean_delta_m = sum / stats.buildings;
    stats.rms_delta_m = std::sqrt(sum_sq / stats.buildings);
  }
  return stats;
}

}  // namespace offsite
