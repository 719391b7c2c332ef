// The period's MPC solves allocate nothing in steady state (issue 13 item 2): the bank's solves
// of every MPC of the library at once, on two threads, into the plans of the period before, warm
// or started cold after a gap. Own executable: it replaces the global operator new.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/testing/allocation_counter.hpp"
#include "recovery/controller_bank.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {
namespace {

const std::string kScenario = std::string(DTMR_SOURCE_DIR) + "/tests/recovery/data/corridor.yaml";

TEST(SolveAllocationTest, TheBanksParallelMpcSolvesAllocateNothingInSteadyState) {
  const sim::Scenario scenario = sim::LoadScenario(kScenario);
  ControllerBank bank(scenario, 2);
  std::vector<int> all, some;  // every MPC of the library; all but the first
  for (int c = 0; c < bank.num_controllers(); ++c) {
    if (bank.name(c) == "pp") continue;  // pure pursuit: no MPC
    all.push_back(c);
    if (c > 0) some.push_back(c);
  }
  ASSERT_GE(all.size(), 3u);
  std::vector<mpc::Plan> plans(all.size());
  mpc::State x = scenario.start;
  long counted = 0, solves = 0, cold = 0;
  for (int period = 0; period < 40; ++period) {
    // Every 10th period the first MPC sits out, so that the next period solves it cold.
    const std::vector<int>& cs = period % 10 == 9 ? some : all;
    const long before = test_support::HeapAllocations();
    bank.SolveEach(cs, period, x, 0.1 * period, plans.data());
    if (period >= 3) {  // the plans have held a plan of the horizon; the solvers are warm
      counted += test_support::HeapAllocations() - before;
      solves += static_cast<long>(cs.size());
      cold += period % 10 == 0;
    }
    for (std::size_t i = 0; i < cs.size(); ++i) {
      ASSERT_TRUE(mpc::IsUsable(plans[i].status) && !plans[i].inputs.empty())
          << bank.name(cs[i]) << " at period " << period;
    }
    const mpc::Input u = plans[cs.size() - 1].inputs.front();
    bank.NotifyApplied(period, u);
    x = plans[cs.size() - 1].states[1];
  }
  EXPECT_EQ(solves, 37 * static_cast<long>(all.size()) - 4);
  EXPECT_EQ(cold, 3);  // periods 10, 20, 30 solved the first MPC cold
  EXPECT_EQ(counted, 0) << "allocations in " << solves << " solves";
}

}  // namespace
}  // namespace dtmr::recovery
