#include "common/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace dtmr {
namespace {

TEST(ParallelForTest, RunsEveryIndexExactlyOnce) {
  std::vector<std::atomic<int>> hits(1000);
  std::size_t last_done = 0;
  ParallelFor(
      hits.size(), 3, [&](std::size_t i) { ++hits[i]; },
      [&](std::size_t done, std::size_t total) {
        EXPECT_EQ(total, hits.size());
        last_done = done;
      });
  for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
  EXPECT_EQ(last_done, hits.size());
  ParallelFor(0, 2, [](std::size_t) { FAIL(); });
}

TEST(ParallelForTest, RethrowsTheFirstFailureAndStops) {
  std::atomic<int> ran{0};
  EXPECT_THROW(ParallelFor(100000, 2,
                           [&](std::size_t i) {
                             ++ran;
                             if (i == 10) throw std::runtime_error("job 10");
                             // Slow later jobs, so that a loaded machine that descheduled the
                             // failing thread does not let the other one finish them all.
                             if (i > 10) std::this_thread::sleep_for(std::chrono::microseconds(20));
                           }),
               std::runtime_error);
  EXPECT_LT(ran.load(), 100000);
}

}  // namespace
}  // namespace dtmr
