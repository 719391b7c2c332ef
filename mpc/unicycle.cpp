#include "mpc/unicycle.hpp"

#include <algorithm>
#include <cmath>

#include "common/throw.hpp"

namespace dtmr::mpc {

bool RobotLimits::HasAccelerationLimits() const {
  return std::isfinite(a_max) || std::isfinite(alpha_max);
}

Input RobotLimits::Clamp(const Input& u, const Input& previous, double dt) const {
  double v = std::clamp(u[0], 0.0, v_max);
  double w = std::clamp(u[1], -omega_max, omega_max);
  if (std::isfinite(a_max)) v = std::clamp(v, previous[0] - a_max * dt, previous[0] + a_max * dt);
  if (std::isfinite(alpha_max)) {
    w = std::clamp(w, previous[1] - alpha_max * dt, previous[1] + alpha_max * dt);
  }
  // The previous input is itself admissible, so the rate window meets the box; the second box
  // clamp only removes round-off at its edges.
  return Input(std::clamp(v, 0.0, v_max), std::clamp(w, -omega_max, omega_max));
}

Input RobotLimits::ClampToBox(const Input& u) const {
  return Input(std::clamp(u[0], 0.0, v_max), std::clamp(u[1], -omega_max, omega_max));
}

bool RobotLimits::InBox(const Input& u) const {
  return u[0] >= 0.0 && u[0] <= v_max && std::abs(u[1]) <= omega_max;
}

void RobotLimits::ClampSequence(const Input* previous, double dt, Input* inputs, int count) const {
  for (int k = 0; k < count; ++k) {
    const Input* before = k == 0 ? previous : &inputs[k - 1];
    inputs[k] = before == nullptr ? ClampToBox(inputs[k]) : Clamp(inputs[k], *before, dt);
  }
}

FailureModel FailureModel::Compose(const std::vector<FailureTransform>& transforms) {
  FailureModel m;
  bool has_speed_loss = false;
  for (const auto& t : transforms) {
    switch (t.type) {
      case FailureTransform::Type::kSteeringLoss:
        DTMR_THROW_UNLESS(t.fraction >= 0.0 && t.fraction < 1.0,
                          "steering loss fraction must be in [0, 1), got " << t.fraction);
        m.steering_ *= 1.0 - t.fraction;
        break;
      case FailureTransform::Type::kSpeedSteeringLoss:
        DTMR_THROW_UNLESS(t.gain >= 0.0, "speed steering-loss gain must be >= 0, got " << t.gain);
        DTMR_THROW_UNLESS(!has_speed_loss,
                          "at most one speed-dependent steering loss can be composed");
        has_speed_loss = true;
        m.speed_loss_ = t.gain;
        break;
      case FailureTransform::Type::kIce:
        DTMR_THROW_UNLESS(t.traction > 0.0 && t.traction <= 1.0,
                          "ice traction must be in (0, 1], got " << t.traction);
        DTMR_THROW_UNLESS(std::isfinite(t.spin_rate), "ice spin rate must be finite");
        m.traction_ *= t.traction;
        m.yaw_drift_ += t.spin_rate;
        break;
      case FailureTransform::Type::kWind:
        DTMR_THROW_UNLESS(std::isfinite(t.wind_x) && std::isfinite(t.wind_y),
                          "wind must be finite");
        m.wind_x_ += t.wind_x;
        m.wind_y_ += t.wind_y;
        break;
    }
  }
  return m;
}

bool FailureModel::IsNominal() const {
  return traction_ == 1.0 && steering_ == 1.0 && speed_loss_ == 0.0 && yaw_drift_ == 0.0 &&
         wind_x_ == 0.0 && wind_y_ == 0.0;
}

bool FailureModel::Drifts() const {
  const State at_rest = Derivative(State::Zero(), Input::Zero());
  return at_rest[0] != 0 || at_rest[1] != 0;
}

State FailureModel::Derivative(const State& x, const Input& u) const {
  const double v = EffectiveSpeed(u);
  return State(v * std::cos(x[2]) + wind_x_, v * std::sin(x[2]) + wind_y_, EffectiveTurnRate(u));
}

Eigen::Matrix3d FailureModel::JacobianState(const State& x, const Input& u) const {
  const double v = EffectiveSpeed(u);
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  a(0, 2) = -v * std::sin(x[2]);
  a(1, 2) = v * std::cos(x[2]);
  return a;
}

Eigen::Matrix<double, 3, 2> FailureModel::JacobianInput(const State& x, const Input& u) const {
  Eigen::Matrix<double, 3, 2> b = Eigen::Matrix<double, 3, 2>::Zero();
  b(0, 0) = traction_ * std::cos(x[2]);
  b(1, 0) = traction_ * std::sin(x[2]);
  b(2, 0) = -steering_ * u[1] * speed_loss_;
  b(2, 1) = steering_ * (1.0 - speed_loss_ * u[0]);
  return b;
}

State FailureModel::Rk4Step(const State& x, const Input& u, double h) const {
  const State k1 = Derivative(x, u);
  const State k2 = Derivative(x + 0.5 * h * k1, u);
  const State k3 = Derivative(x + 0.5 * h * k2, u);
  const State k4 = Derivative(x + h * k3, u);
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

State FailureModel::Integrate(const State& x, const Input& u, double dt, int substeps) const {
  DTMR_THROW_UNLESS(substeps >= 1 && dt > 0,
                    "need dt > 0 and substeps >= 1, got dt=" << dt << " substeps=" << substeps);
  State s = x;
  const double h = dt / substeps;
  for (int i = 0; i < substeps; ++i) s = Rk4Step(s, u, h);
  return s;
}

}  // namespace dtmr::mpc
