#include "common/exact_double.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace dtmr {
namespace {

TEST(ExactDoubleTest, FormatRoundTripsEveryDouble) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t bits = rng();
    double x;
    std::memcpy(&x, &bits, sizeof(x));
    if (!std::isfinite(x)) continue;
    double back = 0;
    ASSERT_TRUE(ParseFiniteDouble(FormatDouble(x), &back)) << FormatDouble(x);
    EXPECT_EQ(std::memcmp(&x, &back, sizeof(x)), 0) << FormatDouble(x);
  }
  EXPECT_EQ(FormatDouble(0.1), "0.1");
}

TEST(ExactDoubleTest, ParseRejectsGarbageAndNonFinite) {
  double v = 0;
  for (const char* bad : {"", " ", "1x", "nan", "inf", "-inf", "1e999", "0x1p3", "1,5"}) {
    EXPECT_FALSE(ParseFiniteDouble(bad, &v)) << bad;
  }
  EXPECT_TRUE(ParseFiniteDouble(" +2.5 ", &v));
  EXPECT_EQ(v, 2.5);
}

}  // namespace
}  // namespace dtmr
