// The recovery period allocates nothing in steady state (issue 13 item 2): RecoveryLoop::ActInto
// into an action reused from period to period, with keep_decisions false and an on_decision that
// does not allocate, on the corridor model under a failure, for both uncertainty schemes and for
// the horizon and the backup safety checks. Own executable: it replaces the global operator new.
// On the corridor model the ctest fixture `recovery_train_corridor` trains.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "common/testing/allocation_counter.hpp"
#include "mpc/brake_controller.hpp"
#include "recovery/controller_bank.hpp"
#include "recovery/recovery_loop.hpp"
#include "sim/controller_factory.hpp"
#include "sim/plant.hpp"
#include "tests/recovery/corridor_fixture.hpp"

namespace dtmr::recovery {
namespace {

// What the counted periods of one episode did.
struct Count {
  int periods = 0;             // counted (after the warm-up)
  int periods_exact = 0;       // of them, with a piece decided by the exact test (CGAL allocates)
  long allocations = 0;        // in the counted periods without such a piece
  int periods_allocating = 0;  // of those, the periods that allocated
  long worst = 0;              // the most in one of them
  int several = 0;             // periods with >= 2 plausible failures and >= 2 candidates
  int most_plausible = 0, most_candidates = 0;
};

class PeriodAllocationTest : public CorridorModelTest {
 protected:
  // `periods` periods of the loop under `failure` from `seed`; the first `warm_up` are not counted.
  static Count Episode(const std::string& failure, std::uint64_t seed, RecoveryOptions options,
                       int periods, int warm_up) {
    Count count;
    int plausible = 0, candidates = 0;  // of the last record: the callback only copies sizes
    options.keep_decisions = false;
    options.on_decision = [&plausible, &candidates](const DecisionRecord& d) {
      plausible = static_cast<int>(d.plausible.size());
      candidates = static_cast<int>(d.candidates.size());
    };
    RecoveryLoop loop(*scenario_, *model_, options);
    sim::Plant plant(*scenario_, scenario_->ModelOf(failure), scenario_->failure_onset,
                     scenario_->start, seed);
    sim::Action action;
    for (int p = 0; p < periods; ++p) {
      const mpc::State observed = plant.Observe();
      const long exact_before = loop.exact_pieces();
      const long before = test_support::HeapAllocations();
      loop.ActInto(observed, plant.time(), &action);
      const long allocations = test_support::HeapAllocations() - before;
      if (p >= warm_up) {
        ++count.periods;
        if (loop.exact_pieces() > exact_before) {
          ++count.periods_exact;
        } else {
          count.allocations += allocations;
          count.periods_allocating += allocations > 0;
          count.worst = std::max(count.worst, allocations);
        }
        count.several += plausible >= 2 && candidates >= 2;
        count.most_plausible = std::max(count.most_plausible, plausible);
        count.most_candidates = std::max(count.most_candidates, candidates);
      }
      plant.Step(action.input);
      loop.NotifyApplied(plant.applied());
    }
    return count;
  }

  // With `backup`, the backup checks: a period may also build the footprint grown by a new
  // margin (RecoveryLoop::GrownFootprints caches them; ~600 allocations each on the corridor), at
  // most once per episode here; and their stop plans, which come to rest, leave many pieces to
  // the exact test (the filter needs chords in the plan-chord frame), so those periods are many.
  static void ExpectNoAllocation(const RecoveryOptions& options, const std::string& what,
                                 bool backup = false) {
    Count all;
    for (const auto& [failure, seed] : {std::pair{std::string("wind"), 1}, {"s30", 2}}) {
      const Count c = Episode(failure, seed, options, 200, 20);
      EXPECT_LE(c.periods_allocating, backup ? 1 : 0)
          << what << " under " << failure << ": " << c.allocations << " allocations in "
          << c.periods_allocating << " of " << c.periods - c.periods_exact
          << " periods without an exact piece, at most " << c.worst << " in one";
      if (!backup) {
        EXPECT_EQ(c.allocations, 0) << what << " under " << failure;
      }
      all.periods += c.periods;
      all.periods_exact += c.periods_exact;
      all.several += c.several;
      all.most_plausible = std::max(all.most_plausible, c.most_plausible);
      all.most_candidates = std::max(all.most_candidates, c.most_candidates);
    }
    EXPECT_EQ(all.periods, 360);
    // The claim is tested on almost every period of the horizon check: the filter decided nearly
    // every piece (on the backup check, on about half).
    EXPECT_LE(all.periods_exact, backup ? all.periods * 2 / 3 : all.periods / 10) << what;
    // Periods with several plausible failures and several candidates were among them.
    EXPECT_GE(all.several, 20) << what;
    EXPECT_GE(all.most_plausible, 2) << what;
    EXPECT_GE(all.most_candidates, 3) << what;
  }
};

TEST_F(PeriodAllocationTest, TheKnnPeriodAllocatesNothingInSteadyState) {
  ExpectNoAllocation({}, "knn, horizon check");
}

TEST_F(PeriodAllocationTest, TheBoundaryPeriodAllocatesNothingInSteadyState) {
  RecoveryOptions o;
  o.uncertainty = Uncertainty::kBoundary;
  ExpectNoAllocation(o, "boundary, horizon check");
}

TEST_F(PeriodAllocationTest, TheBackupCheckAllocatesOnlyInTheExactTestAndItsFootprintCache) {
  // Its stop plans from the candidates' step 1, on the grown footprints (cached per margin).
  for (const Uncertainty u : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
    RecoveryOptions o;
    o.uncertainty = u;
    o.safety_check = SafetyCheck::kHorizonAndBackup;
    ExpectNoAllocation(o, std::string(ToString(u)) + ", horizon-and-backup check", true);
  }
}

TEST_F(PeriodAllocationTest, TheBanksInPlaceStopPlanIsTheBrakeControllersPlan) {
  ControllerBank bank(*scenario_);
  const auto brake = sim::MakeController(*scenario_, sim::kStopController);
  mpc::Plan plan;
  const std::vector<mpc::Input> applied = {{0.8, 0.3}, {0.5, -1.0}, {0.0, 0.0}, {1.0, 0.9}};
  mpc::State x = scenario_->start;
  for (int period = 0; period < static_cast<int>(applied.size()); ++period) {
    bank.SolveInto(bank.stop(), period, x, 0.1 * period, &plan);
    const mpc::Plan expected = brake->Solve(x, 0.1 * period);
    ASSERT_EQ(plan.status, expected.status);
    ASSERT_EQ(plan.inputs, expected.inputs) << "period " << period;
    ASSERT_EQ(plan.states, expected.states) << "period " << period;
    bank.NotifyApplied(period, applied[period]);
    brake->NotifyApplied(applied[period]);
    x = plan.states[1] + mpc::State(0.01, -0.02, 0.05);
  }
}

}  // namespace
}  // namespace dtmr::recovery
