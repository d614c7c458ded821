// Summaries of a set of distances: percentiles, mean, the share under each threshold, and a
// cumulative histogram for plots. Points with no neighbour (+inf) are kept: they fail every
// threshold and sit at the top of the percentiles; means are over the finite ones.
#pragma once

#include <cstddef>
#include <vector>

namespace offsite {

struct DistanceSummary {
  size_t count = 0;         // distances summarised (including no-neighbour ones)
  size_t no_neighbour = 0;  // +inf entries
  double mean_m = 0;        // over the finite distances; NaN when there are none
  double rms_m = 0;         // root mean square over the finite distances; NaN if none
  double max_m = 0;         // largest finite distance; NaN if none
  std::vector<double> percentiles;    // the requested percentiles, percent
  std::vector<double> percentiles_m;  // their values (+inf inside the no-neighbour tail;
                                      // NaN when count = 0)
  std::vector<double> thresholds_m;   // thresholds, metres
  std::vector<size_t> within;         // per threshold: entries with distance < threshold
  std::vector<double> share;          // per threshold: within / count (NaN when count = 0)
};

// Percentiles by linear interpolation between order statistics (rank p / 100 * (n - 1),
// numpy's default "linear" method).
DistanceSummary SummarizeDistances(const std::vector<double>& distances_m,
                                   const std::vector<double>& percentiles,
                                   const std::vector<double>& thresholds_m);

// The value of percentile `p` if it was requested, else NaN.
double PercentileValue(const DistanceSummary& summary, double p);

// Fraction of distances < x at bin edges x_i = i * max_m / bins, i = 0..bins (+inf never
// counts), for plotting cumulative distributions.
std::vector<double> CumulativeShares(const std::vector<double>& distances_m, double max_m,
                                     int bins);

}  // namespace offsite
