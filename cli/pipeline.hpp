#pragma once
// Pieces of the pipeline shared by `dtmr train/run/campaign` and `dtmr demo`.
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "recovery/model.hpp"
#include "recovery/policy.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/training.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::cli {

// Trains with a progress display and writes the model directory.
recovery::TrainingResult TrainModel(const sim::Scenario& scenario,
                                    recovery::TrainingOptions options, const std::string& out);

// One episode under a policy (recovery/policy.hpp).
struct RunSpec {
  std::string failure = "nominal";
  recovery::PolicyKind policy = recovery::PolicyKind::kFullKnn;
  std::uint64_t seed = 1;
  double onset = -1;  // < 0: the scenario's failure_onset; else in [0, duration]
  bool trust_detection = false;
  std::vector<std::string> add_failures;
  double plausible_alpha = 0;                         // 0: the scenario's recovery.plausible_alpha
  std::optional<recovery::SafetyCheck> safety_check;  // unset: the scenario's
  bool plans = false;                                 // also write plans.csv
  int solve_threads = 1;  // RecoveryOptions::solve_threads (the same plans for every count)
};

// Checks a RunSpec against the scenario and the model (the failure, the onset, the operator's
// failures) before any work; InputError naming the flag otherwise.
void CheckRunSpec(const sim::Scenario& scenario, const recovery::Model* model, const RunSpec& spec);

struct RunOutcome {
  sim::EpisodeResult episode;
  std::unique_ptr<recovery::RecoveryLoop> loop;  // null for policy none
};

RunOutcome RunPolicy(const sim::Scenario& scenario, const recovery::Model* model,
                     const RunSpec& spec, const std::function<void(double)>& on_step);
// trajectory.csv, summary.json, trajectory.svg, and for the loop decisions.csv + figures.
void WriteRun(const std::filesystem::path& dir, const sim::Scenario& scenario,
              const recovery::Model* model, const RunOutcome& run, const std::string& title,
              bool plans = false);

}  // namespace dtmr::cli
