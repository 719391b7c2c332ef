#pragma once
// Exact rational text for doubles: every finite double is a dyadic rational p/q, written without
// rounding (GMP mpq_set_d), and parsed back exactly.
#include <gmpxx.h>

#include <string>

#include "geometry/chord_margin.hpp"

namespace dtmr::reach {

// "p/q" in lowest terms ("p" when q = 1). Precondition: finite.
std::string ExactRationalString(double value);
std::string RationalString(const mpq_class& value);
// Strict "p/q" or "p" (optional '-', at most 2000 decimal digits each, q > 0). Returns false
// otherwise.
bool ParseRational(const std::string& text, mpq_class* value);
// The smallest double >= value (+infinity above the double range).
using geometry::RoundUpToDouble;

}  // namespace dtmr::reach
