#include "evaluate/evaluation_pictures.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include "core/error.h"
#include "evaluate/distance_stats.h"

namespace offsite {
namespace {

const cv::Scalar kBackground(245, 245, 245);
const cv::Scalar kText(30, 30, 30);
const cv::Scalar kGrid(215, 215, 215);
// matplotlib's tab:blue and tab:orange, as BGR.
const cv::Scalar kErrorColor(180, 119, 31);
const cv::Scalar kCompletenessColor(14, 127, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Scalar Bgr(const uint8_t rgb[3]) { return cv::Scalar(rgb[2], rgb[1], rgb[0]); }

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5,
          cv::Scalar color = kText, int thickness = 1) {
  cv::putText(img, s, at, kFont, scale, color, thickness, cv::LINE_AA);
}

int TextWidth(const std::string& s, double scale = 0.5, int thickness = 1) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, thickness, &base).width;
}

// A "nice" step (1, 2 or 5 times a power of ten) giving about `target` intervals.
double NiceStep(double range, int target) {
  const double raw = range / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

std::string Metres(double v) {
  if (v == 0) return "0";
  if (std::abs(v) >= 100) return fmt::format("{:.0f}", v);
  if (std::abs(v) >= 1) return fmt::format("{:.2g}", v);
  return fmt::format("{:.3g}", v);
}

void DashedLine(cv::Mat& img, cv::Point a, cv::Point b, cv::Scalar color, int dash = 6) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const int n = std::max(1, static_cast<int>(len / dash));
  for (int i = 0; i < n; i += 2) {
    const double t0 = static_cast<double>(i) / n, t1 = std::min(1.0, static_cast<double>(i + 1) / n);
    cv::line(img, cv::Point(a.x + (b.x - a.x) * t0, a.y + (b.y - a.y) * t0),
             cv::Point(a.x + (b.x - a.x) * t1, a.y + (b.y - a.y) * t1), color, 1, cv::LINE_AA);
  }
}

ImageRgb8 ToImage(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ImageRgb8 out(rgb.cols, rgb.rows);
  for (int y = 0; y < rgb.rows; ++y) std::memcpy(out.At(0, y), rgb.ptr(y), rgb.cols * 3);
  return out;
}

struct MapCanvas {
  cv::Mat img;
  int margin, title_h, w, h;  // the map occupies (margin, title_h) .. + (w, h)
};

// The map part of a top-down picture: the canvas with the splatted, hill-shaded points
// (coloured by colour_of(i, rgb)), its frame, the title and the scale bar; the legend panel
// right of the map is left to the caller.
MapCanvas DrawMapCanvas(const std::vector<Eigen::Vector3d>& points,
                        const std::function<void(size_t, uint8_t[3])>& colour_of,
                        const Roi& extent, const std::string& title, int long_side_px) {
  OFFSITE_CHECK(extent.valid(), "bad picture extent");
  const Eigen::Vector2d size = extent.max - extent.min;
  const double px_per_m = long_side_px / std::max(size.x(), size.y());
  const int w = std::max(1, static_cast<int>(std::lround(size.x() * px_per_m)));
  const int h = std::max(1, static_cast<int>(std::lround(size.y() * px_per_m)));
  // Highest point per pixel.
  std::vector<float> top(static_cast<size_t>(w) * h, -std::numeric_limits<float>::infinity());
  std::vector<int64_t> who(top.size(), -1);
  for (size_t i = 0; i < points.size(); ++i) {
    const int x = static_cast<int>(std::floor((points[i].x() - extent.min.x()) * px_per_m));
    const int y = static_cast<int>(std::floor((extent.max.y() - points[i].y()) * px_per_m));
    if (x < 0 || y < 0 || x >= w || y >= h) continue;
    const size_t k = static_cast<size_t>(y) * w + x;
    if (points[i].z() > top[k]) {
      top[k] = static_cast<float>(points[i].z());
      who[k] = static_cast<int64_t>(i);
    }
  }
  for (int pass = 0; pass < 2; ++pass) {  // close pinholes between sparse points
    std::vector<int64_t> next = who;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t k = static_cast<size_t>(y) * w + x;
        if (who[k] >= 0) continue;
        float best = -std::numeric_limits<float>::infinity();
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
            const size_t kk = static_cast<size_t>(yy) * w + xx;
            if (who[kk] >= 0 && top[kk] > best) {
              best = top[kk];
              next[k] = who[kk];
            }
          }
      }
    for (size_t k = 0; k < who.size(); ++k)
      if (who[k] < 0 && next[k] >= 0) top[k] = static_cast<float>(points[next[k]].z());
    who.swap(next);
  }
  const int margin = 20, title_h = 40, bar_panel = 190, bottom = 50;
  const int canvas_w = std::max(w + 2 * margin + bar_panel, TextWidth(title, 0.6) + 2 * margin);
  cv::Mat img(h + title_h + bottom, canvas_w, CV_8UC3, kBackground);
  cv::Mat map = img(cv::Rect(margin, title_h, w, h));
  map.setTo(cv::Scalar(255, 255, 255));
  // Hill shading from the top heights (light from the north-west, 45 deg up) so that
  // buildings show; a level surface keeps the exact colour of the scale.
  const Eigen::Vector3d light = Eigen::Vector3d(-1, 1, std::sqrt(2.0)).normalized();
  const double level = light.z();
  auto height = [&](int x, int y, float fallback) {
    if (x < 0 || y < 0 || x >= w || y >= h) return fallback;
    const size_t k = static_cast<size_t>(y) * w + x;
    return who[k] >= 0 ? top[k] : fallback;
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t k = static_cast<size_t>(y) * w + x;
      const int64_t i = who[k];
      if (i < 0) continue;
      uint8_t rgb[3];
      colour_of(static_cast<size_t>(i), rgb);
      const float z = top[k];
      const double dz_east = (height(x + 1, y, z) - height(x - 1, y, z)) * px_per_m / 2;
      const double dz_north = (height(x, y - 1, z) - height(x, y + 1, z)) * px_per_m / 2;
      const Eigen::Vector3d n = Eigen::Vector3d(-dz_east, -dz_north, 1).normalized();
      const double shade = std::clamp(0.45 + 0.55 * std::max(0.0, n.dot(light)) / level, 0.3, 1.15);
      cv::Vec3b& out = map.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c)
        out[c] = static_cast<uint8_t>(std::clamp(std::lround(rgb[2 - c] * shade), 0L, 255L));
    }
  cv::rectangle(img, cv::Rect(margin - 1, title_h - 1, w + 2, h + 2), cv::Scalar(120, 120, 120));
  Text(img, title, cv::Point(margin, 27), 0.6, kText, 1);
  // Scale bar (bottom left) and north arrow label.
  const double bar_m = NiceStep(size.x(), 5);
  const int bar_px = static_cast<int>(std::lround(bar_m * px_per_m));
  const int by = title_h + h + 25;
  cv::line(img, cv::Point(margin, by), cv::Point(margin + bar_px, by), kText, 2);
  Text(img, fmt::format("{} m   (north up, orthographic from above)", Metres(bar_m)),
       cv::Point(margin + bar_px + 8, by + 5), 0.45);
  return {img, margin, title_h, w, h};
}

}  // namespace

void DistanceColor(double d, double color_max_m, uint8_t rgb[3]) {
  if (std::isinf(d)) {
    rgb[0] = 255;
    rgb[1] = 0;
    rgb[2] = 255;
    return;
  }
  Colormap(d / color_max_m, rgb);
}

ImageRgb8 DrawTopDownMap(const std::vector<Eigen::Vector3d>& points,
                         const std::vector<double>& values, const Roi& extent, double color_max_m,
                         const std::vector<double>& thresholds_m, const std::string& title,
                         const std::string& value_label, int long_side_px) {
  OFFSITE_CHECK(points.size() == values.size(), "points and values differ in size");
  OFFSITE_CHECK(extent.valid() && color_max_m > 0, "bad picture extent or colour scale");
  MapCanvas canvas = DrawMapCanvas(
      points, [&](size_t i, uint8_t rgb[3]) { DistanceColor(values[i], color_max_m, rgb); },
      extent, title, long_side_px);
  cv::Mat& img = canvas.img;
  const int margin = canvas.margin, title_h = canvas.title_h, w = canvas.w, h = canvas.h;
  // Colour bar with ticks at 0, the thresholds and the top of the scale.
  const int bx = margin + w + 30, bw = 22;
  const int bar_top = title_h + 30, bar_h = std::max(100, std::min(h - 60, 420));
  Text(img, value_label, cv::Point(bx, title_h + 14), 0.5);
  for (int y = 0; y < bar_h; ++y) {
    uint8_t rgb[3];
    Colormap(1.0 - static_cast<double>(y) / (bar_h - 1), rgb);
    cv::line(img, cv::Point(bx, bar_top + y), cv::Point(bx + bw, bar_top + y), Bgr(rgb));
  }
  cv::rectangle(img, cv::Rect(bx - 1, bar_top - 1, bw + 2, bar_h + 2), cv::Scalar(120, 120, 120));
  std::vector<double> ticks = {0.0};
  for (double t : thresholds_m)
    if (t < color_max_m) ticks.push_back(t);
  ticks.push_back(color_max_m);
  for (size_t i = 0; i < ticks.size(); ++i) {
    const int y = bar_top + static_cast<int>(std::lround((1.0 - ticks[i] / color_max_m) * (bar_h - 1)));
    cv::line(img, cv::Point(bx + bw, y), cv::Point(bx + bw + 6, y), kText, 1);
    std::string label = Metres(ticks[i]) + " m";
    if (i + 1 == ticks.size()) label = ">= " + label;
    Text(img, label, cv::Point(bx + bw + 10, y + 5), 0.45);
  }
  size_t no_neighbour = 0;
  for (double v : values) no_neighbour += std::isinf(v);
  if (no_neighbour) {
    const int y = bar_top + bar_h + 20;
    cv::rectangle(img, cv::Rect(bx, y, bw, 14), cv::Scalar(255, 0, 255), cv::FILLED);
    Text(img, fmt::format("no neighbour ({})", no_neighbour), cv::Point(bx + bw + 10, y + 12), 0.45);
  }
  return ToImage(img);
}

ImageRgb8 DrawTopDownCategoryMap(const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<uint8_t>& category,
                                 const std::vector<MapCategory>& categories, const Roi& extent,
                                 const std::string& title, const std::string& legend_title,
                                 int long_side_px) {
  OFFSITE_CHECK(points.size() == category.size(), "points and categories differ in size");
  std::vector<size_t> counts(categories.size(), 0);
  for (uint8_t c : category) {
    OFFSITE_CHECK(c < categories.size(), "category {} out of range", c);
    ++counts[c];
  }
  MapCanvas canvas = DrawMapCanvas(
      points,
      [&](size_t i, uint8_t rgb[3]) {
        for (int k = 0; k < 3; ++k) rgb[k] = categories[category[i]].rgb[k];
      },
      extent, title, long_side_px);
  cv::Mat& img = canvas.img;
  const int bx = canvas.margin + canvas.w + 30, bw = 22;
  Text(img, legend_title, cv::Point(bx, canvas.title_h + 14), 0.5);
  for (size_t c = 0; c < categories.size(); ++c) {
    const int y = canvas.title_h + 30 + 24 * static_cast<int>(c);
    cv::rectangle(img, cv::Rect(bx, y, bw, 16), Bgr(categories[c].rgb), cv::FILLED);
    cv::rectangle(img, cv::Rect(bx - 1, y - 1, bw + 2, 18), cv::Scalar(120, 120, 120));
    Text(img, fmt::format("{} ({})", categories[c].label, counts[c]),
         cv::Point(bx + bw + 10, y + 13), 0.45);
  }
  return ToImage(img);
}

ImageRgb8 DrawCdfPlot(const std::vector<double>& error_m, const std::vector<double>& completeness_m,
                      const std::vector<double>& thresholds_m, double x_max_m,
                      const std::string& title) {
  OFFSITE_CHECK(x_max_m > 0, "bad plot range");
  const int width = 960, height = 600, left = 80, right = 30, top = 50, bottom = 80;
  const int pw = width - left - right, ph = height - top - bottom;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x_m) { return left + static_cast<int>(std::lround(x_m / x_max_m * pw)); };
  auto py = [&](double share) { return top + static_cast<int>(std::lround((1 - share) * ph)); };
  // Grid and axes.
  for (int k = 0; k <= 10; ++k) {
    const int y = py(k / 10.0);
    cv::line(img, cv::Point(left, y), cv::Point(left + pw, y), kGrid, 1);
    const std::string label = fmt::format("{}%", k * 10);
    Text(img, label, cv::Point(left - 10 - TextWidth(label, 0.45), y + 5), 0.45);
  }
  const double step = NiceStep(x_max_m, 8);
  for (int k = 0; k * step <= x_max_m * (1 + 1e-9); ++k) {
    const int x = px(k * step);
    cv::line(img, cv::Point(x, top), cv::Point(x, top + ph), kGrid, 1);
    const std::string label = Metres(k * step);
    Text(img, label, cv::Point(x - TextWidth(label, 0.45) / 2, top + ph + 20), 0.45);
  }
  cv::rectangle(img, cv::Rect(left, top, pw, ph), cv::Scalar(90, 90, 90), 1);
  Text(img, "distance (m)", cv::Point(left + pw / 2 - 50, height - 12), 0.5);
  Text(img, title, cv::Point(left, 30), 0.6);
  // Thresholds, labelled under the axis (a label that would touch the previous one drops
  // a line).
  int label_end[2] = {-1000, -1000};  // right end of the last label on each line
  for (double t : thresholds_m) {
    if (t > x_max_m) continue;
    DashedLine(img, cv::Point(px(t), top), cv::Point(px(t), top + ph), cv::Scalar(60, 60, 60));
    const std::string label = Metres(t);
    const int lx = px(t) - TextWidth(label, 0.4) / 2;
    const int row = lx >= label_end[0] + 6 ? 0 : lx >= label_end[1] + 6 ? 1 : 0;
    label_end[row] = lx + TextWidth(label, 0.4);
    Text(img, label, cv::Point(lx, top + ph + 36 + 14 * row), 0.4, cv::Scalar(60, 60, 60));
  }
  // Curves.
  const int bins = 600;
  struct Curve {
    const std::vector<double>* d;
    cv::Scalar color;
    std::string label;
  };
  const Curve curves[2] = {
      {&error_m, kErrorColor, "Error: reconstruction -> ground truth (precision)"},
      {&completeness_m, kCompletenessColor, "Completeness: ground truth -> reconstruction (recall)"}};
  const cv::Rect legend(left + pw - 450, top + ph - 120, 440, 100);
  cv::rectangle(img, legend, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, legend, cv::Scalar(200, 200, 200), 1);
  for (int c = 0; c < 2; ++c) {
    if (curves[c].d->empty()) continue;
    const std::vector<double> share = CumulativeShares(*curves[c].d, x_max_m, bins);
    std::vector<cv::Point> line;
    for (int i = 0; i <= bins; ++i) line.emplace_back(px(x_max_m * i / bins), py(share[i]));
    cv::polylines(img, line, false, curves[c].color, 2, cv::LINE_AA);
    // Markers at the thresholds; their shares are listed in the legend.
    std::string shares;
    for (size_t k = 0; k < thresholds_m.size(); ++k) {
      const double t = thresholds_m[k];
      size_t below = 0;
      for (double v : *curves[c].d) below += v < t;
      const double s = static_cast<double>(below) / curves[c].d->size();
      shares += fmt::format("{}<{}: {:.1f}%", k ? "   " : "", Metres(t), 100 * s);
      if (t <= x_max_m)
        cv::circle(img, cv::Point(px(t), py(s)), 4, curves[c].color, cv::FILLED, cv::LINE_AA);
    }
    const int lx = left + pw - 440, ly = top + ph - 100 + 42 * c;
    cv::line(img, cv::Point(lx, ly - 4), cv::Point(lx + 30, ly - 4), curves[c].color, 2, cv::LINE_AA);
    Text(img, curves[c].label, cv::Point(lx + 38, ly), 0.42);
    Text(img, shares, cv::Point(lx + 38, ly + 18), 0.42, curves[c].color);
  }
  return ToImage(img);
}

}  // namespace offsite
