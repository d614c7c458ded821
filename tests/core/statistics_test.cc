#include "core/statistics.h"

#include <gtest/gtest.h>

namespace offsite {
namespace {

TEST(Statistics, Median) {
  EXPECT_EQ(Median({}), 0.0);
  EXPECT_EQ(Median({7.0}), 7.0);
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({4.0, 1.0, 3.0, 2.0}), 2.5);  // mean of the two middle values
  EXPECT_EQ(Median({5.0, 5.0, 1.0, 9.0}), 5.0);
}

TEST(Statistics, PercentileInterpolatesLinearly) {
  EXPECT_EQ(Percentile({}, 50), 0.0);
  EXPECT_EQ(Percentile({4.0, 1.0, 3.0, 2.0}, 0), 1.0);
  EXPECT_EQ(Percentile({4.0, 1.0, 3.0, 2.0}, 100), 4.0);
  EXPECT_DOUBLE_EQ(Percentile({4.0, 1.0, 3.0, 2.0}, 50), 2.5);
  EXPECT_DOUBLE_EQ(Percentile({4.0, 1.0, 3.0, 2.0}, 90), 3.7);  // numpy's "linear"
  EXPECT_DOUBLE_EQ(Percentile({10.0, 20.0}, 10), 11.0);
}

}  // namespace
}  // namespace offsite
