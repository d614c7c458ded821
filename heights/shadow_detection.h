// Shadow detection on a satellite image (the paper's Sec. 3.1, with a classical index in
// place of its network): a robust normalisation of 8/16-bit samples, a per-pixel shadow
// likelihood, mean-shift segmentation, and the paper's vote (a segment is shadow when at
// least 70% of its pixels have likelihood at least 0.2), cleaned of building roofs.
//
// Shadow likelihood (documented index). With I the normalised intensity (the mean of R, G
// and B for colour) and B its local median over a window of background_window_m:
//   darkness contrast  c = 1 - I / B                (Liasis & Stavrou 2016 use the same
//                                                     idea: shadow is darker than its
//                                                     surroundings),
//   colour images add  c += saturation_weight * max(0, S - S_B)   (HSV saturation S and its
//                                                     local median; skylit shadow is
//                                                     bluer, so more saturated: Tsai 2006),
//   likelihood         L = clamp(c / full_contrast, 0, 1),
// and L = 0 for pixels brighter than the image's median intensity (a shadow is never among
// the brighter half of a scene).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/json_io.h"
#include "core/polygon.h"

namespace offsite {

struct ShadowDetectionOptions {
  double low_percentile = 0.5;           // percent; samples below map to 0
  double high_percentile = 99.5;         // percent; samples above map to 1
  double background_window_m = 40.0;     // metres; local median window (odd pixel count)
  double full_contrast = 0.5;            // contrast c at which L reaches 1
  double saturation_weight = 0.5;        // colour images: weight of the saturation excess
  bool median_gate = true;               // L = 0 above the image's median intensity
  double meanshift_spatial_radius_px = 5;  // pixels (cv::pyrMeanShiftFiltering sp)
  double meanshift_color_radius = 0.06;  // normalised intensity units (x 255 for OpenCV's sr)
  int meanshift_max_level = 1;           // pyramid levels of the mean-shift filter
  double segment_color_tolerance = 0.02; // normalised units; neighbours closer join a segment
  double vote_likelihood = 0.2;          // paper: pixel likelihood threshold
  double vote_fraction = 0.7;            // paper: share of a segment's pixels above it
  int open_radius_px = 1;                // pixels; morphological opening of the mask (0 = off)
  double min_shadow_area_m2 = 4.0;       // m^2; smaller shadow components are dropped (counted)

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("low_percentile", s.low_percentile);
    v("high_percentile", s.high_percentile);
    v("background_window_m", s.background_window_m);
    v("full_contrast", s.full_contrast);
    v("saturation_weight", s.saturation_weight);
    v("median_gate", s.median_gate);
    v("meanshift_spatial_radius_px", s.meanshift_spatial_radius_px);
    v("meanshift_color_radius", s.meanshift_color_radius);
    v("meanshift_max_level", s.meanshift_max_level);
    v("segment_color_tolerance", s.segment_color_tolerance);
    v("vote_likelihood", s.vote_likelihood);
    v("vote_fraction", s.vote_fraction);
    v("open_radius_px", s.open_radius_px);
    v("min_shadow_area_m2", s.min_shadow_area_m2);
  }
  bool Check() const;
  static ShadowDetectionOptions FromJson(const Json& j, const std::string& context,
                                         const ShadowDetectionOptions& defaults);
  Json ToJson() const;
};

struct ShadowMask {
  int width = 0, height = 0;
  std::vector<uint8_t> mask;       // 1 = shadow, row-major
  ImageF32 normalized;             // [0, 1], 1 or 3 channels
  ImageF32 likelihood;             // [0, 1], 1 channel
  std::vector<int32_t> segments;   // segment label per pixel (0..num_segments-1)
  std::vector<uint8_t> segment_is_shadow;  // per segment, the vote's outcome

  // Figures for the report.
  double low_value = 0, high_value = 0;  // input sample values mapped to 0 and 1
  int num_segments = 0;
  int num_shadow_segments = 0;
  int64_t likely_pixels = 0;        // pixels with L >= vote_likelihood
  int64_t voted_pixels = 0;         // pixels in shadow segments, before cleaning
  int64_t roof_pixels_removed = 0;  // voted pixels inside footprints
  int64_t opened_pixels_removed = 0;
  int small_components_removed = 0;
  int64_t small_pixels_removed = 0;
  int64_t shadow_pixels = 0;        // final mask
  int num_components = 0;           // final mask's connected components
  double time_s = 0;

  bool At(int x, int y) const { return mask[static_cast<size_t>(y) * width + x] != 0; }
  double ShadowFraction() const {
    return width * height > 0 ? static_cast<double>(shadow_pixels) / (double(width) * height) : 0;
  }
  Json SummaryJson() const;
};

// Per-pixel building index (-1 where none) of footprints given in pixel coordinates
// (x = column, y = row, pixel (i, j) centred at (i + 0.5, j + 0.5)): a pixel belongs to a
// footprint when its centre is inside.
std::vector<int32_t> RasteriseFootprints(const std::vector<Polygon>& footprints_px, int width,
                                         int height);

// Normalises `image` (any sample range) robustly to [0, 1] with the options' percentiles;
// throws when the image is empty or constant.
ImageF32 NormalizeImage(const ImageF32& image, const ShadowDetectionOptions& options,
                        double* low_value = nullptr, double* high_value = nullptr);

// Detects shadows. `building_index` (from RasteriseFootprints, or empty) marks roof pixels,
// which are never shadow. pixel_size_m converts the options' metric sizes.
ShadowMask DetectShadows(const ImageF32& image, const std::vector<int32_t>& building_index,
                         double pixel_size_m, const ShadowDetectionOptions& options);

}  // namespace offsite
