#include "common/statistics.hpp"

#include <algorithm>
#include <cmath>

#include "common/throw.hpp"

namespace dtmr {

namespace {
constexpr double kZ95 = 1.959963984540054;
}

Interval WilsonInterval(long k, long n) {
  DTMR_THROW_UNLESS(n >= 1 && k >= 0 && k <= n,
                    "need 0 <= k <= n and n >= 1, got k = " << k << ", n = " << n);
  const double z = kZ95, p = static_cast<double>(k) / n, nd = static_cast<double>(n);
  const double d = 1 + z * z / nd;
  const double c = (p + z * z / (2 * nd)) / d;
  const double h = z * std::sqrt(p * (1 - p) / nd + z * z / (4.0 * nd * nd)) / d;
  return {p, std::max(0.0, c - h), std::min(1.0, c + h)};
}

std::optional<Interval> MeanInterval(const std::vector<double>& values) {
  if (values.empty()) return std::nullopt;
  double s = 0, s2 = 0;
  for (double x : values) s += x;
  const double n = static_cast<double>(values.size());
  const double m = s / n;
  for (double x : values) s2 += (x - m) * (x - m);
  const double h = values.size() > 1 ? kZ95 * std::sqrt(s2 / (n - 1) / n) : 0;
  return Interval{m, m - h, m + h};
}

}  // namespace dtmr
