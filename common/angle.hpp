#pragma once
// The one definition of angle wrapping in dtmr (the plant, the controllers, the tree features).
#include <numbers>

namespace dtmr {

// The angle in (-pi, pi] congruent to `angle` modulo 2 pi, where pi is the double
// std::numbers::pi. Exact: std::remainder is computed without rounding, so an angle already in
// (-pi, pi] is returned unchanged, bit for bit (0.1 stays 0.1, 1e-20 stays 1e-20, -pi becomes pi),
// and any other finite angle becomes the exact remainder of it by the double 2 pi. NaN and
// infinities give NaN.
double WrapAngle(double angle);

}  // namespace dtmr
