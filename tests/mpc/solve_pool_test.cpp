// mpc::SolvePool: every task of a call runs exactly once, on more than one thread when there are
// several, the call returns only when all have finished, and a task's exception reaches the
// caller after the others have run.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "mpc/solve_pool.hpp"

namespace dtmr::mpc {
namespace {

TEST(SolvePoolTest, RunsEveryTaskOnceAndReturnsWhenAllHaveFinished) {
  for (int threads : {1, 2, 4}) {
    SolvePool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int n : {0, 1, 2, 7, 64}) {
      for (int round = 0; round < 20; ++round) {
        std::vector<int> runs(n, 0);
        pool.Run(n, [&](int i) { ++runs[i]; });  // distinct elements: no race
        for (int i = 0; i < n; ++i) ASSERT_EQ(runs[i], 1) << n << " tasks, task " << i;
      }
    }
  }
}

TEST(SolvePoolTest, SharesTheTasksBetweenThreads) {
  SolvePool pool(2);
  std::set<std::thread::id> ids;
  std::vector<std::thread::id> who(8);
  for (int round = 0; round < 20 && ids.size() < 2; ++round) {
    pool.Run(8, [&](int i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      who[i] = std::this_thread::get_id();
    });
    ids.insert(who.begin(), who.end());
  }
  EXPECT_EQ(ids.size(), 2u);
}

TEST(SolvePoolTest, RethrowsATasksExceptionAfterTheOthersHaveRun) {
  SolvePool pool(2);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.Run(6,
                        [&](int i) {
                          ++ran;
                          if (i == 2) throw std::runtime_error("task 2");
                        }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 6);
  pool.Run(3, [&](int) { ++ran; });  // usable afterwards
  EXPECT_EQ(ran.load(), 9);
  EXPECT_THROW(SolvePool(0), std::exception);
}

}  // namespace
}  // namespace dtmr::mpc
