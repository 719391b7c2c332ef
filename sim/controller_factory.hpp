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

// The controller keeps a reference to `scenario.reference`: the scenario must outlive it (the
// overloads for a temporary scenario are deleted).
std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario,
                                                const ControllerSpec& spec);
// By name; throws InputError listing the known controllers if absent.
std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario, const std::string& name);
std::unique_ptr<mpc::Controller> MakeController(Scenario&&, const ControllerSpec&) = delete;
std::unique_ptr<mpc::Controller> MakeController(Scenario&&, const std::string&) = delete;

}  // namespace dtmr::sim
