#include "heights/shadow_direction.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/stopwatch.h"

namespace offsite {

namespace {
constexpr double kPi = 3.14159265358979323846;

double AngleDist180(double a, double b) {
  double d = std::fmod(std::abs(a - b), 180.0);
  return std::min(d, 180.0 - d);
}
}  // namespace

bool ShadowDirectionOptions::Check() const {
  return std::isfinite(rho_px) && rho_px > 0 && std::isfinite(theta_deg) && theta_deg > 0 &&
         theta_deg <= 10 && std::isfinite(min_line_length_m) && min_line_length_m > 0 &&
         std::isfinite(footprint_exclusion_px) && footprint_exclusion_px >= 0 && max_lines > 0 &&
         num_directions > 0 && std::isfinite(peak_separation_deg) && peak_separation_deg > 0 &&
         peak_separation_deg < 90 && std::isfinite(scan_step_deg) && scan_step_deg >= 0 &&
         scan_step_deg <= 90;
}

ShadowDirectionOptions ShadowDirectionOptions::FromJson(const Json& j, const std::string& context,
                                                        const ShadowDirectionOptions& defaults) {
  return ReadCheckedFields(j, context, defaults, "invalid shadow direction options");
}

Json ShadowDirectionOptions::ToJson() const { return WriteFields(*this); }

Json ShadowDirections::SummaryJson() const {
  Json d = Json::array();
  for (const LineOrientation& o : dominant)
    d.push_back({{"image_angle_deg", o.image_angle_deg}, {"votes", o.votes}, {"lines", o.lines}});
  return Json{{"dominant_orientations", d},
              {"edge_pixels", edge_pixels},
              {"excluded_edge_pixels", excluded_edge_pixels},
              {"hough_lines", lines}};
}

ShadowDirections FindShadowDirections(const ShadowMask& mask,
                                      const std::vector<int32_t>& building_index,
                                      double pixel_size_m, const ShadowDirectionOptions& options) {
  const Stopwatch t0;
  OFFSITE_REQUIRE(options.Check(), "shadow directions: invalid options");
  const int w = mask.width, h = mask.height;
  cv::Mat m(h, w, CV_8UC1);
  for (int i = 0; i < w * h; ++i) m.data[i] = mask.mask[i] ? 255 : 0;
  cv::Mat eroded;
  cv::erode(m, eroded, cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3)));
  cv::Mat edges = m - eroded;

  ShadowDirections out;
  if (!building_index.empty() && options.footprint_exclusion_px > 0) {
    cv::Mat roofs(h, w, CV_8UC1);
    for (int i = 0; i < w * h; ++i) roofs.data[i] = building_index[i] >= 0 ? 255 : 0;
    const int r = static_cast<int>(std::ceil(options.footprint_exclusion_px));
    cv::dilate(roofs, roofs, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    for (int i = 0; i < w * h; ++i) {
      if (edges.data[i] && roofs.data[i]) {
        edges.data[i] = 0;
        ++out.excluded_edge_pixels;
      }
    }
  }
  out.edge_pixels = cv::countNonZero(edges);
  OFFSITE_REQUIRE(out.edge_pixels > 0,
                  "shadow directions: the shadow mask has no edges away from the footprints ({} "
                  "shadow pixels); give the azimuth with --sun-azimuth-deg",
                  mask.shadow_pixels);

  const int threshold =
      std::max(3, static_cast<int>(std::lround(options.min_line_length_m / pixel_size_m)));
  std::vector<cv::Vec3f> lines;
  cv::HoughLines(edges, lines, options.rho_px, options.theta_deg * kPi / 180.0, threshold);
  std::sort(lines.begin(), lines.end(),
            [](const cv::Vec3f& a, const cv::Vec3f& b) { return a[2] > b[2]; });
  if (static_cast<int>(lines.size()) > options.max_lines) lines.resize(options.max_lines);
  out.lines = static_cast<int>(lines.size());
  OFFSITE_REQUIRE(!lines.empty(),
                  "shadow directions: no straight shadow edge of {} m or longer; give the azimuth "
                  "with --sun-azimuth-deg",
                  options.min_line_length_m);

  // Orientation histogram (OpenCV's theta is the normal's angle from +x towards +y; the
  // line's direction then has image angle theta, clockwise from up).
  const int bins = static_cast<int>(std::lround(180.0 / options.theta_deg));
  std::vector<double> hist(bins, 0.0);
  for (const cv::Vec3f& l : lines) {
    const double deg = std::fmod(l[1] * 180.0 / kPi + 180.0, 180.0);
    hist[static_cast<int>(std::lround(deg / options.theta_deg)) % bins] += l[2];
  }
  std::vector<double> smooth(bins, 0.0);
  const int half = std::max(1, static_cast<int>(std::lround(1.0 / options.theta_deg)));
  for (int b = 0; b < bins; ++b)
    for (int k = -half; k <= half; ++k) smooth[b] += hist[((b + k) % bins + bins) % bins];

  std::vector<int> order(bins);
  for (int b = 0; b < bins; ++b) order[b] = b;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return smooth[a] > smooth[b]; });
  for (int b : order) {
    if (static_cast<int>(out.dominant.size()) >= options.num_directions || smooth[b] <= 0) break;
    const double angle = b * options.theta_deg;
    bool near = false;
    for (const LineOrientation& o : out.dominant)
      if (AngleDist180(o.image_angle_deg, angle) < options.peak_separation_deg) near = true;
    if (near) continue;
    // Refine: vote-weighted circular mean (doubled angles) of the lines near the peak.
    double sx = 0, sy = 0, votes = 0;
    int count = 0;
    for (const cv::Vec3f& l : lines) {
      const double deg = std::fmod(l[1] * 180.0 / kPi + 180.0, 180.0);
      if (AngleDist180(deg, angle) > options.peak_separation_deg / 2) continue;
      sx += l[2] * std::cos(2 * deg * kPi / 180.0);
      sy += l[2] * std::sin(2 * deg * kPi / 180.0);
      votes += l[2];
      ++count;
    }
    LineOrientation o;
    o.image_angle_deg = std::fmod(std::atan2(sy, sx) * 90.0 / kPi + 180.0, 180.0);
    o.votes = votes;
    o.lines = count;
    out.dominant.push_back(o);
  }
  out.time_s = t0.ElapsedS();
  return out;
}

}  // namespace offsite
