#include "evaluate/distance_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace offsite {

DistanceSummary SummarizeDistances(const std::vector<double>& d,
                                   const std::vector<double>& percentiles,
                                   const std::vector<double>& thresholds_m) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  DistanceSummary s;
  s.count = d.size();
  s.percentiles = percentiles;
  s.thresholds_m = thresholds_m;
  s.within.assign(thresholds_m.size(), 0);
  // Sum in a fixed order so the figures do not depend on threading.
  double sum = 0, sum_sq = 0, max = -1;
  size_t finite = 0;
  for (double x : d) {
    OFFSITE_CHECK(!(x < 0) && !std::isnan(x), "distance {} is negative or NaN", x);
    if (std::isinf(x)) {
      ++s.no_neighbour;
      continue;
    }
    ++finite;
    sum += x;
    sum_sq += x * x;
    max = std::max(max, x);
    // thresholds ascend: count the first one above x and accumulate later
    const auto it = std::upper_bound(thresholds_m.begin(), thresholds_m.end(), x);
    if (it != thresholds_m.end()) ++s.within[it - thresholds_m.begin()];
  }
  for (size_t k = 1; k < s.within.size(); ++k) s.within[k] += s.within[k - 1];
  s.mean_m = finite ? sum / finite : kNan;
  s.rms_m = finite ? std::sqrt(sum_sq / finite) : kNan;
  s.max_m = finite ? max : kNan;
  for (size_t k = 0; k < thresholds_m.size(); ++k)
    s.share.push_back(s.count ? static_cast<double>(s.within[k]) / s.count : kNan);
  if (d.empty()) {
    s.percentiles_m.assign(percentiles.size(), kNan);
    return s;
  }
  // Order statistics by successive selection on a shrinking range (percentiles ascend).
  std::vector<double> v(d);
  const size_t n = v.size();
  size_t lo = 0;  // v[0, lo) holds values <= every value in v[lo, n)
  auto select = [&](size_t k) -> double {
    OFFSITE_CHECK(k >= lo, "percentiles must ascend");
    std::nth_element(v.begin() + lo, v.begin() + k, v.end());
    lo = k;
    return v[k];
  };
  for (double p : percentiles) {
    const double rank = p / 100.0 * static_cast<double>(n - 1);
    const size_t k = static_cast<size_t>(std::floor(rank));
    const double frac = rank - static_cast<double>(k);
    const double a = select(k);
    double value = a;
    if (frac > 0 && k + 1 < n) {
      const double b = *std::min_element(v.begin() + k + 1, v.end());
      value = std::isinf(b) ? b : a + frac * (b - a);
    }
    s.percentiles_m.push_back(value);
  }
  return s;
}

double PercentileValue(const DistanceSummary& s, double p) {
  for (size_t k = 0; k < s.percentiles.size(); ++k)
    if (s.percentiles[k] == p) return s.percentiles_m[k];
  return std::numeric_limits<double>::quiet_NaN();
}

std::vector<double> CumulativeShares(const std::vector<double>& d, double max_m, int bins) {
  OFFSITE_CHECK(max_m > 0 && bins > 0, "bad histogram range");
  std::vector<double> hist(bins + 1, 0.0);
  for (double x : d) {
    if (!std::isfinite(x)) continue;
    // x < edge_i  <=>  i > x / step; the first such edge index
    const double pos = x / max_m * bins;
    if (pos >= bins) continue;
    const int first = static_cast<int>(std::floor(pos)) + 1;
    hist[first] += 1;
  }
  std::vector<double> out(bins + 1, 0.0);
  double acc = 0;
  for (int i = 0; i <= bins; ++i) {
    acc += hist[i];
    out[i] = d.empty() ? 0.0 : acc / d.size();
  }
  return out;
}

}  // namespace offsite
