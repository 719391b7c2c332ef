#include "mpc/mpc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "mpc/nlp_solver.hpp"

namespace dtmr::mpc {
namespace {

using internal::ComputeKktResidual;

class MpcControllerTest : public ::testing::Test {
 protected:
  MpcControllerTest()
      : map_(geometry::Map::Create(
            {{-2, -5}, {20, -5}, {20, 5}, {-2, 5}},
            {{{6, -0.2}, {9, -0.2}, {9, 5}, {6, 5}},              // upper block: the bend
             {{3.0, -0.1}, {3.6, -0.1}, {3.6, 0.4}, {3.0, 0.4}},  // on the path
             {{11, -5}, {12, -5}, {12, -3.2}, {11, -3.2}}})),
        reference_(Reference::Path({{0, 0}, {5, 0}, {8, -1.5}, {15, -1.5}}, 1.0)) {
    limits_.radius = 0.3;
    limits_.v_max = 1.5;
    limits_.omega_max = 1.0;
  }

  std::unique_ptr<MpcController> Make(MpcBackend backend, FailureModel model = {},
                                      MpcOptions o = Options()) {
    o.backend = backend;
    return std::make_unique<MpcController>(ToString(backend), reference_, map_, limits_, model, o);
  }
  static MpcOptions Options() {
    MpcOptions o;
    o.sqp.max_iterations = 100;
    o.sqp.tolerance = 1e-8;
    o.sqp.qp_tolerance = 1e-9;
    o.ipopt.tolerance = 1e-10;
    return o;
  }
  static double MaxInputDifference(const Plan& a, const Plan& b) {
    double d = 0;
    for (std::size_t k = 0; k < a.inputs.size(); ++k) {
      d = std::max(d, (a.inputs[k] - b.inputs[k]).cwiseAbs().maxCoeff());
    }
    return d;
  }
  void ExpectWithinBounds(const Plan& p) const {
    for (const Input& u : p.inputs) {
      EXPECT_GE(u[0], 0.0);
      EXPECT_LE(u[0], limits_.v_max);
      EXPECT_LE(std::abs(u[1]), limits_.omega_max);
    }
  }
  static double MaxObstacleMultiplier(const MpcController& c) {
    const auto& l = c.last_solution().lambda_in;
    return l.size() ? l.maxCoeff() : 0.0;
  }

  geometry::Map map_;
  int warm_total_ = 0, cold_total_ = 0;
  Reference reference_;
  RobotLimits limits_;
};

struct Case {
  State x;
  double t;
  bool obstacle_active;
};

TEST_F(MpcControllerTest, SqpAndIpoptAgreeWithAndWithoutActiveObstacles) {
  FailureTransform f2{FailureTransform::Type::kSteeringLoss};
  f2.fraction = 0.3;
  const Case cases[] = {
      {State(0.0, 0.0, 0.0), 0.0, true},      // the small block straddles the path ahead
      {State(2.0, -0.35, 0.0), 2.0, true},    // skimming the small block
      {State(5.0, 0.1, -0.2), 5.0, true},     // the turn under the upper block
      {State(7.0, -1.0, -0.6), 6.5, false},   // past the corner of the bend
      {State(12.0, -1.6, 0.1), 12.0, false},  // the straight after the bend
  };
  for (const FailureModel& model : {FailureModel{}, FailureModel::Compose({f2})}) {
    for (const Case& c : cases) {
      auto sqp = Make(MpcBackend::kSqp, model);
      auto ipopt = Make(MpcBackend::kIpopt, model);
      const Plan a = sqp->Solve(c.x, c.t);
      const Plan b = ipopt->Solve(c.x, c.t);
      // Converged; a case whose cold-start half-planes cannot all be met uses the slacks.
      ASSERT_TRUE(a.status == SolveStatus::kConverged || a.status == SolveStatus::kInfeasibleSoft)
          << ToString(a.status) << " at " << c.x.transpose();
      ASSERT_EQ(a.status, b.status) << c.x.transpose();
      EXPECT_LT(MaxInputDifference(a, b), 1e-4) << c.x.transpose();
      EXPECT_NEAR(a.cost, b.cost, 1e-6 * (1.0 + std::abs(b.cost))) << c.x.transpose();
      // The case is what it claims: an obstacle half-plane is active or none is.
      for (const MpcController* m : {sqp.get(), ipopt.get()}) {
        if (c.obstacle_active) {
          EXPECT_GT(MaxObstacleMultiplier(*m), 1e-3) << m->name() << " " << c.x.transpose();
        } else {
          EXPECT_LT(MaxObstacleMultiplier(*m), 1e-5) << m->name() << " " << c.x.transpose();
        }
        // Max-norm KKT residual relative to 1 + the largest multiplier (5e3: the slack weights).
        const auto& sol = m->last_solution();
        const double scale =
            1.0 +
            std::max({sol.lambda_eq.cwiseAbs().maxCoeff(), sol.lambda_in.cwiseAbs().maxCoeff(),
                      sol.z_lower.cwiseAbs().maxCoeff(), sol.z_upper.cwiseAbs().maxCoeff()});
        EXPECT_LT(ComputeKktResidual(m->problem(), sol).Max(), 1e-7 * scale) << m->name();
      }
      ExpectWithinBounds(a);
      ExpectWithinBounds(b);
    }
  }
}

// The structured solver against Ipopt on many problems: a noisy closed loop through the map (the
// plant has a 10% steering loss the model lacks), driven by the SQP with its production options.
// Each period's problem (the controller's half-planes and initial state) is solved from the same
// initial point (the previous plan's inputs, shifted) by the SQP with the Riccati KKT system and
// with SuiteSparse LDL (production options: the same iterates up to rounding), and at tight
// tolerances by the Riccati SQP and Ipopt: the same optimum, to the SQP's tolerance. (Its KKT
// test scales with 1 + the largest multiplier, which is at least the slacks' l1 weight, 1000: at
// 1e-9 the SQP's objective is within ~1e-6 of Ipopt's (relative to 1 + |f|) in this loop, at the
// production 1e-6 within ~1e-2, in the low-cost periods at the end of the path.)
TEST_F(MpcControllerTest, StructuredSqpReachesIpoptsOptimumOnManyProblems) {
  FailureTransform loss{FailureTransform::Type::kSteeringLoss};
  loss.fraction = 0.1;
  const FailureModel plant = FailureModel::Compose({loss});
  auto driver = Make(MpcBackend::kSqp, {}, MpcOptions{});
  const TrackingProblem& problem = driver->problem();
  SqpOptions riccati, ldl, tight;
  ldl.kkt = SqpOptions::Kkt::kSparseLdl;
  tight.max_iterations = 100;
  tight.tolerance = 1e-9;
  IpoptOptions ipopt_tight;
  ipopt_tight.tolerance = 1e-10;
  const auto sqp = internal::MakeSqpSolver(problem, riccati);
  const auto sqp_ldl = internal::MakeSqpSolver(problem, ldl);
  const auto sqp_tight = internal::MakeSqpSolver(problem, tight);
  const auto ipopt = internal::MakeIpoptSolver(problem, ipopt_tight);
  auto converged = [&](internal::NlpSolver& solver, internal::NlpSolution* s) {
    return solver.Solve(problem, s).status == internal::NlpStatus::kConverged;
  };
  auto input_difference = [&](const internal::NlpSolution& a, const internal::NlpSolution& b) {
    double d = 0;
    for (int k = 0; k < problem.horizon_steps(); ++k) {
      const int ui = TrackingProblem::InputIndex(k);
      d = std::max(d, (a.z.segment<2>(ui) - b.z.segment<2>(ui)).cwiseAbs().maxCoeff());
    }
    return d;
  };
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  State x(0.0, 0.0, 0.0);
  std::vector<Input> start(problem.horizon_steps(), Input(0.5, 0.0));
  const int periods = 130;
  int compared = 0, active = 0;
  double kkt_systems = 0, tight_input = 0, tight_objective = 0, loose_objective = 0;
  for (int step = 0; step < periods; ++step) {
    const Plan plan = driver->Solve(x, 0.1 * step);
    ASSERT_TRUE(IsUsable(plan.status)) << step;
    internal::NlpSolution from;
    from.Resize(problem);
    problem.FillFromInputs(start, from.z.data());
    internal::NlpSolution a = from, b = from, t = from, c = from;
    if (converged(*sqp, &a) && converged(*sqp_ldl, &b)) {
      kkt_systems = std::max(kkt_systems, (a.z - b.z).cwiseAbs().maxCoeff());
    }
    if (converged(*sqp_tight, &t) && converged(*ipopt, &c)) {
      ++compared;
      active += t.lambda_in.size() > 0 && t.lambda_in.maxCoeff() > 1e-3;
      const double fc = problem.Objective(c.z.data());
      tight_input = std::max(tight_input, input_difference(t, c));
      auto objective_difference = [&](const internal::NlpSolution& s) {
        return std::abs(problem.Objective(s.z.data()) - fc) / (1 + std::abs(fc));
      };
      tight_objective = std::max(tight_objective, objective_difference(t));
      loose_objective = std::max(loose_objective, objective_difference(a));
    }
    // Next period: the plant moves; the plan, shifted, is the next start.
    x = plant.Integrate(x, plan.inputs.front(), 0.1, 10) + State(noise(rng), noise(rng), 0.0);
    for (std::size_t k = 0; k + 1 < start.size(); ++k) start[k] = plan.inputs[k + 1];
    start.back() = plan.inputs.back();
  }
  std::printf(
      "%d of %d periods compared (%d with an active row): Riccati vs LDL %.1e; tight SQP vs "
      "Ipopt: input %.1e, objective %.1e; production SQP objective %.1e\n",
      compared, periods, active, kkt_systems, tight_input, tight_objective, loose_objective);
  EXPECT_GE(compared, periods * 9 / 10);
  EXPECT_GE(active, periods / 4);
  EXPECT_LT(kkt_systems, 1e-6);
  EXPECT_LT(tight_input, 1e-3);
  EXPECT_LT(tight_objective, 1e-5);
  EXPECT_LT(loose_objective, 1e-2);
}

TEST_F(MpcControllerTest, PlanStatesAreTheModelRolloutOfTheInputs) {
  FailureTransform ice{FailureTransform::Type::kIce};
  ice.spin_rate = -0.15;
  ice.traction = 0.85;
  const FailureModel model = FailureModel::Compose({ice});
  auto c = Make(MpcBackend::kSqp, model);
  const Plan p = c->Solve(State(1, 0.1, 0.05), 1.0);
  ASSERT_TRUE(IsUsable(p.status));
  ASSERT_EQ(p.states.size(), p.inputs.size() + 1);
  EXPECT_EQ(p.states[0], State(1, 0.1, 0.05));
  for (std::size_t k = 0; k < p.inputs.size(); ++k) {
    const State fine = model.Integrate(p.states[k], p.inputs[k], 0.1, 50);
    EXPECT_LT((fine - p.states[k + 1]).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST_F(MpcControllerTest, WarmStartReducesIterations) {
  // The same closed loop (the model as the plant) once warm-started and once reset before every
  // solve; the warm one needs fewer iterations in total and on the median step.
  for (MpcBackend backend : {MpcBackend::kSqp, MpcBackend::kIpopt}) {
    for (bool warm : {true, false}) {
      auto c = Make(backend);
      State x(0.0, 0.0, 0.0);
      std::vector<int> iterations;
      for (int step = 0; step < 20; ++step) {
        if (!warm) c->Reset();
        const Plan p = c->Solve(x, 4.0 + 0.1 * step);
        ASSERT_TRUE(IsUsable(p.status));
        iterations.push_back(p.iterations);
        x = p.states[1];
      }
      const int total = std::accumulate(iterations.begin(), iterations.end(), 0);
      std::sort(iterations.begin(), iterations.end());
      std::printf("%s %s: %d iterations in total, median %d\n", ToString(backend),
                  warm ? "warm" : "cold", total, iterations[iterations.size() / 2]);
      (warm ? warm_total_ : cold_total_) = total;
    }
    EXPECT_LT(warm_total_, cold_total_) << ToString(backend);
  }
}

TEST_F(MpcControllerTest, StatusPaths) {
  // Max iterations: one SQP iteration (not RTI) from a cold start cannot converge.
  MpcOptions o = Options();
  o.sqp.max_iterations = 1;
  EXPECT_EQ(Make(MpcBackend::kSqp, {}, o)->Solve(State(5, 0.1, -0.2), 5.0).status,
            SolveStatus::kMaxIterations);
  o = Options();
  o.ipopt.max_iterations = 2;
  EXPECT_EQ(Make(MpcBackend::kIpopt, {}, o)->Solve(State(5, 0.1, -0.2), 5.0).status,
            SolveStatus::kMaxIterations);
  // RTI: one QP, reported as max_iterations unless its step was already negligible.
  o = Options();
  o.sqp.rti = true;
  const Plan rti = Make(MpcBackend::kSqp, {}, o)->Solve(State(5, 0.1, -0.2), 5.0);
  EXPECT_EQ(rti.status, SolveStatus::kMaxIterations);
  EXPECT_EQ(rti.iterations, 1);
  // Infeasible-soft: the robot already inside the padding of the small block.
  for (MpcBackend b : {MpcBackend::kSqp, MpcBackend::kIpopt}) {
    const Plan p = Make(b)->Solve(State(3.3, -0.3, 0.0), 3.3);
    EXPECT_EQ(p.status, SolveStatus::kInfeasibleSoft) << ToString(b);
    EXPECT_TRUE(IsUsable(p.status));
    ExpectWithinBounds(p);
  }
  // Numerical failure: a QP that cannot finish in its iteration budget gives no plan.
  o = Options();
  o.sqp.qp_max_iterations = 1;
  const Plan fail = Make(MpcBackend::kSqp, {}, o)->Solve(State(5, 0.1, -0.2), 5.0);
  EXPECT_EQ(fail.status, SolveStatus::kNumericalFailure);
  EXPECT_FALSE(IsUsable(fail.status));
  EXPECT_TRUE(fail.inputs.empty());
  // Numerical failure of both back ends: a state so far out that the objective overflows.
  for (MpcBackend b : {MpcBackend::kSqp, MpcBackend::kIpopt}) {
    auto c = Make(b);
    const Plan p = c->Solve(State(1e200, 0.0, 0.0), 1.0);
    EXPECT_EQ(p.status, SolveStatus::kNumericalFailure) << ToString(b);
    EXPECT_TRUE(p.inputs.empty());
    EXPECT_FALSE(c->warm());  // the next period starts cold
  }
}

TEST_F(MpcControllerTest, AppliedInputEntersTheRateCost) {
  // Same state and time; only u_{-1} differs. A stopped robot (u_{-1} = 0) plans a gentler start.
  auto a = Make(MpcBackend::kSqp);
  auto b = Make(MpcBackend::kSqp);
  a->NotifyApplied(Input(1.0, 0.0));
  b->NotifyApplied(Input(0.0, 0.0));
  const Plan pa = a->Solve(State(12.0, -1.5, 0.0), 12.0);
  const Plan pb = b->Solve(State(12.0, -1.5, 0.0), 12.0);
  ASSERT_TRUE(IsUsable(pa.status) && IsUsable(pb.status));
  EXPECT_LT(pb.inputs[0][0], pa.inputs[0][0] - 0.05);
}

TEST_F(MpcControllerTest, ShorterHorizonOfTheJackalScenarios) {
  MpcOptions o = Options();
  o.horizon_steps = 30;  // 3 s at dt = 0.1
  auto sqp = Make(MpcBackend::kSqp, {}, o);
  auto ipopt = Make(MpcBackend::kIpopt, {}, o);
  const Plan a = sqp->Solve(State(5.0, 0.1, -0.2), 5.0);
  const Plan b = ipopt->Solve(State(5.0, 0.1, -0.2), 5.0);
  ASSERT_EQ(a.status, SolveStatus::kConverged);
  ASSERT_EQ(b.status, SolveStatus::kConverged);
  EXPECT_EQ(a.inputs.size(), 30u);
  EXPECT_EQ(a.states.size(), 31u);
  EXPECT_LT(MaxInputDifference(a, b), 1e-4);
}

TEST_F(MpcControllerTest, InvalidOptionsThrow) {
  MpcOptions o = Options();
  o.tracking.slack_l2 = 0;
  EXPECT_THROW(Make(MpcBackend::kSqp, {}, o), std::invalid_argument);
  o = Options();
  o.sqp.max_iterations = 0;
  EXPECT_THROW(Make(MpcBackend::kSqp, {}, o), std::invalid_argument);
}

}  // namespace
}  // namespace dtmr::mpc
