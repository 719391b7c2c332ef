#pragma once
// The chord margin, defined once and exactly. A path driven for a time h with the input held, at
// speed <= v and turn rate <= w, has acceleration <= v w (wind adds velocity, not acceleration),
// and stays within h^2 v w / 8 of the chord between its end points (proofs/SOUNDNESS.md, A2).
// The reachable sets and certificates use the exact value; the simulator's collision check uses
// the double derived from it by rounding up, so that its margin is never below the exact one.
// CGAL-free (GMP only): the simulator includes it.
#include <gmpxx.h>

namespace dtmr::geometry {

// h^2 v w / 8, exact. Throws std::invalid_argument unless h > 0, v >= 0 and w >= 0.
mpq_class ExactChordMargin(const mpq_class& h, const mpq_class& speed, const mpq_class& turn_rate);
// The same on the exact values of the doubles (which must be finite).
mpq_class ExactChordMargin(double h, double speed, double turn_rate);
// The smallest double >= ExactChordMargin(h, speed, turn_rate).
double ChordMargin(double h, double speed, double turn_rate);

// The smallest double >= q (+infinity above the double range).
double RoundUpToDouble(const mpq_class& q);

}  // namespace dtmr::geometry
