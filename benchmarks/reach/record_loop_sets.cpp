// Records the reachable sets that the recovery loop decides on paper_sim, for
// loop_sets_benchmark.cpp (which then needs nothing but reach/):
//
//   build/benchmarks/reach/reach_record_loop_sets benchmarks/reach/loop_sets.json
//
// As recovery_period_benchmark: a model trained at start-up (2 fit and 2 calibration episodes per
// failure, tree depth 12, min leaf 5; bounds in the axes frame, and once more with the same
// episodes' seeds in the plan-chord frame), the loop (axes model) with every trained
// failure made plausible (add_failures f1..f5, plausible_alpha 0.5), the plant under f2 from
// t = 2 s with seed 7, 200 periods. Beside the loop, a controller bank of its own plans every
// controller of the library (the stop included) from each observed state, with the loop's
// reference time; every 20th period each converged plan is written (all N + 1 states; the loop
// decides the first safety_horizon / dt pieces), together with the map, the footprint of each
// failure (radius and exact chord margin, as the loop builds them) and both bounds.json. A set is
// then (plan of c, bounds of (c, f), footprint of f) for every failure f the model knows: the
// loop's candidates under its plausible failures.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "reach/rational.hpp"
#include "reach/safe_set.hpp"
#include "recovery/controller_bank.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/training.hpp"
#include "recovery/training_episode.hpp"
#include "sim/plant.hpp"
#include "sim/reference_clock.hpp"
#include "sim/scenario.hpp"

using namespace dtmr;

namespace {

nlohmann::json Points(const geometry::Polygon2& p) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& q : p) out.push_back({q.x, q.y});
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: reach_record_loop_sets OUT.json\n";
    return 2;
  }
  const sim::Scenario scenario =
      sim::LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
  recovery::TrainingOptions o;
  o.episodes = 2;
  o.calibration_episodes = 2;
  o.tree.max_depth = 12;
  o.tree.min_samples_leaf = 5;
  o.bounds.frame = reach::TubeFrame::kPlanChord;
  const auto plan_chord = recovery::Train(scenario, o).bounds;
  o.bounds.frame = reach::TubeFrame::kAxes;
  auto trained = recovery::Train(scenario, o);
  const recovery::Model model(std::move(trained.tree), std::move(trained.samples),
                              std::move(trained.bounds), std::move(trained.plausible),
                              scenario.recovery.neighbors, scenario.recovery.deviation_steps,
                              trained.median_delta);
  const int steps =
      std::max(1, static_cast<int>(std::lround(scenario.recovery.safety_horizon / scenario.dt)));

  nlohmann::json out;
  out["scenario"] = "paper_sim";
  out["check_steps"] = steps;
  out["workspace"] = Points(scenario.map.workspace());
  out["obstacles"] = nlohmann::json::array();
  for (const auto& p : scenario.map.obstacles()) out["obstacles"].push_back(Points(p));
  out["bounds"] = {{"axes", nlohmann::json::parse(model.bounds().ToJson())},
                   {"plan-chord", nlohmann::json::parse(plan_chord.ToJson())}};
  for (const auto& label : model.tree().label_names()) {
    const mpc::FailureModel m = scenario.ModelOf(label);
    const auto motion =
        reach::ComputeMotionBounds(scenario.dt, scenario.robot.v_max, scenario.robot.omega_max,
                                   m.traction(), m.steering(), m.speed_loss(), m.yaw_drift());
    out["footprints"][label] = {{"radius", scenario.robot.radius},
                                {"chord_margin", reach::RationalString(motion.chord_margin)}};
  }
  out["plans"] = nlohmann::json::array();

  recovery::RecoveryOptions options;
  options.add_failures = {"f1", "f2", "f3", "f4", "f5"};
  options.plausible_alpha = 0.5;
  options.keep_decisions = false;
  recovery::RecoveryLoop loop(scenario, model, options);
  sim::Plant plant(scenario, scenario.ModelOf("f2"), 2.0, scenario.start, 7);
  recovery::ControllerBank bank(scenario);
  sim::ProgressTracker progress(scenario.reference);
  for (int period = 0; period < 200; ++period) {
    const mpc::State observed = plant.Observe();
    progress.Update({observed[0], observed[1]});
    for (int c = 0; c < bank.size(); ++c) {
      const mpc::Plan plan = bank.Solve(c, period, observed, progress.ReferenceTime());
      if (period % 20 != 0 || !recovery::IsDeployable(plan.status) ||
          static_cast<int>(plan.states.size()) <= steps)
        continue;
      nlohmann::json states = nlohmann::json::array();
      for (const auto& x : plan.states) states.push_back({x[0], x[1]});
      out["plans"].push_back(
          {{"period", period}, {"controller", bank.name(c)}, {"prediction", states}});
    }
    const sim::Action a = loop.Act(observed, plant.time());
    plant.Step(a.input);
    loop.NotifyApplied(plant.applied());
    bank.NotifyApplied(period, plant.applied());
  }
  WriteFileAtomically(argv[1], out.dump() + "\n");
  std::cerr << "wrote " << out["plans"].size() << " plans to " << argv[1] << "\n";
  return 0;
}
