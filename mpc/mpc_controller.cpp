#include "mpc/mpc_controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/throw.hpp"

namespace dtmr::mpc {
namespace {

int ObstacleRows(const geometry::Map& map, int max_obstacles) {
  const int pieces = static_cast<int>(map.obstacle_parts().size() + map.workspace().size());
  return std::min(max_obstacles, pieces);
}

}  // namespace

bool MpcOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (horizon_steps < 1) return fail("horizon_steps must be >= 1");
  if (!(dt > 0 && std::isfinite(dt))) return fail("dt must be finite and > 0");
  if (!(slack_tolerance >= 0)) return fail("slack_tolerance must be >= 0");
  std::string sub;
  if (!tracking.IsValid(&sub)) return fail(sub);
  if (!sqp.IsValid(&sub)) return fail(sub);
  if (!ipopt.IsValid(&sub)) return fail(sub);
  return true;
}

MpcController::MpcController(std::string name, const Reference& reference, const geometry::Map& map,
                             const RobotLimits& limits, FailureModel model, MpcOptions options)
    : name_(std::move(name)),
      reference_(reference),
      options_(options),
      problem_(options.horizon_steps, options.dt, limits, model, options.tracking,
               ObstacleRows(map, options.tracking.max_obstacles)),
      planes_(map, limits.radius + options.tracking.safety_margin) {
  std::string why;
  DTMR_THROW_UNLESS(options_.IsValid(&why), "invalid MPC options: " << why);
  solver_ = options_.backend == MpcBackend::kSqp
                ? internal::MakeSqpSolver(problem_, options_.sqp)
                : internal::MakeIpoptSolver(problem_, options_.ipopt);
  solution_.Resize(problem_);
  previous_.Resize(problem_);
  stage_planes_.resize(std::max(1, problem_.obstacle_rows()));
  rolled_.setZero(problem_.num_variables());
}

MpcController::~MpcController() = default;

void MpcController::Reset() {
  warm_ = false;
  has_previous_input_ = false;
}

void MpcController::NotifyApplied(const Input& applied) {
  DTMR_THROW_UNLESS(applied.allFinite() && problem_.limits().InBox(applied),
                    "applied input (" << applied[0] << ", " << applied[1]
                                      << ") must be finite and inside the input box");
  previous_input_ = applied;
  has_previous_input_ = true;
}

void MpcController::SetUpStages(const State& observed, double t) {
  const int n = problem_.horizon_steps();
  problem_.SetInitialState(observed);
  if (has_previous_input_) {
    problem_.SetPreviousInput(previous_input_);
  } else {
    problem_.ClearPreviousInput();
  }
  // Headings unwrapped into a continuous sequence starting next to the observed heading.
  double theta = observed[2], prev_raw = 0.0;
  for (int k = 0; k <= n; ++k) {
    ReferenceSample r = reference_.At(options_.hold ? t : t + k * problem_.dt());
    if (options_.hold) r.v = r.omega = 0.0;
    theta = k == 0 ? observed[2] + WrapAngle(r.theta - observed[2])
                   : theta + WrapAngle(r.theta - prev_raw);
    prev_raw = r.theta;
    r.theta = theta;
    problem_.SetReference(k, r);
  }
}

void MpcController::ColdStart(const State& observed) {
  const int n = problem_.horizon_steps();
  Eigen::VectorXd& z = solution_.z;
  for (int k = 0; k <= n; ++k) {
    const ReferenceSample& r = problem_.reference(k);
    const int xi = TrackingProblem::StateIndex(k);
    z[xi] = k == 0 ? observed[0] : r.x;
    z[xi + 1] = k == 0 ? observed[1] : r.y;
    z[xi + 2] = k == 0 ? observed[2] : r.theta;
    if (k < n) {
      const int ui = TrackingProblem::InputIndex(k);
      z[ui] = r.v;
      z[ui + 1] = r.omega;
    }
  }
  MakeInputsAdmissible(&z);
  for (int k = 1; k <= n; ++k) z[problem_.SlackIndex(k)] = 0.0;
  solution_.has_multipliers = false;
}

void MpcController::MakeInputsAdmissible(Eigen::VectorXd* z) const {
  const RobotLimits& lim = problem_.limits();
  const Input* previous = problem_.has_previous_input() ? &problem_.previous_input() : nullptr;
  Input before;
  for (int k = 0; k < problem_.horizon_steps(); ++k) {
    double* u = z->data() + TrackingProblem::InputIndex(k);
    const Input in(u[0], u[1]);
    const Input out = previous == nullptr ? lim.ClampToBox(in) : lim.Clamp(in, *previous, dt());
    u[0] = out[0];
    u[1] = out[1];
    before = out;
    previous = &before;
  }
}

void MpcController::ShiftWarmStart(const State& observed) {
  const int n = problem_.horizon_steps();
  const Eigen::VectorXd& old = previous_.z;
  Eigen::VectorXd& z = solution_.z;
  // The shifted heading sequence keeps its turns but follows a 2 pi jump of the observed heading.
  const double old_theta1 = old[TrackingProblem::StateIndex(1) + 2];
  const double turn = 2.0 * M_PI * std::round((observed[2] - old_theta1) / (2.0 * M_PI));
  auto stage_map = [&](Eigen::VectorXd& dst, const Eigen::VectorXd& src, bool states) {
    for (int k = 0; k <= n; ++k) {
      const int from = std::min(k + 1, n);
      for (int i = 0; i < 3; ++i) {
        dst[TrackingProblem::StateIndex(k) + i] = src[TrackingProblem::StateIndex(from) + i];
      }
      if (states) dst[TrackingProblem::StateIndex(k) + 2] += turn;
      if (k < n) {
        const int uf = std::min(k + 1, n - 1);
        for (int i = 0; i < 2; ++i) {
          dst[TrackingProblem::InputIndex(k) + i] = src[TrackingProblem::InputIndex(uf) + i];
        }
      }
      if (k >= 1) dst[problem_.SlackIndex(k)] = src[problem_.SlackIndex(from)];
    }
  };
  stage_map(z, old, true);
  // The shifted inputs start from the applied input now: clamped sequentially, they are
  // admissible (the acceleration-limit rows hold at the initial point).
  MakeInputsAdmissible(&z);
  // Last state: one more step of the model from the old terminal state.
  const int xn = TrackingProblem::StateIndex(n), un = TrackingProblem::InputIndex(n - 1);
  const State next = DiscreteNext(problem_.model(), State(old[xn], old[xn + 1], old[xn + 2] + turn),
                                  Input(old[un], old[un + 1]), problem_.dt());
  for (int i = 0; i < 3; ++i) z[xn + i] = next[i];
  for (int i = 0; i < 3; ++i) z[i] = observed[i];
  stage_map(solution_.z_lower, previous_.z_lower, false);
  stage_map(solution_.z_upper, previous_.z_upper, false);
  // Equality multipliers: the x_0 rows take those of the old first dynamics rows.
  const int me = problem_.num_equalities();
  for (int r = 0; r < me; ++r)
    solution_.lambda_eq[r] = previous_.lambda_eq[std::min(r + 3, me - 1)];
  const int rows = problem_.obstacle_rows();
  for (int k = 1; k <= n; ++k) {
    for (int j = 0; j < rows; ++j) {
      solution_.lambda_in[problem_.InequalityRow(k, j)] =
          previous_.lambda_in[problem_.InequalityRow(std::min(k + 1, n), j)];
    }
  }
  const int components = static_cast<int>(problem_.rate_components().size());
  for (int k = 1; k < n; ++k) {
    for (int c = 0; c < components; ++c) {
      for (int side = 0; side < 2; ++side) {
        solution_.lambda_in[problem_.RateRow(k, c, side)] =
            previous_.lambda_in[problem_.RateRow(std::min(k + 1, n - 1), c, side)];
      }
    }
  }
  solution_.has_multipliers = previous_.has_multipliers;
}

Plan MpcController::Solve(const State& observed, double t) {
  Plan plan;
  SolveInto(observed, t, &plan);
  return plan;
}

void MpcController::SolveInto(const State& observed, double t, Plan* out) {
  const auto start = std::chrono::steady_clock::now();
  Plan& plan = *out;
  DTMR_THROW_UNLESS(observed.allFinite(), "observed state must be finite");
  const int n = problem_.horizon_steps();
  SetUpStages(observed, t);
  if (warm_) {
    ShiftWarmStart(observed);
  } else {
    ColdStart(observed);
  }
  // Half-planes per stage from the initial trajectory; slacks raised to make it feasible.
  Eigen::VectorXd& z = solution_.z;
  const int rows = problem_.obstacle_rows();
  for (int k = 1; k <= n; ++k) {
    const int xi = TrackingProblem::StateIndex(k);
    if (rows > 0) {
      planes_.Nearest(z[xi], z[xi + 1], rows, stage_planes_.data());
      for (int j = 0; j < rows; ++j) problem_.SetHalfPlane(k, j, stage_planes_[j]);
    }
    const int si = problem_.SlackIndex(k);
    z[si] = std::max(z[si], problem_.RequiredSlack(k, z[xi], z[xi + 1]));
  }

  const internal::NlpResult r = solver_->Solve(problem_, &solution_);

  plan.iterations = r.iterations;
  last_inner_iterations_ = r.inner_iterations;
  plan.inputs.resize(n);
  bool finite = true;
  for (int k = 0; k < n; ++k) {
    const int ui = TrackingProblem::InputIndex(k);
    plan.inputs[k] = Input(z[ui], z[ui + 1]);
    finite = finite && plan.inputs[k].allFinite();
  }
  // The inputs as the plant applies them: clamped sequentially from the previous input. The
  // solvers keep the bounds and the acceleration-limit rows to their tolerance, so this removes
  // that residual only; afterwards every input is a fixed point of RobotLimits::Clamp.
  if (finite) {
    problem_.limits().ClampSequence(
        problem_.has_previous_input() ? &problem_.previous_input() : nullptr, dt(),
        plan.inputs.data(), n);
  }
  if (r.status == internal::NlpStatus::kFailed || !finite) {
    plan.status = SolveStatus::kNumericalFailure;
    plan.inputs.clear();
    plan.states.clear();
    plan.cost = 0.0;
    warm_ = false;  // next period starts cold
  } else {
    Eigen::VectorXd& rolled = rolled_;
    problem_.FillFromInputs(plan.inputs, rolled.data());
    plan.states.resize(n + 1);
    for (int k = 0; k <= n; ++k) {
      plan.states[k] = rolled.segment<3>(TrackingProblem::StateIndex(k));
    }
    plan.cost = problem_.Objective(rolled.data());
    double max_slack = 0.0;
    for (int k = 1; k <= n; ++k) max_slack = std::max(max_slack, rolled[problem_.SlackIndex(k)]);
    if (r.status == internal::NlpStatus::kMaxIterations) {
      plan.status = SolveStatus::kMaxIterations;
    } else {
      plan.status = max_slack > options_.slack_tolerance ? SolveStatus::kInfeasibleSoft
                                                         : SolveStatus::kConverged;
    }
    previous_ = solution_;
    warm_ = true;
    previous_input_ = plan.inputs.front();
    has_previous_input_ = true;
  }
  plan.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace dtmr::mpc
