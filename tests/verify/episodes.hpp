#pragma once
// Test support: the training episodes of verify::CollectDeviations (every controller under every
// trained failure, jittered starts, the same seeds), recorded into recorders of several tube
// frames at once, so that axes and plan-chord bounds come from the very same episodes.
#include <vector>

#include "reach/deviation_bounds.hpp"
#include "sim/controller_factory.hpp"
#include "sim/random.hpp"
#include "sim/scenario.hpp"
#include "verify/certifier.hpp"

namespace dtmr::verify::testing {

inline std::vector<reach::DeviationRecorder> RecordEpisodes(
    const sim::Scenario& scenario, const std::vector<reach::TubeFrame>& frames, int episodes,
    double duration, std::uint64_t seed = 1) {
  std::vector<reach::DeviationRecorder> recorders;
  for (auto f : frames) recorders.emplace_back(scenario.HorizonSteps(), f);
  int pair = 0;
  for (const auto& name : CertifiedControllers(scenario)) {
    auto controller = sim::MakeController(scenario, name);
    for (const auto& failure : scenario.FailureNames(/*training_only=*/true)) {
      for (int e = 0; e < episodes; ++e) {
        const std::uint64_t s = seed + 7919ULL * pair + e;
        sim::Random jitter(s ^ 0x9e3779b97f4a7c15ULL);
        sim::EpisodeOptions eo;
        eo.failure = failure;
        eo.seed = s;
        eo.duration = duration;
        eo.use_start_override = true;
        const auto& tr = scenario.training;
        eo.start = scenario.start + mpc::State(jitter.Uniform(-1, 1) * tr.start_jitter_xy,
                                               jitter.Uniform(-1, 1) * tr.start_jitter_xy,
                                               jitter.Uniform(-1, 1) * tr.start_jitter_theta);
        controller->Reset();
        sim::FixedControllerPolicy policy(*controller, scenario.reference, "none");
        const auto result = sim::RunEpisode(scenario, policy, eo);
        for (auto& r : recorders) RecordEpisode(scenario, result, name, failure, &r);
      }
      ++pair;
    }
  }
  return recorders;
}

}  // namespace dtmr::verify::testing
