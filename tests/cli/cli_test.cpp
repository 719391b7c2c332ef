// The dtmr program as a user runs it: exit codes, one-line reasons on stderr, output files.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "tests/cli/run_dtmr.hpp"

namespace dtmr {
namespace {

namespace fs = std::filesystem;
using cli_test::CommandResult;
using cli_test::Dtmr;
using cli_test::kScenarios;

TEST(CliTest, HelpListsTheCommands) {
  const CommandResult r = Dtmr("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("simulate"), std::string::npos);
  EXPECT_NE(r.out.find("demo"), std::string::npos);
}

TEST(CliTest, UsageErrorsExitWithTwo) {
  EXPECT_EQ(Dtmr("").code, 2);
  EXPECT_EQ(Dtmr("frobnicate").code, 2);
  const CommandResult r = Dtmr("simulate --out /tmp/x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--scenario"), std::string::npos) << r.err;
}

TEST(CliTest, BadScenarioNamesFileLineAndKey) {
  const fs::path bad =
      fs::temp_directory_path() / ("dtmr_cli_bad_" + std::to_string(::getpid()) + ".yaml");
  std::string text = ReadFileToString(kScenarios + "paper_sim.yaml");
  text.replace(text.find("dt: 0.1"), 7, "dt: -0.1");
  WriteFileAtomically(bad, text);
  const CommandResult r =
      Dtmr("simulate --scenario " + bad.string() + " --out /tmp/dtmr_cli_never");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(bad.string() + ":"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("key 'dt': must be > 0, got -0.1"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists("/tmp/dtmr_cli_never"));
}

TEST(CliTest, MissingScenarioFile) {
  const CommandResult r = Dtmr("simulate --scenario /nonexistent.yaml --out /tmp/x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/nonexistent.yaml: cannot read file"), std::string::npos) << r.err;
}

TEST(CliTest, UnknownFailureAndController) {
  CommandResult r =
      Dtmr("simulate --scenario " + kScenarios + "paper_sim.yaml --failure f9 --out /tmp/x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown failure 'f9'"), std::string::npos) << r.err;
  r = Dtmr("simulate --scenario " + kScenarios + "paper_sim.yaml --controller c9 --out /tmp/x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown controller 'c9'"), std::string::npos) << r.err;
}

TEST(CliTest, SimulateWritesTheRunDirectory) {
  const fs::path out = fs::temp_directory_path() / "dtmr_cli_run";
  fs::remove_all(out);
  const CommandResult r = Dtmr("simulate --scenario " + kScenarios +
                               "jackal_lab.yaml --failure s20 --seed 3 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = nlohmann::json::parse(ReadFileToString(out / "summary.json"));
  EXPECT_EQ(summary["failure"], "s20");
  EXPECT_EQ(summary["seed"], 3);
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(out / "trajectory.svg"));
  fs::remove_all(out);
}

}  // namespace
}  // namespace dtmr

namespace dtmr {
namespace {

TEST(CliTest, RecoveryCommandsRejectBadInputWithExitTwo) {
  // A model is required for every policy but `none`.
  CommandResult r = Dtmr("run --scenario " + kScenarios +
                         "paper_sim.yaml --failure f4 --policy full --out /tmp/dtmr_never");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--model"), std::string::npos) << r.err;
  // The policy is refused for itself, while parsing: not because the model is missing.
  r = Dtmr("run --scenario " + kScenarios +
           "paper_sim.yaml --failure f4 --policy sometimes --model /nonexistent --out /tmp/x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--policy"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'sometimes'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("none, dt-only, full"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("model directory"), std::string::npos) << r.err;
  r = Dtmr("explain --model /nonexistent --controller c0 --obs 0,0,0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/nonexistent: model directory not found"), std::string::npos) << r.err;
  r = Dtmr("train --scenario /nonexistent.yaml --out /tmp/x");
  EXPECT_EQ(r.code, 2);
  r = Dtmr("campaign --scenario " + kScenarios +
           "paper_sim.yaml --model /nonexistent --out /tmp/x");
  EXPECT_EQ(r.code, 2);
}

TEST(CliTest, RunWithPolicyNoneNeedsNoModel) {
  const fs::path out = fs::temp_directory_path() / ("dtmr_cli_none_" + std::to_string(::getpid()));
  const CommandResult r = Dtmr("run --scenario " + kScenarios +
                               "paper_sim.yaml --failure f4 --policy none --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = nlohmann::json::parse(ReadFileToString(out / "summary.json"));
  EXPECT_EQ(summary["collided"], true);  // the wind pushes the uncorrected robot into the pillar
  EXPECT_EQ(summary["policy"], "none");
  fs::remove_all(out);
}

}  // namespace
}  // namespace dtmr
