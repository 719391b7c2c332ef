#pragma once
// What the job-running commands (train, certify, audit, campaign) share: the --resume flag, the
// job runner's options (common/job_runner.hpp) with the output directory as the record, a
// progress display of jobs done, rate and time left, and the digest of a model directory that a
// record names its inputs by.
#include <CLI/CLI.hpp>
#include <cstddef>
#include <filesystem>
#include <string>

#include "cli/progress.hpp"
#include "common/job_runner.hpp"

namespace dtmr::cli {

// Adds --resume to `command`.
void AddResumeFlag(CLI::App* command, bool* resume);

// The runner's options for a command writing into `out`: threads per process, the record in
// OUT/.dtmr-jobs (continued with `resume`), `run_id` naming what the jobs depend on.
JobListOptions MakeJobListOptions(const std::string& name, const std::filesystem::path& out,
                                  int threads, bool resume, const std::string& run_id);

// SHA-256 over the names and bytes of the files of a model directory that the jobs read
// (recovery::Model::Load and the audit's tubes: manifest.json, tree.json, samples.csv,
// calibration.json, bounds*.json; not windows.csv and calibration.csv, written for people).
std::string ModelDigest(const std::filesystem::path& dir);

// Progress over a job list: "[campaign]  40.0% 48/120 episodes, 2.1/s, 34 s left". The rate
// counts the jobs finished in this run, not those read from a record.
class JobProgress {
 public:
  JobProgress(const std::string& label, std::string unit) : progress_(label), unit_(unit) {}
  void Update(std::size_t done, std::size_t total);
  void Done() { progress_.Done(); }

 private:
  using Clock = std::chrono::steady_clock;
  Progress progress_;
  std::string unit_;
  bool started_ = false;
  std::size_t first_done_ = 0;
  Clock::time_point start_;
};

}  // namespace dtmr::cli
