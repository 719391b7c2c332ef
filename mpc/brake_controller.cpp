#include "mpc/brake_controller.hpp"

#include "common/throw.hpp"
#include "mpc/tracking_problem.hpp"

namespace dtmr::mpc {

BrakeController::BrakeController(std::string name, const RobotLimits& limits, FailureModel model,
                                 int horizon_steps, double dt)
    : name_(std::move(name)),
      limits_(limits),
      model_(model),
      horizon_steps_(horizon_steps),
      dt_(dt) {
  DTMR_THROW_UNLESS(horizon_steps >= 1 && dt > 0,
                    "need horizon_steps >= 1 and dt > 0, got " << horizon_steps << ", " << dt);
}

void BrakeController::NotifyApplied(const Input& applied) {
  DTMR_THROW_UNLESS(applied.allFinite(), "applied input must be finite");
  previous_ = applied;
}

std::vector<Input> BrakeController::BrakingInputs(const RobotLimits& limits, const Input& previous,
                                                  int steps, double dt) {
  std::vector<Input> inputs;
  inputs.reserve(steps);
  Input u = previous;
  for (int k = 0; k < steps; ++k) {
    u = limits.Clamp(Input::Zero(), u, dt);  // the admissible input nearest to standing still
    inputs.push_back(u);
  }
  return inputs;
}

Plan BrakeController::Solve(const State& observed, double /*t*/) {
  Plan plan;
  plan.status = SolveStatus::kConverged;
  plan.inputs = BrakingInputs(limits_, previous_, horizon_steps_, dt_);
  Rollout(model_, observed, plan.inputs, dt_, &plan.states);
  return plan;
}

void BrakeController::Rollout(const FailureModel& model, const State& start,
                              std::span<const Input> inputs, double dt,
                              std::vector<State>* states) {
  states->resize(inputs.size() + 1);
  (*states)[0] = start;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    (*states)[k + 1] = DiscreteNext(model, (*states)[k], inputs[k], dt);
  }
}

}  // namespace dtmr::mpc
