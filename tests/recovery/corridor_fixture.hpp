#pragma once
// The corridor scenario (tests/recovery/data/corridor.yaml) and the model that the ctest fixture
// `recovery_train_corridor` trains from it, loaded once per test suite, and one episode of the
// loop on them. For the test programs that need the fixture's model.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

inline const std::string kCorridorScenario =
    std::string(DTMR_SOURCE_DIR) + "/tests/recovery/data/corridor.yaml";
inline const std::filesystem::path kCorridorModel =
    std::filesystem::path(DTMR_BINARY_DIR) / "tests" / "recovery" / "corridor_model";

class CorridorModelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new sim::Scenario(sim::LoadScenario(kCorridorScenario));
    model_ = Model::Load(kCorridorModel, scenario_).release();
  }
  static void TearDownTestSuite() {
    delete model_;
    delete scenario_;
  }
  // One episode of the loop under `failure` from `seed`, with the onset of `scenario` (default
  // the corridor; a copy with other recovery keys compares them on the same model).
  static sim::EpisodeResult Run(std::uint64_t seed, const std::string& failure,
                                RecoveryOptions options, std::vector<DecisionRecord>* decisions,
                                int* toggles = nullptr, const sim::Scenario* scenario = nullptr) {
    const sim::Scenario& s = scenario ? *scenario : *scenario_;
    sim::EpisodeOptions o;
    o.failure = failure;
    o.seed = seed;
    o.onset = s.failure_onset;
    RecoveryLoop loop(s, *model_, options);
    auto r = sim::RunEpisode(s, loop, o);
    if (decisions) *decisions = loop.decisions();
    if (toggles) *toggles = loop.toggles();
    return r;
  }
  static inline sim::Scenario* scenario_ = nullptr;
  static inline Model* model_ = nullptr;
};

}  // namespace dtmr::recovery
