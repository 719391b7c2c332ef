#include "recovery/controller_bank.hpp"

#include "common/throw.hpp"
#include "mpc/brake_controller.hpp"
#include "mpc/tracking_problem.hpp"
#include "sim/controller_factory.hpp"

namespace dtmr::recovery {

ControllerBank::ControllerBank(const sim::Scenario& scenario)
    : limits_(scenario.robot), dt_(scenario.dt), horizon_steps_(scenario.HorizonSteps()) {
  names_ = sim::LibraryControllerNames(scenario);
  for (const auto& n : names_) controllers_.push_back(sim::MakeController(scenario, n));
  stop_ = Find(sim::kStopController);
  DTMR_THROW_UNLESS(stop_ == size() - 1, "the stop must be the library's last controller");
  last_solved_.assign(controllers_.size(), -2);
}

int ControllerBank::Find(const std::string& name) const {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

mpc::Plan ControllerBank::Solve(int c, int period, const mpc::State& observed,
                                double reference_time) {
  DTMR_THROW_UNLESS(c >= 0 && c < size(), "controller index " << c << " out of range");
  mpc::Controller& controller = *controllers_[c];
  if (last_solved_[c] != period - 1) {
    controller.Reset();
    controller.NotifyApplied(last_applied_);
  }
  last_solved_[c] = period;
  return controller.Solve(observed, reference_time);
}

mpc::Plan ControllerBank::StopPlanFrom(const mpc::State& start, const mpc::Input& previous) const {
  mpc::Plan plan;
  plan.status = mpc::SolveStatus::kConverged;
  plan.inputs = mpc::BrakeController::BrakingInputs(limits_, previous, horizon_steps_, dt_);
  plan.states.resize(horizon_steps_ + 1);
  plan.states[0] = start;
  const mpc::FailureModel& model = controllers_[stop_]->model();
  for (int k = 0; k < horizon_steps_; ++k) {
    plan.states[k + 1] = mpc::DiscreteNext(model, plan.states[k], plan.inputs[k], dt_);
  }
  return plan;
}

void ControllerBank::NotifyApplied(int period, const mpc::Input& applied) {
  last_applied_ = applied;
  for (std::size_t c = 0; c < controllers_.size(); ++c) {
    if (last_solved_[c] == period) controllers_[c]->NotifyApplied(applied);
  }
}

void ControllerBank::Reset() {
  for (auto& c : controllers_) c->Reset();
  last_solved_.assign(controllers_.size(), -2);
  last_applied_ = mpc::Input::Zero();
}

}  // namespace dtmr::recovery
