// The long differential test of the interval filter (label slow): 10^6 near-contact cases, the
// fast path's verdicts against the exact path's (tests/reach/differential_cases.hpp).
#include <gtest/gtest.h>

#include "tests/reach/differential_cases.hpp"

namespace dtmr::reach {
namespace {

TEST(IntervalFilterLong, AgreesWithTheExactPathOnAMillionCases) {
  testing::RunDifferential(1, 1000000);
}

}  // namespace
}  // namespace dtmr::reach
