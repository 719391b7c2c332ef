// The job runner in one process (common/job_runner.hpp): results in job order whatever the
// threads, a failing job named in the error with the finished jobs recorded, a resumed run that
// runs only the jobs not recorded, and the records it refuses. The byte streams the results
// travel in (common/byte_stream.hpp) give back every double bit for bit. Runs over several MPI
// ranks are tested by tests/mpi.
#include "common/job_runner.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/byte_stream.hpp"
#include "common/input_error.hpp"

namespace dtmr {
namespace {

namespace fs = std::filesystem;

class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = (fs::temp_directory_path() / "dtmr_jobs_XXXXXX").string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~ScratchDir() { fs::remove_all(path_); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Job i's result: its index and a value whose bits matter, plus work of varying length.
std::string Job(std::size_t i) {
  ByteWriter w;
  w.U64(i);
  w.F64(std::sqrt(static_cast<double>(i)) / 3.0);
  w.Str(std::string(i % 7, 'x'));
  return w.Take();
}

TEST(ByteStreamTest, DoublesComeBackBitForBit) {
  const std::vector<double> values = {0.1,
                                      -0.0,
                                      std::numeric_limits<double>::infinity(),
                                      std::numeric_limits<double>::denorm_min(),
                                      std::nextafter(1.0, 2.0),
                                      std::numeric_limits<double>::quiet_NaN()};
  ByteWriter w;
  w.F64s(values);
  w.Str(std::string("a\0b", 3));
  w.I64(-5);
  w.Bool(true);
  const std::string bytes = w.Take();
  ByteReader r(bytes, "test");
  const std::vector<double> back = r.F64s();
  ASSERT_EQ(back.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back[i]), std::bit_cast<std::uint64_t>(values[i]));
  EXPECT_EQ(r.Str(), std::string("a\0b", 3));
  EXPECT_EQ(r.I64(), -5);
  EXPECT_TRUE(r.Bool());
  EXPECT_NO_THROW(r.End());
}

TEST(ByteStreamTest, TruncatedOrOversizedInputIsAnInputErrorNamingTheSource) {
  ByteWriter w;
  w.Str("hello");
  const std::string bytes = w.Take();
  ByteReader truncated(std::string_view(bytes).substr(0, 10), "rank 2");
  try {
    truncated.Str();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "rank 2");
    EXPECT_NE(std::string(e.what()).find("exceeds the bytes left"), std::string::npos) << e.what();
  }
  ByteReader leftover(bytes, "x");
  EXPECT_THROW(leftover.End(), InputError);
  ByteWriter flag;
  flag.U64(2);
  ByteReader not_a_flag(flag.bytes(), "x");
  EXPECT_THROW(not_a_flag.Bool(), InputError);
}

TEST(JobRunnerTest, ResultsComeInJobOrderWhateverTheThreads) {
  JobListOptions o;
  std::size_t last_done = 0;
  o.progress = [&](std::size_t done, std::size_t total) {
    EXPECT_EQ(total, 200u);
    EXPECT_GE(done, last_done);
    last_done = done;
  };
  for (int threads : {1, 2, 5}) {
    o.threads = threads;
    last_done = 0;
    const std::vector<std::string> results = RunJobList(200, Job, o);
    ASSERT_EQ(results.size(), 200u);
    for (std::size_t i = 0; i < results.size(); ++i) EXPECT_EQ(results[i], Job(i)) << i;
    EXPECT_EQ(last_done, 200u);
  }
  o.progress = nullptr;
  EXPECT_TRUE(RunJobList(0, Job, o).empty());
}

TEST(JobRunnerTest, AFailedJobIsNamedAndTheFinishedOnesAreRecordedForAResumedRun) {
  ScratchDir dir;
  JobListOptions o;
  o.name = "test";
  o.threads = 2;
  o.record.dir = dir.path();
  o.record.run_id = "run A";
  o.describe = [](std::size_t i) { return "job number " + std::to_string(i); };
  std::atomic<int> calls{0};
  std::atomic<bool> failing_job_started{false};
  auto failing = [&](std::size_t i) {
    ++calls;
    if (i == 30) {
      failing_job_started = true;
      throw InputError("some.yaml", 3, "key", "bad value");
    }
    // The jobs after the failing one are slow once it has started, so that the other thread
    // cannot drain the list while the exception unwinds (a sanitizer build unwinds slowly): the
    // property asserted is that no job is handed out after the failure is stored.
    if (i > 30) {
      while (!failing_job_started) std::this_thread::yield();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return Job(i);
  };
  try {
    RunJobList(100, failing, o);
    FAIL() << "no error";
  } catch (const InputError& e) {  // an InputError stays one (exit code 2)
    const std::string m = e.what();
    EXPECT_NE(m.find("test: job 30 of 100 (job number 30) failed: some.yaml:3: key 'key': bad"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("--resume"), std::string::npos) << m;
  }
  const int first_calls = calls.load();
  EXPECT_LT(first_calls, 100);  // no job is handed out after the failure (2 threads: at most 1)
  ASSERT_TRUE(fs::is_directory(JobRecordDirectory(dir.path())));

  // Without resume, a record is refused; with it, only the jobs not recorded run.
  EXPECT_THROW(RunJobList(100, Job, o), InputError);
  o.record.resume = true;
  std::atomic<int> resumed_calls{0};
  const std::vector<std::string> results = RunJobList(
      100,
      [&](std::size_t i) {
        ++resumed_calls;
        return Job(i);
      },
      o);
  for (std::size_t i = 0; i < results.size(); ++i) EXPECT_EQ(results[i], Job(i)) << i;
  // Every job that finished in the first run was recorded: only the failed one and those never
  // started run again.
  EXPECT_EQ(resumed_calls.load(), 100 - (first_calls - 1));

  // Another run's record is refused, naming both runs.
  o.record.run_id = "run B";
  try {
    RunJobList(100, Job, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("recorded by another run (run A), not by this one (run "
                                         "B)"),
              std::string::npos)
        << e.what();
  }
  RemoveJobRecord(o.record);
  EXPECT_FALSE(fs::exists(JobRecordDirectory(dir.path())));
}

TEST(JobRunnerTest, ACorruptBatchIsRefusedByName) {
  ScratchDir dir;
  JobListOptions o;
  o.threads = 1;
  o.record.dir = dir.path();
  o.record.run_id = "r";
  auto failing = [](std::size_t i) {
    if (i == 20) throw std::runtime_error("stop");
    return Job(i);
  };
  EXPECT_THROW(RunJobList(40, failing, o), std::runtime_error);
  const fs::path batch = JobRecordDirectory(dir.path()) / "batch-000000.rec";
  ASSERT_TRUE(fs::exists(batch));
  const std::string bytes = ReadFileToString(batch);
  WriteFileAtomically(batch, bytes.substr(0, bytes.size() - 3));
  o.record.resume = true;
  try {
    RunJobList(40, Job, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), batch.string());
    EXPECT_NE(std::string(e.what()).find("corrupt job record"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dtmr
