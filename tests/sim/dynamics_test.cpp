// The plant's dynamics against closed forms, and each failure transform's effect.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry/chord_margin.hpp"
#include "mpc/unicycle.hpp"
#include "sim/runner.hpp"

namespace dtmr::mpc {
namespace {

using T = FailureTransform::Type;

FailureModel Make(std::vector<FailureTransform> t) {
  return FailureModel::Compose(t);
}

State Turn(const State& x0, double v, double w, double t) {
  return State(x0[0] + v / w * (std::sin(x0[2] + w * t) - std::sin(x0[2])),
               x0[1] - v / w * (std::cos(x0[2] + w * t) - std::cos(x0[2])), x0[2] + w * t);
}

TEST(DynamicsTest, StraightLineIsExact) {
  const FailureModel nominal;
  const State x = nominal.Integrate(State(1, 2, 0.3), Input(0.8, 0), 5.0, 50);
  EXPECT_NEAR(x[0], 1 + 0.8 * 5 * std::cos(0.3), 1e-12);
  EXPECT_NEAR(x[1], 2 + 0.8 * 5 * std::sin(0.3), 1e-12);
  EXPECT_NEAR(x[2], 0.3, 1e-15);
}

TEST(DynamicsTest, ConstantRateTurnMatchesTheCircle) {
  const FailureModel nominal;
  const State x0(0.5, -1, 0.7);
  const State x = nominal.Integrate(x0, Input(1.2, 0.9), 3.0, 300);
  EXPECT_LT((x - Turn(x0, 1.2, 0.9, 3.0)).norm(), 1e-9);
}

TEST(DynamicsTest, SteeringLossScalesTheTurnRate) {
  const FailureModel f = Make({{T::kSteeringLoss, 0.3}});
  const State x = f.Integrate(State::Zero(), Input(1.0, 0.5), 2.0, 200);
  EXPECT_LT((x - Turn(State::Zero(), 1.0, 0.35, 2.0)).norm(), 1e-9);
}

TEST(DynamicsTest, SpeedDependentSteeringLossGrowsWithSpeed) {
  FailureTransform t;
  t.type = T::kSpeedSteeringLoss;
  t.gain = 0.4;
  const FailureModel f = Make({t});
  EXPECT_DOUBLE_EQ(f.EffectiveTurnRate(Input(0.5, 1.0)), 0.8);
  EXPECT_DOUBLE_EQ(f.EffectiveTurnRate(Input(1.5, 1.0)), 0.4);
  const State x = f.Integrate(State::Zero(), Input(1.5, 1.0), 2.0, 200);
  EXPECT_LT((x - Turn(State::Zero(), 1.5, 0.4, 2.0)).norm(), 1e-9);
}

TEST(DynamicsTest, IceSpinsAndSlips) {
  FailureTransform t;
  t.type = T::kIce;
  t.spin_rate = 0.2;
  t.traction = 0.5;
  const FailureModel f = Make({t});
  // Commanded straight: the robot turns at the spin rate with half the speed.
  const State x = f.Integrate(State::Zero(), Input(1.0, 0.0), 2.0, 200);
  EXPECT_LT((x - Turn(State::Zero(), 0.5, 0.2, 2.0)).norm(), 1e-9);
}

TEST(DynamicsTest, WindAddsAConstantDrift) {
  FailureTransform t;
  t.type = T::kWind;
  t.wind_x = 0.1;
  t.wind_y = -0.3;
  const FailureModel f = Make({t});
  const State x = f.Integrate(State::Zero(), Input(1.0, 0.0), 2.0, 20);
  EXPECT_NEAR(x[0], 2.2, 1e-12);
  EXPECT_NEAR(x[1], -0.6, 1e-12);
}

TEST(DynamicsTest, TransformsCompose) {
  FailureTransform wind;
  wind.type = T::kWind;
  wind.wind_y = 0.2;
  const FailureModel f = Make({{T::kSteeringLoss, 0.5}, wind, {T::kSteeringLoss, 0.2}});
  EXPECT_DOUBLE_EQ(f.steering(), 0.5 * 0.8);
  EXPECT_DOUBLE_EQ(f.wind_y(), 0.2);
  FailureTransform speed;
  speed.type = T::kSpeedSteeringLoss;
  speed.gain = 0.1;
  EXPECT_THROW(Make({speed, speed}), std::invalid_argument);
  EXPECT_THROW(Make({{T::kSteeringLoss, 1.0}}), std::invalid_argument);
}

TEST(DynamicsTest, AnalyticJacobiansMatchFiniteDifferences) {
  FailureTransform ice{T::kIce};
  ice.spin_rate = 0.1;
  ice.traction = 0.9;
  FailureTransform speed{T::kSpeedSteeringLoss};
  speed.gain = 0.3;
  const FailureModel f = Make({{T::kSteeringLoss, 0.2}, ice, speed});
  const State x(1, 2, 0.6);
  const Input u(0.7, -0.4);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    State dx = State::Zero();
    dx[i] = h;
    const State fd = (f.Derivative(x + dx, u) - f.Derivative(x - dx, u)) / (2 * h);
    EXPECT_LT((fd - f.JacobianState(x, u).col(i)).norm(), 1e-8);
  }
  for (int i = 0; i < 2; ++i) {
    Input du = Input::Zero();
    du[i] = h;
    const State fd = (f.Derivative(x, u + du) - f.Derivative(x, u - du)) / (2 * h);
    EXPECT_LT((fd - f.JacobianInput(x, u).col(i)).norm(), 1e-8);
  }
}

TEST(DynamicsTest, ChordMarginCoversTheArc) {
  // Sagitta of a constant-rate arc of duration h: R (1 - cos(w h / 2)) <= h^2 v w / 8.
  for (double v : {0.1, 1.0, 2.0}) {
    for (double w : {0.05, 1.0, 3.0}) {
      for (double h : {0.001, 0.01, 0.1}) {
        const double s = std::sin(w * h / 4);  // 1 - cos(x) = 2 sin^2(x / 2), no cancellation
        const double sagitta = v / w * 2 * s * s;
        EXPECT_LE(sagitta, geometry::ChordMargin(h, v, w) * (1 + 1e-12));
      }
    }
  }
}

TEST(DynamicsTest, WrapAngle) {
  EXPECT_DOUBLE_EQ(WrapAngle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(WrapAngle(-M_PI), M_PI);
  EXPECT_NEAR(WrapAngle(3 * M_PI + 0.1), -M_PI + 0.1, 1e-12);
  EXPECT_NEAR(WrapAngle(-0.2), -0.2, 1e-15);
}

}  // namespace
}  // namespace dtmr::mpc

namespace dtmr::mpc {
namespace {

TEST(RobotLimitsTest, ClampHonoursTheBoxAndTheAccelerationLimits) {
  RobotLimits lim;
  lim.v_max = 1.5;
  lim.omega_max = 1.0;
  // Without acceleration limits only the box applies.
  EXPECT_EQ(lim.Clamp(Input(2.0, -3.0), Input::Zero(), 0.1), Input(1.5, -1.0));
  EXPECT_FALSE(lim.HasAccelerationLimits());
  lim.a_max = 2.0;
  lim.alpha_max = 4.0;
  EXPECT_TRUE(lim.HasAccelerationLimits());
  // From rest: at most 0.2 m/s and 0.4 rad/s more per 0.1 s period.
  const Input u = lim.Clamp(Input(1.0, 1.0), Input::Zero(), 0.1);
  EXPECT_DOUBLE_EQ(u[0], 0.2);
  EXPECT_DOUBLE_EQ(u[1], 0.4);
  // Braking: the speed falls by at most 0.2 m/s per period.
  EXPECT_DOUBLE_EQ(lim.Clamp(Input(0.0, 0.0), Input(1.0, 0.0), 0.1)[0], 0.8);
  // Within the window the request is applied as it is.
  EXPECT_EQ(lim.Clamp(Input(0.9, 0.1), Input(1.0, 0.0), 0.1), Input(0.9, 0.1));
}

}  // namespace
}  // namespace dtmr::mpc
