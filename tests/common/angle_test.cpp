#include "common/angle.hpp"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace dtmr {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WrapAngleTest, InRangeAnglesAreReturnedBitForBit) {
  // The former fmod-based wrap turned 0.1 into 0.10000000000000009 and 1e-20 into 0.
  EXPECT_EQ(WrapAngle(0.1), 0.1);
  EXPECT_EQ(WrapAngle(1e-20), 1e-20);
  EXPECT_EQ(WrapAngle(-1e-300), -1e-300);
  EXPECT_EQ(WrapAngle(std::numeric_limits<double>::denorm_min()),
            std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(WrapAngle(kPi), kPi);
  EXPECT_EQ(WrapAngle(std::nextafter(-kPi, 0.0)), std::nextafter(-kPi, 0.0));
  EXPECT_EQ(WrapAngle(0.0), 0.0);
}

TEST(WrapAngleTest, TheRangeIsHalfOpen) {
  EXPECT_EQ(WrapAngle(-kPi), kPi);
  EXPECT_EQ(WrapAngle(3 * kPi), kPi);
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-3 * kPi / 2), kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(2 * kPi + 0.25), 0.25, 1e-15);
  EXPECT_TRUE(std::isnan(WrapAngle(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(WrapAngle(std::numeric_limits<double>::infinity())));
}

RC_GTEST_PROP(WrapAngleTest, IdentityInRangeAndIntoRangeOtherwise, (double angle)) {
  RC_PRE(std::isfinite(angle));
  const double w = WrapAngle(angle);
  RC_ASSERT(w > -kPi);
  RC_ASSERT(w <= kPi);
  if (angle > -kPi && angle <= kPi) RC_ASSERT(w == angle);
  // Idempotent: a wrapped angle is in range, so wrapping it again changes nothing.
  RC_ASSERT(WrapAngle(w) == w);
  // Congruent modulo the double 2 pi (exactly: std::remainder does not round); the check in
  // doubles allows the rounding of the subtraction.
  if (std::abs(angle) < 1e6) {
    const double turns = std::round((angle - w) / (2 * kPi));
    RC_ASSERT(std::abs(angle - w - turns * 2 * kPi) <= 1e-9);
  }
}

}  // namespace
}  // namespace dtmr
