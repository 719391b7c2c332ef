// The period's candidate MPCs solved at once (RecoveryOptions::solve_threads, issue 13 item 2):
// the loop's decisions and the deployed plans are the same, bit for bit, for every thread count;
// and the bank's parallel solves are those of its one-after-the-other solves. On the corridor
// model the ctest fixture `recovery_train_corridor` trains.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "recovery/controller_bank.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"
#include "tests/recovery/corridor_fixture.hpp"

namespace dtmr::recovery {
namespace {

// Everything of an episode that depends on the plans: per period the decision record (but its
// wall time) and the applied input, state and predicted states, as exact text.
std::string Trace(const sim::EpisodeResult& r, const std::vector<DecisionRecord>& decisions,
                  const std::vector<std::string>& names) {
  std::string out = std::to_string(r.collided) + std::to_string(r.reached_goal) + "\n";
  auto hex = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%a ", v);
    return std::string(buf);
  };
  for (const auto& s : r.steps) {
    out += s.controller + " ";
    for (int i = 0; i < 3; ++i) out += hex(s.state[i]);
    for (int i = 0; i < 2; ++i) out += hex(s.input[i]);
    for (const auto& p : s.predicted) {
      for (int i = 0; i < 3; ++i) out += hex(p[i]);
    }
    out += "\n";
  }
  for (DecisionRecord d : decisions) {
    d.seconds = 0;
    out += DecisionsCsvRow(d);
  }
  return out + names.front();
}

class ParallelPeriodTest : public CorridorModelTest {
 protected:
  static std::string Episode(const std::string& failure, std::uint64_t seed,
                             RecoveryOptions options, int threads, int* max_candidates) {
    options.solve_threads = threads;
    RecoveryLoop loop(*scenario_, *model_, options);
    sim::EpisodeOptions o;
    o.failure = failure;
    o.seed = seed;
    o.onset = scenario_->failure_onset;
    const sim::EpisodeResult r = sim::RunEpisode(*scenario_, loop, o);
    for (const auto& d : loop.decisions()) {
      *max_candidates = std::max(*max_candidates, static_cast<int>(d.candidates.size()));
    }
    return Trace(r, loop.decisions(), loop.controller_names());
  }
};

TEST_F(ParallelPeriodTest, EveryThreadCountGivesTheSameDecisionsAndPlansBitForBit) {
  RecoveryOptions all;  // every failure plausible: every MPC is a candidate every period
  for (const auto& f : model_->tree().label_names()) {
    if (f != "nominal") all.add_failures.push_back(f);
  }
  RecoveryOptions boundary;
  boundary.uncertainty = Uncertainty::kBoundary;
  int episodes = 0, max_candidates = 0;
  for (const auto& [failure, seed, options] :
       {std::tuple{std::string("wind"), 1, all}, std::tuple{std::string("s30"), 2, boundary},
        std::tuple{std::string("nominal"), 3, RecoveryOptions{}}}) {
    const std::string one = Episode(failure, seed, options, 1, &max_candidates);
    for (int threads : {2, 3}) {
      EXPECT_EQ(one, Episode(failure, seed, options, threads, &max_candidates))
          << failure << " seed " << seed << " on " << threads << " threads";
    }
    ++episodes;
  }
  EXPECT_EQ(episodes, 3);
  EXPECT_GE(max_candidates, 3);  // the parallel solves were exercised
}

TEST_F(ParallelPeriodTest, TheBanksParallelSolvesAreItsSolvesOneAfterTheOther) {
  ControllerBank serial(*scenario_, 1), parallel(*scenario_, 2);
  EXPECT_EQ(parallel.solve_threads(), 2);
  const std::vector<int> cs = {0, 1, 2, serial.stop()};
  std::vector<mpc::Plan> plans(cs.size());
  mpc::State x = scenario_->start;
  for (int period = 0; period < 30; ++period) {
    parallel.SolveEach(cs, period, x, 0.1 * period, plans.data());
    for (std::size_t i = 0; i < cs.size(); ++i) {
      const mpc::Plan p = serial.Solve(cs[i], period, x, 0.1 * period);
      ASSERT_EQ(p.status, plans[i].status) << "period " << period << " controller " << cs[i];
      ASSERT_EQ(p.inputs, plans[i].inputs) << "period " << period << " controller " << cs[i];
      ASSERT_EQ(p.states, plans[i].states) << "period " << period << " controller " << cs[i];
    }
    ASSERT_FALSE(plans[0].inputs.empty());
    const mpc::Input u = plans[0].inputs.front();
    serial.NotifyApplied(period, u);
    parallel.NotifyApplied(period, u);
    x = plans[0].states[1];
  }
  EXPECT_THROW(parallel.SolveEach(std::vector<int>{0, 0}, 30, x, 3.0, plans.data()),
               std::exception);
}

}  // namespace
}  // namespace dtmr::recovery
