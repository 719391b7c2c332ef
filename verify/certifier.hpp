#pragma once
// The offline certifier: deviation bounds from simulated episodes, and safe/unsafe verdicts with
// certificates for every controller-failure pair along the scenario's reference task.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "reach/deviation_bounds.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::verify {

struct CampaignOptions {
  int episodes = 0;        // per pair; 0: the scenario's training.episodes
  std::uint64_t seed = 1;  // episode e of pair p uses seed + 7919 p + e
  double duration = 0.0;   // 0: training.duration, else the scenario's duration
  bool IsValid(std::string* why) const;
};

// Feeds one episode's log (true positions, predictions) to the recorder.
void RecordEpisode(const sim::EpisodeResult& episode, const std::string& controller,
                   const std::string& failure, reach::DeviationRecorder* recorder);

// Runs every controller under every trained failure ("nominal" included), failure from t = 0,
// with the training start jitter. `progress(done, total)` is called after each episode.
reach::DeviationRecorder CollectDeviations(const sim::Scenario& scenario,
                                           const CampaignOptions& options,
                                           const std::function<void(int, int)>& progress = {});

struct CertifyOptions {
  int stride = 10;         // certify every stride-th control period of the reference run
  std::uint64_t seed = 1;  // seed of the reference runs
  bool write_certificates = true;
  bool IsValid(std::string* why) const;
};

struct StepVerdict {
  std::string controller, failure;
  int step = 0;
  double time = 0;
  std::string verdict;      // safe | unsafe | unknown | numerical_failure
  std::string summary;      // one line
  std::string certificate;  // file name relative to CERT_DIR ("" if none)
};

struct PairSummary {
  std::string controller, failure;
  int steps = 0, safe = 0, unsafe = 0, unknown = 0, numerical_failure = 0;
  double first_unsafe_time = -1;
};

struct CertifyReport {
  std::vector<StepVerdict> steps;
  std::vector<PairSummary> pairs;
  bool certificates_written = false;
  std::string note;  // why certificates were not written, if they were not
};

// Certifies along the reference task: for each pair (c, f), c is run under f (failure from t = 0,
// the scenario's start, seed `options.seed`); every stride-th prediction is inflated by
// sigma[c][f] and checked exactly. Writes, into `out_dir`: certificates/*.json, verdicts.csv,
// summary.csv, summary.md, trusted_inputs.json and bounds.json (a copy of the bounds used).
CertifyReport Certify(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                      const CertifyOptions& options, const std::string& out_dir,
                      const std::function<void(int, int)>& progress = {});

// The trusted inputs of the checker as JSON (exact rationals): the map, the robot, dt and every
// failure's effective-model parameters. `dtmr check --scenario` and dtmr-check --trusted use it.
std::string TrustedInputsJson(const sim::Scenario& scenario);

}  // namespace dtmr::verify
