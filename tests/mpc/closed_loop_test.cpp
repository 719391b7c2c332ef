// Closed loop of the NMPC on the paper's scenario, through the simulator (noise, RK4 plant,
// continuous collision check).
#include <cmath>
#include <cstdint>
#include <cstdio>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "mpc/mpc_controller.hpp"
#include "sim/controller_factory.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::sim {
namespace {

const std::string kPaperSim = std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml";

struct EpisodeRun {
  EpisodeResult result;
  double max_rollout_gap = 0;  // predicted x_p(1) vs the controller model's own step
};

EpisodeRun RunController(const Scenario& s, const std::string& controller,
                         const std::string& failure, std::uint64_t seed = 7) {
  auto c = MakeController(s, controller);
  FixedControllerPolicy policy(*c, s.reference, "none");
  EpisodeOptions o;
  o.failure = failure;
  o.onset = s.failure_onset;
  o.seed = seed;
  EpisodeRun run{RunEpisode(s, policy, o)};
  for (const StepRecord& r : run.result.steps) {
    if (r.predicted.size() < 2) continue;
    // The plan's predictions are the rollout of its inputs under the controller's model.
    const mpc::State next = c->model().Integrate(r.predicted[0], r.input, s.dt, 100);
    run.max_rollout_gap = std::max(run.max_rollout_gap, (next - r.predicted[1]).norm());
  }
  std::printf(
      "%s under %s: goal %d at %.1f s, collided %d, min clearance %.3f m, mean tracking "
      "error %.3f m, mean path error %.3f m, unusable plans %d\n",
      controller.c_str(), failure.c_str(), run.result.reached_goal, run.result.time_to_goal,
      run.result.collided, run.result.min_clearance, run.result.mean_tracking_error,
      run.result.mean_path_error, run.result.unusable_plans);
  return run;
}

TEST(ClosedLoopTest, NominalMpcReachesTheGoalOnPaperSim) {
  const Scenario s = LoadScenario(kPaperSim);
  ASSERT_EQ(s.FindController(s.nominal_controller)->type, ControllerType::kMpc);
  const EpisodeRun run = RunController(s, s.nominal_controller, "nominal");
  EXPECT_TRUE(run.result.reached_goal);
  EXPECT_FALSE(run.result.collided);
  EXPECT_GT(run.result.min_clearance, 0.0);
  EXPECT_EQ(run.result.unusable_plans, 0);
  EXPECT_LT(run.result.mean_path_error, 0.1);
  // The tracking error is to the time-indexed reference, which does not wait: a robot that starts
  // at rest and accelerates at a_max to the reference speed v falls v^2 / (2 a_max) behind it for
  // good (1.8 m on paper_sim), and slows further in the bends.
  const double v_ref = s.reference.At(0.0).v;
  EXPECT_LT(run.result.mean_tracking_error, v_ref * v_ref / (2 * s.robot.a_max) + 0.3);
  // The plant applies the commanded input (inside the limits) and the predictions are the
  // model rollout of the plan's inputs. The applied input may differ from plan.inputs[0] only
  // where the plant clamps, which it never needs to here.
  for (const StepRecord& r : run.result.steps) {
    EXPECT_GE(r.input[0], 0.0);
    EXPECT_LE(r.input[0], s.robot.v_max);
    EXPECT_LE(std::abs(r.input[1]), s.robot.omega_max);
  }
  EXPECT_LT(run.max_rollout_gap, 1e-9);
}

TEST(ClosedLoopTest, MatchedControllersTrackBetterThanTheNominalOne) {
  const Scenario s = LoadScenario(kPaperSim);
  for (const auto& [controller, failure] :
       std::vector<std::pair<std::string, std::string>>{{"c1", "f1"}, {"c2", "f2"}, {"c4", "f4"}}) {
    const EpisodeRun matched = RunController(s, controller, failure);
    const EpisodeRun nominal = RunController(s, s.nominal_controller, failure);
    EXPECT_TRUE(matched.result.reached_goal) << controller;
    EXPECT_FALSE(matched.result.collided) << controller;
    EXPECT_LT(matched.result.mean_path_error, nominal.result.mean_path_error) << controller;
  }
}

// On a narrowed copy of the map (tests/mpc/data/narrow_sim.yaml) running wide is fatal: the
// nominal NMPC, which does not model the wind, is pushed into the pillar at the first bend; the
// wind-matched one reaches the goal. (scenarios/paper_sim.yaml shows the same effect for its own
// failures; tests/sim/runner_test.cpp checks its designed one, f1.)
TEST(ClosedLoopTest, MatchedControllerReachesTheGoalWhereTheNominalOneCollides) {
  const Scenario s = LoadScenario(std::string(DTMR_SOURCE_DIR) + "/tests/mpc/data/narrow_sim.yaml");
  for (std::uint64_t seed : {1, 2, 3}) {
    const EpisodeRun nominal = RunController(s, "c0", "f4", seed);
    const EpisodeRun matched = RunController(s, "c4", "f4", seed);
    EXPECT_TRUE(nominal.result.collided) << seed;
    EXPECT_FALSE(nominal.result.reached_goal) << seed;
    EXPECT_TRUE(matched.result.reached_goal) << seed;
    EXPECT_FALSE(matched.result.collided) << seed;
  }
  const EpisodeRun nominal = RunController(s, "c0", "nominal");
  EXPECT_TRUE(nominal.result.reached_goal);
  EXPECT_FALSE(nominal.result.collided);
}

// On the final approach under the wind, most of c4's horizon lies beyond the path's end, where a
// robot held at the goal must face into the wind. With the path's heading weight kept there
// (east, across the wind) the SQP oscillated between the two and stopped at its iteration limit
// in 24 of the last 25 periods, plans the recovery loop never deploys (dt-only then never
// reached the goal under f4); the heading weight at the goal (q_theta_at_goal) of a controller
// whose model drifts frees it.
TEST(ClosedLoopTest, WindControllerConvergesOnTheFinalApproach) {
  const Scenario s = LoadScenario(kPaperSim);
  auto late_iteration_limits = [&](const ControllerSpec& spec, std::uint64_t seed) {
    auto c = MakeController(s, spec);
    FixedControllerPolicy policy(*c, s.reference, "none");
    EpisodeOptions o;
    o.failure = "f4";
    o.onset = s.failure_onset;
    o.seed = seed;
    const EpisodeResult r = RunEpisode(s, policy, o);
    EXPECT_TRUE(r.reached_goal) << seed;
    int n = 0;
    for (const StepRecord& step : r.steps) {
      const double to_goal = std::hypot(step.state[0] - s.goal->x, step.state[1] - s.goal->y);
      if (to_goal < 4.0 && step.status == mpc::SolveStatus::kMaxIterations) ++n;
    }
    return n;
  };
  ControllerSpec path_heading = *s.FindController("c4");
  path_heading.params["q_theta_at_goal"] = path_heading.params.at("q_theta");
  for (std::uint64_t seed : {1, 2}) {
    EXPECT_EQ(late_iteration_limits(*s.FindController("c4"), seed), 0) << seed;
    EXPECT_GT(late_iteration_limits(path_heading, seed), 10) << seed;
  }
}

// The same closed loop (same seed, so the same noise) with the SQP, its RTI mode and Ipopt: the
// trajectories agree, since the back ends solve the same problems.
TEST(ClosedLoopTest, BackEndsGiveTheSameClosedLoop) {
  const Scenario s = LoadScenario(kPaperSim);
  std::vector<std::vector<mpc::State>> paths;
  for (const auto& [backend, rti] :
       std::vector<std::pair<mpc::MpcBackend, double>>{{mpc::MpcBackend::kSqp, 0.0},
                                                       {mpc::MpcBackend::kIpopt, 0.0},
                                                       {mpc::MpcBackend::kSqp, 1.0}}) {
    ControllerSpec spec = *s.FindController("c2");
    spec.backend = backend;
    if (rti > 0) spec.params["rti"] = rti;
    auto c = MakeController(s, spec);
    FixedControllerPolicy policy(*c, s.reference, "none");
    EpisodeOptions o;
    o.failure = "f2";
    o.onset = s.failure_onset;
    o.duration = 12.0;  // through the first bend
    o.seed = 3;
    const EpisodeResult r = RunEpisode(s, policy, o);
    EXPECT_FALSE(r.collided) << ToString(backend);
    EXPECT_EQ(r.unusable_plans, 0) << ToString(backend);
    std::vector<mpc::State> path;
    for (const StepRecord& step : r.steps) path.push_back(step.state);
    paths.push_back(path);
  }
  for (std::size_t i = 1; i < paths.size(); ++i) {
    ASSERT_EQ(paths[i].size(), paths[0].size());
    double gap = 0;
    for (std::size_t k = 0; k < paths[0].size(); ++k) {
      gap = std::max(gap, (paths[i][k].head<2>() - paths[0][k].head<2>()).norm());
    }
    // Ipopt: the solvers' tolerances, amplified by the closed loop over 120 periods with the
    // acceleration limits active in the bend (3.6e-4 m measured since the SQP solves its QPs to
    // the SQP's own tolerance, 2.4e-5 m before; per-period inputs agree within 3e-5); RTI: one QP
    // per period lags the converged SQP (4.1e-3 m measured). Both far below the tubes (cm).
    EXPECT_LT(gap, i == 1 ? 1e-3 : 1e-2) << "back end " << i;
    std::printf("closed-loop position gap to the SQP: %s %.2e m\n", i == 1 ? "ipopt" : "rti", gap);
  }
}

TEST(ControllerFactoryTest, MpcParamsAreCheckedWithFileAndLine) {
  Scenario s = LoadScenario(kPaperSim);
  ControllerSpec spec = *s.FindController("c2");
  spec.params["q_poss"] = 1.0;
  spec.param_lines["q_poss"] = 42;
  try {
    MakeController(s, spec);
    FAIL() << "unknown parameter accepted";
  } catch (const dtmr::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("q_poss"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("42"), std::string::npos) << e.what();
  }
  spec = *s.FindController("c2");
  spec.params["r_v"] = -1.0;
  EXPECT_THROW(MakeController(s, spec), dtmr::InputError);
  spec = *s.FindController("c2");
  spec.params["rti"] = 2.0;
  EXPECT_THROW(MakeController(s, spec), dtmr::InputError);
  spec = *s.FindController("c2");
  spec.backend = mpc::MpcBackend::kIpopt;
  spec.params["rti"] = 1.0;  // RTI is an SQP mode
  EXPECT_THROW(MakeController(s, spec), dtmr::InputError);
  spec = *s.FindController("c2");
  spec.backend = mpc::MpcBackend::kIpopt;
  spec.params["max_iterations"] = 50;
  auto c = MakeController(s, spec);
  auto* m = dynamic_cast<mpc::MpcController*>(c.get());
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->options().backend, mpc::MpcBackend::kIpopt);
  EXPECT_EQ(m->options().ipopt.max_iterations, 50);
  EXPECT_EQ(m->options().horizon_steps, 50);
}

}  // namespace
}  // namespace dtmr::sim
