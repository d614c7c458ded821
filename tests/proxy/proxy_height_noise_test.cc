// Height noise of Eq. 10: H'_b = H_b + D, D ~ N(0, H_b * E_r), one seeded draw per building.
#include <gtest/gtest.h>

#include <cmath>

#include "proxy/height_noise.h"

namespace offsite {
namespace {

Proxy ManyBuildings(int n, double height, bool with_tower) {
  Proxy p;
  p.ground_z_m = 2.0;
  for (int i = 0; i < n; ++i) {
    ProxyBuilding b;
    b.id = i;
    Polygon f;
    f.outer = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 10), Vec2(0, 10)};
    if (with_tower) {
      b.layers.push_back({f, p.ground_z_m, p.ground_z_m + 0.4 * height});
      Polygon t;
      t.outer = {Vec2(2, 2), Vec2(6, 2), Vec2(6, 6), Vec2(2, 6)};
      b.layers.push_back({t, p.ground_z_m + 0.4 * height, p.ground_z_m + height});
    } else {
      b.layers.push_back({f, p.ground_z_m, p.ground_z_m + height});
    }
    p.buildings.push_back(b);
  }
  return p;
}

TEST(HeightNoise, MeanAndSpreadMatchTheDistribution) {
  const int n = 20000;
  const double h = 40.0;
  for (double e_r : {0.05, 0.10, 0.15}) {
    SCOPED_TRACE(e_r);
    Proxy p = ManyBuildings(n, h, false);
    const HeightNoiseStats st = ApplyHeightNoise(&p, e_r, 42);
    EXPECT_EQ(st.buildings, n);
    EXPECT_EQ(st.clamped, 0);
    double sum = 0, sum_sq = 0;
    for (const auto& b : p.buildings) {
      const double d = (b.TopZ() - p.ground_z_m) - h;
      EXPECT_DOUBLE_EQ(b.true_height_m, h);
      sum += d;
      sum_sq += d * d;
    }
    const double sigma = h * e_r;
    const double mean = sum / n;
    const double sd = std::sqrt(sum_sq / n - mean * mean);
    // Standard errors: sigma / sqrt(n) for the mean, sigma / sqrt(2n) for the spread.
    EXPECT_NEAR(mean, 0.0, 4.0 * sigma / std::sqrt(n));
    EXPECT_NEAR(sd, sigma, 4.0 * sigma / std::sqrt(2.0 * n));
    EXPECT_NEAR(st.mean_delta_m, mean, 1e-9);
    // About 68.3% of the draws within one sigma, 95.4% within two.
    int one = 0, two = 0;
    for (const auto& b : p.buildings) {
      const double d = std::abs((b.TopZ() - p.ground_z_m) - h);
      one += d < sigma;
      two += d < 2 * sigma;
    }
    EXPECT_NEAR(one / static_cast<double>(n), 0.6827, 0.015);
    EXPECT_NEAR(two / static_cast<double>(n), 0.9545, 0.01);
  }
}

TEST(HeightNoise, SpreadScalesWithHeight) {
  // sigma = H_b * E_r: buildings twice as tall get twice the spread.
  Proxy low = ManyBuildings(10000, 10.0, false), high = ManyBuildings(10000, 20.0, false);
  const HeightNoiseStats a = ApplyHeightNoise(&low, 0.1, 3);
  const HeightNoiseStats b = ApplyHeightNoise(&high, 0.1, 3);
  EXPECT_NEAR(a.rms_delta_m, 1.0, 0.05);
  EXPECT_NEAR(b.rms_delta_m, 2.0, 0.1);
  // Same seed and ids: the same standard normal draws, scaled.
  EXPECT_NEAR(high.buildings[17].TopZ() - high.ground_z_m - 20.0,
              2.0 * (low.buildings[17].TopZ() - low.ground_z_m - 10.0), 1e-9);
}

TEST(HeightNoise, SeededPerBuildingAndOrderIndependent) {
  Proxy a = ManyBuildings(50, 30.0, false), b = ManyBuildings(50, 30.0, false),
        c = ManyBuildings(50, 30.0, false);
  ApplyHeightNoise(&a, 0.1, 9);
  std::reverse(b.buildings.begin(), b.buildings.end());
  ApplyHeightNoise(&b, 0.1, 9);
  ApplyHeightNoise(&c, 0.1, 10);
  int differs = 0;
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(a.buildings[i].TopZ(), b.buildings[49 - i].TopZ());  // bit-identical
    differs += a.buildings[i].TopZ() != c.buildings[i].TopZ();
  }
  EXPECT_EQ(differs, 50);
  EXPECT_EQ(a.seed, 9u);
  EXPECT_DOUBLE_EQ(a.height_noise, 0.1);
}

TEST(HeightNoise, LayersShiftTogetherAndStayStacked) {
  Proxy p = ManyBuildings(2000, 50.0, true);
  const HeightNoiseStats st = ApplyHeightNoise(&p, 0.15, 5);
  EXPECT_EQ(st.buildings, 2000);
  for (const auto& b : p.buildings) {
    ASSERT_EQ(b.layers.size(), 2u);
    EXPECT_DOUBLE_EQ(b.layers[0].z_base_m, p.ground_z_m);
    EXPECT_DOUBLE_EQ(b.layers[1].z_base_m, b.layers[0].z_top_m);  // still stacked
    EXPECT_GT(b.layers[0].z_top_m, b.layers[0].z_base_m);
    EXPECT_GT(b.layers[1].z_top_m, b.layers[1].z_base_m);
    // The podium keeps its share of the height: the whole building scales.
    EXPECT_NEAR((b.layers[0].z_top_m - p.ground_z_m) / (b.TopZ() - p.ground_z_m), 0.4, 1e-9);
    EXPECT_DOUBLE_EQ(b.true_height_m, 50.0);
  }
}

TEST(HeightNoise, ExtremeDrawsAreClampedAndCounted) {
  Proxy p = ManyBuildings(20000, 10.0, false);
  const HeightNoiseStats st = ApplyHeightNoise(&p, 0.6, 1);  // P(D < -0.9 H) = P(z < -1.5)
  EXPECT_GT(st.clamped, 1000);
  for (const auto& b : p.buildings) EXPECT_GE(b.TopZ() - p.ground_z_m, 1.0 - 1e-9);
}

TEST(HeightNoise, ZeroIsExactAndBadValuesThrow) {
  Proxy p = ManyBuildings(10, 25.0, false);
  const Proxy before = p;
  ApplyHeightNoise(&p, 0.0, 4);
  for (size_t i = 0; i < p.buildings.size(); ++i)
    EXPECT_EQ(p.buildings[i].TopZ(), before.buildings[i].TopZ());
  EXPECT_THROW(ApplyHeightNoise(&p, -0.1, 4), Error);
  EXPECT_THROW(ApplyHeightNoise(&p, std::nan(""), 4), Error);
}

}  // namespace
}  // namespace offsite
