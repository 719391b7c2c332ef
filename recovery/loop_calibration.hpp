#pragma once
// `dtmr calibrate`: the plausible sets calibrated on the run-time loop's own windows.
//
// Training calibrates each cell (controller c, failure y) on episodes driven by a random schedule
// of controllers (recovery/training_episode.hpp). The loop deploys a controller in states of its
// own choosing, and there the tree's errors can differ: on jackal_lab the loop keeps c3 on the
// nominal robot at speed after a false alarm, and the tree mislabels 8.9% of those windows
// against 2.3% of the schedule's, so a threshold of 0 (the schedule's) misses nominal in every
// one (benchmarks/RESULTS.md, "Support regions"). This runs episodes with the loop itself (the
// full policy of each scheme, the model's current thresholds, onsets and starts drawn as for the
// audit, failure labels in turn, a seed stream disjoint from training's, calibration's and the
// audit's) and scores, per episode and cell, one clean window drawn uniformly (reservoir
// sampling in time order, as training's calibration does): the true label's score under the
// scheme: one round. PlausibleSetCalibration pools the rounds and takes, per cell, the larger of
// the schedule's and the pooled rounds' quantile (recovery/calibration.hpp states the guarantee,
// and why rounds).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/job_runner.hpp"
#include "recovery/calibration.hpp"
#include "recovery/model.hpp"
#include "recovery/policy.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

struct LoopCalibrationOptions {
  int episodes = 200;  // per scheme (the failure labels take turns)
  std::uint64_t seed = 555;
  int threads = 0;  // 0: hardware concurrency
  std::vector<Uncertainty> schemes{Uncertainty::kKnn, Uncertainty::kBoundary};
  std::optional<SafetyCheck> safety_check;  // unset: the scenario's
  std::function<void(int, int)> progress;   // (done, total) over all schemes' episodes
  // Where the episodes' results are recorded for a resumed run; the caller's run id names the
  // model, RunLoopCalibration appends what the episodes depend on.
  JobRecordOptions record;
  // episodes >= 1, at least one scheme and none twice; else the reason in `why`.
  bool IsValid(std::string* why) const;
};

struct LoopCalibrationSummary {
  Uncertainty scheme = Uncertainty::kKnn;
  PlausibleSetCalibration::LoopScores scores;  // the round
  long windows = 0;  // clean labelled windows seen (all episodes, before the draw)
  // Cells with enough scores in this round for the scenario's level; the cells whose threshold
  // at that level the round raises, or lowers, against the model's (pooled with earlier rounds,
  // a round can lower one back towards the schedule's).
  int cells_calibrated = 0, cells_raised = 0, cells_lowered = 0;
};

// Runs one round (options.episodes per scheme) and returns its scores per scheme; the model is
// not changed (PlausibleSetCalibration::AddLoopRound applies them).
std::vector<LoopCalibrationSummary> RunLoopCalibration(const sim::Scenario& scenario,
                                                       const Model& model,
                                                       const LoopCalibrationOptions& options);

}  // namespace dtmr::recovery
