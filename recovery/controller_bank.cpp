#include "recovery/controller_bank.hpp"

#include "common/throw.hpp"
#include "mpc/brake_controller.hpp"
#include "mpc/tracking_problem.hpp"
#include "sim/controller_factory.hpp"

namespace dtmr::recovery {

ControllerBank::ControllerBank(const sim::Scenario& scenario, int solve_threads)
    : limits_(scenario.robot),
      dt_(scenario.dt),
      horizon_steps_(scenario.HorizonSteps()),
      reference_speed_(scenario.reference.speed()),
      pool_(solve_threads) {
  names_ = sim::LibraryControllerNames(scenario);
  for (const auto& n : names_) controllers_.push_back(sim::MakeController(scenario, n));
  stop_ = Find(sim::kStopController);
  DTMR_THROW_UNLESS(stop_ == size() - 1, "the stop must be the library's last controller");
  num_controllers_ = static_cast<int>(scenario.controllers.size());
  for (int h = num_controllers_; h < stop_; ++h)
    backup_holds_.push_back(sim::MakeController(scenario, names_[h]));
  last_solved_.assign(controllers_.size(), -2);
  hold_anchor_.assign(controllers_.size(), 0.0);
}

ControllerBank::~ControllerBank() = default;

int ControllerBank::Find(const std::string& name) const {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

mpc::Plan ControllerBank::Solve(int c, int period, const mpc::State& observed,
                                double reference_time) {
  mpc::Plan plan;
  SolveInto(c, period, observed, reference_time, &plan);
  return plan;
}

void ControllerBank::SolveInto(int c, int period, const mpc::State& observed, double reference_time,
                               mpc::Plan* plan) {
  DTMR_THROW_UNLESS(c >= 0 && c < size(), "controller index " << c << " out of range");
  mpc::Controller& controller = *controllers_[c];
  const bool starts = last_solved_[c] != period - 1;
  if (starts) {
    controller.Reset();
    controller.NotifyApplied(last_applied_);
  }
  last_solved_[c] = period;
  if (IsHold(c)) {
    if (starts) hold_anchor_[c] = HoldAnchor(reference_time, last_applied_[0]);
    reference_time = hold_anchor_[c];
  }
  // The stop brakes from the input it was last notified of, which is last_applied_ (notified
  // above when it starts, and by NotifyApplied while it keeps solving): its plan, in place.
  if (c == stop_) {
    StopPlanInto(observed, last_applied_, plan);
    return;
  }
  controller.SolveInto(observed, reference_time, plan);
}

void ControllerBank::SolveEach(std::span<const int> controllers, int period,
                               const mpc::State& observed, double reference_time,
                               mpc::Plan* plans) {
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    const int c = controllers[i];
    DTMR_THROW_UNLESS(c >= 0 && c < size(), "controller index " << c << " out of range");
    for (std::size_t j = 0; j < i; ++j) {
      DTMR_THROW_UNLESS(controllers[j] != c, "controller " << c << " solved twice at once");
    }
  }
  pool_.Run(static_cast<int>(controllers.size()),
            [&](int i) { SolveInto(controllers[i], period, observed, reference_time, &plans[i]); });
}

mpc::Plan ControllerBank::StopPlanFrom(const mpc::State& start, const mpc::Input& previous) const {
  mpc::Plan plan;
  StopPlanInto(start, previous, &plan);
  return plan;
}

void ControllerBank::StopPlanInto(const mpc::State& start, const mpc::Input& previous,
                                  mpc::Plan* plan) const {
  // mpc::BrakeController::Solve with the bank's stop (the robot's limits, the nominal model, the
  // scenario's horizon and period), its braking inputs (BrakingInputs) computed in place.
  plan->status = mpc::SolveStatus::kConverged;
  plan->cost = 0.0;
  plan->iterations = 0;
  plan->solve_seconds = 0.0;
  plan->inputs.resize(horizon_steps_);
  mpc::Input u = previous;
  for (int k = 0; k < horizon_steps_; ++k) {
    u = limits_.Clamp(mpc::Input::Zero(), u, dt_);  // the admissible input nearest to rest
    plan->inputs[k] = u;
  }
  mpc::BrakeController::Rollout(controllers_[stop_]->model(), start, plan->inputs, dt_,
                                &plan->states);
}

mpc::Plan ControllerBank::HoldPlanFrom(int h, const mpc::State& start, const mpc::Input& previous,
                                       double reference_time) {
  DTMR_THROW_UNLESS(IsHold(h), "controller " << h << " is no hold");
  mpc::Controller& hold = *backup_holds_[h - num_controllers_];
  hold.Reset();
  hold.NotifyApplied(previous);
  return hold.Solve(start, HoldAnchor(reference_time, previous[0]));
}

double ControllerBank::HoldAnchor(double reference_time, double speed) const {
  if (!(limits_.a_max > 0) || !(reference_speed_ > 0)) return reference_time;
  return reference_time + speed * speed / (2 * limits_.a_max) / reference_speed_;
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
