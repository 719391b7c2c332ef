// Acceleration limits (RobotLimits::a_max, alpha_max) in the tracking NMPC and the pure-pursuit
// baseline: hard linear constraints honoured by both back ends, plans whose inputs are exactly
// what the plant applies (fixed points of RobotLimits::Clamp from the input before them).
#include <algorithm>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "mpc/mpc_controller.hpp"
#include "mpc/pure_pursuit.hpp"

namespace dtmr::mpc {
namespace {

using internal::ComputeKktResidual;

// Every input of the plan is a fixed point of the plant's clamp from the one before it (the
// first from `previous`): the plant applies the plan exactly.
void ExpectAdmissible(const RobotLimits& limits, double dt, const Input& previous, const Plan& p) {
  ASSERT_FALSE(p.inputs.empty());
  const Input* before = &previous;
  for (std::size_t k = 0; k < p.inputs.size(); ++k) {
    EXPECT_EQ(limits.Clamp(p.inputs[k], *before, dt), p.inputs[k])
        << "input " << k << " = " << p.inputs[k].transpose() << " after " << before->transpose();
    before = &p.inputs[k];
  }
}

class AccelerationLimitsTest : public ::testing::Test {
 protected:
  AccelerationLimitsTest()
      : map_(geometry::Map::Create({{-2, -5}, {20, -5}, {20, 5}, {-2, 5}},
                                   {{{6, -0.2}, {9, -0.2}, {9, 5}, {6, 5}},
                                    {{3.0, -0.1}, {3.6, -0.1}, {3.6, 0.4}, {3.0, 0.4}}})),
        reference_(Reference::Path({{0, 0}, {5, 0}, {8, -1.5}, {15, -1.5}}, 1.0)) {
    limits_.radius = 0.3;
    limits_.v_max = 1.5;
    limits_.omega_max = 1.0;
    limits_.a_max = 0.5;
    limits_.alpha_max = 0.8;
  }
  std::unique_ptr<MpcController> Make(MpcBackend backend, const Reference& reference,
                                      bool rti = false) const {
    MpcOptions o;
    o.backend = backend;
    o.sqp.max_iterations = 100;
    o.sqp.tolerance = 1e-8;
    o.sqp.qp_tolerance = 1e-9;
    o.sqp.rti = rti;
    o.ipopt.tolerance = 1e-10;
    return std::make_unique<MpcController>(ToString(backend), reference, map_, limits_,
                                           FailureModel{}, o);
  }
  // The largest multiplier of the acceleration-limit rows and of u_0's bounds.
  static double MaxRateMultiplier(const MpcController& c) {
    const TrackingProblem& p = c.problem();
    const auto& s = c.last_solution();
    double m = 0;
    for (int r = p.num_inequalities() - p.num_rate_rows(); r < p.num_inequalities(); ++r) {
      m = std::max(m, s.lambda_in[r]);
    }
    return m;
  }

  geometry::Map map_;
  Reference reference_;
  RobotLimits limits_;
};

TEST_F(AccelerationLimitsTest, RowsExistOnlyForFiniteLimits) {
  RobotLimits none;
  TrackingProblem free(10, 0.1, none, FailureModel{}, TrackingOptions{}, 2);
  EXPECT_EQ(free.num_rate_rows(), 0);
  EXPECT_EQ(free.num_inequalities(), 20);
  RobotLimits speed_only;
  speed_only.a_max = 1.0;
  TrackingProblem one(10, 0.1, speed_only, FailureModel{}, TrackingOptions{}, 2);
  EXPECT_EQ(one.num_rate_rows(), 2 * 9);
  TrackingProblem both(10, 0.1, limits_, FailureModel{}, TrackingOptions{}, 2);
  EXPECT_EQ(both.num_rate_rows(), 4 * 9);
  // k = 0: u_0's bounds are the window around the previous input, within the box.
  std::vector<double> lo(both.num_variables()), up(both.num_variables());
  both.VariableBounds(lo.data(), up.data());
  const int u0 = TrackingProblem::InputIndex(0);
  EXPECT_EQ(lo[u0], 0.0);
  EXPECT_EQ(up[u0], 1.5);
  both.SetPreviousInput(Input(0.02, -0.95));
  both.VariableBounds(lo.data(), up.data());
  EXPECT_EQ(lo[u0], 0.0);
  EXPECT_DOUBLE_EQ(up[u0], 0.07);
  EXPECT_EQ(lo[u0 + 1], -1.0);
  EXPECT_DOUBLE_EQ(up[u0 + 1], -0.87);
  EXPECT_THROW(both.SetPreviousInput(Input(1.6, 0.0)), std::invalid_argument);
  RobotLimits bad = limits_;
  bad.a_max = 0.0;
  EXPECT_THROW(TrackingProblem(10, 0.1, bad, FailureModel{}, TrackingOptions{}, 2),
               std::invalid_argument);
}

TEST_F(AccelerationLimitsTest, BackEndsAgreeWhereTheLimitsAreActive) {
  struct Case {
    State x;
    double t;
    Input previous;
  };
  const Case cases[] = {
      {State(0.0, 0.0, 0.0), 0.0, Input(0.0, 0.0)},     // start from rest: the speed ramps up
      {State(5.0, 0.1, -0.2), 5.0, Input(1.0, 0.6)},    // the bend, turning the wrong way
      {State(12.0, -1.6, 0.1), 12.0, Input(0.2, 0.0)},  // slow on the straight
  };
  for (const Case& c : cases) {
    auto sqp = Make(MpcBackend::kSqp, reference_);
    auto ipopt = Make(MpcBackend::kIpopt, reference_);
    sqp->NotifyApplied(c.previous);
    ipopt->NotifyApplied(c.previous);
    const Plan a = sqp->Solve(c.x, c.t);
    const Plan b = ipopt->Solve(c.x, c.t);
    ASSERT_TRUE(a.status == SolveStatus::kConverged || a.status == SolveStatus::kInfeasibleSoft)
        << ToString(a.status) << " at " << c.x.transpose();
    ASSERT_EQ(a.status, b.status) << c.x.transpose();
    double diff = 0;
    for (std::size_t k = 0; k < a.inputs.size(); ++k) {
      diff = std::max(diff, (a.inputs[k] - b.inputs[k]).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(diff, 1e-4) << c.x.transpose();
    EXPECT_NEAR(a.cost, b.cost, 1e-6 * (1.0 + std::abs(b.cost))) << c.x.transpose();
    for (const MpcController* m : {sqp.get(), ipopt.get()}) {
      // The limits shape the solution: a rate row or u_0's window bound is active.
      const auto& sol = m->last_solution();
      const int u0 = TrackingProblem::InputIndex(0);
      const double window =
          std::max({sol.z_lower[u0], sol.z_upper[u0], sol.z_lower[u0 + 1], sol.z_upper[u0 + 1]});
      EXPECT_GT(std::max(MaxRateMultiplier(*m), window), 1e-3)
          << m->name() << " " << c.x.transpose();
      const double scale =
          1.0 + std::max({sol.lambda_eq.cwiseAbs().maxCoeff(), sol.lambda_in.cwiseAbs().maxCoeff(),
                          sol.z_lower.cwiseAbs().maxCoeff(), sol.z_upper.cwiseAbs().maxCoeff()});
      EXPECT_LT(ComputeKktResidual(m->problem(), sol).Max(), 1e-7 * scale) << m->name();
    }
    ExpectAdmissible(limits_, 0.1, c.previous, a);
    ExpectAdmissible(limits_, 0.1, c.previous, b);
  }
}

TEST_F(AccelerationLimitsTest, EveryPlanIsAdmissibleOverAClosedLoop) {
  // The model as the plant, clamping as sim::Plant does; the applied input is notified each
  // period, the robot starts at rest. SQP, RTI and Ipopt, and the pure-pursuit baseline.
  auto run = [&](Controller& c, int periods) -> int {
    State x(0.0, 0.0, 0.0);
    Input applied = Input::Zero();
    c.NotifyApplied(applied);
    int plans = 0;
    for (int step = 0; step < periods; ++step) {
      const Plan p = c.Solve(x, 0.1 * step);
      if (!IsUsable(p.status)) continue;
      ++plans;
      SCOPED_TRACE(c.name() + " period " + std::to_string(step));
      ExpectAdmissible(limits_, 0.1, applied, p);
      EXPECT_EQ(p.states.size(), p.inputs.size() + 1);
      const Input next = limits_.Clamp(p.inputs.front(), applied, 0.1);
      EXPECT_EQ(next, p.inputs.front()) << c.name() << " period " << step;
      applied = next;
      x = c.model().Integrate(x, applied, 0.1, 10);
      c.NotifyApplied(applied);
    }
    return plans;
  };
  for (bool rti : {false, true}) {
    auto c = Make(MpcBackend::kSqp, reference_, rti);
    EXPECT_EQ(run(*c, 120), 120) << "rti " << rti;
  }
  auto ipopt = Make(MpcBackend::kIpopt, reference_);
  EXPECT_EQ(run(*ipopt, 40), 40);
  PurePursuitOptions po;
  PurePursuit pursuit("pp", reference_, limits_, FailureModel{}, po);
  EXPECT_EQ(run(pursuit, 120), 120);
  // The pure-pursuit prediction is the rollout of its clamped inputs.
  pursuit.Reset();
  pursuit.NotifyApplied(Input(1.5, -1.0));
  const Plan p = pursuit.Solve(State(0.0, 0.5, 0.0), 0.0);
  ExpectAdmissible(limits_, 0.1, Input(1.5, -1.0), p);
  EXPECT_DOUBLE_EQ(p.inputs[0][0], 1.45);  // a_max dt = 0.05 below full speed
  for (std::size_t k = 0; k < p.inputs.size(); ++k) {
    const State next = FailureModel{}.Integrate(p.states[k], p.inputs[k], 0.1, 4);
    EXPECT_LT((next - p.states[k + 1]).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST_F(AccelerationLimitsTest, BrakingFromFullSpeedTakesVOverAMaxSeconds) {
  // The robot at full speed on the goal of a path it has finished (the reference holds the goal
  // with zero speed): the plan brakes as hard as a_max allows, reaching zero speed after
  // v_max / a_max seconds, no sooner.
  const Reference finished = Reference::Path({{-20, 0}, {0, 0}}, 1.0);
  for (MpcBackend backend : {MpcBackend::kSqp, MpcBackend::kIpopt}) {
    auto c = Make(backend, finished);
    const Input full(limits_.v_max, 0.0);
    c->NotifyApplied(full);
    const Plan p = c->Solve(State(0.0, 0.0, 0.0), 100.0);
    ASSERT_TRUE(IsUsable(p.status)) << ToString(backend);
    ExpectAdmissible(limits_, 0.1, full, p);
    const double step = limits_.a_max * 0.1;
    const int periods = static_cast<int>(std::lround(limits_.v_max / step));  // 30 = 3 s
    for (int k = 0; k < periods; ++k) {
      EXPECT_NEAR(p.inputs[k][0], limits_.v_max - (k + 1) * step, 1e-6)
          << ToString(backend) << " period " << k;
    }
    EXPECT_GT(p.inputs[periods - 2][0], step - 1e-6) << ToString(backend);
    for (int k = periods; k < static_cast<int>(p.inputs.size()); ++k) {
      EXPECT_NEAR(p.inputs[k][0], 0.0, 1e-6) << ToString(backend) << " period " << k;
    }
    EXPECT_NEAR(periods * 0.1, limits_.v_max / limits_.a_max, 1e-12);
  }
}

}  // namespace
}  // namespace dtmr::mpc
