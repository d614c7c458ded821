// footprints.png: a top view of the proxy footprints over the height map.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/image.h"
#include "proxy/proxy_builder.h"

namespace offsite {

ImageRgb8 RenderFootprints(const ProxyBuildResult& result) {
  const ImageF32& hm = result.height_map;
  OFFSITE_REQUIRE(hm.width > 0 && hm.height > 0, "footprint picture: empty height map");
  // One pixel per cell, at most 4096 pixels on a side; small maps are enlarged by a whole
  // factor to about 1000 pixels so outlines stay visible.
  const int side = std::max(hm.width, hm.height);
  const double scale = side > 4096 ? 4096.0 / side : std::max(1, 1000 / side);
  const int w = std::max(1, static_cast<int>(std::lround(hm.width * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(hm.height * scale)));
  double max_h = 1e-6;
  for (float v : hm.data) max_h = std::max(max_h, static_cast<double>(v));
  for (const auto& b : result.proxy.buildings)
    max_h = std::max(max_h, b.TopZ() - result.proxy.ground_z_m);

  cv::Mat grey(hm.height, hm.width, CV_8U);
  for (int r = 0; r < hm.height; ++r)
    for (int c = 0; c < hm.width; ++c)
      grey.at<uint8_t>(r, c) =
          static_cast<uint8_t>(30 + 190 * std::clamp(hm.At(c, r) / max_h, 0.0, 1.0));
  if (w != hm.width || h != hm.height)
    cv::resize(grey, grey, cv::Size(w, h), 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_NEAREST);
  cv::Mat base;
  cv::cvtColor(grey, base, cv::COLOR_GRAY2RGB);

  // Local (x, y) -> pixel, with 4 fractional bits for fillPoly.
  constexpr int kShift = 4;
  const double px_per_m = scale / result.cell_m;
  auto to_px = [&](const Vec2& p) {
    const double u = (p.x() - result.map_origin.x()) * px_per_m;
    const double v = h - (p.y() - result.map_origin.y()) * px_per_m;
    return cv::Point(static_cast<int>(std::lround((u - 0.5) * (1 << kShift))),
                     static_cast<int>(std::lround((v - 0.5) * (1 << kShift))));
  };
  auto to_poly = [&](const Polygon& poly) {
    std::vector<std::vector<cv::Point>> rings;
    rings.emplace_back();
    for (const auto& p : poly.outer) rings.back().push_back(to_px(p));
    for (const auto& hole : poly.holes) {
      rings.emplace_back();
      for (const auto& p : hole) rings.back().push_back(to_px(p));
    }
    return rings;
  };
  cv::Mat fill = base.clone();
  cv::Mat lines = cv::Mat::zeros(h, w, CV_8U);
  for (const auto& b : result.proxy.buildings) {
    for (const auto& l : b.layers) {
      uint8_t rgb[3];
      Colormap((l.z_top_m - result.proxy.ground_z_m) / max_h, rgb);
      const auto rings = to_poly(l.footprint);
      cv::fillPoly(fill, rings, cv::Scalar(rgb[0], rgb[1], rgb[2]), cv::LINE_AA, kShift);
      cv::polylines(lines, rings, true, cv::Scalar(255), 1, cv::LINE_AA, kShift);
    }
  }
  cv::Mat out;
  cv::addWeighted(fill, 0.7, base, 0.3, 0.0, out);
  out.setTo(cv::Scalar(0, 0, 0), lines > 128);

  ImageRgb8 image(w, h);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const cv::Vec3b& p = out.at<cv::Vec3b>(r, c);
      uint8_t* q = image.At(c, r);
      q[0] = p[0];
      q[1] = p[1];
      q[2] = p[2];
    }
  return image;
}

}  // namespace offsite
