#include "mpc/brake_controller.hpp"

#include <gtest/gtest.h>

#include "mpc/tracking_problem.hpp"

namespace dtmr::mpc {
namespace {

RobotLimits Limits() {
  RobotLimits lim;
  lim.v_max = 1.5;
  lim.omega_max = 1.0;
  lim.a_max = 2.0;
  lim.alpha_max = 4.0;
  return lim;
}

TEST(BrakeController, BrakesAtTheAccelerationLimitThenHoldsStill) {
  BrakeController stop("stop", Limits(), FailureModel(), 20, 0.1);
  stop.NotifyApplied(Input(1.0, 0.6));
  const Plan plan = stop.Solve(State(1, 2, 0.5), 7.0);
  ASSERT_EQ(plan.status, SolveStatus::kConverged);
  ASSERT_EQ(plan.inputs.size(), 20u);
  ASSERT_EQ(plan.states.size(), 21u);
  // 0.2 m/s and 0.4 rad/s less per period: v = 0.8, 0.6, ..., 0 after 5 periods; omega 0 after 2.
  for (int k = 0; k < 20; ++k) {
    EXPECT_NEAR(plan.inputs[k][0], std::max(0.0, 1.0 - 0.2 * (k + 1)), 1e-12) << k;
    EXPECT_NEAR(plan.inputs[k][1], std::max(0.0, 0.6 - 0.4 * (k + 1)), 1e-12) << k;
  }
  // The states are the exact rollout of the inputs in the controller's model; still from step 5.
  State x = plan.states[0];
  EXPECT_EQ(x, State(1, 2, 0.5));
  for (int k = 0; k < 20; ++k) {
    x = DiscreteNext(FailureModel(), x, plan.inputs[k], 0.1);
    EXPECT_EQ(plan.states[k + 1], x);
  }
  EXPECT_EQ(plan.states[5], plan.states[20]);
  // The braking distance: sum of v dt over the ramp, 0.1 (0.8 + 0.6 + 0.4 + 0.2) = 0.2 m.
  EXPECT_NEAR((plan.states[20].head<2>() - plan.states[0].head<2>()).norm(), 0.2, 1e-3);
}

TEST(BrakeController, WithoutLimitsItStopsAtOnceAndFromRestItStaysPut) {
  RobotLimits lim;
  BrakeController stop("stop", lim, FailureModel(), 5, 0.1);
  stop.NotifyApplied(Input(1.0, 0.5));
  const Plan plan = stop.Solve(State(0, 0, 0), 0.0);
  for (const auto& u : plan.inputs) EXPECT_EQ(u, Input::Zero());
  for (const auto& x : plan.states) EXPECT_EQ(x, State(0, 0, 0));
  stop.Reset();  // from rest
  BrakeController limited("stop", Limits(), FailureModel(), 5, 0.1);
  for (const auto& x : limited.Solve(State(3, 4, 1), 0.0).states) EXPECT_EQ(x, State(3, 4, 1));
}

}  // namespace
}  // namespace dtmr::mpc
