#include "common/angle.hpp"

#include <cmath>

namespace dtmr {

double WrapAngle(double angle) {
  constexpr double kTwoPi = 2 * std::numbers::pi;  // exact: doubling a double does not round
  double a = std::remainder(angle, kTwoPi);        // exact, in [-pi, pi]
  if (a <= -std::numbers::pi) a += kTwoPi;         // -pi + 2 pi == pi exactly
  return a;
}

}  // namespace dtmr
