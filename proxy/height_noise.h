// Height noise of the paper's Eq. 10: H'_b = H_b + D, D ~ N(0, H_b * E_r), one draw per
// building from a seeded generator.
#pragma once

#include <cstdint>

#include "core/proxy.h"

namespace offsite {

struct HeightNoiseStats {
  int buildings = 0;         // buildings perturbed
  int clamped = 0;           // draws that would have put a top at or below its base
  double mean_delta_m = 0;   // mean of the applied D, metres
  double rms_delta_m = 0;    // root mean square of the applied D, metres
};

// Perturbs every building's height above proxy->ground_z_m. H_b is the building's top above
// ground (its highest layer); the draw D comes from Random(Random::Derive(seed, id)), so a
// building's noise does not depend on the others or their order. All layers of a building
// are scaled by H'_b / H_b about the ground, so the top moves by exactly D and stacked
// layers stay stacked; a draw that would leave a layer with z_top <= z_base (or H'_b below
// 10% of H_b) is clamped to that limit and counted. true_height_m keeps H_b (set from the
// layers when it is 0). Sets proxy->height_noise = e_r and proxy->seed = seed. e_r = 0
// leaves the heights untouched. Throws when e_r is negative or not finite.
HeightNoiseStats ApplyHeightNoise(Proxy* proxy, double e_r, uint64_t seed);

}  // namespace offsite
