#pragma once
// The unicycle and its failure models.
//
// A failure is a transform of the plant; every failure type of the toolkit composes into one
// canonical effective model, so that the simulator, the MPCs (which plan with the model of the
// failure they were built for) and the reachability stage share one definition:
//
//   v_e     = traction * v
//   omega_e = steering * omega * (1 - speed_loss * v) + yaw_drift
//   x'      = v_e cos(theta) + wind_x
//   y'      = v_e sin(theta) + wind_y
//   theta'  = omega_e
//
// The commanded inputs (v, omega) are bounded by the robot's limits; the effective ones may be
// smaller (steering loss) or biased (ice spin, wind).
#include <array>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/angle.hpp"

namespace dtmr::mpc {

using State = Eigen::Vector3d;  // x [m], y [m], theta [rad]
using Input = Eigen::Vector2d;  // v [m/s], omega [rad/s]

struct RobotLimits {
  double radius = 0.3;     // footprint radius [m]
  double v_max = 1.0;      // commanded speed in [0, v_max] [m/s]
  double omega_max = 1.0;  // commanded turn rate in [-omega_max, omega_max] [rad/s]
  // Acceleration limits on the commanded inputs: between consecutive control periods the held
  // input may change by at most a_max dt (speed) and alpha_max dt (turn rate). Infinity: none.
  double a_max = std::numeric_limits<double>::infinity();      // [m/s^2]
  double alpha_max = std::numeric_limits<double>::infinity();  // [rad/s^2]
  bool HasAccelerationLimits() const;
  // The admissible input nearest to u, per component: within the input box and, with
  // acceleration limits, within a_max dt / alpha_max dt of `previous` (the input held over the
  // previous period). The one definition of input admissibility (plant, stop, MPC warm starts).
  Input Clamp(const Input& u, const Input& previous, double dt) const;
  // The input box only (no previous input known).
  Input ClampToBox(const Input& u) const;
  // Whether u lies in the input box.
  bool InBox(const Input& u) const;
  // Makes a sequence of inputs admissible in place, as the plant would apply them: u_0 clamped
  // against `previous` (nullptr: the box only), each u_k against the admissible u_{k-1}. Clamp
  // is idempotent, so a sequence that already is admissible stays bitwise unchanged.
  void ClampSequence(const Input* previous, double dt, Input* inputs, int count) const;
};

// One primitive transform, as written in a scenario.
struct FailureTransform {
  enum class Type { kSteeringLoss, kSpeedSteeringLoss, kIce, kWind };
  Type type = Type::kSteeringLoss;
  double fraction = 0.0;   // kSteeringLoss: omega_e = (1 - fraction) omega, fraction in [0, 1)
  double gain = 0.0;       // kSpeedSteeringLoss: omega_e = omega (1 - gain v), gain v_max < 1
  double spin_rate = 0.0;  // kIce: yaw drift [rad/s]
  double traction = 1.0;   // kIce: v_e = traction v, traction in (0, 1]
  double wind_x = 0.0;     // kWind: position drift [m/s]
  double wind_y = 0.0;
};

// The canonical effective model (the composition of zero or more transforms).
class FailureModel {
 public:
  FailureModel() = default;  // nominal
  // Composes transforms in order. Throws std::invalid_argument for parameters out of range, or
  // for two speed-dependent steering losses (their product leaves the canonical form).
  static FailureModel Compose(const std::vector<FailureTransform>& transforms);

  double traction() const { return traction_; }
  double steering() const { return steering_; }
  double speed_loss() const { return speed_loss_; }
  double yaw_drift() const { return yaw_drift_; }
  double wind_x() const { return wind_x_; }
  double wind_y() const { return wind_y_; }
  bool IsNominal() const;

  // Effective inputs for commanded ones.
  double EffectiveSpeed(const Input& u) const { return traction_ * u[0]; }
  double EffectiveTurnRate(const Input& u) const {
    return steering_ * u[1] * (1.0 - speed_loss_ * u[0]) + yaw_drift_;
  }

  // Continuous dynamics x' = f(x, u) and its Jacobians.
  State Derivative(const State& x, const Input& u) const;
  // Whether the model moves a robot at rest (its position derivative at zero input is not zero:
  // a wind; ice only turns it): under it rest is no fixed point.
  bool Drifts() const;
  Eigen::Matrix3d JacobianState(const State& x, const Input& u) const;
  Eigen::Matrix<double, 3, 2> JacobianInput(const State& x, const Input& u) const;

  // One RK4 step of length h with the input held constant.
  State Rk4Step(const State& x, const Input& u, double h) const;
  // Integrates over dt with `substeps` RK4 steps (input held).
  State Integrate(const State& x, const Input& u, double dt, int substeps) const;

 private:
  double traction_ = 1.0, steering_ = 1.0, speed_loss_ = 0.0, yaw_drift_ = 0.0;
  double wind_x_ = 0.0, wind_y_ = 0.0;
};

// Wraps an angle into (-pi, pi]: the one definition in common/angle.hpp.
using dtmr::WrapAngle;

}  // namespace dtmr::mpc
