#include "recovery/training.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/parallel.hpp"
#include "common/throw.hpp"
#include "sim/controller_factory.hpp"
#include "sim/random.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::recovery {

bool DeviationFeatures(const std::vector<sim::StepRecord>& steps, std::size_t t, int lag,
                       std::array<double, 3>* alpha) {
  if (lag < 1 || t < static_cast<std::size_t>(lag) || t >= steps.size()) return false;
  const auto& plan = steps[t - lag].predicted;
  if (plan.size() <= static_cast<std::size_t>(lag)) return false;
  const mpc::State& predicted = plan[lag];
  const mpc::State& observed = steps[t].observed;
  (*alpha)[0] = observed[0] - predicted[0];
  (*alpha)[1] = observed[1] - predicted[1];
  (*alpha)[2] = trees::WrapAngle(observed[2] - predicted[2]);
  return true;
}

namespace {

struct Job {
  int controller, failure, episode;
};

struct JobOutput {
  std::vector<std::array<double, 3>> alphas;
  std::vector<std::vector<geometry::Point2>> predicted;
  std::vector<geometry::Point2> realised;
  bool collided = false;
};

JobOutput RunJob(const sim::Scenario& scenario, const std::string& controller,
                 const std::string& failure, std::uint64_t seed) {
  sim::Random jitter(seed ^ 0x5DEECE66DULL);
  const auto& t = scenario.training;
  sim::EpisodeOptions o;
  o.failure = failure;
  o.onset = 0.0;  // the whole episode under the failure: every sample has an unambiguous label
  o.seed = seed;
  o.duration = t.duration > 0 ? t.duration : scenario.duration;
  o.use_start_override = true;
  o.start = scenario.start;
  o.start[0] += jitter.Uniform(-t.start_jitter_xy, t.start_jitter_xy);
  o.start[1] += jitter.Uniform(-t.start_jitter_xy, t.start_jitter_xy);
  o.start[2] += jitter.Uniform(-t.start_jitter_theta, t.start_jitter_theta);
  auto c = sim::MakeController(scenario, controller);
  sim::FixedControllerPolicy policy(*c, "training");
  const sim::EpisodeResult r = sim::RunEpisode(scenario, policy, o);
  JobOutput out;
  out.collided = r.collided;
  const int lag = scenario.recovery.deviation_steps;
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    std::array<double, 3> a;
    if (DeviationFeatures(r.steps, k, lag, &a)) out.alphas.push_back(a);
    std::vector<geometry::Point2> pts;
    for (const auto& x : r.steps[k].predicted) pts.push_back({x[0], x[1]});
    out.predicted.push_back(std::move(pts));
    out.realised.push_back({r.steps[k].state[0], r.steps[k].state[1]});
  }
  return out;
}

}  // namespace

TrainingResult Train(const sim::Scenario& scenario, const TrainingOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int episodes = options.episodes > 0 ? options.episodes : scenario.training.episodes;
  std::vector<std::string> controllers;
  for (const auto& c : scenario.controllers) controllers.push_back(c.name);
  const std::vector<std::string> failures = scenario.FailureNames(/*training_only=*/true);
  // Validate every controller once, up front, so that bad parameters fail before any work.
  for (const auto& c : controllers) sim::MakeController(scenario, c);

  std::vector<Job> jobs;
  for (int c = 0; c < static_cast<int>(controllers.size()); ++c) {
    for (int f = 0; f < static_cast<int>(failures.size()); ++f) {
      for (int e = 0; e < episodes; ++e) jobs.push_back({c, f, e});
    }
  }
  std::vector<JobOutput> outputs(jobs.size());
  ParallelFor(
      jobs.size(), options.threads,
      [&](std::size_t i) {
        const Job& j = jobs[i];
        outputs[i] = RunJob(scenario, controllers[j.controller], failures[j.failure],
                            sim::DeriveSeed(options.seed, i));
      },
      options.progress
          ? [&](std::size_t done,
                std::size_t
                    total) { options.progress(static_cast<int>(done), static_cast<int>(total)); }
          : std::function<void(std::size_t, std::size_t)>());

  // Merge in job order: the model does not depend on the number of threads.
  TrainingResult result;
  result.samples.controller_names = controllers;
  result.samples.label_names = failures;
  reach::DeviationRecorder recorder(scenario.HorizonSteps());
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const Job& j = jobs[i];
    for (const auto& a : outputs[i].alphas) result.samples.Add(a, j.controller, j.failure);
    recorder.AddEpisode(controllers[j.controller], failures[j.failure], outputs[i].predicted,
                        outputs[i].realised);
    result.episodes_collided += outputs[i].collided;
  }
  result.episodes_run = static_cast<int>(jobs.size());
  if (result.samples.size() == 0) {
    throw InputError(scenario.file, 0, "recovery.deviation_steps",
                     "training produced no samples (episodes shorter than the deviation lag?)");
  }
  std::string why;  // the caller validates the tree options before any episode runs
  DTMR_THROW_UNLESS(options.tree.IsValid(&why), "invalid tree options: " << why);
  result.tree = trees::DecisionTree::Fit(result.samples, options.tree);
  trees::KnnOptions knn;
  knn.neighbors = scenario.recovery.neighbors;
  knn.metric.weights = result.tree.metric_weights();
  const trees::KnnPerturbation perturbation(result.samples, knn);
  result.deltas = perturbation.deltas();
  std::vector<double> sorted = result.deltas;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  result.median_delta = sorted[sorted.size() / 2];
  result.bounds = reach::DeviationBounds::Estimate(recorder, options.bounds);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

void WriteModel(const std::filesystem::path& dir, const sim::Scenario& scenario,
                const std::string& scenario_text, const TrainingOptions& options,
                const TrainingResult& result) {
  EnsureDirectory(dir);
  std::ostringstream samples;
  samples << "dx,dy,dtheta,controller,failure,delta\n";
  const auto& s = result.samples;
  for (std::size_t i = 0; i < s.size(); ++i) {
    samples << FormatDouble(s.x[i][0]) << ',' << FormatDouble(s.x[i][1]) << ','
            << FormatDouble(s.x[i][2]) << ',' << s.controller_names[s.controller[i]] << ','
            << s.label_names[s.label[i]] << ',' << FormatDouble(result.deltas[i]) << '\n';
  }
  WriteFileAtomically(dir / "samples.csv", samples.str());
  WriteFileAtomically(dir / "tree.json", result.tree.ToJson().dump(1) + "\n");
  WriteFileAtomically(dir / "bounds.json", result.bounds.ToJson());
  nlohmann::json m;
  m["format"] = "dtmr-model";
  m["version"] = 1;
  m["dtmr_version"] = "0.1.0";
  m["scenario"] = scenario.name;
  m["scenario_file"] = scenario.file;
  m["scenario_hash"] = std::to_string(std::hash<std::string>{}(scenario_text));
  m["seed"] = options.seed;
  m["episodes_per_pair"] =
      result.episodes_run /
      std::max<std::size_t>(1, scenario.controllers.size() * result.samples.label_names.size());
  m["episodes_run"] = result.episodes_run;
  m["episodes_collided"] = result.episodes_collided;
  m["samples"] = result.samples.size();
  m["controllers"] = result.samples.controller_names;
  m["failures"] = result.samples.label_names;
  m["deviation_steps"] = scenario.recovery.deviation_steps;
  m["neighbors"] = scenario.recovery.neighbors;
  m["median_delta"] = result.median_delta;
  m["tree_leaves"] = result.tree.num_leaves();
  m["tree_depth"] = result.tree.depth();
  m["bounds_estimator"] = reach::ToString(result.bounds.estimator());
  m["bounds_alpha"] = result.bounds.alpha();
  m["training_seconds"] = result.seconds;
  WriteFileAtomically(dir / "manifest.json", m.dump(2) + "\n");
}

}  // namespace dtmr::recovery
