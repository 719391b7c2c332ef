#pragma once
// Baseline path follower (pure pursuit with curvature-limited speed). It stays as a reference
// point for the MPCs and needs no solver. Its "plan" is the closed loop of the pursuit law rolled
// out on the controller's own model over the horizon, so its predictions are as meaningful as an
// MPC's for detection. Every planned input is admissible as the plant applies it
// (RobotLimits::Clamp from the input before it; u_0 from the previous input, which is the last
// NotifyApplied one, else its own last first input, else none after Reset: the box only), and the
// prediction is the rollout of those clamped inputs.
#include <string>

#include "mpc/controller.hpp"
#include "mpc/reference.hpp"

namespace dtmr::mpc {

struct PurePursuitOptions {
  double lookahead = 1.0;           // [m]
  double speed = 1.0;               // cruise speed [m/s] (capped by v_max)
  double min_speed = 0.2;           // speed floor in sharp turns [m/s]
  double curvature_slowdown = 0.5;  // v = speed / (1 + curvature_slowdown * |kappa|)
  int horizon_steps = 50;
  double dt = 0.1;
  bool IsValid(std::string* why) const;
};

class PurePursuit final : public Controller {
 public:
  PurePursuit(std::string name, const Reference& reference, const RobotLimits& limits,
              FailureModel model, PurePursuitOptions options);

  const std::string& name() const override { return name_; }
  const FailureModel& model() const override { return model_; }
  Plan Solve(const State& observed, double t) override;
  void Reset() override {
    progress_ = 0.0;
    has_previous_input_ = false;
  }
  void NotifyApplied(const Input& applied) override;

 private:
  Input Law(const State& x, double* progress) const;

  std::string name_;
  const Reference& reference_;
  RobotLimits limits_;
  FailureModel model_;
  PurePursuitOptions options_;
  double progress_ = 0.0;  // arc length reached so far (monotone)
  bool has_previous_input_ = false;
  Input previous_input_ = Input::Zero();
};

}  // namespace dtmr::mpc
