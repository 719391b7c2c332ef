#pragma once
// The offline certifier: deviation bounds from simulated episodes, and safe/unsafe verdicts with
// certificates for every controller-failure pair along the scenario's reference task.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/job_runner.hpp"
#include "reach/deviation_bounds.hpp"
#include "reach/safe_set.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::verify {

struct CampaignOptions {
  int episodes = 0;        // per pair; 0: the scenario's training.episodes
  std::uint64_t seed = 1;  // episode e of pair p uses seed + 7919 p + e
  double duration = 0.0;   // 0: training.duration, else the scenario's duration
  bool IsValid(std::string* why) const;
};

// Feeds one episode's log (true positions, predictions) to the recorder; the stop's plans rolled
// out in the failure's model (sim::StopPlanUnder), as training records them.
void RecordEpisode(const sim::Scenario& scenario, const sim::EpisodeResult& episode,
                   const std::string& controller, const std::string& failure,
                   reach::DeviationRecorder* recorder);

// Runs every controller under every trained failure ("nominal" included), failure from t = 0,
// with the training start jitter. `progress(done, total)` is called after each episode.
reach::DeviationRecorder CollectDeviations(const sim::Scenario& scenario,
                                           const CampaignOptions& options,
                                           const std::function<void(int, int)>& progress = {});

struct CertifyOptions {
  int stride = 10;         // certify every stride-th control period of the reference run
  std::uint64_t seed = 1;  // seed of the reference runs
  bool write_certificates = true;
  reach::FootprintOptions footprint;  // the robot's disc as a circumscribed polygon (or square)
  // The pairs are jobs (common/job_runner.hpp): threads per process (0: its cores), and where
  // their outcomes are recorded for a resumed run (Certify sets the run id).
  int threads = 0;
  JobRecordOptions record;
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

// The controllers that are certified, in order. Certification treats every controller alike:
// a controller joins (the fail-safe stop, say) by being in this list.
std::vector<std::string> CertifiedControllers(const sim::Scenario& scenario);

// The reference run of a pair: `controller` deployed under `failure` from the scenario's start
// (failure from t = 0, seed `seed`), with a freshly built controller, so that it is reproduced
// bit for bit (warm starts included) by running it again.
struct ReferenceStep {
  mpc::State observed = mpc::State::Zero();  // the state the controller planned from
  std::vector<geometry::Point2> plan;        // its prediction x_p(0..N); empty if unusable
};
std::vector<ReferenceStep> RunReference(const sim::Scenario& scenario,
                                        const std::string& controller, const std::string& failure,
                                        std::uint64_t seed);

// Certifies along the reference task: for each pair (c, f), every stride-th prediction of c's
// reference run under f is inflated by sigma[c][f] and the footprint of f and decided exactly.
// Writes into `out_dir`: certificates/<c>__<f>__step<k>.json, run.json (the reference runs'
// states and verdicts, for `dtmr check --run` and `dtmr certify --replay`), verdicts.csv,
// summary.csv, summary.md and bounds.json (a copy of the bounds used). The trusted inputs are not
// written here: `dtmr trusted` writes them, apart from the certificates.
CertifyReport Certify(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                      const CertifyOptions& options, const std::string& out_dir,
                      const std::function<void(int, int)>& progress = {});

// Why a certificate is not the one its reference run gives ("" if it is): its scenario, step,
// state and prediction must be the run's, bit for bit. Outside the trusted base.
std::string MatchCertificate(const std::string& certificate_text, const sim::Scenario& scenario,
                             const std::vector<ReferenceStep>& run);

struct ReplayReport {
  int pairs = 0, steps = 0, certificates = 0;
  std::vector<std::string> mismatches;  // one line each; empty: the run is reproduced
};

// `dtmr certify --replay CERT_DIR`: re-runs every pair's reference run named in CERT_DIR/run.json
// (its seed and stride), and confirms the logged states, the verdicts (recomputed with `bounds`
// and the run's footprint) and each certificate's statement, state and plan bit for bit. Bad
// input (no run.json, another scenario) throws InputError.
ReplayReport Replay(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                    const std::string& cert_dir,
                    const std::function<void(int, int)>& progress = {});

// The trusted inputs of the checker as JSON (version 2, exact rationals): the scenario's name and
// digest, the digest of the bounds file's bytes, the map, the robot, dt, every failure's
// effective-model parameters and every certified controller's model. `dtmr trusted` writes it.
std::string TrustedInputsJson(const sim::Scenario& scenario, const std::string& bounds_text);

}  // namespace dtmr::verify
