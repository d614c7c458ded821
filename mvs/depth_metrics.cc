#include "mvs/depth_metrics.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace offsite {

bool DepthAccuracyOptions::Check() const {
  return relative_threshold > 0 && std::isfinite(relative_threshold) && texture_radius_px >= 0 &&
         min_texture_std >= 0 && std::isfinite(min_texture_std);
}

void DepthAccuracy::Add(const DepthAccuracy& o) {
  pixels += o.pixels;
  visible += o.visible;
  textured += o.textured;
  estimated += o.estimated;
  within += o.within;
  estimated_visible += o.estimated_visible;
  within_visible += o.within_visible;
}

Json DepthAccuracy::ToJson() const {
  return Json{{"pixels", pixels},
              {"visible", visible},
              {"textured", textured},
              {"estimated", estimated},
              {"within", within},
              {"estimated_share", EstimatedShare()},
              {"within_share", WithinShare()},
              {"estimated_visible", estimated_visible},
              {"within_visible", within_visible},
              {"estimated_share_of_visible", visible ? double(estimated_visible) / visible : 0.0},
              {"within_share_of_estimated_visible",
               estimated_visible ? double(within_visible) / estimated_visible : 0.0}};
}

DepthAccuracy CompareDepth(const ImageF32& est, const ImageF32& gt, const ImageRgb8& image,
                           const DepthAccuracyOptions& o) {
  OFFSITE_CHECK(o.Check(), "invalid DepthAccuracyOptions");
  OFFSITE_CHECK(est.channels == 1 && gt.channels == 1, "depth maps need one channel");
  OFFSITE_CHECK(image.width == est.width && image.height == est.height,
                "image {}x{} and depth map {}x{} differ", image.width, image.height, est.width,
                est.height);
  const int w = est.width, h = est.height;
  // Integral images of grey and grey^2 for the window standard deviation.
  std::vector<double> s1(static_cast<size_t>(w + 1) * (h + 1), 0), s2(s1.size(), 0);
  for (int y = 0; y < h; ++y) {
    double r1 = 0, r2 = 0;
    for (int x = 0; x < w; ++x) {
      const uint8_t* c = image.At(x, y);
      const double g = (0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]) / 255.0;
      r1 += g;
      r2 += g * g;
      const size_t i = static_cast<size_t>(y + 1) * (w + 1) + x + 1;
      s1[i] = s1[i - (w + 1)] + r1;
      s2[i] = s2[i - (w + 1)] + r2;
    }
  }
  auto box = [&](const std::vector<double>& s, int x0, int y0, int x1, int y1) {
    return s[static_cast<size_t>(y1) * (w + 1) + x1] - s[static_cast<size_t>(y0) * (w + 1) + x1] -
           s[static_cast<size_t>(y1) * (w + 1) + x0] + s[static_cast<size_t>(y0) * (w + 1) + x0];
  };
  const int r = o.texture_radius_px;
  DepthAccuracy a;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      ++a.pixels;
      const int gx = std::min(gt.width - 1, static_cast<int>((x + 0.5) * gt.width / w));
      const int gy = std::min(gt.height - 1, static_cast<int>((y + 0.5) * gt.height / h));
      const float dg = gt.At(gx, gy);
      if (!(std::isfinite(dg) && dg > 0)) continue;
      ++a.visible;
      const float de = est.At(x, y);
      const bool has = std::isfinite(de) && de > 0;
      const bool good = has && std::abs(de - dg) <= o.relative_threshold * dg;
      if (has) ++a.estimated_visible;
      if (good) ++a.within_visible;
      const int x0 = std::max(0, x - r), y0 = std::max(0, y - r);
      const int x1 = std::min(w, x + r + 1), y1 = std::min(h, y + r + 1);
      const double n = static_cast<double>(x1 - x0) * (y1 - y0);
      const double m = box(s1, x0, y0, x1, y1) / n;
      const double var = box(s2, x0, y0, x1, y1) / n - m * m;
      if (!(var >= o.min_texture_std * o.min_texture_std)) continue;
      ++a.textured;
      if (has) ++a.estimated;
      if (good) ++a.within;
    }
  return a;
}

}  // namespace offsite
