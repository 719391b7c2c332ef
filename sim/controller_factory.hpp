#pragma once
// Builds the controllers named in a scenario (`controllers:`), each with the model of the failure
// it is tuned for, its parameters and its back end. Unknown parameters are InputErrors with the
// scenario file and line.
#include <memory>
#include <string>
#include <vector>

#include "mpc/controller.hpp"
#include "sim/scenario.hpp"

namespace dtmr::sim {

// The built-in fail-safe stop (mpc::BrakeController, planning with the nominal model): part of
// every controller library, so that a stopped robot has a plan, evidence and deviation bounds like
// any other. No scenario controller may take this name.
inline constexpr const char* kStopController = "stop";

// The run-time controller library: the scenario's controllers in file order, then the stop.
std::vector<std::string> LibraryControllerNames(const Scenario& scenario);

std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario,
                                                const ControllerSpec& spec);
// By name (kStopController included); throws InputError listing the known controllers if absent.
std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario, const std::string& name);

}  // namespace dtmr::sim
