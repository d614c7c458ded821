// Photo-consistency of a reference window against a source image through a plane-induced
// homography: bilateral-weighted normalised cross-correlation (NCC) over a sparse window,
// the source sampled bilinearly. The inner loop has a portable and an AVX2+FMA version,
// picked once at run time; both compute the same sums.
#pragma once

#include <cstdint>
#include <vector>

namespace offsite {

constexpr int kMaxWindowSamples = 256;  // samples_per_side^2 at most
constexpr float kInvalidCost = 2.0f;    // 1 - NCC of a window that cannot be matched

// Sample offsets of the window (px, relative to its centre): a grid of n x n samples
// `step_px` apart, centred (even n: offsets +-step/2, +-3 step/2, ...), padded to a multiple
// of 8 with zero-weight samples. When the grid has 8k + 1 samples the centre itself is left
// out (as Gipuma does), saving a padded block.
struct WindowPattern {
  int num_samples = 0;  // real samples
  int num_padded = 0;   // multiple of 8
  alignas(32) float dx[kMaxWindowSamples];
  alignas(32) float dy[kMaxWindowSamples];
  alignas(32) float spatial_weight[kMaxWindowSamples];  // exp(-r^2 / (2 sigma_s^2))
};
WindowPattern MakeWindowPattern(int samples_per_side, int step_px, double sigma_spatial_px);

// The reference side of one window, normalised so that the weights sum to one and the
// weighted reference values have zero mean and unit variance.
struct RefWindow {
  alignas(32) float weight[kMaxWindowSamples];       // w_k / sum(w)
  alignas(32) float weighted_ref[kMaxWindowSamples];  // w_k / sum(w) * (r_k - mean) / std
  float std = 0;                                      // weighted standard deviation of r
};

// A grey image (row-major floats, width x height) and, optionally, the same image as
// bilinear quads: per pixel (x, y) the four 16-bit values I(x, y), I(x+1, y), I(x, y+1),
// I(x+1, y+1) (clamped at the border) in one 64-bit word, so that one gather fetches all
// taps of a bilinear sample.
struct GreyView {
  const float* data = nullptr;
  int width = 0, height = 0;
  const uint64_t* quads = nullptr;
};
std::vector<uint64_t> MakeBilinearQuads(const float* data, int width, int height);

// Fills `out` for the window centred on integer pixel (x, y) of `ref` (samples outside the
// image are clamped to the border). Returns false when the window is flatter than
// `min_std` (textureless) or its weights vanish.
bool PrepareRefWindow(const GreyView& ref, int x, int y, const WindowPattern& pattern,
                      const float* color_weight_lut, int lut_size, float min_std,
                      RefWindow* out);
// The portable implementation (PrepareRefWindow uses an AVX2 one when the CPU has it).
bool PrepareRefWindowPortable(const GreyView& ref, int x, int y, const WindowPattern& pattern,
                              const float* color_weight_lut, int lut_size, float min_std,
                              RefWindow* out);
// exp(-d^2 / (2 sigma_c^2)) for d = i / (lut_size - 1), i in [0, lut_size).
void MakeColorWeightLut(double sigma_color, int lut_size, float* lut);

// 1 - NCC of the window at reference pixel (x, y) mapped into `src` by the 3x3 row-major
// homography `h` (reference pixel index coordinates to source pixel index coordinates,
// integer = pixel centre). kInvalidCost when a sample leaves the source image, lies
// behind it, or the source window is flat.
float WindowCost(const GreyView& src, const float h[9], float x, float y,
                 const WindowPattern& pattern, const RefWindow& ref);
// WindowCost for `num` sources at once (h: num row-major 3x3 matrices).
void WindowCosts(const GreyView* src, const float* h, int num, float x, float y,
                 const WindowPattern& pattern, const RefWindow& ref, float* costs);
// The portable implementation (for tests comparing the two).
float WindowCostPortable(const GreyView& src, const float h[9], float x, float y,
                         const WindowPattern& pattern, const RefWindow& ref);
bool WindowCostUsesAvx2();

}  // namespace offsite
