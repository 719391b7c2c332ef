#include "cli/job_options.hpp"

#include <cmath>

#include "common/atomic_file.hpp"
#include "proofs/sha256.hpp"

namespace dtmr::cli {

namespace fs = std::filesystem;

void AddResumeFlag(CLI::App* command, bool* resume) {
  command->add_flag("--resume", *resume,
                    "Continue an interrupted run: skip the jobs recorded in the output directory "
                    "(OUT/.dtmr-jobs) by an earlier run with the same inputs");
}

JobListOptions MakeJobListOptions(const std::string& name, const fs::path& out, int threads,
                                  bool resume, const std::string& run_id) {
  JobListOptions o;
  o.name = name;
  o.threads = threads;
  o.record.dir = out;
  o.record.resume = resume;
  o.record.run_id = run_id;
  return o;
}

std::string ModelDigest(const fs::path& dir) {
  std::string all;
  for (const char* name :
       {"manifest.json", "tree.json", "samples.csv", "calibration.json", "bounds.json",
        "bounds-max.json", "bounds-conformal.json", "bounds-joint-conformal.json"}) {
    if (!fs::is_regular_file(dir / name)) continue;
    const std::string bytes = ReadFileToString(dir / name);
    all += std::string(name) + '\n' + std::to_string(bytes.size()) + '\n' + bytes;
  }
  return proofs::Sha256Hex(all);
}

void JobProgress::Update(std::size_t done, std::size_t total) {
  const auto now = Clock::now();
  if (!started_) {
    started_ = true;
    first_done_ = done;
    start_ = now;
  }
  std::string detail = std::to_string(done) + "/" + std::to_string(total) + " " + unit_;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  if (done > first_done_ && seconds > 0) {
    const double rate = static_cast<double>(done - first_done_) / seconds;
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, ", %.3g/s, %.0f s left", rate,
                  std::ceil(static_cast<double>(total - done) / rate));
    detail += buffer;
  }
  progress_.Update(static_cast<double>(done), static_cast<double>(total), detail);
}

}  // namespace dtmr::cli
