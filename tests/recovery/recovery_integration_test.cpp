// End to end on paper_sim: train a small model, run the loop, replay its decisions against the
// selection rule, and check the paper's claims on the wind failure f4: without correction the
// robot hits the pillar; the full approach recovers (with either uncertainty scheme).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/csv.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/training.hpp"
#include "sim/controller_factory.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {
namespace {

namespace fs = std::filesystem;

class RecoveryIntegrationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string path = std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml";
    text_ = new std::string(ReadFileToString(path));
    scenario_ = new sim::Scenario(sim::ParseScenario(*text_, path));
    TrainingOptions o;
    o.episodes = 2;
    o.seed = 11;
    o.tree.max_depth = 12;
    o.tree.min_samples_leaf = 5;
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("dtmr_recovery_model_" + std::to_string(::getpid())));
    const TrainingResult r = Train(*scenario_, o);
    WriteModel(*dir_, *scenario_, *text_, o, r);
    model_ = Model::Load(*dir_, scenario_).release();
  }
  static void TearDownTestSuite() {
    delete model_;
    fs::remove_all(*dir_);
    delete dir_;
    delete scenario_;
    delete text_;
  }

  static sim::EpisodeResult Run(std::uint64_t seed, const std::string& failure,
                                RecoveryOptions options, std::vector<DecisionRecord>* decisions) {
    sim::EpisodeOptions o;
    o.failure = failure;
    o.seed = seed;
    o.onset = scenario_->failure_onset;
    RecoveryLoop loop(*scenario_, *model_, options);
    auto r = sim::RunEpisode(*scenario_, loop, o);
    if (decisions) *decisions = loop.decisions();
    return r;
  }

  static std::string* text_;
  static sim::Scenario* scenario_;
  static fs::path* dir_;
  static Model* model_;
};

std::string* RecoveryIntegrationTest::text_ = nullptr;
sim::Scenario* RecoveryIntegrationTest::scenario_ = nullptr;
fs::path* RecoveryIntegrationTest::dir_ = nullptr;
Model* RecoveryIntegrationTest::model_ = nullptr;

TEST_F(RecoveryIntegrationTest, ModelDirectoryHoldsEverythingAndReloadsIdentically) {
  for (const char* f : {"samples.csv", "tree.json", "bounds.json", "manifest.json"}) {
    EXPECT_TRUE(fs::exists(*dir_ / f)) << f;
  }
  const auto manifest = nlohmann::json::parse(ReadFileToString(*dir_ / "manifest.json"));
  EXPECT_EQ(manifest["episodes_per_pair"], 2);
  // `unknown` is never trained; `nominal` is a class of its own.
  const auto& labels = model_->tree().label_names();
  EXPECT_EQ(std::count(labels.begin(), labels.end(), "unknown"), 0);
  EXPECT_EQ(std::count(labels.begin(), labels.end(), "nominal"), 1);
  const auto again = Model::Load(*dir_, scenario_);
  const auto& s = model_->samples();
  for (std::size_t i = 0; i < s.size(); i += 97) {
    EXPECT_EQ(again->tree().Predict(s.x[i].data(), s.controller[i]),
              model_->tree().Predict(s.x[i].data(), s.controller[i]));
  }
}

TEST_F(RecoveryIntegrationTest, NoCorrectionCollidesUnderWindAndTheFullApproachDoesNot) {
  for (std::uint64_t seed : {1, 2, 3}) {
    auto c = sim::MakeController(*scenario_, scenario_->nominal_controller);
    sim::FixedControllerPolicy none(*c, scenario_->reference, "none");
    sim::EpisodeOptions o;
    o.failure = "f4";
    o.seed = seed;
    o.onset = scenario_->failure_onset;
    EXPECT_TRUE(sim::RunEpisode(*scenario_, none, o).collided) << "seed " << seed;
    for (auto u : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
      RecoveryOptions ro;
      ro.uncertainty = u;
      const auto r = Run(seed, "f4", ro, nullptr);
      EXPECT_FALSE(r.collided) << "seed " << seed
                               << (u == Uncertainty::kKnn ? " knn" : " boundary");
    }
  }
}

// Replays every logged decision against the rule of recovery/selection.hpp.
TEST_F(RecoveryIntegrationTest, DecisionsObeyTheSelectionRule) {
  std::vector<DecisionRecord> decisions;
  for (const char* failure : {"f1", "f4", "unknown"}) {
    Run(5, failure, {}, &decisions);
    ASSERT_FALSE(decisions.empty());
    const double gamma = scenario_->recovery.gamma, eta_star = scenario_->recovery.eta_star;
    const auto index = [&](const std::string& name) {
      for (std::size_t i = 0; i < scenario_->controllers.size(); ++i) {
        if (scenario_->controllers[i].name == name) return static_cast<int>(i);
      }
      return -1;
    };
    std::vector<double> previous(scenario_->controllers.size(),
                                 1.0 / scenario_->controllers.size());
    int checked = 0;
    for (const auto& d : decisions) {
      if (d.warmup) {
        previous = d.confidences;
        continue;
      }
      ++checked;
      // The plausible set always holds the detection.
      EXPECT_NE(std::find(d.plausible.begin(), d.plausible.end(), d.detection), d.plausible.end());
      const bool chosen_safe = std::find(d.safe.begin(), d.safe.end(), d.chosen) != d.safe.end();
      switch (d.rule) {
        case SelectionRule::kDetection:
          ADD_FAILURE() << "the full policy logged the dt-only rule at t = " << d.t;
          break;
        case SelectionRule::kFailSafe:
          EXPECT_TRUE(d.safe.empty()) << "t = " << d.t;
          EXPECT_TRUE(d.fail_safe);
          break;
        case SelectionRule::kConfident:
          ASSERT_TRUE(chosen_safe) << "t = " << d.t;
          EXPECT_GE(d.confidences[index(d.chosen)], gamma);
          break;
        case SelectionRule::kResetLowestEta: {
          ASSERT_TRUE(chosen_safe);
          for (double c : d.confidences) EXPECT_DOUBLE_EQ(c, 1.0 / d.confidences.size());
          for (std::size_t i = 0; i < d.candidates.size(); ++i) {
            if (std::find(d.safe.begin(), d.safe.end(), d.candidates[i]) == d.safe.end()) continue;
            ASSERT_TRUE(d.latest_eta[i].has_value());
            EXPECT_GT(*d.latest_eta[i], eta_star);
          }
          break;
        }
        case SelectionRule::kLowestWorstCase: {
          ASSERT_TRUE(chosen_safe) << "t = " << d.t;
          double chosen_worst = 0;
          for (std::size_t i = 0; i < d.candidates.size(); ++i) {
            if (d.candidates[i] == d.chosen) chosen_worst = d.worst_case[i];
          }
          for (std::size_t i = 0; i < d.candidates.size(); ++i) {
            const bool safe =
                std::find(d.safe.begin(), d.safe.end(), d.candidates[i]) != d.safe.end();
            if (!safe) continue;
            EXPECT_LT(d.confidences[index(d.candidates[i])], gamma) << "t = " << d.t;
            if (!d.latest_eta[i] || *d.latest_eta[i] <= eta_star) {
              EXPECT_LE(chosen_worst, d.worst_case[i]) << "t = " << d.t;
            }
          }
          break;
        }
      }
      previous = d.confidences;
    }
    EXPECT_GT(checked, 100);
  }
}

TEST_F(RecoveryIntegrationTest, FailSafeEngagesWhenEveryControllerIsUnsafe) {
  // The same model with every deviation bound multiplied by 100: no reachable set fits.
  auto j = nlohmann::json::parse(ReadFileToString(*dir_ / "bounds.json"));
  for (auto& pair : j["pairs"]) {
    for (const char* axis : {"sigma_x", "sigma_y"}) {
      for (auto& v : pair[axis]) {
        if (!v.is_string()) continue;
        std::string s = v.get<std::string>();
        const auto slash = s.find('/');
        v = slash == std::string::npos ? s + "00" : s.substr(0, slash) + "00" + s.substr(slash);
      }
    }
  }
  const Model inflated(
      model_->tree(), model_->samples(), reach::DeviationBounds::FromJson(j.dump(), "inflated"),
      scenario_->recovery.neighbors, model_->deviation_steps(), model_->median_delta());
  RecoveryLoop loop(*scenario_, inflated, {});
  sim::EpisodeOptions o;
  o.failure = "f2";
  o.onset = scenario_->failure_onset;
  o.duration = 3.0;
  const auto r = sim::RunEpisode(*scenario_, loop, o);
  int fail_safe = 0;
  for (const auto& d : loop.decisions()) {
    if (d.warmup) continue;
    EXPECT_TRUE(d.safe.empty());
    EXPECT_EQ(d.rule, SelectionRule::kFailSafe);
    EXPECT_EQ(d.fail_safe_verdict, "safe");  // f2 has no wind: the stop is itself safe
    fail_safe += d.fail_safe;
  }
  EXPECT_GT(fail_safe, 10);
  EXPECT_FALSE(r.collided);
  EXPECT_GT(r.fail_safe_steps, 10);
}

TEST_F(RecoveryIntegrationTest, DecisionsCsvHasOneRowPerPeriod) {
  std::vector<DecisionRecord> decisions;
  RecoveryLoop loop(*scenario_, *model_, {});
  sim::EpisodeOptions o;
  o.failure = "f2";
  o.duration = 4.0;
  const auto r = sim::RunEpisode(*scenario_, loop, o);
  const auto table =
      CsvTable::Parse(DecisionsCsv(loop.decisions(), loop.controller_names()), "d.csv");
  EXPECT_EQ(table.rows(), r.steps.size());
  for (const char* col :
       {"t", "detection", "explanation", "plausible", "safe", "chosen", "eta", "conf_c0"}) {
    EXPECT_TRUE(table.HasColumn(col)) << col;
  }
}

}  // namespace
}  // namespace dtmr::recovery
