// A user's program against the installed dtmr: load a scenario, run the nominal controller.
#include <dtmr/sim/controller_factory.hpp>
#include <dtmr/sim/runner.hpp>
#include <dtmr/sim/scenario.hpp>
#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const auto scenario = dtmr::sim::LoadScenario(argv[1]);
  auto controller = dtmr::sim::MakeController(scenario, scenario.nominal_controller);
  dtmr::sim::FixedControllerPolicy policy(*controller, scenario.reference);
  const auto result = dtmr::sim::RunEpisode(scenario, policy, {});
  std::cout << "reached_goal=" << result.reached_goal << " collided=" << result.collided << "\n";
  return 0;
}
