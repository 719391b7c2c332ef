#include "recovery/selection.hpp"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace dtmr::recovery {
namespace {

CandidateState C(int id, bool safe, double worst, double conf, std::optional<double> eta = {}) {
  CandidateState c;
  c.controller = id;
  c.safe = safe;
  c.worst_case_deviation = worst;
  c.confidence = conf;
  c.latest_eta = eta;
  return c;
}

TEST(SelectionTest, FailSafeWhenNothingIsSafe) {
  const auto s = SelectController({C(0, false, 0.1, 0.9), C(1, false, 0.2, 0.1)}, 0.75, 0.2);
  EXPECT_EQ(s.rule, SelectionRule::kFailSafe);
  EXPECT_EQ(s.controller, -1);
  EXPECT_EQ(SelectController({}, 0.75, 0.2).rule, SelectionRule::kFailSafe);
}

TEST(SelectionTest, ConfidentSafeControllerWins) {
  const auto s = SelectController({C(0, true, 0.1, 0.1), C(1, true, 0.9, 0.8)}, 0.75, 0.2);
  EXPECT_EQ(s.rule, SelectionRule::kConfident);
  EXPECT_EQ(s.controller, 1);
}

TEST(SelectionTest, ConfidentButUnsafeIsNotDeployed) {
  const auto s = SelectController({C(0, true, 0.3, 0.1), C(1, false, 0.1, 0.9)}, 0.75, 0.2);
  EXPECT_EQ(s.rule, SelectionRule::kLowestWorstCase);
  EXPECT_EQ(s.controller, 0);
}

TEST(SelectionTest, LowestWorstCaseSkipsControllersKnownToMiss) {
  const auto s = SelectController(
      {C(0, true, 0.1, 0.2, 0.5), C(1, true, 0.3, 0.2), C(2, true, 0.2, 0.2, 0.1)}, 0.75, 0.2);
  EXPECT_EQ(s.rule, SelectionRule::kLowestWorstCase);
  EXPECT_EQ(s.controller, 2);
}

TEST(SelectionTest, ResetWhenEverySafeControllerMissed) {
  const auto s = SelectController(
      {C(0, true, 0.1, 0.2, 0.5), C(1, true, 0.3, 0.2, 0.4), C(2, false, 0.0, 0.2)}, 0.75, 0.2);
  EXPECT_EQ(s.rule, SelectionRule::kResetLowestEta);
  EXPECT_TRUE(s.reset_confidences);
  EXPECT_EQ(s.controller, 1);
}

TEST(SelectionTest, TiesBreakTowardsTheLowerIndex) {
  const auto s = SelectController({C(3, true, 0.2, 0.1), C(1, true, 0.2, 0.1)}, 0.75, 0.2);
  EXPECT_EQ(s.controller, 1);
}

// Whatever the candidates, the selection satisfies the stated rule.
RC_GTEST_PROP(SelectionTest, ObeysTheRule, ()) {
  const int n = *rc::gen::inRange(0, 7);
  std::vector<CandidateState> cs;
  for (int i = 0; i < n; ++i) {
    CandidateState c;
    c.controller = i;
    c.safe = *rc::gen::arbitrary<bool>();
    c.worst_case_deviation = *rc::gen::inRange(0, 10) / 10.0;
    c.confidence = *rc::gen::inRange(0, 11) / 10.0;
    if (*rc::gen::arbitrary<bool>()) c.latest_eta = *rc::gen::inRange(0, 6) / 10.0;
    cs.push_back(c);
  }
  const double gamma = 0.75, eta_star = 0.25;
  const Selection s = SelectController(cs, gamma, eta_star);
  bool any_safe = false, any_confident = false, all_missed = true;
  for (const auto& c : cs) {
    if (!c.safe) continue;
    any_safe = true;
    any_confident = any_confident || c.confidence >= gamma;
    all_missed = all_missed && c.latest_eta && *c.latest_eta > eta_star;
  }
  if (!any_safe) {
    RC_ASSERT(s.rule == SelectionRule::kFailSafe);
    RC_ASSERT(s.controller == -1);
    return;
  }
  const CandidateState& chosen = cs.at(s.controller);
  RC_ASSERT(chosen.safe);
  for (const auto& c : cs) {
    if (!c.safe) continue;
    switch (s.rule) {
      case SelectionRule::kConfident:
        RC_ASSERT(chosen.confidence >= gamma);
        RC_ASSERT(chosen.confidence >= c.confidence || c.confidence < gamma);
        break;
      case SelectionRule::kResetLowestEta:
        RC_ASSERT(!any_confident && all_missed);
        RC_ASSERT(*chosen.latest_eta <= *c.latest_eta);
        break;
      case SelectionRule::kLowestWorstCase:
        RC_ASSERT(!any_confident && !all_missed);
        RC_ASSERT(!chosen.latest_eta || *chosen.latest_eta <= eta_star);
        if (!c.latest_eta || *c.latest_eta <= eta_star) {
          RC_ASSERT(chosen.worst_case_deviation <= c.worst_case_deviation);
        }
        break;
      case SelectionRule::kFailSafe:
        RC_FAIL("fail-safe with a safe candidate");
      case SelectionRule::kDetection:
        RC_FAIL("the rule never returns the dt-only marker");
      case SelectionRule::kDwell:
      case SelectionRule::kFallback:
      case SelectionRule::kNoSafeAction:
      case SelectionRule::kWarmup:
        RC_FAIL("the rule returns only the paper's rules; the loop adds the others");
    }
  }
}

}  // namespace
}  // namespace dtmr::recovery
