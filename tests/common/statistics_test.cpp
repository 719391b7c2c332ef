#include "common/statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace dtmr {
namespace {

TEST(StatisticsTest, WilsonIntervalMatchesTheClosedForm) {
  // 0 of 100: the upper end is z^2 / (n + z^2) = 0.0370 (the "rule of three" is 0.03).
  const Interval none = WilsonInterval(0, 100);
  EXPECT_EQ(none.value, 0.0);
  EXPECT_NEAR(none.lo, 0.0, 1e-15);
  EXPECT_NEAR(none.hi, 0.03699, 1e-5);
  // 50 of 100: symmetric around 0.5, half-width 0.0962.
  const Interval half = WilsonInterval(50, 100);
  EXPECT_NEAR(half.lo, 0.40383, 1e-5);
  EXPECT_NEAR(half.hi, 0.59617, 1e-5);
  EXPECT_THROW(WilsonInterval(1, 0), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(3, 2), std::invalid_argument);
}

TEST(StatisticsTest, MeanIntervalIsEmptyWithoutData) {
  EXPECT_FALSE(MeanInterval({}).has_value());
  const auto m = MeanInterval({1.0, 2.0, 3.0});
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(m->value, 2.0);
  EXPECT_NEAR(m->hi - m->value, 1.959963984540054 * 1.0 / std::sqrt(3.0), 1e-12);
}

}  // namespace
}  // namespace dtmr
