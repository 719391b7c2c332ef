#pragma once
// The offline training pipeline (`dtmr train`): every controller on every training failure
// (all combinations, as in the paper), N randomised episodes each, in parallel; from the logs the
// monitor's samples alpha = [dx, dy, dtheta, c] with the failure as label, the decision tree,
// the perturbation distances delta, and the deviation bounds sigma per pair and horizon step.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "reach/deviation_bounds.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"
#include "trees/decision_tree.hpp"
#include "trees/samples.hpp"

namespace dtmr::recovery {

struct TrainingOptions {
  int episodes = 0;        // per controller-failure pair; 0: the scenario's training.episodes
  std::uint64_t seed = 1;  // base seed; episode seeds are derived from it and the job index
  int threads = 0;         // 0: hardware concurrency
  reach::BoundsOptions bounds;
  trees::TreeOptions tree;
  // Called from the coordinating thread as jobs finish (done, total).
  std::function<void(int, int)> progress;
};

// alpha(t) for a log: the observation at step t against the prediction made `lag` steps earlier
// by the controller deployed then (dtheta wrapped to (-pi, pi]). Returns false when there is no
// such prediction (t < lag, or that plan was empty or too short).
bool DeviationFeatures(const std::vector<sim::StepRecord>& steps, std::size_t t, int lag,
                       std::array<double, 3>* alpha);

struct TrainingResult {
  trees::SampleSet samples;  // labelled: controller names x failure names
  trees::DecisionTree tree;
  std::vector<double> deltas;  // per sample (kNN perturbation distance, N_s = neighbors)
  double median_delta = 0;
  reach::DeviationBounds bounds;
  int episodes_run = 0, episodes_collided = 0;
  double seconds = 0;
};

TrainingResult Train(const sim::Scenario& scenario, const TrainingOptions& options);

// Writes MODEL_DIR: samples.csv (with a delta column), tree.json, bounds.json, manifest.json
// (scenario hash, seed, episode counts, versions, options). Each file atomically.
void WriteModel(const std::filesystem::path& dir, const sim::Scenario& scenario,
                const std::string& scenario_text, const TrainingOptions& options,
                const TrainingResult& result);

}  // namespace dtmr::recovery
