#include "sim/runner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/throw.hpp"
#include "geometry/chord_margin.hpp"

namespace dtmr::sim {

FixedControllerPolicy::FixedControllerPolicy(mpc::Controller& controller,
                                             const mpc::Reference& reference,
                                             std::string policy_name)
    : controller_(controller), progress_(reference), policy_name_(std::move(policy_name)) {}

Action FixedControllerPolicy::Act(const mpc::State& observed, double /*t*/) {
  Action a;
  a.controller = controller_.name();
  progress_.Update({observed[0], observed[1]});
  a.plan = controller_.Solve(observed, progress_.ReferenceTime());
  if (mpc::IsUsable(a.plan.status) && !a.plan.inputs.empty()) {
    last_ = a.plan;
    last_offset_ = 0;
    a.input = a.plan.inputs.front();
  } else if (last_offset_ + 1 < last_.inputs.size()) {
    // Never apply a failed solve: fall back on the rest of the last usable plan.
    ++last_offset_;
    a.input = last_.inputs[last_offset_];
  } else {
    a.input = mpc::Input::Zero();
    a.fail_safe = true;
  }
  return a;
}

namespace {

// Sums of the cross-track error per lap of a closed reference (one bucket per lap started).
class LapPathErrors {
 public:
  explicit LapPathErrors(double lap_length) : lap_length_(lap_length) {}
  void Add(double progress, double error) {
    const auto lap = static_cast<std::size_t>(std::floor(progress / lap_length_));
    if (lap >= sums_.size()) {
      sums_.resize(lap + 1, 0.0);
      counts_.resize(lap + 1, 0);
    }
    sums_[lap] += error;
    ++counts_[lap];
  }
  // The means of the laps completed by `progress`.
  std::vector<double> Completed(double progress) const {
    const auto done = static_cast<std::size_t>(std::floor(progress / lap_length_));
    std::vector<double> means;
    for (std::size_t i = 0; i < std::min(done, sums_.size()); ++i) {
      if (counts_[i] > 0) means.push_back(sums_[i] / counts_[i]);
    }
    return means;
  }

 private:
  double lap_length_;
  std::vector<double> sums_;
  std::vector<long> counts_;
};

bool EndsStuck(const EpisodeResult& r, double dt) {
  if (r.reached_goal || r.collided) return false;
  int stopped = 0;
  for (auto it = r.steps.rbegin(); it != r.steps.rend() && it->fail_safe; ++it) ++stopped;
  return stopped * dt >= kStuckSeconds - 1e-9;
}

}  // namespace

EpisodeResult RunEpisode(const Scenario& scenario, Policy& policy, const EpisodeOptions& options) {
  const mpc::FailureModel failure = scenario.ModelOf(options.failure);
  const mpc::State start = options.use_start_override ? options.start : scenario.start;
  Plant plant(scenario, failure, options.onset, start, options.seed);
  const geometry::ClearanceField field(scenario.map);
  const double duration = options.duration > 0 ? options.duration : scenario.duration;
  const double h = scenario.dt / scenario.substeps;
  // Effective speeds can exceed the commanded ones only through wind and spin.
  const double v_bound = scenario.robot.v_max + std::hypot(failure.wind_x(), failure.wind_y());
  const double w_bound =
      scenario.robot.omega_max * failure.steering() + std::abs(failure.yaw_drift());
  const double margin = geometry::ChordMargin(h, v_bound, w_bound);
  const double radius = scenario.robot.radius;

  EpisodeResult result;
  result.policy = policy.name();
  result.failure = options.failure;
  result.seed = options.seed;
  result.onset = options.onset;
  result.min_clearance = std::numeric_limits<double>::infinity();
  result.fine_path.push_back(plant.state());
  double sum_track = 0, sum_path = 0;
  ProgressTracker progress(scenario.reference);
  const int max_steps = static_cast<int>(std::floor(duration / scenario.dt + 1e-9));
  const auto& ref = scenario.reference;
  const double goal_length = scenario.goal ? ref.length() : scenario.laps * ref.length();
  LapPathErrors laps(ref.length());
  // The robot starts at rest: the first plan's input must respect the acceleration limits from
  // (0, 0), as the plant's clamp does (mpc::MpcController::NotifyApplied).
  policy.NotifyApplied(plant.applied());

  for (int k = 0; k < max_steps; ++k) {
    const double t = plant.time();
    StepRecord rec;
    rec.t = t;
    rec.state = plant.state();
    rec.observed = plant.Observe();
    Action action = policy.Act(rec.observed, t);
    rec.controller = action.controller;
    rec.status = action.plan.status;
    rec.fail_safe = action.fail_safe;
    rec.predicted = action.plan.states;
    rec.solve_seconds = action.plan.solve_seconds;
    if (!mpc::IsUsable(action.plan.status)) ++result.unusable_plans;
    if (action.fail_safe) ++result.fail_safe_steps;
    if (result.controller.empty()) result.controller = action.controller;
    const auto& fine = plant.Step(action.input);
    rec.input = plant.applied();
    policy.NotifyApplied(rec.input);
    // Continuous collision check along every chord of the fine path.
    double period_clearance = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < fine.size(); ++i) {
      const geometry::Point2 a{fine[i - 1][0], fine[i - 1][1]};
      const geometry::Point2 b{fine[i][0], fine[i][1]};
      const double c = field.Segment(a, b);
      period_clearance = std::min(period_clearance, c);
      result.fine_path.push_back(fine[i]);
      if (!result.collided && c <= radius + margin) {
        result.collided = true;
        result.collision_time = t + (i - 1) * h;
        result.collision_point = a;
        break;
      }
    }
    rec.clearance = period_clearance;
    result.min_clearance = std::min(result.min_clearance, period_clearance - radius);
    const auto r = ref.At(t);
    sum_track += std::hypot(rec.state[0] - r.x, rec.state[1] - r.y);
    const geometry::Point2 p{rec.state[0], rec.state[1]};
    const double s = progress.Update(p);
    const auto q = ref.PointAt(s);
    const double path_error = std::hypot(p.x - q.x, p.y - q.y);
    sum_path += path_error;
    if (!scenario.goal) laps.Add(s, path_error);
    result.steps.push_back(std::move(rec));
    if (options.on_step) options.on_step(plant.time());
    if (result.collided) break;
    const mpc::State& x = plant.state();
    const bool done =
        scenario.goal
            ? std::hypot(x[0] - scenario.goal->x, x[1] - scenario.goal->y) <=
                  scenario.goal_tolerance
            : scenario.laps > 0 && progress.progress() >= goal_length - scenario.goal_tolerance;
    if (done) {
      result.reached_goal = true;
      result.time_to_goal = plant.time();
      break;
    }
  }
  result.end_time = plant.time();
  result.ended_stuck = EndsStuck(result, scenario.dt);
  const double n = std::max<std::size_t>(1, result.steps.size());
  result.mean_tracking_error = sum_track / n;
  result.mean_path_error = sum_path / n;
  // A patrol that finished its `laps` within the goal tolerance has completed its last lap.
  if (!scenario.goal) {
    result.lap_path_errors =
        laps.Completed(result.reached_goal ? goal_length : progress.progress());
  }
  return result;
}

}  // namespace dtmr::sim
