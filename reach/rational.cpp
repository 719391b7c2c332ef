#include "reach/rational.hpp"

#include <cmath>

#include "common/throw.hpp"

namespace dtmr::reach {

std::string ExactRationalString(double value) {
  DTMR_THROW_UNLESS(std::isfinite(value), "cannot write a non-finite value, got " << value);
  mpq_class q;
  mpq_set_d(q.get_mpq_t(), value);  // exact: a double is a dyadic rational
  return RationalString(q);
}

std::string RationalString(const mpq_class& value) {
  return value.get_str(10);
}

bool ParseRational(const std::string& text, mpq_class* value) {
  const std::size_t slash = text.find('/');
  auto digits = [](const std::string& s, bool allow_sign) {
    std::size_t i = allow_sign && !s.empty() && s[0] == '-' ? 1 : 0;
    if (i >= s.size() || s.size() > 2000) return false;  // more digits: not a bound we take
    for (; i < s.size(); ++i) {
      if (s[i] < '0' || s[i] > '9') return false;
    }
    return true;
  };
  const std::string num = text.substr(0, slash);
  const std::string den = slash == std::string::npos ? "1" : text.substr(slash + 1);
  if (!digits(num, true) || !digits(den, false)) return false;
  mpz_class n(num, 10), d(den, 10);
  if (d == 0) return false;
  *value = mpq_class(n, d);
  value->canonicalize();
  return true;
}

}  // namespace dtmr::reach
