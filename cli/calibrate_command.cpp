// dtmr calibrate: the plausible sets calibrated on the loop's own windows as well
// (recovery/loop_calibration.hpp). Appends one round of loop scores per scheme and round to
// MODEL_DIR/calibration.json, rewritten atomically after each round; the schedule's scores and
// earlier rounds are kept. Exit 0, or 2 for bad input.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/job_options.hpp"
#include "cli/options.hpp"
#include "cli/progress.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "recovery/loop_calibration.hpp"
#include "recovery/model.hpp"

namespace dtmr::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string scenario, model, safety_check;
  std::vector<std::string> schemes{"knn", "boundary"};
  int rounds = 1;
  bool resume = false;
  recovery::LoopCalibrationOptions options;
};

int RunCalibrateCommand(CalibrateArgs a) {
  a.options.schemes.clear();
  for (const std::string& s : a.schemes)
    a.options.schemes.push_back(*recovery::ParseUncertainty(s));
  a.options.safety_check = ParseSafetyCheckFlag(a.safety_check);
  std::string why;
  if (!a.options.IsValid(&why)) throw InputError("command line", 0, "calibrate options", why);
  const sim::Scenario scenario = sim::LoadScenario(a.scenario);
  auto model = recovery::Model::Load(a.model, &scenario);
  const fs::path file = fs::path(a.model) / "calibration.json";
  std::cout << "calibrating " << file.string() << " on the loop's own windows (level "
            << scenario.recovery.plausible_alpha << ")\n";
  const std::uint64_t base_seed = a.options.seed;
  for (int round = 1; round <= a.rounds; ++round) {
    // Each round's episodes are new ones (round k of the model, earlier runs' rounds counted,
    // has seed S + k - 1); its loop runs with the thresholds of every earlier round.
    std::size_t earlier = 0;
    for (recovery::Uncertainty s : a.options.schemes) {
      earlier = std::max(earlier, model->plausible().loop_rounds(s).size());
    }
    a.options.seed = base_seed + earlier;
    a.options.record.dir = a.model;
    a.options.record.resume = a.resume;
    a.options.record.run_id = "model " + ModelDigest(a.model);
    JobProgress progress("calibrate", "episodes");
    a.options.progress = [&](int done, int total) { progress.Update(done, total); };
    const auto summaries = recovery::RunLoopCalibration(scenario, *model, a.options);
    progress.Done();
    recovery::PlausibleSetCalibration calibration = model->plausible();
    for (const auto& s : summaries) calibration.AddLoopRound(s.scheme, s.scores);
    WriteFileAtomically(
        file, calibration.ToJson(model->tree().controller_names(), model->tree().label_names()));
    RemoveJobRecord(a.options.record);
    for (const auto& s : summaries) {
      std::cout << "  round " << calibration.loop_rounds(s.scheme).size() << " " << std::left
                << std::setw(9) << recovery::ToString(s.scheme) << s.scores.episodes
                << " episodes (full-" << recovery::ToString(s.scheme) << ", seed " << s.scores.seed
                << "), " << s.windows << " clean windows; " << s.cells_calibrated
                << " cells with enough windows; thresholds raised in " << s.cells_raised
                << ", lowered in " << s.cells_lowered << "\n";
    }
    if (round < a.rounds) model = recovery::Model::Load(a.model, &scenario);
  }
  return 0;
}

}  // namespace

void AddCalibrateCommand(CLI::App& app, Context& context) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cal = app.add_subcommand(
      "calibrate", "Calibrate the plausible sets on the recovery loop's own windows as well");
  cal->add_option("--scenario", a->scenario, "Scenario YAML")->required();
  cal->add_option("--model", a->model,
                  "Model directory (from dtmr train; calibration.json is "
                  "rewritten)")
      ->required();
  cal->add_option("--episodes", a->options.episodes, "Loop episodes per scheme")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000000));
  cal->add_option(
         "--rounds", a->rounds,
         "Rounds, each run with the thresholds of the ones before (the model's k-th round has "
         "seed S + k - 1)")
      ->capture_default_str()
      ->check(IntegerIn(1, 100));
  cal->add_option("--seed", a->options.seed,
                  "Base seed (a stream disjoint from training's and the audit's)")
      ->capture_default_str()
      ->check(Seed());
  cal->add_option("--threads", a->options.threads, "Worker threads (default: all cores)")
      ->check(IntegerIn(0, kMaxThreads));
  cal->add_option("--schemes", a->schemes, "knn and/or boundary (each by its full policy's loop)")
      ->capture_default_str()
      ->check(UncertaintyName());
  AddSafetyCheckOption(cal, &a->safety_check);
  AddResumeFlag(cal, &a->resume);
  cal->callback([a, &context] { context.exit_code = RunCalibrateCommand(*a); });
}

}  // namespace dtmr::cli
