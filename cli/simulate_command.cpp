// dtmr simulate.
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "sim/controller_factory.hpp"
#include "sim/episode_io.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::cli {
namespace {

struct SimulateOptions {
  std::string scenario, failure = "nominal", controller, out;
  std::uint64_t seed = 1;
  double onset = -1;  // <0: the scenario's failure_onset
  bool plans = false;
};

sim::EpisodeResult Simulate(const sim::Scenario& scenario, const std::string& controller_name,
                            const std::string& failure, std::uint64_t seed, double onset,
                            const std::string& label) {
  scenario.ModelOf(failure);  // validates the name before any work
  auto controller = sim::MakeController(scenario, controller_name);
  sim::FixedControllerPolicy policy(*controller, scenario.reference, "none");
  sim::EpisodeOptions options;
  options.failure = failure;
  options.seed = seed;
  options.onset = onset >= 0 ? onset : scenario.failure_onset;
  Progress progress(label);
  options.on_step = [&](double t) {
    std::ostringstream os;
    os << "t = " << t << " s";
    progress.Update(t, scenario.duration, os.str());
  };
  return sim::RunEpisode(scenario, policy, options);
}

void PrintSummary(const sim::EpisodeResult& r) {
  std::cout << r.controller << " under " << r.failure << ": "
            << (r.collided ? "COLLIDED at t = " + std::to_string(r.collision_time) + " s"
                : r.reached_goal
                    ? "reached the goal at t = " + std::to_string(r.time_to_goal) + " s"
                    : "did not reach the goal")
            << ", min clearance " << r.min_clearance << " m, mean path error " << r.mean_path_error
            << " m\n";
}

int RunSimulate(const SimulateOptions& o) {
  const sim::Scenario scenario = sim::LoadScenario(o.scenario);
  const std::string controller = o.controller.empty() ? scenario.nominal_controller : o.controller;
  const auto result = Simulate(scenario, controller, o.failure, o.seed, o.onset, "simulate");
  sim::WriteEpisode(o.out, scenario, result,
                    scenario.name + ": " + controller + " under " + o.failure, {o.plans});
  PrintSummary(result);
  std::cout << "wrote " << o.out << "/{trajectory.csv,summary.json,trajectory.svg"
            << (o.plans ? ",plans.csv" : "") << "}\n";
  return 0;
}

}  // namespace

void AddSimulateCommands(CLI::App& app, Context& context) {
  auto opts = std::make_shared<SimulateOptions>();
  CLI::App* sim = app.add_subcommand(
      "simulate", "Run one closed-loop episode with a fixed controller (no monitor)");
  sim->add_option("--scenario", opts->scenario, "Scenario YAML file")->required();
  sim->add_option("--failure", opts->failure, "Failure to inject (nominal or a key of failures:)");
  sim->add_option("--controller", opts->controller,
                  "Controller to deploy (default: the nominal one)");
  sim->add_option("--seed", opts->seed, "Episode seed (noise)");
  sim->add_option("--onset", opts->onset, "Failure onset time [s] (default: the scenario's)");
  sim->add_option("--out", opts->out, "Output directory")->required();
  sim->add_flag("--plans", opts->plans, "Also write plans.csv: every period's plan x_p(0..N)");
  sim->callback([opts, &context] { context.exit_code = RunSimulate(*opts); });
}

}  // namespace dtmr::cli
