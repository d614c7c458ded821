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

}  // namespace
}  // namespace offsite
