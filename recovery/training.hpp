#pragma once
// The offline training pipeline (`dtmr train`). Two splits of run-time-like episodes
// (recovery/training_episode.hpp), each with the failure labels in turn ("nominal" included) and
// seeds of their own:
//   - fit episodes: the monitor's samples alpha = [dx, dy, dtheta, c] (clean windows labelled by
//     the failure over the whole window), the decision tree, the perturbation distances delta and
//     the per-step scale of the deviation tubes;
//   - calibration episodes, never used for fitting: the windows on which the plausible sets are
//     calibrated (recovery/calibration.hpp) and the plans that calibrate the tubes.
// Jobs run in parallel (threads, and MPI ranks: common/job_runner.hpp) and are merged in job order:
// the model does not depend on the thread or rank count.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/job_runner.hpp"
#include "reach/deviation_bounds.hpp"
#include "recovery/calibration.hpp"
#include "recovery/training_episode.hpp"
#include "sim/scenario.hpp"
#include "trees/decision_tree.hpp"
#include "trees/samples.hpp"

namespace dtmr::recovery {

struct TrainingOptions {
  int episodes = 0;              // fit episodes per failure label; 0: the scenario's
  int calibration_episodes = 0;  // calibration episodes per label; 0: the scenario's
  std::uint64_t seed = 1;        // base seed; episode seeds are derived from it and the job index
  int threads = 0;               // 0: hardware concurrency
  reach::BoundsOptions bounds;   // the estimator written to bounds.json (all three are written)
  trees::TreeOptions tree;
  // Called from the coordinating thread as jobs finish (done, total).
  std::function<void(int, int)> progress;
  // Where the episodes' results are recorded for a resumed run (common/job_runner.hpp): the
  // directory and whether to resume; Train sets the run id (what the episodes depend on).
  JobRecordOptions record;
  // Whether the options are valid (counts >= 0, valid bounds and tree options); if not and `why`
  // is given, the reason. (class_weights against the labels is checked by Train.)
  bool IsValid(std::string* why) const;
};

struct TrainingResult {
  std::vector<std::string> controllers;  // the library (scenario order, then the stop)
  std::vector<std::string> labels;       // "nominal" first, then the trained failures
  trees::SampleSet samples;              // clean labelled windows of the fit episodes
  trees::SampleSet calibration;          // clean labelled windows of the calibration episodes
  std::vector<LabelledWindow> windows;   // every clean window of both splits (windows.csv)
  std::vector<bool> window_is_calibration;
  trees::DecisionTree tree;
  std::vector<double> deltas;  // per sample (kNN perturbation distance, N_s = neighbors)
  double median_delta = 0;
  // The monitor's nominal prior: the class weight of "nominal" in the tree, the smallest of
  // kNominalWeights whose 2-fold cross-validated false-alarm rate over the fit episodes is <=
  // recovery.false_alarm; and the false-alarm rate of the final tree on the calibration windows.
  double nominal_weight = 1;
  double false_alarm_cv = 0;
  long calibration_nominal_windows = 0, calibration_false_alarms = 0;
  double matched_eta_star = 0;  // MatchedEtaStar of the calibration windows (manifest.json)
  PlausibleSetCalibration plausible;
  // The tubes of each estimator, and the one chosen by the options.
  std::array<reach::DeviationBounds, 3> bounds_by_estimator;
  reach::DeviationBounds bounds;
  int episodes_run = 0, episodes_collided = 0;
  int fit_episodes = 0, calibration_episodes = 0;
  double seconds = 0;
};

inline constexpr double kNominalWeights[] = {1, 1.5, 2, 3, 5, 8, 13};

// A conformal level a needs n >= (1 - a) / a scores per cell, else its quantile is +inf (a label
// always plausible, an infinite tube). A cell (controller, label) gets at most one score per
// calibration episode of its label, so fewer episodes per label can never reach the level; and
// joint tubes need segments that outlast the horizon. Train() itself accepts any count (small
// test models) and reports the cells below the level in the manifest; the commands refuse a run
// with a shortfall before any episode, each naming its own flag or keyword.
struct CalibrationShortfall {
  bool in_scenario = false;  // the scenario's key (else a TrainingOptions field) is at fault
  std::string key;           // "calibration_episodes", "bounds.alpha", or a scenario key
  std::string why;
};
std::optional<CalibrationShortfall> FindCalibrationShortfall(const sim::Scenario& scenario,
                                                             const TrainingOptions& options);

TrainingResult Train(const sim::Scenario& scenario, const TrainingOptions& options);

// The eta* the Bayesian confidence assumes (`recovery.eta_star: auto`): the smallest threshold
// that each of the scenario's controllers meets with probability `p_meet` (the scenario's
// p_meet_given_good) on its calibration windows under the failure it is tuned for (its `model`,
// nominal included): the largest over those pairs of the ceil(p_meet n)-th smallest
// eta = ||alpha|| of the pair's n windows. 0 if no pair has a window. A fixed eta* that every
// controller meets under most failures (paper_sim's 0.25 passes c1 on the nominal robot in 92%
// of the windows) makes the confidence learn little about which controller is matched.
double MatchedEtaStar(const sim::Scenario& scenario, const trees::SampleSet& calibration,
                      double p_meet);

// manifest.json's text for a training run: the scenario, the options and the run's statistics
// (WriteModel writes it; the Python module shows it for a model trained in memory).
std::string ManifestJson(const sim::Scenario& scenario, const TrainingOptions& options,
                         const TrainingResult& result);

// Writes MODEL_DIR: samples.csv (with a delta column), calibration.csv, windows.csv, tree.json,
// bounds.json (the chosen estimator) and bounds-<estimator>.json for each, calibration.json (the
// plausible-set scores), manifest.json. Each file atomically.
void WriteModel(const std::filesystem::path& dir, const sim::Scenario& scenario,
                const TrainingOptions& options, const TrainingResult& result);

}  // namespace dtmr::recovery
