#pragma once
// The closed-loop runner: a policy (a fixed controller, or the recovery loop) drives the plant;
// collisions are detected continuously along the fine RK4 path; the episode stops on collision,
// on reaching the goal (or finishing the patrol's `laps`), or at the scenario's duration (a patrol
// without `laps` has no goal and always runs for the duration unless it collides).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/class_semantics.hpp"
#include "geometry/clearance.hpp"
#include "mpc/controller.hpp"
#include "sim/plant.hpp"
#include "sim/reference_clock.hpp"
#include "sim/scenario.hpp"

namespace dtmr::sim {

// What a policy decides in one control period.
struct Action {
  mpc::Input input = mpc::Input::Zero();
  std::string controller;  // name of the controller deployed
  mpc::Plan plan;          // its plan (predictions), may be empty for a fail-safe stop
  bool fail_safe = false;
};

// Policies keep references to controllers, models and scenarios, and state between periods: they
// are identities, never copied or moved.
class Policy {
 public:
  Policy() = default;
  DTMR_NO_COPY_NO_MOVE(Policy);
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  // Decides from the observed state at time t.
  virtual Action Act(const mpc::State& observed, double t) = 0;
  // The input the plant actually applied over the period just decided (after its clamp to the
  // robot's limits): with acceleration limits the next plans start from it.
  virtual void NotifyApplied(const mpc::Input& applied) { (void)applied; }
};

// Deploys one controller throughout, with the reference clocked by path progress
// (sim/reference_clock.hpp). A plan that is not usable is never applied: the remaining inputs of
// the last usable plan are (shifted by one period), else the robot stops.
class FixedControllerPolicy final : public Policy {
 public:
  // Keeps references to `controller` and `reference`, which must outlive the policy.
  FixedControllerPolicy(mpc::Controller& controller, const mpc::Reference& reference,
                        std::string policy_name = "none");
  FixedControllerPolicy(const FixedControllerPolicy&) = delete;
  FixedControllerPolicy& operator=(const FixedControllerPolicy&) = delete;
  std::string name() const override { return policy_name_; }
  Action Act(const mpc::State& observed, double t) override;
  void NotifyApplied(const mpc::Input& applied) override { controller_.NotifyApplied(applied); }

 private:
  mpc::Controller& controller_;
  ProgressTracker progress_;
  std::string policy_name_;
  mpc::Plan last_;
  std::size_t last_offset_ = 0;
};

struct EpisodeOptions {
  std::string failure = "nominal";
  double onset = 0.0;
  std::uint64_t seed = 1;
  double duration = 0.0;  // 0: the scenario's
  bool use_start_override = false;
  mpc::State start = mpc::State::Zero();
  // Called after every period with the step just recorded (progress, logging).
  std::function<void(double t)> on_step;
};

struct StepRecord {
  double t = 0;
  mpc::State state;     // true state at t
  mpc::State observed;  // what the policy saw at t
  mpc::Input input;     // applied over [t, t + dt)
  std::string controller;
  mpc::SolveStatus status = mpc::SolveStatus::kConverged;
  bool fail_safe = false;
  std::vector<mpc::State> predicted;  // the plan's predicted states x_p(0..N)
  double clearance = 0;               // min clearance of the footprint centre over the period
  double solve_seconds = 0;
};

struct EpisodeResult {
  std::string policy, failure, controller;
  std::uint64_t seed = 0;
  double onset = 0;  // failure onset [s] the episode ran with
  std::vector<StepRecord> steps;
  std::vector<mpc::State> fine_path;  // every RK4 sub-step state
  bool collided = false;
  double collision_time = -1;
  geometry::Point2 collision_point{};
  bool reached_goal = false;
  double time_to_goal = -1;
  double min_clearance = 0;        // min over the fine path of (clearance - radius)
  double mean_tracking_error = 0;  // mean distance to the time-indexed reference
  double mean_path_error = 0;      // mean distance to the reference path (cross-track)
  // Patrols only: the mean cross-track error of each completed lap, in order. Lap i holds the
  // periods whose path progress (sim/reference_clock.hpp) lies in [i L, (i + 1) L), L the lap
  // length; it is complete once the progress reaches (i + 1) L.
  std::vector<double> lap_path_errors;
  int fail_safe_steps = 0;
  int unusable_plans = 0;
  double end_time = 0;
  // Neither at the goal nor collided, and under a fail-safe (the stop or a hold) for at least the
  // last kStuckSeconds of the episode: the loop found no way on (issue 10's "stuck").
  bool ended_stuck = false;
};

// How long an episode must end under a fail-safe to count as stuck [s].
inline constexpr double kStuckSeconds = 5.0;

EpisodeResult RunEpisode(const Scenario& scenario, Policy& policy, const EpisodeOptions& options);

}  // namespace dtmr::sim
