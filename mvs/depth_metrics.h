// Measuring a depth map against ground truth (a renderer's exact depth): the share of
// visible, textured pixels that have an estimate, and the share of those within a relative
// depth error. Measurement only: the reconstruction never sees ground-truth depth.
#pragma once

#include <cstddef>

#include "core/image.h"
#include "core/json_io.h"

namespace offsite {

struct DepthAccuracyOptions {
  double relative_threshold = 0.01;  // |d - d_gt| / d_gt counted as accurate
  int texture_radius_px = 4;         // px, window of the texture test (working resolution)
  double min_texture_std = 0.01;     // grey std (0..1) a window needs to count as textured
  bool Check() const;
};

struct DepthAccuracy {
  size_t pixels = 0;             // all pixels compared
  size_t visible = 0;            // ground truth has a finite positive depth
  size_t textured = 0;           // visible and textured
  size_t estimated = 0;          // textured with an estimate
  size_t within = 0;             // of those, within relative_threshold
  size_t estimated_visible = 0;  // visible (textured or not) with an estimate
  size_t within_visible = 0;     // of those, within relative_threshold
  double EstimatedShare() const { return textured ? double(estimated) / textured : 0; }
  double WithinShare() const { return estimated ? double(within) / estimated : 0; }
  void Add(const DepthAccuracy& o);
  Json ToJson() const;
};

// `estimate` (working resolution, 0 = none) against `ground_truth` (any resolution: each
// working pixel centre reads the ground-truth pixel under it); texture from `image` (same
// size as `estimate`).
DepthAccuracy CompareDepth(const ImageF32& estimate, const ImageF32& ground_truth,
                           const ImageRgb8& image, const DepthAccuracyOptions& options);

}  // namespace offsite
