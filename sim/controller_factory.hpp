#pragma once
// Builds the controllers named in a scenario (`controllers:`), each with the model of the failure
// it is tuned for, its parameters and its back end. Unknown parameters are InputErrors with the
// scenario file and line.
#include <memory>
#include <string>
#include <vector>

#include "mpc/controller.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::sim {

// The built-in fail-safe stop (mpc::BrakeController, planning with the nominal model): part of
// every controller library, so that a stopped robot has a plan, evidence and deviation bounds like
// any other. No scenario controller may take this name.
inline constexpr const char* kStopController = "stop";

// The run-time controller library: the scenario's controllers in file order, then the holds of
// `recovery.holds` (HoldControllerName), then the stop.
std::vector<std::string> LibraryControllerNames(const Scenario& scenario);

// The failure a library controller plans with, by library name: "nominal" for the stop, the
// scenario controller's `model` otherwise (a hold's is its controller's); "" if there is none.
std::string PlanningModelName(const Scenario& scenario, const std::string& library_name);

// The stop's plan at step k of `episode`, rolled out in `model` (mpc::BrakeController::Rollout):
// its braking inputs from the input applied over step k - 1 (from rest at step 0), from the state
// its logged plan starts at, into `states`. In the stop's own nominal model it is the logged plan,
// bit for bit (where the step's controller is the stop); in a failure's, the centre of the stop's
// tube under that failure (docs/recovery.md, "The stop under each failure").
void StopPlanUnder(const Scenario& scenario, const EpisodeResult& episode, std::size_t k,
                   const mpc::FailureModel& model, std::vector<mpc::State>* states);

// The controller keeps a reference to `scenario.reference`: the scenario must outlive it (the
// overloads for a temporary scenario are deleted).
std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario,
                                                const ControllerSpec& spec);
// By name (kStopController and the holds included); throws InputError listing the known
// controllers if absent.
std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario, const std::string& name);
std::unique_ptr<mpc::Controller> MakeController(Scenario&&, const ControllerSpec&) = delete;
std::unique_ptr<mpc::Controller> MakeController(Scenario&&, const std::string&) = delete;

}  // namespace dtmr::sim
