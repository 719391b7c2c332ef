#include "geometry/chord_margin.hpp"

#include <cmath>
#include <limits>

#include "common/throw.hpp"

namespace dtmr::geometry {

mpq_class ExactChordMargin(const mpq_class& h, const mpq_class& speed, const mpq_class& turn_rate) {
  DTMR_THROW_UNLESS(h > 0 && speed >= 0 && turn_rate >= 0,
                    "the chord margin needs h > 0, v >= 0 and w >= 0, got h = "
                        << h << ", v = " << speed << ", w = " << turn_rate);
  return mpq_class(h * h * speed * turn_rate / 8);
}

mpq_class ExactChordMargin(double h, double speed, double turn_rate) {
  DTMR_THROW_UNLESS(
      std::isfinite(h) && std::isfinite(speed) && std::isfinite(turn_rate),
      "the chord margin needs finite h, v, w, got " << h << ", " << speed << ", " << turn_rate);
  return ExactChordMargin(mpq_class(h), mpq_class(speed), mpq_class(turn_rate));
}

double ChordMargin(double h, double speed, double turn_rate) {
  return RoundUpToDouble(ExactChordMargin(h, speed, turn_rate));
}

double RoundUpToDouble(const mpq_class& q) {
  double d = q.get_d();  // truncates towards zero; +-inf beyond the double range
  if (!std::isfinite(d)) return q > 0 ? INFINITY : -std::numeric_limits<double>::max();
  if (mpq_class(d) < q) d = std::nextafter(d, INFINITY);
  return d;
}

}  // namespace dtmr::geometry
