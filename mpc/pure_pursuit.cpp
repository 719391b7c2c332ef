#include "mpc/pure_pursuit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/throw.hpp"

namespace dtmr::mpc {

const char* ToString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged:
      return "converged";
    case SolveStatus::kMaxIterations:
      return "max_iterations";
    case SolveStatus::kInfeasibleSoft:
      return "infeasible_soft";
    case SolveStatus::kNumericalFailure:
      return "numerical_failure";
  }
  return "unknown";
}

bool PurePursuitOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(lookahead > 0)) return fail("lookahead must be > 0");
  if (!(speed > 0)) return fail("speed must be > 0");
  if (!(min_speed >= 0 && min_speed <= speed)) return fail("min_speed must be in [0, speed]");
  if (!(curvature_slowdown >= 0)) return fail("curvature_slowdown must be >= 0");
  if (horizon_steps < 1) return fail("horizon_steps must be >= 1");
  if (!(dt > 0)) return fail("dt must be > 0");
  return true;
}

PurePursuit::PurePursuit(std::string name, const Reference& reference, const RobotLimits& limits,
                         FailureModel model, PurePursuitOptions options)
    : name_(std::move(name)),
      reference_(reference),
      limits_(limits),
      model_(model),
      options_(options) {
  std::string why;
  DTMR_THROW_UNLESS(options_.IsValid(&why), "invalid pure-pursuit options: " << why);
}

Input PurePursuit::Law(const State& x, double* progress) const {
  const geometry::Point2 p{x[0], x[1]};
  const double L = options_.lookahead;
  *progress = std::max(*progress, reference_.Project(p, *progress - 0.25, *progress + 2.0 * L));
  const double target_s = *progress + L;
  const bool at_end = !reference_.closed() && *progress >= reference_.length() - 1e-6;
  const geometry::Point2 target = reference_.PointAt(target_s);
  const double dx = target.x - x[0], dy = target.y - x[1];
  const double dist = std::hypot(dx, dy);
  if (at_end || dist < 1e-9) return Input(0.0, 0.0);
  const double alpha = WrapAngle(std::atan2(dy, dx) - x[2]);
  const double kappa = 2.0 * std::sin(alpha) / std::max(dist, 1e-6);
  double v = std::min(options_.speed, limits_.v_max) /
             (1.0 + options_.curvature_slowdown * std::abs(kappa));
  v = std::max(v, options_.min_speed);
  // Slow down towards the end of an open path.
  if (!reference_.closed()) v = std::min(v, std::max(0.0, reference_.length() - *progress) + 0.1);
  // The law asks for the turn rate that yields curvature kappa on the controller's own model.
  const double gain = model_.steering() * (1.0 - model_.speed_loss() * v);
  double omega = (kappa * model_.traction() * v - model_.yaw_drift()) / std::max(gain, 1e-3);
  omega = std::clamp(omega, -limits_.omega_max, limits_.omega_max);
  return Input(std::clamp(v, 0.0, limits_.v_max), omega);
}

void PurePursuit::NotifyApplied(const Input& applied) {
  DTMR_THROW_UNLESS(applied.allFinite() && limits_.InBox(applied),
                    "applied input (" << applied[0] << ", " << applied[1]
                                      << ") must be finite and inside the input box");
  previous_input_ = applied;
  has_previous_input_ = true;
}

Plan PurePursuit::Solve(const State& observed, double /*t*/) {
  const auto start = std::chrono::steady_clock::now();
  Plan plan;
  plan.states.push_back(observed);
  double progress = progress_;
  const Input first = Law(observed, &progress);
  progress_ = progress;
  State x = observed;
  for (int k = 0; k < options_.horizon_steps; ++k) {
    const Input law = k == 0 ? first : Law(x, &progress);
    // The input as the plant applies it (acceleration limits against the one before).
    const Input* before = k > 0                 ? &plan.inputs.back()
                          : has_previous_input_ ? &previous_input_
                                                : nullptr;
    const Input u =
        before == nullptr ? limits_.ClampToBox(law) : limits_.Clamp(law, *before, options_.dt);
    plan.inputs.push_back(u);
    x = model_.Integrate(x, u, options_.dt, 4);
    plan.states.push_back(x);
  }
  previous_input_ = plan.inputs.front();
  has_previous_input_ = true;
  plan.status = SolveStatus::kConverged;
  plan.iterations = 1;
  plan.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return plan;
}

}  // namespace dtmr::mpc
