#include "common/job_runner.hpp"

#include <sched.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <regex>
#include <stdexcept>
#include <thread>

#include "common/atomic_file.hpp"
#include "common/byte_stream.hpp"
#include "common/input_error.hpp"
#include "common/mpi_session.hpp"
#include "common/throw.hpp"

namespace dtmr {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using mpi::internal::Message;

constexpr char kRecordMagic[] = "dtmr-job-record";
constexpr std::uint64_t kRecordVersion = 1;
constexpr std::size_t kNoJob = std::numeric_limits<std::size_t>::max();

// The environment's integer `name`, or -1 if it is not set (or not a number >= 0).
long EnvIndex(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return -1;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  return *end == '\0' && x >= 0 ? x : -1;
}

// FNV-1a: every rank checks that it built the job list rank 0 built.
std::uint64_t Fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

bool job_reports = true;

struct Failure {
  std::size_t index = kNoJob;  // kNoJob: not a job (a rank with another job list)
  int rank = 0;
  bool input_error = false;
  std::string what;
};

// Runs job i (or the test hook's failure), catching what it throws into `failure`.
std::optional<std::string> RunOne(const std::function<std::string(std::size_t)>& job, std::size_t i,
                                  Failure* failure) {
  failure->index = i;
  failure->rank = mpi::Rank();
  try {
    if (EnvIndex("DTMR_TEST_FAIL_JOB") == static_cast<long>(i))
      throw std::runtime_error("DTMR_TEST_FAIL_JOB=" + std::to_string(i) + " (a test hook)");
    if (const long ms = EnvIndex("DTMR_TEST_JOB_DELAY_MS"); ms > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    return job(i);
  } catch (const InputError& e) {
    failure->input_error = true;
    failure->what = e.what();
  } catch (const std::exception& e) {
    failure->what = e.what();
  } catch (...) {
    failure->what = "an unknown exception";
  }
  return std::nullopt;
}

// OUT/.dtmr-jobs/batch-NNNNNN.rec: the results of some jobs, each file written atomically.
class Record {
 public:
  Record(const JobRecordOptions& options, std::size_t n)
      : options_(options),
        n_(n),
        dir_(options.dir.empty() ? fs::path() : JobRecordDirectory(options.dir)) {}

  bool enabled() const { return !dir_.empty(); }
  const fs::path& dir() const { return dir_; }

  // The results recorded by an earlier run (resume); refuses a record without resume.
  std::size_t Load(std::vector<std::optional<std::string>>* results) {
    if (!enabled()) return 0;
    const std::vector<std::pair<int, fs::path>> files = BatchFiles();
    if (!options_.resume) {
      if (files.empty()) return 0;
      throw InputError(dir_.string(), 0, "",
                       "holds the record of an unfinished run (" + std::to_string(files.size()) +
                           " batch files): add --resume to continue it, or remove " +
                           dir_.string() + " to start again");
    }
    std::size_t loaded = 0;
    for (const auto& [number, file] : files) {
      const std::string text = ReadFileToString(file);
      ByteReader r(text, file.string());
      if (r.Str() != kRecordMagic || r.U64() != kRecordVersion)
        throw InputError(file.string(), 0, "", "not a dtmr job record (version 1)");
      const std::string run_id = r.Str();
      if (run_id != options_.run_id)
        throw InputError(file.string(), 0, "run",
                         "was recorded by another run (" + run_id + "), not by this one (" +
                             options_.run_id + "): resume with that run's arguments, or remove " +
                             dir_.string());
      if (r.U64() != n_) throw InputError(file.string(), 0, "jobs", "another job count");
      const std::size_t count = r.Count(16);
      for (std::size_t k = 0; k < count; ++k) {
        const std::uint64_t i = r.U64();
        if (i >= n_ || (*results)[i])
          throw InputError(file.string(), 0, "",
                           "corrupt job record: job " + std::to_string(i) +
                               (i >= n_ ? " out of range" : " recorded twice"));
        (*results)[i] = r.Str();
        ++loaded;
      }
      r.End();
      next_batch_ = std::max(next_batch_, number + 1);
    }
    return loaded;
  }

  void WriteBatch(const std::vector<std::size_t>& jobs,
                  const std::vector<std::optional<std::string>>& results) {
    if (!enabled() || jobs.empty()) return;
    EnsureDirectory(dir_);
    ByteWriter w;
    w.Str(kRecordMagic);
    w.U64(kRecordVersion);
    w.Str(options_.run_id);
    w.U64(n_);
    w.U64(jobs.size());
    for (std::size_t i : jobs) {
      w.U64(i);
      w.Str(*results[i]);
    }
    char name[32];
    std::snprintf(name, sizeof name, "batch-%06d.rec", next_batch_++);
    WriteFileAtomically(dir_ / name, w.bytes());
  }

 private:
  std::vector<std::pair<int, fs::path>> BatchFiles() const {
    std::vector<std::pair<int, fs::path>> files;
    std::error_code ec;
    if (!fs::is_directory(dir_, ec)) return files;
    static const std::regex kName("batch-([0-9]{6})\\.rec");
    for (const auto& entry : fs::directory_iterator(dir_)) {
      std::smatch m;
      const std::string name = entry.path().filename().string();
      // Anything else (a temporary file of a batch being written when the run was killed) is
      // not part of the record.
      if (std::regex_match(name, m, kName)) files.emplace_back(std::stoi(m[1]), entry.path());
    }
    std::sort(files.begin(), files.end());
    return files;
  }

  const JobRecordOptions& options_;
  std::size_t n_;
  fs::path dir_;
  int next_batch_ = 0;
};

// The error that ends a run with a failed job.
[[noreturn]] void ThrowFailure(const Failure& f, std::size_t n, const JobListOptions& options,
                               const Record& record) {
  std::string m = options.name + ": ";
  if (f.index == kNoJob) {
    m += f.what;
  } else {
    m += "job " + std::to_string(f.index) + " of " + std::to_string(n);
    if (options.describe) m += " (" + options.describe(f.index) + ")";
    m += " failed";
    if (mpi::Size() > 1) m += " on rank " + std::to_string(f.rank);
    m += ": " + f.what;
  }
  if (record.enabled())
    m += "; the jobs finished before it are recorded in " + record.dir().string() +
         " (--resume continues the run)";
  if (f.input_error) throw InputError("", 0, "", m);
  throw std::runtime_error(m);
}

// Rank 0: hands out the jobs to its own threads and to the other ranks, keeps the results and
// the record, shows progress.
class Coordinator {
 public:
  Coordinator(std::size_t n, const std::function<std::string(std::size_t)>& job,
              const JobListOptions& options)
      : n_(n),
        job_(job),
        options_(options),
        record_(options.record, n),
        results_(n),
        per_rank_(mpi::Size(), 0) {}
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  std::vector<std::string> Run() {
    done_ = record_.Load(&results_);
    for (std::size_t i = 0; i < n_; ++i) {
      if (!results_[i]) todo_.push_back(i);
    }
    if (mpi::Size() > 1) mpi::internal::SetServing();
    const int threads = options_.threads > 0 ? options_.threads : DefaultJobThreads();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads && static_cast<std::size_t>(t) < todo_.size(); ++t)
      pool.emplace_back([this] { Work(); });
    try {
      Serve();
    } catch (...) {  // a batch that cannot be written, a progress callback that threw
      {
        std::lock_guard lock(mutex_);
        stop_ = true;
      }
      for (auto& t : pool) t.join();
      throw;
    }
    for (auto& t : pool) t.join();
    std::unique_lock lock(mutex_);
    // After a success the results go to the outputs; the batches of a long run stay until the
    // command has written them (RemoveJobRecord). A short run that succeeds leaves no record.
    if (failure_) {
      RecordFinished();
      ThrowFailure(*failure_, n_, options_, record_);
    }
    lock.unlock();
    if (options_.progress) options_.progress(n_, n_);
    if (mpi::Size() > 1 && job_reports) {
      std::string line = "[" + options_.name + "] " + std::to_string(done_here_) + " jobs over " +
                         std::to_string(mpi::Size()) + " ranks:";
      for (std::size_t r = 0; r < per_rank_.size(); ++r)
        line += (r ? ", " : " ") + std::to_string(per_rank_[r]);
      if (done_ > done_here_)
        line += " (" + std::to_string(done_ - done_here_) + " recorded before)";
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::vector<std::string> out;
    out.reserve(n_);
    for (auto& r : results_) out.push_back(std::move(*r));
    return out;
  }

 private:
  // The calling thread: messages from the other ranks, batches of the record, progress.
  void Serve() {
    const long kill_after = EnvIndex("DTMR_TEST_KILL_AFTER_JOBS");
    const bool several = mpi::Size() > 1;
    auto last_batch = Clock::now(), last_progress = Clock::time_point{};
    std::unique_lock lock(mutex_);
    for (;;) {
      if (several) {
        lock.unlock();
        Message m;
        while (mpi::internal::Poll(&m)) Handle(m);
        lock.lock();
      }
      if (failure_ || done_ == n_) break;
      if (kill_after >= 0 && done_here_ >= static_cast<std::size_t>(kill_after)) {
        RecordFinished();
        std::raise(SIGKILL);
      }
      const auto now = Clock::now();
      if (!unrecorded_.empty() &&
          std::chrono::duration<double>(now - last_batch).count() >= options_.record_interval) {
        RecordFinished();
        last_batch = now;
      }
      if (options_.progress && now - last_progress >= std::chrono::milliseconds(100)) {
        last_progress = now;
        const std::size_t done = done_;
        lock.unlock();
        options_.progress(done, n_);
        lock.lock();
      }
      cv_.wait_for(lock, several ? std::chrono::milliseconds(1) : std::chrono::milliseconds(50));
    }
    stop_ = true;
  }

  // A thread of rank 0.
  void Work() {
    for (;;) {
      std::size_t i;
      {
        std::lock_guard lock(mutex_);
        if (stop_ || failure_ || next_ >= todo_.size()) return;
        i = todo_[next_++];
      }
      Failure f;
      std::optional<std::string> result = RunOne(job_, i, &f);
      {
        std::lock_guard lock(mutex_);
        if (result) {
          Store(i, std::move(*result), 0);
        } else if (!failure_) {
          failure_ = std::move(f);
        }
      }
      cv_.notify_all();
      if (!result) return;
    }
  }

  void Store(std::size_t i, std::string bytes, int rank) {
    results_[i] = std::move(bytes);
    ++per_rank_[rank];
    ++done_;
    ++done_here_;
    unrecorded_.push_back(i);
  }

  void RecordFinished() {
    std::sort(unrecorded_.begin(), unrecorded_.end());
    record_.WriteBatch(unrecorded_, results_);
    unrecorded_.clear();
  }

  // One message from another rank.
  void Handle(const Message& m) {
    const std::string source = "rank " + std::to_string(m.source);
    ByteReader r(m.bytes, source);
    std::lock_guard lock(mutex_);
    if (m.tag == mpi::internal::kRequest) {
      const std::uint64_t n = r.U64(), id = r.U64(), wanted = r.U64();
      if ((n != n_ || id != Fnv1a(options_.name + '\n' + options_.record.run_id)) && !failure_) {
        failure_ = Failure{kNoJob, m.source, true,
                           source + " built another job list (" + std::to_string(n) +
                               " jobs; rank 0: " + std::to_string(n_) +
                               "): do all ranks read the same input files?"};
      }
      ByteWriter w;
      std::vector<std::size_t> given;
      while (!failure_ && given.size() < wanted && next_ < todo_.size())
        given.push_back(todo_[next_++]);
      w.U64(given.size());
      for (std::size_t i : given) w.U64(i);
      mpi::internal::Send(m.source, mpi::internal::kAssign, w.bytes());
    } else if (m.tag == mpi::internal::kResult) {
      const std::uint64_t i = r.U64();
      std::string bytes = r.Str();
      r.End();
      DTMR_THROW_UNLESS(i < n_ && !results_[i],
                        source << " sent job " << i << " of " << n_ << " twice or out of range");
      Store(i, std::move(bytes), m.source);
    } else if (m.tag == mpi::internal::kFailure) {
      Failure f;
      f.index = r.U64();
      f.rank = m.source;
      f.input_error = r.Bool();
      f.what = r.Str();
      if (!failure_) failure_ = std::move(f);
    }
  }

  const std::size_t n_;
  const std::function<std::string(std::size_t)>& job_;
  const JobListOptions& options_;
  Record record_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::optional<std::string>> results_;
  std::vector<std::size_t> todo_;  // jobs not recorded, in order
  std::size_t next_ = 0;           // todo_[next_] is the next job handed out
  std::size_t done_ = 0, done_here_ = 0;
  std::vector<std::size_t> unrecorded_;
  std::vector<std::size_t> per_rank_;  // jobs run by each rank in this run
  std::optional<Failure> failure_;
  bool stop_ = false;
};

// A rank other than 0: asks rank 0 for a job whenever one of its threads is idle, sends each
// result as it is finished, then waits for rank 0 to end the run.
class Worker {
 public:
  Worker(std::size_t n, const std::function<std::string(std::size_t)>& job,
         const JobListOptions& options)
      : n_(n), job_(job), options_(options) {}
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  [[noreturn]] void Run() {
    mpi::internal::SetServing();
    threads_ = options_.threads > 0 ? options_.threads : DefaultJobThreads();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads_; ++t) pool.emplace_back([this] { Work(); });
    bool released = false;
    try {
      released = Exchange();
    } catch (const std::exception& e) {  // a message that cannot be read: a bug
      std::fprintf(stderr, "dtmr: internal error on rank %d: %s\n", mpi::Rank(), e.what());
      mpi::Abort(3);
      std::abort();
    }
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    for (auto& t : pool) t.join();
    // After a failure rank 0 ends the run (mpi::Abort); else it releases us when it is done.
    while (!released) {
      Message m;
      while (!released && mpi::internal::Poll(&m)) released = m.tag == mpi::internal::kRelease;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    mpi::Finalize();
    std::exit(0);
  }

 private:
  // Requests, assignments and results until the job list is done here (or failed); true if rank 0
  // released this rank on the way.
  bool Exchange() {
    bool requested = false, released = false;
    std::unique_lock lock(mutex_);
    for (;;) {
      while (!outbox_.empty()) {
        auto [i, bytes] = std::move(outbox_.front());
        outbox_.pop_front();
        lock.unlock();
        ByteWriter w;
        w.U64(i);
        w.Str(bytes);
        mpi::internal::Send(0, mpi::internal::kResult, w.bytes());
        lock.lock();
      }
      if (failure_) {
        ByteWriter w;
        w.U64(failure_->index);
        w.Bool(failure_->input_error);
        w.Str(failure_->what);
        lock.unlock();
        mpi::internal::Send(0, mpi::internal::kFailure, w.bytes());
        return false;
      }
      const int idle = threads_ - running_ - static_cast<int>(queue_.size());
      if (no_more_ && queue_.empty() && running_ == 0) return released;
      if (!no_more_ && !requested && idle > 0) {
        ByteWriter w;
        w.U64(n_);
        w.U64(Fnv1a(options_.name + '\n' + options_.record.run_id));
        w.U64(static_cast<std::uint64_t>(idle));
        lock.unlock();
        mpi::internal::Send(0, mpi::internal::kRequest, w.bytes());
        lock.lock();
        requested = true;
      }
      lock.unlock();
      Message m;
      while (mpi::internal::Poll(&m)) {
        if (m.tag == mpi::internal::kRelease) {
          released = true;  // rank 0 is done without us (it needs no further result)
          continue;
        }
        if (m.tag != mpi::internal::kAssign) continue;
        ByteReader r(m.bytes, "rank 0");
        const std::size_t count = r.Count(8);
        std::lock_guard guard(mutex_);
        for (std::size_t k = 0; k < count; ++k) queue_.push_back(r.U64());
        if (count == 0) no_more_ = true;
        requested = false;
      }
      cv_.notify_all();
      lock.lock();
      if (released) {
        no_more_ = true;
        queue_.clear();
      }
      cv_.wait_for(lock, std::chrono::milliseconds(1));
    }
  }

  void Work() {
    for (;;) {
      std::size_t i;
      {
        std::unique_lock lock(mutex_);
        cv_.wait(lock, [&] { return stop_ || failure_ || no_more_ || !queue_.empty(); });
        if (stop_ || failure_ || queue_.empty()) return;
        i = queue_.front();
        queue_.pop_front();
        ++running_;
      }
      Failure f;
      std::optional<std::string> result = RunOne(job_, i, &f);
      {
        std::lock_guard lock(mutex_);
        --running_;
        if (result) {
          outbox_.emplace_back(i, std::move(*result));
        } else if (!failure_) {
          failure_ = std::move(f);
        }
      }
      cv_.notify_all();
    }
  }

  const std::size_t n_;
  const std::function<std::string(std::size_t)>& job_;
  const JobListOptions& options_;
  int threads_ = 1;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::size_t> queue_;
  std::deque<std::pair<std::size_t, std::string>> outbox_;
  int running_ = 0;
  bool no_more_ = false, stop_ = false;
  std::optional<Failure> failure_;
};

}  // namespace

void SetJobReports(bool on) {
  job_reports = on;
}

bool JobListOptions::IsValid(std::string* why) const {
  std::string reason;
  if (threads < 0) {
    reason = "threads must be >= 0 (0: all cores), got " + std::to_string(threads);
  } else if (!(record_interval > 0)) {
    reason = "record_interval must be > 0 s";
  } else if (record.resume && record.dir.empty()) {
    reason = "resume needs a record directory";
  }
  if (why) *why = reason;
  return reason.empty();
}

std::vector<std::string> RunJobList(std::size_t n,
                                    const std::function<std::string(std::size_t)>& job,
                                    const JobListOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid job list options: " << why);
  if (!mpi::IsRoot()) Worker(n, job, options).Run();
  return Coordinator(n, job, options).Run();
}

std::filesystem::path JobRecordDirectory(const std::filesystem::path& out) {
  return out / ".dtmr-jobs";
}

void RemoveJobRecord(const JobRecordOptions& record) {
  if (record.dir.empty() || !mpi::IsRoot()) return;
  std::error_code ec;
  fs::remove_all(JobRecordDirectory(record.dir), ec);
  if (ec)
    throw InputError(JobRecordDirectory(record.dir).string(), 0, "",
                     "cannot remove the job record: " + ec.message());
}

int DefaultJobThreads() {
  const int machine = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int allowed = CPU_COUNT(&set);
    if (allowed > 0 && allowed < machine) return allowed;  // bound by the launcher or a cgroup
  }
  return std::max(1, machine / std::max(1, mpi::LocalSize()));
}

}  // namespace dtmr
