// dtmr train, campaign, certify and audit under `mpirun --oversubscribe -n 3` write every output
// file byte for byte as one process does (docs/scale-out.md); a run killed midway, or ended by a
// failing job, completes with --resume to the same files, and a record is never merged into
// another run. Tiny scenario (tests/fuzz/data/tiny.yaml): each command takes a second or two.
// DTMR_TEST_JOB_DELAY_MS makes its millisecond jobs last long enough for every rank to get some.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/csv.hpp"
#include "tests/cli/run_dtmr.hpp"

namespace dtmr {
namespace {

namespace fs = std::filesystem;
using cli_test::CommandResult;
using cli_test::kTiny;
using cli_test::RunShell;
using cli_test::ScratchDir;

constexpr bool kWithMpi = DTMR_TEST_MPI;

// `dtmr ARGS` in one process (ranks 0) or under mpirun with `ranks` processes, with the
// environment variables `env` ("NAME=value").
CommandResult RunDtmr(int ranks, const std::string& args,
                      const std::vector<std::string>& env = {}) {
  std::string command;
  if (ranks == 0) {
    for (const auto& e : env) command += e + " ";
  } else {
    command = std::string(DTMR_MPIEXEC) + " -n " + std::to_string(ranks) + " --oversubscribe";
    if (::geteuid() == 0) command += " --allow-run-as-root";  // as CI may run
    for (const auto& e : env) command += " -x " + e;
    command += " ";
  }
  return RunShell(command + DTMR_EXE + " " + args);
}

// Every file under `dir`, relative, sorted.
std::vector<std::string> Files(const fs::path& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(fs::relative(e.path(), dir).string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// A file's bytes, without the wall times that no two runs share: manifest.json's
// training_seconds, the solver times (`seconds`) of a replay's decisions.csv.
std::string Content(const fs::path& file) {
  std::string text = ReadFileToString(file);
  if (file.filename() == "manifest.json")
    text = std::regex_replace(text, std::regex("\n *\"training_seconds\": [^\n]*"), "");
  if (file.filename() == "decisions.csv") {
    const CsvTable t = CsvTable::Parse(text, file.string());
    const std::size_t wall = t.Column("seconds");
    text.clear();
    for (std::size_t row = 0; row < t.rows(); ++row) {
      for (std::size_t c = 0; c < t.header().size(); ++c)
        text += (c == wall ? std::string() : t.Cell(row, c)) + ',';
      text += '\n';
    }
  }
  return text;
}

// The same files with the same bytes in both directories (and no record left in `b`).
void ExpectSameFiles(const fs::path& a, const fs::path& b) {
  const std::vector<std::string> files = Files(a);
  ASSERT_FALSE(files.empty()) << a;
  ASSERT_EQ(files, Files(b)) << a << " vs " << b;
  for (const auto& f : files) EXPECT_TRUE(Content(a / f) == Content(b / f)) << f << " differs";
}

// What a command prints, with its output directory's name replaced.
std::string Stdout(const CommandResult& r, const std::string& out) {
  std::string s = r.out;
  for (std::size_t at; (at = s.find(out)) != std::string::npos;) s.replace(at, out.size(), "OUT");
  return s;
}

// The jobs per rank of the line "[NAME] N jobs over K ranks: a, b, c" on stderr; empty if none.
std::vector<int> JobsPerRank(const std::string& err, const std::string& name) {
  const std::regex line("\\[" + name + "\\] [0-9]+ jobs over [0-9]+ ranks: ([0-9]+(, [0-9]+)*)");
  std::smatch m;
  if (!std::regex_search(err, m, line)) return {};
  std::vector<int> counts;
  std::istringstream is(m[1].str());
  for (std::string cell; std::getline(is, cell, ',');) counts.push_back(std::stoi(cell));
  return counts;
}

void ExpectEveryRankWorked(const CommandResult& r, const std::string& name, int ranks) {
  const std::vector<int> counts = JobsPerRank(r.err, name);
  ASSERT_EQ(counts.size(), static_cast<std::size_t>(ranks)) << r.err;
  for (int c : counts) EXPECT_GT(c, 0) << r.err;
}

// One model for the commands that need one, trained by one process.
class ScaleOutTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir("scale_out");
    const CommandResult r = RunDtmr(0, Train(model()));
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!kWithMpi) GTEST_SKIP() << "built without MPI (DTMR_WITH_MPI=OFF)";
  }
  static std::string model() { return *dir_ / "model"; }
  static std::string Train(const std::string& out) {
    return "train --quiet --scenario " + kTiny + " --episodes 2 --out " + out;
  }
  static std::string Campaign(const std::string& out) {
    return "campaign --scenario " + kTiny + " --model " + model() + " --seeds 3 --out " + out;
  }
  static ScratchDir* dir_;
};

ScratchDir* ScaleOutTest::dir_ = nullptr;

TEST_F(ScaleOutTest, TrainUnderMpirunWritesTheModelOfOneProcess) {
  ScratchDir dir("train");
  const CommandResult r =
      RunDtmr(3, "train --scenario " + kTiny + " --episodes 2 --out " + dir / "m",
              {"DTMR_TEST_JOB_DELAY_MS=5"});
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectEveryRankWorked(r, "train", 3);
  ExpectSameFiles(model(), dir / "m");
}

TEST_F(ScaleOutTest, CampaignUnderMpirunWritesTheFilesOfOneProcess) {
  ScratchDir dir("campaign");
  const CommandResult one = RunDtmr(0, Campaign(dir / "one") + " --quiet");
  ASSERT_EQ(one.code, 0) << one.err;
  const CommandResult three = RunDtmr(3, Campaign(dir / "three"), {"DTMR_TEST_JOB_DELAY_MS=20"});
  ASSERT_EQ(three.code, 0) << three.err;
  ExpectEveryRankWorked(three, "campaign", 3);
  ExpectSameFiles(dir / "one", dir / "three");
  EXPECT_EQ(Stdout(one, dir / "one"), Stdout(three, dir / "three"));
}

TEST_F(ScaleOutTest, CertifyUnderMpirunWritesTheCertificatesOfOneProcess) {
  ScratchDir dir("certify");
  // The max tubes bound every pair of this small model: certificates for most steps.
  const std::string args =
      "certify --scenario " + kTiny + " --bounds " + model() + "/bounds-max.json --stride 4 --out ";
  const CommandResult one = RunDtmr(0, args + dir / "one" + " --quiet");
  ASSERT_EQ(one.code, 0) << one.err;
  const CommandResult three = RunDtmr(3, args + dir / "three", {"DTMR_TEST_JOB_DELAY_MS=100"});
  ASSERT_EQ(three.code, 0) << three.err;
  ExpectEveryRankWorked(three, "certify", 3);
  ExpectSameFiles(dir / "one", dir / "three");
  EXPECT_GT(Files(fs::path(dir / "one") / "certificates").size(), 10u);
  EXPECT_EQ(Stdout(one, dir / "one"), Stdout(three, dir / "three"));
}

TEST_F(ScaleOutTest, AuditUnderMpirunWritesTheFilesOfOneProcess) {
  ScratchDir dir("audit");
  const std::string args =
      "audit --scenario " + kTiny + " --model " + model() + " --episodes 12 --replay --out ";
  const CommandResult one = RunDtmr(0, args + dir / "one" + " --quiet");
  ASSERT_LE(one.code, 1) << one.err;  // 1: a level exceeded on this small model
  const CommandResult three = RunDtmr(3, args + dir / "three", {"DTMR_TEST_JOB_DELAY_MS=50"});
  EXPECT_EQ(three.code, one.code) << three.err;
  ExpectEveryRankWorked(three, "audit", 3);
  ExpectSameFiles(dir / "one", dir / "three");
  EXPECT_EQ(Stdout(one, dir / "one"), Stdout(three, dir / "three"));
}

TEST_F(ScaleOutTest, AKilledRunResumesToTheFilesOfAnUninterruptedRun) {
  ScratchDir dir("resume");
  const CommandResult reference = RunDtmr(0, Campaign(dir / "reference") + " --quiet");
  ASSERT_EQ(reference.code, 0) << reference.err;

  // Killed under mpirun after 8 of its 24 episodes, resumed by one process ...
  const std::string a = dir / "a";
  CommandResult r =
      RunDtmr(3, Campaign(a), {"DTMR_TEST_JOB_DELAY_MS=20", "DTMR_TEST_KILL_AFTER_JOBS=8"});
  EXPECT_NE(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(fs::path(a) / "campaign.csv"));
  ASSERT_TRUE(fs::is_directory(fs::path(a) / ".dtmr-jobs")) << r.err;
  // ... which refuses to start afresh over the record, or to continue it with other arguments.
  r = RunDtmr(0, Campaign(a));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("holds the record of an unfinished run"), std::string::npos) << r.err;
  r = RunDtmr(
      0, "campaign --scenario " + kTiny + " --model " + model() + " --seeds 4 --resume --out " + a);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("was recorded by another run"), std::string::npos) << r.err;
  r = RunDtmr(0, Campaign(a) + " --quiet --resume");
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectSameFiles(dir / "reference", a);
  EXPECT_EQ(Stdout(reference, dir / "reference"), Stdout(r, a));

  // Killed as one process after 10 episodes, resumed under mpirun.
  const std::string b = dir / "b";
  r = RunDtmr(0, Campaign(b), {"DTMR_TEST_KILL_AFTER_JOBS=10"});
  EXPECT_NE(r.code, 0) << r.err;
  ASSERT_TRUE(fs::is_directory(fs::path(b) / ".dtmr-jobs")) << r.err;
  r = RunDtmr(3, Campaign(b) + " --resume", {"DTMR_TEST_JOB_DELAY_MS=20"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("(10 recorded before)"), std::string::npos) << r.err;
  ExpectSameFiles(dir / "reference", b);

  // A training killed midway resumes to the model of one uninterrupted process.
  const std::string m = dir / "m";
  r = RunDtmr(3, Train(m), {"DTMR_TEST_JOB_DELAY_MS=5", "DTMR_TEST_KILL_AFTER_JOBS=40"});
  EXPECT_NE(r.code, 0) << r.err;
  r = RunDtmr(0, Train(m) + " --resume");
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectSameFiles(model(), m);
}

TEST_F(ScaleOutTest, AFailingJobEndsTheRunNamingItAndTheRunResumes) {
  ScratchDir dir("failure");
  const CommandResult reference = RunDtmr(0, Campaign(dir / "reference") + " --quiet");
  ASSERT_EQ(reference.code, 0) << reference.err;
  const std::string out = dir / "out";
  // Jobs are failure-major: 13 is wind (the second failure), policy none, seed index 1.
  CommandResult r =
      RunDtmr(3, Campaign(out), {"DTMR_TEST_JOB_DELAY_MS=20", "DTMR_TEST_FAIL_JOB=13"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("campaign: job 13 of 24 (failure wind, policy none, seed index 1) failed "
                       "on rank "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--resume continues the run"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(fs::path(out) / "campaign.csv"));
  r = RunDtmr(3, Campaign(out) + " --resume", {"DTMR_TEST_JOB_DELAY_MS=20"});
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectSameFiles(dir / "reference", out);
}

}  // namespace
}  // namespace dtmr
