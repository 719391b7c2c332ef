#pragma once
// The fail-safe stop as an ordinary controller: it brakes as hard as the robot's acceleration
// limits allow (speed to zero at a_max, turn rate to zero at alpha_max; at once without limits)
// and then holds still. Its plan is exact in its own model: the inputs are the braking sequence
// and the states their closed-form rollout (DiscreteNext), so a stopped or stopping robot has a
// prediction like any other, its deviations are evidence (drift under wind, spin under ice), and
// its reachable sets come from its own deviation bounds (pairs `stop x f`).
#include <span>
#include <string>
#include <vector>

#include "mpc/controller.hpp"

namespace dtmr::mpc {

class BrakeController final : public Controller {
 public:
  BrakeController(std::string name, const RobotLimits& limits, FailureModel model,
                  int horizon_steps, double dt);

  const std::string& name() const override { return name_; }
  const FailureModel& model() const override { return model_; }
  // Brakes from the input last notified (or from rest if none); `t` is not used.
  Plan Solve(const State& observed, double t) override;
  void Reset() override { previous_ = Input::Zero(); }
  void NotifyApplied(const Input& applied) override;

  // The braking inputs u(0..steps-1) from `previous` (the input held over the last period).
  static std::vector<Input> BrakingInputs(const RobotLimits& limits, const Input& previous,
                                          int steps, double dt);
  // The states of `inputs` applied from `start` in `model` (DiscreteNext), into `states`
  // (inputs.size() + 1 of them; its storage reused). The stop's inputs do not depend on the state
  // it meets, so its plan rolled out in a failure's model is where the stop takes the robot
  // under that failure, up to the noise: the centre of its tube under that failure
  // (docs/recovery.md, "The stop under each failure").
  static void Rollout(const FailureModel& model, const State& start, std::span<const Input> inputs,
                      double dt, std::vector<State>* states);

 private:
  std::string name_;
  RobotLimits limits_;
  FailureModel model_;
  int horizon_steps_;
  double dt_;
  Input previous_ = Input::Zero();
};

}  // namespace dtmr::mpc
