#pragma once
// Interval estimates used wherever dtmr reports a rate or a mean (campaigns, audits).
#include <optional>
#include <vector>

namespace dtmr {

struct Interval {
  double value = 0, lo = 0, hi = 0;
};

// The Wilson score interval of a proportion k / n at 95% (z = 1.96). n must be >= 1.
Interval WilsonInterval(long k, long n);

// The mean with a normal-approximation 95% interval; nullopt for no data.
std::optional<Interval> MeanInterval(const std::vector<double>& values);

}  // namespace dtmr
