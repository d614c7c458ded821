// The NCC window cost: analytic cases (an exact warp costs ~0 whatever the gain and offset
// of the source, a wrong warp costs much more, leaving the image is invalid), the window
// pattern, and the AVX2 kernels (source window cost, reference window) against the
// portable ones.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/random.h"
#include "mvs/photo_consistency.h"

namespace offsite {
namespace {

struct Images {
  int w = 200, h = 150;
  std::vector<float> ref, src;
  std::vector<uint64_t> ref_q, src_q;
};

// A smooth random texture T(x, y); the source is 0.5 T(x - 7.25, y + 3.5) + 0.2.
float Texture(double x, double y) {
  return static_cast<float>(0.5 + 0.2 * std::sin(0.9 * x + 0.3 * y) + 0.15 * std::sin(0.37 * x - 1.1 * y) +
                            0.1 * std::cos(1.7 * x + 0.8 * y));
}

Images MakeImages() {
  Images im;
  im.ref.resize(im.w * im.h);
  im.src.resize(im.w * im.h);
  for (int y = 0; y < im.h; ++y)
    for (int x = 0; x < im.w; ++x) {
      im.ref[y * im.w + x] = Texture(x, y);
      im.src[y * im.w + x] = 0.5f * Texture(x - 7.25, y + 3.5) + 0.2f;
    }
  im.ref_q = MakeBilinearQuads(im.ref.data(), im.w, im.h);
  im.src_q = MakeBilinearQuads(im.src.data(), im.w, im.h);
  return im;
}

TEST(WindowPattern, GridSizesAndCentreDropping) {
  const WindowPattern p5 = MakeWindowPattern(5, 2, 4.0);
  EXPECT_EQ(p5.num_samples, 24);  // 25 minus the centre
  EXPECT_EQ(p5.num_padded, 24);
  for (int k = 0; k < p5.num_samples; ++k) EXPECT_FALSE(p5.dx[k] == 0 && p5.dy[k] == 0);
  const WindowPattern p4 = MakeWindowPattern(4, 2, 4.0);
  EXPECT_EQ(p4.num_samples, 16);
  EXPECT_FLOAT_EQ(p4.dx[0], -3.0f);
  EXPECT_FLOAT_EQ(p4.dx[3], 3.0f);
  const WindowPattern p7 = MakeWindowPattern(7, 1, 3.0);
  EXPECT_EQ(p7.num_samples, 48);  // 49 = 6 * 8 + 1: the centre goes
  const WindowPattern p6 = MakeWindowPattern(6, 2, 3.0);
  EXPECT_EQ(p6.num_samples, 36);
  EXPECT_EQ(p6.num_padded, 40);
  for (int k = p6.num_samples; k < p6.num_padded; ++k) EXPECT_EQ(p6.spatial_weight[k], 0.0f);
  EXPECT_THROW(MakeWindowPattern(4, 1, 3.0), Error);  // even size needs an even step
}

TEST(WindowCost, ExactWarpIsNearZeroWrongWarpIsNot) {
  const Images im = MakeImages();
  const GreyView ref{im.ref.data(), im.w, im.h, im.ref_q.data()};
  const GreyView src{im.src.data(), im.w, im.h, im.src_q.data()};
  const WindowPattern p = MakeWindowPattern(5, 2, 4.0);
  std::vector<float> lut(1024);
  MakeColorWeightLut(0.1, 1024, lut.data());
  RefWindow rw;
  ASSERT_TRUE(PrepareRefWindow(ref, 100, 70, p, lut.data(), 1024, 0.001f, &rw));
  // Weights normalised; weighted reference has zero mean, unit variance.
  double sw = 0, swr = 0, swrr = 0;
  for (int k = 0; k < p.num_padded; ++k) {
    sw += rw.weight[k];
    swr += rw.weighted_ref[k];
    if (rw.weight[k] > 0) swrr += rw.weighted_ref[k] * rw.weighted_ref[k] / rw.weight[k];
  }
  EXPECT_NEAR(sw, 1.0, 1e-5);
  EXPECT_NEAR(swr, 0.0, 1e-5);
  EXPECT_NEAR(swrr, 1.0, 1e-4);
  // Source pixel = reference pixel + (7.25, -3.5).
  const float exact[9] = {1, 0, 7.25f, 0, 1, -3.5f, 0, 0, 1};
  const float wrong[9] = {1, 0, 9.25f, 0, 1, -2.5f, 0, 0, 1};
  // (Not 0: bilinear interpolation of a texture with near-Nyquist detail.)
  EXPECT_LT(WindowCost(src, exact, 100, 70, p, rw), 0.03f);
  EXPECT_LT(WindowCostPortable(src, exact, 100, 70, p, rw), 0.03f);
  EXPECT_GT(WindowCost(src, wrong, 100, 70, p, rw), 0.3f);
  // A homography that maps the window off the image is invalid, as is one behind it.
  const float off[9] = {1, 0, 190, 0, 1, 0, 0, 0, 1};
  EXPECT_EQ(WindowCost(src, off, 100, 70, p, rw), kInvalidCost);
  const float behind[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  EXPECT_EQ(WindowCost(src, behind, 100, 70, p, rw), kInvalidCost);
  // A flat window is textureless.
  std::vector<float> flat(im.w * im.h, 0.4f);
  EXPECT_FALSE(PrepareRefWindow(GreyView{flat.data(), im.w, im.h, nullptr}, 50, 50, p, lut.data(),
                                1024, 0.001f, &rw));
}

TEST(WindowCost, Avx2AndPortableAgree) {
  if (!WindowCostUsesAvx2()) GTEST_SKIP() << "no AVX2 on this CPU: only the portable kernel runs";
  const Images im = MakeImages();
  const GreyView ref{im.ref.data(), im.w, im.h, im.ref_q.data()};
  const GreyView src{im.src.data(), im.w, im.h, im.src_q.data()};
  std::vector<float> lut(1024);
  MakeColorWeightLut(0.1, 1024, lut.data());
  Random rng(3);
  int compared = 0;
  for (int n : {4, 5, 7}) {
    const WindowPattern p = MakeWindowPattern(n, n % 2 ? 1 : 2, 3.0);
    for (int t = 0; t < 400; ++t) {
      const int x = rng.UniformInt(10, im.w - 11), y = rng.UniformInt(10, im.h - 11);
      RefWindow rw;
      if (!PrepareRefWindow(ref, x, y, p, lut.data(), 1024, 0.001f, &rw)) continue;
      const float h[9] = {static_cast<float>(rng.Uniform(0.9, 1.1)), static_cast<float>(rng.Uniform(-0.1, 0.1)),
                          static_cast<float>(rng.Uniform(-8, 8)),    static_cast<float>(rng.Uniform(-0.1, 0.1)),
                          static_cast<float>(rng.Uniform(0.9, 1.1)), static_cast<float>(rng.Uniform(-8, 8)),
                          static_cast<float>(rng.Uniform(-1e-4, 1e-4)), static_cast<float>(rng.Uniform(-1e-4, 1e-4)),
                          1.0f};
      const float a = WindowCost(src, h, x, y, p, rw);
      const float b = WindowCostPortable(src, h, x, y, p, rw);
      EXPECT_EQ(a == kInvalidCost, b == kInvalidCost) << "x " << x << " y " << y;
      if (a != kInvalidCost && b != kInvalidCost) {
        EXPECT_NEAR(a, b, 2e-3) << "x " << x << " y " << y;  // 16-bit quads vs floats
        ++compared;
      }
      // The batched call gives the same per-source values.
      const GreyView two[2] = {src, src};
      float hh[18];
      for (int k = 0; k < 9; ++k) hh[k] = hh[9 + k] = h[k];
      float c[2];
      WindowCosts(two, hh, 2, x, y, p, rw, c);
      EXPECT_EQ(c[0], a);
      EXPECT_EQ(c[1], a);
    }
  }
  EXPECT_GT(compared, 500);
}

TEST(RefWindow, Avx2AndPortableAgree) {
  if (!WindowCostUsesAvx2()) GTEST_SKIP() << "no AVX2 on this CPU: only the portable kernel runs";
  Images im = MakeImages();
  // A flat patch (rejected as textureless by both) and a sharp edge (the colour weights
  // matter there) in the corner region.
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 30; ++x) im.ref[y * im.w + x] = x < 15 ? 0.3f : 0.3f + (y < 20 ? 0.0f : 0.6f);
  const GreyView ref{im.ref.data(), im.w, im.h, nullptr};
  std::vector<float> lut(1024);
  MakeColorWeightLut(0.1, 1024, lut.data());
  Random rng(5);
  int both = 0, neither = 0;
  for (int n : {4, 5, 7}) {
    const WindowPattern p = MakeWindowPattern(n, n % 2 ? 1 : 2, 3.0);
    for (int t = 0; t < 600; ++t) {
      // Borders included: the samples are clamped there.
      const int x = t < 100 ? rng.UniformInt(0, 29) : rng.UniformInt(0, im.w - 1);
      const int y = t < 100 ? rng.UniformInt(0, 29) : rng.UniformInt(0, im.h - 1);
      RefWindow a, b;
      const bool ok_a = PrepareRefWindow(ref, x, y, p, lut.data(), 1024, 0.004f, &a);
      const bool ok_b = PrepareRefWindowPortable(ref, x, y, p, lut.data(), 1024, 0.004f, &b);
      EXPECT_NEAR(a.std, b.std, 1e-5 + 1e-4 * b.std) << "x " << x << " y " << y;
      ASSERT_EQ(ok_a, ok_b) << "x " << x << " y " << y << " std " << b.std;
      if (!ok_a) {
        ++neither;
        continue;
      }
      ++both;
      for (int k = 0; k < p.num_padded; ++k) {
        EXPECT_NEAR(a.weight[k], b.weight[k], 1e-6) << k;
        EXPECT_NEAR(a.weighted_ref[k], b.weighted_ref[k], 1e-4) << k;
      }
    }
  }
  EXPECT_GT(both, 1000);
  EXPECT_GT(neither, 10);  // the flat patch
}

}  // namespace
}  // namespace offsite
