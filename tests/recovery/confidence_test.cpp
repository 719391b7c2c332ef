#include "recovery/confidence.hpp"

#include <gtest/gtest.h>

#include <numeric>

namespace dtmr::recovery {
namespace {

double Sum(const BayesianConfidence& c) {
  return std::accumulate(c.values().begin(), c.values().end(), 0.0);
}

TEST(ConfidenceTest, StartsUniformAndStaysNormalised) {
  BayesianConfidence c(4, {});
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(c[i], 0.25);
  c.Update(1, true);
  c.Update(2, false);
  EXPECT_NEAR(Sum(c), 1.0, 1e-15);
}

TEST(ConfidenceTest, OneUpdateIsBayesRule) {
  BayesianConfidence c(3, {0.8, 0.3, 0.0});
  c.Update(0, true);
  // Prior 1/3 each; likelihoods 0.8 (deployed right) and 0.3 (another right).
  EXPECT_NEAR(c[0], 0.8 / (0.8 + 0.3 + 0.3), 1e-15);
  EXPECT_NEAR(c[1], 0.3 / (0.8 + 0.3 + 0.3), 1e-15);
  c.Reset();
  c.Update(2, false);
  EXPECT_NEAR(c[2], 0.2 / (0.2 + 0.7 + 0.7), 1e-15);
}

TEST(ConfidenceTest, RepeatedSuccessCrossesGammaAndFailureDropsIt) {
  BayesianConfidence c(6, {});
  int updates = 0;
  while (c[3] < 0.75) {
    c.Update(3, true);
    ++updates;
  }
  EXPECT_EQ(updates, 3);  // odds 1:5 times (8/3)^k >= 3 needs k = 3
  for (int i = 0; i < 3; ++i) c.Update(3, false);
  EXPECT_LT(c[3], 0.75);
}

TEST(ConfidenceTest, FloorKeepsEveryControllerLearnable) {
  BayesianConfidence c(2, {0.8, 0.3, 1e-6});
  for (int i = 0; i < 500; ++i) c.Update(0, true);
  EXPECT_GE(c[1], 1e-6 * 0.99);
  for (int i = 0; i < 200 && c[1] < 0.75; ++i) c.Update(1, true);
  EXPECT_GE(c[1], 0.75);
}

TEST(ConfidenceTest, RejectsBadOptionsAndIndices) {
  EXPECT_THROW(BayesianConfidence(3, {0.3, 0.8, 0}), std::invalid_argument);
  EXPECT_THROW(BayesianConfidence(0, {}), std::invalid_argument);
  BayesianConfidence c(2, {});
  EXPECT_THROW(c.Update(2, true), std::invalid_argument);
}

}  // namespace
}  // namespace dtmr::recovery
