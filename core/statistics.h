// Small statistics shared by the stages, benchmarks and tests.
#pragma once

#include <vector>

namespace offsite {

// Median of a list of values: the middle one, or the mean of the two middle ones (0 for none).
double Median(std::vector<double> values);

// The pct-th percentile (0..100) with linear interpolation between the sorted values (the
// "linear" rule of numpy and R type 7); 0 for none.
double Percentile(std::vector<double> values, double pct);

}  // namespace offsite
