#pragma once
// The controller interface shared by the MPC back ends and the baseline path follower.
// A controller plans from the observed state: inputs over the horizon and the states its own
// model predicts for them. Predictions drive failure detection (deviations) and reachability.
#include <string>
#include <vector>

#include "common/class_semantics.hpp"
#include "mpc/unicycle.hpp"

namespace dtmr::mpc {

enum class SolveStatus {
  kConverged,         // optimal to the solver's tolerance
  kMaxIterations,     // iteration or time budget spent; the iterate is feasible for the bounds
  kInfeasibleSoft,    // converged only by using the obstacle slacks (the padding is violated)
  kNumericalFailure,  // no usable plan
};

const char* ToString(SolveStatus status);
// A plan may be applied only if it is not a numerical failure.
inline bool IsUsable(SolveStatus s) {
  return s != SolveStatus::kNumericalFailure;
}

struct Plan {
  SolveStatus status = SolveStatus::kNumericalFailure;
  std::vector<Input> inputs;  // u(0..N-1)
  std::vector<State> states;  // x(0..N), states[0] is the observed state planned from
  double cost = 0.0;
  int iterations = 0;
  double solve_seconds = 0.0;
};

// Controllers keep warm-start state and references to the reference path and the map: they are
// identities, held by pointer, never copied or moved.
class Controller {
 public:
  Controller() = default;
  DTMR_NO_COPY_NO_MOVE(Controller);
  virtual ~Controller() = default;
  virtual const std::string& name() const = 0;
  // The failure model the controller plans with.
  virtual const FailureModel& model() const = 0;
  // Plans at time t from the observed state. Controllers may keep warm-start state between calls.
  virtual Plan Solve(const State& observed, double t) = 0;
  // Solve into `plan`, whose storage may be reused (the same plan as Solve's). MpcController's
  // SQP back end allocates nothing here once `plan` has held a plan of its horizon.
  virtual void SolveInto(const State& observed, double t, Plan* plan) {
    *plan = Solve(observed, t);
  }
  // Forgets warm-start state (a new episode).
  virtual void Reset() {}
  // The input actually applied over the last period, when it was not this controller's own first
  // planned input (another controller was deployed, or a fall-back plan). MPCs use it as
  // u_{-1} of their input-rate cost; by default they assume their own first input was applied.
  virtual void NotifyApplied(const Input& applied) { (void)applied; }
};

}  // namespace dtmr::mpc
