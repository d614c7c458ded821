// Small statistics shared by the stages, benchmarks and tests.
#pragma once

#include <vector>

namespace offsite {

// Median of a list of values: the middle one, or the mean of the two middle ones (0 for none).
double Median(std::vector<double> values);

}  // namespace offsite
