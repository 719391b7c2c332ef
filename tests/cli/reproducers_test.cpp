// The reproducers of issue 12 ("Numbers accepted", "Exit 3", "Duplicate keys", "Messages"), each
// as a user runs it: every one is now exit 2, before any work, with a message that names the flag
// or the file and the range or the key (or it works).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "common/atomic_file.hpp"
#include "proofs/sha256.hpp"
#include "tests/cli/run_dtmr.hpp"

namespace dtmr {
namespace {

namespace fs = std::filesystem;
using cli_test::CommandResult;
using cli_test::Dtmr;
using cli_test::kScenarios;
using cli_test::kTiny;
using cli_test::ScratchDir;

bool Has(const CommandResult& r, const std::string& text) {
  return r.err.find(text) != std::string::npos;
}

// Exit 2 and every piece of text in the message (one line on stderr).
void ExpectUsage(const std::string& args, std::initializer_list<std::string> texts) {
  const CommandResult r = Dtmr(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
  for (const auto& t : texts)
    EXPECT_TRUE(Has(r, t)) << args << "\nwanted: " << t << "\ngot: " << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << args;
}

// --- Numbers accepted ---------------------------------------------------------------------------

TEST(Issue12NumbersTest, CampaignSeedsMustBePositive) {
  ScratchDir out("campaign");
  for (const std::string seeds : {"0", "-2", "1.5", "1e3"}) {
    ExpectUsage("campaign --scenario " + kTiny + " --model /nonexistent --seeds " + seeds +
                    " --out " + out / "c",
                {"--seeds", "must be an integer in [1, 100000]", "'" + seeds + "'"});
  }
  EXPECT_FALSE(fs::exists(out / "c"));
}

TEST(Issue12NumbersTest, SeedsAreUnsigned64BitIntegers) {
  ScratchDir out("seed");
  for (const std::string seed : {"-3", "18446744073709551616", "2^64", "1e3", "0x10", ""}) {
    ExpectUsage("simulate --scenario " + kTiny + " --seed '" + seed + "' --out " + out / "s",
                {"--seed", "must be an integer in [0, 18446744073709551615]"});
    ExpectUsage("run --scenario " + kTiny + " --failure s30 --policy none --seed '" + seed +
                    "' --out " + out / "r",
                {"--seed", "[0, 18446744073709551615]"});
  }
  ExpectUsage("train --scenario " + kTiny + " --seed -3 --out " + out / "m", {"--seed"});
  ExpectUsage("campaign --scenario " + kTiny + " --model x --seed -3 --out " + out / "c",
              {"--seed"});
  ExpectUsage("demo --seed -3 --out " + out / "d", {"--seed"});
  ExpectUsage("bounds --scenario " + kTiny + " --seed -3 --out " + out / "b.json", {"--seed"});
  EXPECT_TRUE(fs::is_empty(out.path()));
  // The largest seed works.
  const CommandResult r =
      Dtmr("simulate --scenario " + kTiny + " --seed 18446744073709551615 --out " + out / "ok");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary =
      nlohmann::json::parse(ReadFileToString(fs::path(out / "ok") / "summary.json"));
  EXPECT_EQ(summary["seed"].get<std::uint64_t>(), 18446744073709551615u);
}

TEST(Issue12NumbersTest, OnsetMustBeAFiniteTimeWithinTheEpisode) {
  ScratchDir out("onset");
  for (const std::string onset : {"-5", "nan", "inf", "1e400", "abc"}) {
    ExpectUsage("simulate --scenario " + kTiny + " --onset " + onset + " --out " + out / "s",
                {"--onset", "in [0, 1000000000]"});
    ExpectUsage("run --scenario " + kTiny + " --failure s30 --policy none --onset " + onset +
                    " --out " + out / "r",
                {"--onset"});
  }
  ExpectUsage("simulate --scenario " + kTiny + " --onset 9 --out " + out / "s",
              {"--onset", "must be in [0, 8] (the scenario's duration), got 9"});
  EXPECT_TRUE(fs::is_empty(out.path()));
}

TEST(Issue12NumbersTest, SummaryRecordsOnsetSeedVersionAndScenarioDigest) {
  ScratchDir out("summary");
  const CommandResult r = Dtmr("simulate --scenario " + kTiny +
                               " --failure wind --onset 1.5 --seed 7 --out " + out / "s");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary =
      nlohmann::json::parse(ReadFileToString(fs::path(out / "s") / "summary.json"));
  EXPECT_EQ(summary["onset"], 1.5);
  EXPECT_EQ(summary["seed"], 7);
  EXPECT_EQ(summary["dtmr_version"], DTMR_VERSION);
  EXPECT_EQ(summary["scenario_digest"], proofs::Sha256Hex(ReadFileToString(kTiny)));
  // Without --onset, the scenario's.
  ASSERT_EQ(Dtmr("simulate --scenario " + kTiny + " --out " + out / "d").code, 0);
  const auto d = nlohmann::json::parse(ReadFileToString(fs::path(out / "d") / "summary.json"));
  EXPECT_EQ(d["onset"], 0.5);
}

TEST(Issue12NumbersTest, TrainOptionsAreCheckedBeforeAnyEpisode) {
  ScratchDir out("train");
  for (const std::string n : {"-1", "0"}) {
    ExpectUsage("train --scenario " + kTiny + " --episodes " + n + " --out " + out / "m",
                {"--episodes", "must be an integer in [1, 1000000]"});
  }
  ExpectUsage("train --scenario " + kTiny + " --min-samples-leaf 0 --out " + out / "m",
              {"--min-samples-leaf", "[1, 1000000]"});
  ExpectUsage("train --scenario " + kTiny + " --max-depth 0 --out " + out / "m",
              {"max_depth must be positive or negative"});
  ExpectUsage("train --scenario " + kTiny + " --alpha 0 --out " + out / "m", {"--alpha", "(0, 1)"});
  ExpectUsage("train --scenario " + kTiny + " --threads -1 --out " + out / "m", {"--threads"});
  ExpectUsage("train --scenario " + kTiny + " --bounds maximum --out " + out / "m",
              {"--bounds", "max, conformal"});
  EXPECT_FALSE(fs::exists(out / "m"));  // nothing ran, nothing was written
}

// The flags of issues 9 and 10 (train's tubes and calibration, run's plausible sets, audit).
TEST(Issue12NumbersTest, TubeCalibrationAndAuditFlagsHaveRanges) {
  ScratchDir out("newflags");
  const std::string train = "train --scenario " + kTiny + " --out " + out / "m";
  ExpectUsage(train + " --calibration-episodes 0", {"--calibration-episodes", "[1, 1000000]"});
  for (const std::string alpha : {"0", "1", "-0.1", "nan"}) {
    ExpectUsage(train + " --alpha " + alpha, {"--alpha", "(0, 1)"});
  }
  ExpectUsage(train + " --bounds joint", {"--bounds", "max, conformal, joint-conformal"});
  ExpectUsage(train + " --frame chord", {"--frame", "axes, plan-chord", "'chord'"});
  const std::string run =
      "run --scenario " + kTiny + " --failure s30 --policy none --out " + out / "r";
  for (const std::string alpha : {"0", "1", "1.5", "inf"}) {
    ExpectUsage(run + " --plausible-alpha " + alpha, {"--plausible-alpha", "(0, 1)"});
  }
  const std::string audit =
      "audit --scenario " + kTiny + " --model /nonexistent --out " + out / "a";
  ExpectUsage(audit + " --episodes 0", {"--episodes", "[1, 1000000]"});
  ExpectUsage(audit + " --seed -1", {"--seed", "[0, 18446744073709551615]"});
  ExpectUsage(audit + " --threads -2", {"--threads", "[0, 1024]"});
  ExpectUsage(audit + " --policy none", {"--policy", "dt-only, full, full-knn, full-boundary"});
  ExpectUsage(audit + " --uncertainty knm", {"--uncertainty", "knn, boundary"});
  ExpectUsage(audit + " --plausible-alpha 1", {"--plausible-alpha", "(0, 1)"});
  ExpectUsage(audit + " --safety-check stop",
              {"--safety-check", "horizon, horizon-and-backup, backup, horizon-or-backup"});
  ExpectUsage(run + " --safety-check horizon+backup", {"--safety-check", "'horizon+backup'"});
  ExpectUsage(audit, {"/nonexistent: model directory not found"});
  EXPECT_TRUE(fs::is_empty(out.path()));
  // The output directory before the model (and before any episode).
  WriteFileAtomically(out / "plain", "x");
  ExpectUsage("audit --scenario " + kTiny + " --model /nonexistent --out " + out / "plain/a",
              {"plain", "not a directory"});
}

TEST(Issue12NumbersTest, TreeAndBoundsOptionsHaveRanges) {
  ScratchDir out("tree");
  WriteFileAtomically(out / "s.csv", "dx,dy,dtheta,controller,failure\n0,0,0,a,x\n1,0,0,a,y\n");
  ExpectUsage("tree fit --samples " + out / "s.csv" + " --min-samples-leaf 0 --out " + out / "t",
              {"--min-samples-leaf", "[1, "});
  ExpectUsage("tree fit --samples " + out / "s.csv" + " --min-samples-split 1 --out " + out / "t",
              {"--min-samples-split", "[2, "});
  ExpectUsage("tree fit --samples " + out / "s.csv" + " --criterion gin --out " + out / "t",
              {"--criterion", "gini, entropy"});
  ExpectUsage(
      "tree knn --samples " + out / "s.csv" + " --queries " + out / "s.csv" + " --neighbors 0",
      {"--neighbors", "[1, 100000]"});
  ExpectUsage(
      "tree knn --samples " + out / "s.csv" + " --queries " + out / "s.csv" + " --weights 1,nan,1",
      {"--weights", "'nan'"});
  ExpectUsage("tree margin --tree x --samples x --radius -1", {"--radius", "[0, inf)"});
  ExpectUsage("bounds --scenario " + kTiny + " --episodes 0 --out " + out / "b.json",
              {"--episodes"});
  ExpectUsage("certify --scenario " + kTiny + " --bounds x --stride 0 --out " + out / "c",
              {"--stride"});
  EXPECT_FALSE(fs::exists(out / "t"));
}

TEST(Issue12NumbersTest, ScenarioHorizonDurationAndSubstepsHaveStatedMaxima) {
  ScratchDir out("caps");
  const std::string text = ReadFileToString(kTiny);
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    WriteFileAtomically(out / "s.yaml", t);
    return "simulate --scenario " + out / "s.yaml" + " --out " + out / "run";
  };
  ExpectUsage(with("horizon: 1.0", "horizon: 1000000"),
              {"s.yaml:6: key 'horizon'", "at most 1000 steps, got 1e+07"});
  ExpectUsage(with("duration: 8.0", "duration: 1e9"),
              {"key 'duration'", "at most 100000 control periods"});
  ExpectUsage(with("substeps: 4", "substeps: 1001"), {"key 'substeps'", "[1, 1000]"});
  ExpectUsage(with("duration: 8.0\nsubsteps: 4", "duration: 2000\nsubsteps: 100"),
              {"key 'duration'", "at most 1000000 plant sub-steps"});
  ExpectUsage(with("duration: 8.0", "duration: 0.05"), {"key 'duration'", "at least one dt"});
  EXPECT_FALSE(fs::exists(out / "run"));
}

// --- Exit 3 -------------------------------------------------------------------------------------

TEST(Issue12ExitThreeTest, MissingOutputDirectoryIsRefusedBeforeTheEpisodes) {
  ScratchDir out("bounds");
  const CommandResult r =
      Dtmr("bounds --scenario " + kTiny + " --out " + out / "missing_dir/bounds.json");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(Has(r, "missing_dir/bounds.json: cannot write file")) << r.err;
  EXPECT_TRUE(Has(r, "does not exist")) << r.err;
  EXPECT_FALSE(Has(r, "[bounds]")) << "episodes ran first: " << r.err;
  // A file where a directory is needed.
  WriteFileAtomically(out / "plain", "x");
  ExpectUsage("simulate --scenario " + kTiny + " --out " + out / "plain", {"not a directory"});
  ExpectUsage("run --scenario " + kTiny + " --failure s30 --policy none --out " + out / "plain/x",
              {"not a directory"});
  ExpectUsage("tree predict --tree x --samples y --out " + out / "missing/p.csv",
              {"does not exist"});
}

// A tree fitted by dtmr itself, and a model directory around it (manifest and tree only: every
// command below fails on them before it reads the rest).
struct TreeFiles {
  explicit TreeFiles(const ScratchDir& dir) : dir(dir) {
    WriteFileAtomically(dir / "train.csv",
                        "dx,dy,dtheta,controller,failure\n-1,0,0,c0,s30\n-0.5,0,0,c0,s30\n"
                        "0.5,0,0,c0,nominal\n1,0,0,c0,nominal\n-1,0,0,c1,s30\n1,0,0,c1,wind\n"
                        "-1,0,0,c2,wind\n1,0,0,c2,nominal\n");
    const CommandResult r =
        Dtmr("tree fit --samples " + dir / "train.csv" + " --out " + dir / "tree.json");
    EXPECT_EQ(r.code, 0) << r.err;
    tree = ReadFileToString(dir / "tree.json");
    fs::create_directories(dir / "model");
  }
  // Writes MODEL/manifest.json and MODEL/tree.json.
  void Model(const std::string& manifest, const std::string& tree_text) const {
    WriteFileAtomically(fs::path(dir / "model") / "manifest.json", manifest);
    WriteFileAtomically(fs::path(dir / "model") / "tree.json", tree_text);
  }
  std::string With(const std::string& from, const std::string& to) const {
    std::string t = tree;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  }
  const ScratchDir& dir;
  std::string tree;
  const std::string manifest = R"({"neighbors": 3, "deviation_steps": 5, "median_delta": 0.1})";
};

// Found by the merge of issue 10's training: one fit episode per label leaves a controller of
// tiny.yaml without a clean window, and the kNN scheme then had no samples for it (exit 3).
TEST(Issue12ExitThreeTest, AControllerWithoutTrainingWindowsIsNamed) {
  ScratchDir dir("fewepisodes");
  ExpectUsage("train --quiet --scenario " + kTiny + " --episodes 1 --seed 1 --out " + dir / "m",
              {"tiny.yaml: key 'training.episodes': no clean fit window under controller"});
  EXPECT_FALSE(fs::exists(dir / "m"));
}

TEST(Issue12ExitThreeTest, OutOfRangeNumbersInTreeJsonAreExitTwo) {
  ScratchDir dir("tree1e400");
  TreeFiles files(dir);
  ASSERT_NE(files.tree.find("\"threshold\": "), std::string::npos) << files.tree;
  const std::string bad = files.With("\"threshold\": ", "\"threshold\": 1e400, \"x\": ");
  WriteFileAtomically(dir / "bad.json", bad);
  files.Model(files.manifest, bad);
  const std::string tree_file = dir / "bad.json";
  const std::string model = dir / "model";
  ExpectUsage("tree predict --tree " + tree_file + " --samples " + dir / "train.csv",
              {tree_file + ": not valid JSON", "number overflow"});
  ExpectUsage("tree margin --tree " + tree_file + " --samples " + dir / "train.csv",
              {tree_file + ": not valid JSON"});
  ExpectUsage("explain --model " + model + " --controller c0 --obs 0,0,0",
              {"model/tree.json: not valid JSON"});
  ExpectUsage("run --scenario " + kTiny + " --failure s30 --policy dt-only --model " + model +
                  " --out " + dir / "run",
              {"model/tree.json: not valid JSON"});
  ExpectUsage("run --scenario " + kTiny + " --failure s30 --policy none --model " + model +
                  " --out " + dir / "run",
              {"model/tree.json: not valid JSON"});
  EXPECT_FALSE(fs::exists(dir / "run"));
}

// --- Duplicate keys -----------------------------------------------------------------------------

TEST(Issue12DuplicateKeysTest, ScenarioYamlRefusesAKeyGivenTwice) {
  ScratchDir dir("dupyaml");
  std::string text = ReadFileToString(kTiny);
  text.replace(text.find("horizon: 1.0"), 12, "horizon: 1.0\ndt: 0.05");
  WriteFileAtomically(dir / "s.yaml", text);
  ExpectUsage("simulate --scenario " + dir / "s.yaml" + " --out " + dir / "run",
              {dir / "s.yaml" + ":7: key 'dt': duplicate key (first given on line 5)"});
  // Nested mappings too, and flow mappings.
  text = ReadFileToString(kTiny);
  text.replace(text.find("lookahead: 0.5}}"), 16, "lookahead: 0.5, lookahead: 0.7}}");
  WriteFileAtomically(dir / "s.yaml", text);
  ExpectUsage("simulate --scenario " + dir / "s.yaml" + " --out " + dir / "run",
              {"key 'controllers.c0.params.lookahead': duplicate key"});
  text = ReadFileToString(kTiny);
  text.replace(text.find("  c2:"), 5, "  c1: {type: pure_pursuit, model: s30}\n  c2:");
  WriteFileAtomically(dir / "s.yaml", text);
  ExpectUsage("simulate --scenario " + dir / "s.yaml" + " --out " + dir / "run",
              {"key 'controllers.c1': duplicate key"});
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(Issue12DuplicateKeysTest, EveryJsonFileRefusesAKeyGivenTwice) {
  ScratchDir dir("dupjson");
  TreeFiles files(dir);
  const std::string dup_tree = files.With("\"format\": ", "\"version\": 1, \"format\": ");
  WriteFileAtomically(dir / "dup.json", dup_tree);
  ExpectUsage("tree predict --tree " + dir / "dup.json" + " --samples " + dir / "train.csv",
              {"dup.json: key 'version': duplicate key"});
  files.Model(R"({"neighbors": 3, "deviation_steps": 5, "median_delta": 0.1, "neighbors": 4})",
              files.tree);
  ExpectUsage("explain --model " + dir / "model" + " --controller c0 --obs 0,0,0",
              {"manifest.json: key 'neighbors': duplicate key"});
  // bounds.json, from dtmr itself.
  const CommandResult b =
      Dtmr("bounds --scenario " + kTiny + " --episodes 1 --out " + dir / "bounds.json");
  ASSERT_EQ(b.code, 0) << b.err;
  std::string bounds = ReadFileToString(dir / "bounds.json");
  bounds.replace(bounds.find("\"pairs\": ["), 10,
                 "\"pairs\": [{\"controller\": \"c0\", \"controller\": \"c0\"},");
  WriteFileAtomically(dir / "dup_bounds.json", bounds);
  ExpectUsage("certify --scenario " + kTiny + " --bounds " + dir / "dup_bounds.json" + " --out " +
                  dir / "cert",
              {"dup_bounds.json: key 'pairs[0].controller': duplicate key"});
}

// calibration.json (version 2) and bounds.json version 2, in a model trained by dtmr itself.
TEST(Issue12DuplicateKeysTest, CalibrationAndTubesOfATrainedModelAreReadStrictly) {
  ScratchDir dir("dupcal");
  const CommandResult t =
      Dtmr("train --quiet --scenario " + kTiny + " --episodes 2 --out " + dir / "m");
  ASSERT_EQ(t.code, 0) << t.err;
  const fs::path m = dir / "m";
  const std::string explain = "explain --model " + m.string() + " --controller c0 --obs 0,0,0";
  ASSERT_EQ(Dtmr(explain).code, 0);
  const std::string calibration = ReadFileToString(m / "calibration.json");
  const std::string bounds = ReadFileToString(m / "bounds.json");
  auto with = [](std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
  };
  WriteFileAtomically(m / "calibration.json",
                      with(calibration, "\"format\":", "\"version\": 2, \"format\":"));
  ExpectUsage(explain, {"calibration.json: key 'version': duplicate key"});
  WriteFileAtomically(m / "calibration.json",
                      with(calibration, "\"version\": 2", "\"version\": 1e400"));
  ExpectUsage(explain, {"calibration.json: not valid JSON"});
  WriteFileAtomically(m / "calibration.json",
                      with(calibration, "\"format\":", "\"extra\": 1, \"format\":"));
  ExpectUsage(explain, {"calibration.json: key 'extra': unknown key"});
  WriteFileAtomically(m / "calibration.json", calibration);
  ASSERT_EQ(Dtmr(explain).code, 0);
  WriteFileAtomically(m / "bounds.json",
                      with(bounds, "\"frame\":", "\"frame\": \"axes\", \"frame\":"));
  ExpectUsage(explain, {"bounds.json: key 'frame': duplicate key"});
}

// --- Messages -----------------------------------------------------------------------------------

TEST(Issue12MessagesTest, UnknownCommandsAreNamedWithTheNearestOne) {
  for (const std::string args : {"frobnicate", "frobnicate --help"}) {
    const CommandResult r = Dtmr(args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_TRUE(Has(r, "unknown command 'frobnicate'")) << r.err;
    EXPECT_TRUE(Has(r, "commands: simulate, demo, tree")) << r.err;
    EXPECT_FALSE(Has(r, "A subcommand is required")) << r.err;
  }
  ExpectUsage("simulat --scenario x", {"unknown command 'simulat' (did you mean 'simulate'?)"});
  ExpectUsage("tree fitt --samples x",
              {"unknown command 'fitt' (did you mean 'fit'?)", "see `dtmr tree --help`"});
  ExpectUsage("tree", {"dtmr tree --help"});
}

TEST(Issue12MessagesTest, UnknownOptionsSuggestTheNearestAndPointAtTheCommandsHelp) {
  ExpectUsage(
      "simulate --scenaro " + kTiny + " --out /tmp/x",
      {"unknown option --scenaro (did you mean --scenario?)", "(see `dtmr simulate --help`)"});
  ExpectUsage("run --scenario " + kTiny + " --failure s30 --polcy none --out /tmp/x",
              {"unknown option --polcy (did you mean --policy?)", "see `dtmr run --help`"});
  ExpectUsage("tree knn --sample x --queries y",
              {"did you mean --samples?", "see `dtmr tree knn --help`"});
  ExpectUsage("simulate --out /tmp/x", {"--scenario is required", "see `dtmr simulate --help`"});
  ExpectUsage("train --scenario " + kTiny + " --out /tmp/x extra", {"unexpected argument 'extra'"});
}

TEST(Issue12MessagesTest, ADirectoryAsAScenarioSaysItIsADirectory) {
  ScratchDir dir("dirscenario");
  ExpectUsage("simulate --scenario " + dir.path().string() + " --out " + dir / "run",
              {dir.path().string() + ": is a directory, not a file"});
  ExpectUsage("train --scenario " + dir.path().string() + " --out " + dir / "m",
              {"is a directory"});
}

TEST(Issue12MessagesTest, AModelGivenIsCheckedEvenForPolicyNone) {
  ScratchDir dir("nonemodel");
  ExpectUsage("run --scenario " + kTiny + " --failure s30 --policy none --model /nonexistent" +
                  " --out " + dir / "run",
              {"/nonexistent: model directory not found"});
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(Issue12MessagesTest, ProgressIsLinesOffATerminalAndQuietSilencesIt) {
  ScratchDir dir("progress");
  // stderr is a file here: plain lines, never a carriage return. The display starts after 1 s.
  const auto start = std::chrono::steady_clock::now();
  CommandResult r = Dtmr("bounds --scenario " + kTiny + " --episodes 300 --out " + dir / "a.json");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  int lines = 0;
  for (std::size_t at = 0; at < r.err.size(); ++lines) {  // every line is a progress line
    const std::size_t end = r.err.find('\n', at);
    ASSERT_NE(end, std::string::npos) << r.err;
    EXPECT_EQ(r.err.compare(at, 9, "[bounds] "), 0) << r.err;
    at = end + 1;
  }
  if (seconds > 1.5) {
    EXPECT_GE(lines, 2) << "a progress line and the final one";
  }
  EXPECT_LE(lines, 2 + seconds / 5) << "a line every 5 s";
  r = Dtmr("bounds --quiet --scenario " + kTiny + " --episodes 300 --out " + dir / "b.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

}  // namespace
}  // namespace dtmr
