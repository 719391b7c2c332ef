#include "recovery/training_episode.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/throw.hpp"
#include "sim/controller_factory.hpp"
#include "sim/random.hpp"
#include "sim/reference_clock.hpp"

namespace dtmr::recovery {

bool IsDeployable(mpc::SolveStatus status) {
  return status == mpc::SolveStatus::kConverged || status == mpc::SolveStatus::kInfeasibleSoft;
}

namespace {

// Drives the robot with a random schedule of controllers and stops. A plan that is not
// deployable is replaced by the stop for that period, as the run-time loop would.
class ScheduledPolicy final : public sim::Policy {
 public:
  ScheduledPolicy(const sim::Scenario& scenario, ControllerBank& bank, int focus,
                  std::uint64_t seed)
      : spec_(scenario.training),
        bank_(bank),
        progress_(scenario.reference),
        random_(seed),
        focus_(focus) {}
  ScheduledPolicy(const ScheduledPolicy&) = delete;
  ScheduledPolicy& operator=(const ScheduledPolicy&) = delete;

  std::string name() const override { return "training"; }

  sim::Action Act(const mpc::State& observed, double t) override {
    if (t >= segment_end_ - 1e-9) NextSegment(t);
    progress_.Update({observed[0], observed[1]});
    sim::Action a;
    a.plan = bank_.Solve(current_, period_, observed, progress_.ReferenceTime());
    int deployed = current_;
    if (!IsDeployable(a.plan.status) || a.plan.inputs.empty()) {
      deployed = bank_.stop();
      a.plan = bank_.Solve(deployed, period_, observed, progress_.ReferenceTime());
    }
    a.controller = bank_.name(deployed);
    a.input = a.plan.inputs.front();
    a.fail_safe = bank_.IsFailSafe(deployed);
    return a;
  }

  void NotifyApplied(const mpc::Input& applied) override {
    bank_.NotifyApplied(period_++, applied);
  }

 private:
  void NextSegment(double t) {
    // With focus 0 no draw is made, so such schedules are those of earlier versions.
    if (spec_.focus > 0 && random_.Uniform() < spec_.focus) {
      current_ = focus_;
    } else {
      // A fail-safe segment: the stop with stop_probability, and each hold with it too (without
      // holds the draws are those of earlier versions). Else one of the scenario's controllers,
      // uniformly.
      const int fail_safes = bank_.size() - bank_.num_controllers();  // holds + the stop
      const double u = random_.Uniform();
      int k = 0;  // the fail-safe drawn: 0 .. holds - 1 a hold, holds the stop
      while (k < fail_safes && !(u < spec_.stop_probability * (k + 1))) ++k;
      if (k < fail_safes) {
        current_ = k + 1 == fail_safes ? bank_.stop() : bank_.num_controllers() + k;
      } else {
        current_ = static_cast<int>(random_.Uniform() * bank_.num_controllers());
      }
    }
    const auto& range = bank_.IsFailSafe(current_) ? spec_.stop_dwell : spec_.dwell;
    segment_end_ = t + random_.Uniform(range[0], range[1]);
  }

  const sim::TrainingSpec& spec_;
  ControllerBank& bank_;
  sim::ProgressTracker progress_;
  sim::Random random_;
  int current_ = 0;
  int period_ = 0;
  double segment_end_ = -1;
  int focus_ = 0;
};

// The windows of an episode, from its log, through the same buffer as the run-time loop.
void ExtractWindows(const sim::Scenario& scenario, const ControllerBank& bank,
                    const sim::EpisodeResult& r, const TrainingEpisodeOptions& options,
                    double onset, TrainingEpisode* out) {
  EvidenceBuffer buffer(scenario.recovery.deviation_steps);
  const int lag = buffer.lag();
  const double dt = scenario.dt;
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    const sim::StepRecord& s = r.steps[k];
    const Evidence e = buffer.Current(s.observed);
    buffer.Push({bank.Find(s.controller), s.predicted});
    if (!e.clean) continue;
    LabelledWindow w;
    w.evidence = e;
    w.episode = options.episode;
    w.t = s.t;
    w.label = WindowLabel(s.t, lag * dt, onset, /*nominal=*/0, options.failure_label);
    out->windows.push_back(w);
  }
}

}  // namespace

void ForEachRealisedPlan(const sim::Scenario& scenario, const sim::EpisodeResult& r,
                         const std::string& failure, double onset,
                         const std::function<void(const std::string&, const std::string&,
                                                  const std::vector<geometry::Point2>&,
                                                  const std::vector<geometry::Point2>&)>& visit) {
  const double dt = scenario.dt;
  const std::size_t n = r.steps.size();
  const mpc::FailureModel nominal, acting = scenario.ModelOf(failure);
  std::vector<mpc::State> stop_states;
  // Positions up to step k_on were reached under nominal dynamics only.
  const std::size_t k_on = std::isfinite(onset)
                               ? static_cast<std::size_t>(std::floor(onset / dt + 1e-9))
                               : std::numeric_limits<std::size_t>::max();
  std::vector<geometry::Point2> plan, truth;
  for (std::size_t t = 0; t < n; ++t) {
    const sim::StepRecord& s = r.steps[t];
    if (s.predicted.empty()) continue;
    const bool before = s.t < onset - 1e-9;  // the plan was made under nominal dynamics
    const std::size_t last = before ? std::min(k_on, n - 1) : n - 1;
    // Step j + 1 is realised by this controller if it was also deployed over period t + j.
    std::size_t j_max = 0;
    while (j_max + 1 < s.predicted.size() && t + j_max + 1 <= last &&
           r.steps[t + j_max].controller == s.controller) {
      ++j_max;
    }
    plan.clear();
    truth.clear();
    const std::vector<mpc::State>* predicted = &s.predicted;
    if (s.controller == sim::kStopController) {
      sim::StopPlanUnder(scenario, r, t, before ? nominal : acting, &stop_states);
      predicted = &stop_states;
    }
    for (const auto& x : *predicted) plan.push_back({x[0], x[1]});
    for (std::size_t j = 0; j <= j_max; ++j) {
      truth.push_back({r.steps[t + j].state[0], r.steps[t + j].state[1]});
    }
    visit(s.controller, before ? "nominal" : failure, plan, truth);
  }
}

sim::EpisodeOptions RunTimeEpisodeOptions(const sim::Scenario& scenario, const std::string& failure,
                                          std::uint64_t seed, std::uint64_t* policy_seed) {
  const sim::TrainingSpec& spec = scenario.training;
  sim::Random random(seed ^ 0x5DEECE66DULL);
  sim::EpisodeOptions o;
  o.failure = failure;
  o.seed = seed;
  o.duration = spec.duration > 0 ? spec.duration : scenario.duration;
  o.onset = failure == "nominal" ? std::numeric_limits<double>::infinity()
                                 : random.Uniform(spec.onset[0], spec.onset[1]);
  o.use_start_override = true;
  o.start = scenario.start;
  o.start[0] += random.Uniform(-spec.start_jitter_xy, spec.start_jitter_xy);
  o.start[1] += random.Uniform(-spec.start_jitter_xy, spec.start_jitter_xy);
  o.start[2] += random.Uniform(-spec.start_jitter_theta, spec.start_jitter_theta);
  if (policy_seed) *policy_seed = random.Next();
  return o;
}

bool TrainingEpisodeOptions::IsValid(std::string* why) const {
  std::string reason;
  if (failure.empty()) {
    reason = "failure must be named";
  } else if (failure_label < 0) {
    reason = "failure_label must be >= 0, got " + std::to_string(failure_label);
  } else if (episode < 0) {
    reason = "episode must be >= 0, got " + std::to_string(episode);
  } else if (label_episode < 0) {
    reason = "label_episode must be >= 0, got " + std::to_string(label_episode);
  }
  if (why) *why = reason;
  return reason.empty();
}

TrainingEpisode RunTrainingEpisode(const sim::Scenario& scenario, ControllerBank& bank,
                                   const TrainingEpisodeOptions& options,
                                   reach::DeviationRecorder* recorder) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid training episode options: " << why);
  std::uint64_t policy_seed = 0;
  const sim::EpisodeOptions o =
      RunTimeEpisodeOptions(scenario, options.failure, options.seed, &policy_seed);
  bank.Reset();
  ScheduledPolicy policy(scenario, bank, options.label_episode % bank.size(), policy_seed);
  const sim::EpisodeResult r = sim::RunEpisode(scenario, policy, o);
  TrainingEpisode out;
  out.failure = options.failure;
  out.onset = o.onset;
  out.collided = r.collided;
  out.steps = static_cast<int>(r.steps.size());
  ExtractWindows(scenario, bank, r, options, o.onset, &out);
  if (recorder) {
    recorder->BeginEpisode(options.seed);
    ForEachRealisedPlan(
        scenario, r, options.failure, o.onset,
        [&](const std::string& c, const std::string& f, const std::vector<geometry::Point2>& plan,
            const std::vector<geometry::Point2>& truth) { recorder->AddPlan(c, f, plan, truth); });
    recorder->EndEpisode();
  }
  return out;
}

}  // namespace dtmr::recovery
