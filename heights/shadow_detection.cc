#include "heights/shadow_detection.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/stopwatch.h"

namespace offsite {

bool ShadowDetectionOptions::Check() const {
  auto finite = [](double v) { return std::isfinite(v); };
  return finite(low_percentile) && finite(high_percentile) && low_percentile >= 0 &&
         high_percentile <= 100 && low_percentile < high_percentile &&
         finite(background_window_m) && background_window_m > 0 && finite(full_contrast) &&
         full_contrast > 0 && full_contrast <= 1 && finite(saturation_weight) &&
         saturation_weight >= 0 && finite(meanshift_spatial_radius_px) &&
         meanshift_spatial_radius_px > 0 && finite(meanshift_color_radius) &&
         meanshift_color_radius > 0 && meanshift_max_level >= 0 && meanshift_max_level <= 4 &&
         finite(segment_color_tolerance) && segment_color_tolerance >= 0 &&
         finite(vote_likelihood) && vote_likelihood >= 0 && vote_likelihood <= 1 &&
         finite(vote_fraction) && vote_fraction > 0 && vote_fraction <= 1 && open_radius_px >= 0 &&
         open_radius_px <= 10 && finite(min_shadow_area_m2) && min_shadow_area_m2 >= 0;
}

ShadowDetectionOptions ShadowDetectionOptions::FromJson(const Json& j, const std::string& context,
                                                        const ShadowDetectionOptions& defaults) {
  return ReadCheckedFields(j, context, defaults, "invalid shadow detection options");
}

Json ShadowDetectionOptions::ToJson() const { return WriteFields(*this); }

Json ShadowMask::SummaryJson() const {
  return Json{{"width_px", width},
              {"height_px", height},
              {"normalisation_low_value", low_value},
              {"normalisation_high_value", high_value},
              {"segments", num_segments},
              {"shadow_segments", num_shadow_segments},
              {"likely_pixels", likely_pixels},
              {"voted_pixels", voted_pixels},
              {"roof_pixels_removed", roof_pixels_removed},
              {"opened_pixels_removed", opened_pixels_removed},
              {"small_components_removed", small_components_removed},
              {"small_pixels_removed", small_pixels_removed},
              {"shadow_pixels", shadow_pixels},
              {"shadow_fraction", ShadowFraction()},
              {"shadow_components", num_components}};
}

std::vector<int32_t> RasteriseFootprints(const std::vector<Polygon>& footprints_px, int width,
                                         int height) {
  std::vector<int32_t> index(static_cast<size_t>(width) * height, -1);
  for (size_t b = 0; b < footprints_px.size(); ++b) {
    const Polygon& poly = footprints_px[b];
    if (poly.outer.size() < 3) continue;
    Vec2 lo, hi;
    BoundsOf(poly.outer, &lo, &hi);
    const int x0 = std::max(0, static_cast<int>(std::floor(lo.x() - 0.5)));
    const int x1 = std::min(width - 1, static_cast<int>(std::ceil(hi.x() + 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::floor(lo.y() - 0.5)));
    const int y1 = std::min(height - 1, static_cast<int>(std::ceil(hi.y() + 0.5)));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (Contains(poly, Vec2(x + 0.5, y + 0.5)))
          index[static_cast<size_t>(y) * width + x] = static_cast<int32_t>(b);
      }
    }
  }
  return index;
}

namespace {

std::vector<float> Intensity(const ImageF32& image) {
  std::vector<float> out(static_cast<size_t>(image.width) * image.height);
  for (size_t i = 0; i < out.size(); ++i) {
    float s = 0;
    for (int c = 0; c < image.channels; ++c) s += image.data[i * image.channels + c];
    out[i] = s / image.channels;
  }
  return out;
}

double Percentile(std::vector<float> values, double pct) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1,
                            static_cast<size_t>(std::floor(pct / 100.0 * (values.size() - 1) + 0.5)));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

cv::Mat To8Bit(const std::vector<float>& v, int width, int height) {
  cv::Mat m(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      m.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(v[static_cast<size_t>(y) * width + x] * 255.0f);
  return m;
}

struct UnionFind {
  std::vector<int32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int32_t Find(int32_t a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  }
  void Unite(int32_t a, int32_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

ImageF32 NormalizeImage(const ImageF32& image, const ShadowDetectionOptions& options,
                        double* low_value, double* high_value) {
  OFFSITE_REQUIRE(image.width > 0 && image.height > 0, "shadow detection: the image is empty");
  const std::vector<float> intensity = Intensity(image);
  const double lo = Percentile(intensity, options.low_percentile);
  const double hi = Percentile(intensity, options.high_percentile);
  OFFSITE_REQUIRE(hi - lo > 1e-9 * std::max(1.0, std::abs(hi)),
                  "shadow detection: the image is constant between its {} and {} percentiles "
                  "(value {}); nothing to detect",
                  options.low_percentile, options.high_percentile, lo);
  ImageF32 out(image.width, image.height, image.channels);
  for (size_t i = 0; i < image.data.size(); ++i)
    out.data[i] = static_cast<float>(std::clamp((image.data[i] - lo) / (hi - lo), 0.0, 1.0));
  if (low_value) *low_value = lo;
  if (high_value) *high_value = hi;
  return out;
}

namespace {

// Stage 1: the local background's window: background_window_m in pixels, odd, at least 3
// and at most the image's shorter side.
int BackgroundWindowPx(const ShadowDetectionOptions& options, double pixel_size_m, int w, int h) {
  int k = static_cast<int>(std::lround(options.background_window_m / pixel_size_m)) | 1;
  int max_k = std::min(w, h);
  if (max_k % 2 == 0) --max_k;
  return std::max(3, std::min(k, max_k));
}

// Stage 2 (colour images): each pixel's saturation and its local median over the k x k
// window.
void LocalSaturation(const ImageF32& normalized, int k, std::vector<float>* sat,
                     std::vector<float>* sat_bg) {
  const int w = normalized.width, h = normalized.height;
  const size_t n = static_cast<size_t>(w) * h;
  sat->resize(n);
  for (size_t i = 0; i < n; ++i) {
    const float* p = &normalized.data[i * 3];
    const float mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
    (*sat)[i] = mx > 1e-4f ? (mx - mn) / mx : 0.f;
  }
  cv::Mat s_bg;
  cv::medianBlur(To8Bit(*sat, w, h), s_bg, k);
  sat_bg->resize(n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      (*sat_bg)[static_cast<size_t>(y) * w + x] = s_bg.at<uint8_t>(y, x) / 255.f;
}

// Stage 3: the shadow likelihood of every pixel: its darkness against the local background
// (plus the saturation it gains over its surroundings), 0 above the median intensity with
// median_gate; the pixels at vote_likelihood or above counted.
void ShadowLikelihood(const std::vector<float>& intensity, const cv::Mat& background,
                      const std::vector<float>& sat, const std::vector<float>& sat_bg,
                      const ShadowDetectionOptions& options, ShadowMask* out) {
  const int w = out->width, h = out->height;
  const double median_intensity = Percentile(intensity, 50.0);
  out->likelihood = ImageF32(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const double b = std::max(background.at<uint8_t>(y, x) / 255.0, 1.0 / 255.0);
      double c = 1.0 - intensity[i] / b;
      if (!sat.empty()) c += options.saturation_weight * std::max(0.0f, sat[i] - sat_bg[i]);
      double l = std::clamp(c / options.full_contrast, 0.0, 1.0);
      if (options.median_gate && intensity[i] > median_intensity) l = 0;
      out->likelihood.data[i] = static_cast<float>(l);
      if (l >= options.vote_likelihood) ++out->likely_pixels;
    }
  }
}

// Stage 4a: the mean-shift filter's 8-bit, 3-channel input (BGR): the grey image thrice,
// or the normalised colours.
cv::Mat MeanShiftInput(const ImageF32& normalized, const cv::Mat& i8) {
  const int w = normalized.width, h = normalized.height;
  cv::Mat src(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      cv::Vec3b& p = src.at<cv::Vec3b>(y, x);
      if (normalized.channels == 1) {
        p = cv::Vec3b(i8.at<uint8_t>(y, x), i8.at<uint8_t>(y, x), i8.at<uint8_t>(y, x));
      } else {
        for (int c = 0; c < 3; ++c)  // OpenCV order BGR
          p[2 - c] = cv::saturate_cast<uint8_t>(normalized.data[i * 3 + c] * 255.f);
      }
    }
  }
  return src;
}

// Stage 4: mean-shift filtering and connected regions of similar colour (within
// segment_color_tolerance per channel) as out's segments, numbered in pixel order.
void SegmentSimilarColours(const cv::Mat& src, const ShadowDetectionOptions& options,
                           ShadowMask* out) {
  const int w = out->width, h = out->height;
  const size_t n = static_cast<size_t>(w) * h;
  cv::Mat filtered;
  cv::pyrMeanShiftFiltering(src, filtered, options.meanshift_spatial_radius_px,
                            options.meanshift_color_radius * 255.0, options.meanshift_max_level);
  const int tol = static_cast<int>(std::lround(options.segment_color_tolerance * 255.0));
  UnionFind uf(n);
  auto close = [&](const cv::Vec3b& a, const cv::Vec3b& b) {
    return std::abs(a[0] - b[0]) <= tol && std::abs(a[1] - b[1]) <= tol &&
           std::abs(a[2] - b[2]) <= tol;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const cv::Vec3b& p = filtered.at<cv::Vec3b>(y, x);
      const int32_t i = y * w + x;
      if (x + 1 < w && close(p, filtered.at<cv::Vec3b>(y, x + 1))) uf.Unite(i, i + 1);
      if (y + 1 < h && close(p, filtered.at<cv::Vec3b>(y + 1, x))) uf.Unite(i, i + w);
    }
  }
  out->segments.assign(n, -1);
  std::vector<int32_t> root_label(n, -1);
  for (size_t i = 0; i < n; ++i) {
    const int32_t r = uf.Find(static_cast<int32_t>(i));
    if (root_label[r] < 0) root_label[r] = out->num_segments++;
    out->segments[i] = root_label[r];
  }
}

// Stage 5, the paper's vote: a segment is shadow when at least vote_fraction of its pixels
// have a likelihood of vote_likelihood or more.
void VoteSegments(const ShadowDetectionOptions& options, ShadowMask* out) {
  const size_t n = out->segments.size();
  std::vector<int64_t> seg_total(out->num_segments, 0), seg_likely(out->num_segments, 0);
  for (size_t i = 0; i < n; ++i) {
    ++seg_total[out->segments[i]];
    if (out->likelihood.data[i] >= options.vote_likelihood) ++seg_likely[out->segments[i]];
  }
  out->segment_is_shadow.assign(out->num_segments, 0);
  for (int s = 0; s < out->num_segments; ++s) {
    if (seg_likely[s] >= options.vote_fraction * seg_total[s]) {
      out->segment_is_shadow[s] = 1;
      ++out->num_shadow_segments;
    }
  }
}

// Stage 6: the pixels of shadow segments but roofs (a roof is never shadow), counted.
cv::Mat VotedMask(const std::vector<int32_t>& building_index, ShadowMask* out) {
  cv::Mat mask(out->height, out->width, CV_8UC1, cv::Scalar(0));
  for (size_t i = 0; i < out->segments.size(); ++i) {
    if (!out->segment_is_shadow[out->segments[i]]) continue;
    ++out->voted_pixels;
    if (!building_index.empty() && building_index[i] >= 0) {
      ++out->roof_pixels_removed;
      continue;
    }
    mask.data[i] = 1;
  }
  return mask;
}

// Stage 7: a morphological opening of open_radius_px (0: none), the pixels it removes
// counted.
void OpenMask(const ShadowDetectionOptions& options, cv::Mat* mask, ShadowMask* out) {
  if (options.open_radius_px <= 0) return;
  const int before = cv::countNonZero(*mask);
  const int d = 2 * options.open_radius_px + 1;
  cv::morphologyEx(*mask, *mask, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d)));
  out->opened_pixels_removed = before - cv::countNonZero(*mask);
}

// Stage 8: the 8-connected components of min_shadow_area_m2 or more become out's mask;
// the smaller ones are counted.
void KeepLargeComponents(const cv::Mat& mask, double pixel_size_m,
                         const ShadowDetectionOptions& options, ShadowMask* out) {
  const int w = out->width, h = out->height;
  cv::Mat labels, stats, centroids;
  const int num = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  const double min_px = options.min_shadow_area_m2 / (pixel_size_m * pixel_size_m);
  std::vector<uint8_t> keep(num, 1);
  keep[0] = 0;
  for (int c = 1; c < num; ++c) {
    const int area = stats.at<int>(c, cv::CC_STAT_AREA);
    if (area < min_px) {
      keep[c] = 0;
      ++out->small_components_removed;
      out->small_pixels_removed += area;
    } else {
      ++out->num_components;
    }
  }
  out->mask.assign(static_cast<size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    const int32_t* row = labels.ptr<int32_t>(y);
    for (int x = 0; x < w; ++x) {
      if (keep[row[x]]) {
        out->mask[static_cast<size_t>(y) * w + x] = 1;
        ++out->shadow_pixels;
      }
    }
  }
}

}  // namespace

ShadowMask DetectShadows(const ImageF32& image, const std::vector<int32_t>& building_index,
                         double pixel_size_m, const ShadowDetectionOptions& options) {
  const Stopwatch t0;
  OFFSITE_REQUIRE(options.Check(), "shadow detection: invalid options");
  OFFSITE_REQUIRE(std::isfinite(pixel_size_m) && pixel_size_m > 0,
                  "shadow detection: pixel size {} m is not positive", pixel_size_m);
  OFFSITE_REQUIRE(image.channels == 1 || image.channels == 3,
                  "shadow detection: {} channels; expected 1 or 3", image.channels);
  const int w = image.width, h = image.height;
  const size_t n = static_cast<size_t>(w) * h;
  OFFSITE_REQUIRE(w >= 8 && h >= 8, "shadow detection: the image ({} x {} px) is too small", w, h);
  OFFSITE_REQUIRE(building_index.empty() || building_index.size() == n,
                  "shadow detection: building index of the wrong size");

  ShadowMask out;
  out.width = w;
  out.height = h;
  out.normalized = NormalizeImage(image, options, &out.low_value, &out.high_value);
  const std::vector<float> intensity = Intensity(out.normalized);
  // Local background: the median over the window.
  const int k = BackgroundWindowPx(options, pixel_size_m, w, h);
  const cv::Mat i8 = To8Bit(intensity, w, h);
  cv::Mat background;
  cv::medianBlur(i8, background, k);
  std::vector<float> sat, sat_bg;
  if (image.channels == 3) LocalSaturation(out.normalized, k, &sat, &sat_bg);
  ShadowLikelihood(intensity, background, sat, sat_bg, options, &out);
  SegmentSimilarColours(MeanShiftInput(out.normalized, i8), options, &out);
  VoteSegments(options, &out);
  cv::Mat mask = VotedMask(building_index, &out);
  OpenMask(options, &mask, &out);
  KeepLargeComponents(mask, pixel_size_m, options, &out);
  out.time_s = t0.ElapsedS();
  return out;
}

}  // namespace offsite
