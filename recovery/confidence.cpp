#include "recovery/confidence.hpp"

#include <algorithm>

#include "common/throw.hpp"

namespace dtmr::recovery {

bool ConfidenceOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(p_good > 0 && p_good < 1)) return fail("p_good must be in (0, 1)");
  if (!(p_bad > 0 && p_bad < 1)) return fail("p_bad must be in (0, 1)");
  if (!(p_good > p_bad)) return fail("p_good must exceed p_bad (a met criterion must be evidence)");
  if (!(floor >= 0 && floor < 0.01)) return fail("floor must be in [0, 0.01)");
  return true;
}

BayesianConfidence::BayesianConfidence(int num_controllers, ConfidenceOptions options)
    : options_(options) {
  std::string why;
  DTMR_THROW_UNLESS(options_.IsValid(&why), "invalid confidence options: " << why);
  DTMR_THROW_UNLESS(num_controllers >= 1, "need at least one controller, got " << num_controllers);
  p_.assign(num_controllers, 1.0 / num_controllers);
}

void BayesianConfidence::Update(int deployed, bool met) {
  DTMR_THROW_UNLESS(deployed >= 0 && deployed < size(),
                    "deployed controller " << deployed << " out of range [0, " << size() << ")");
  const double l_right = met ? options_.p_good : 1.0 - options_.p_good;
  const double l_wrong = met ? options_.p_bad : 1.0 - options_.p_bad;
  double beta = 0;
  for (int i = 0; i < size(); ++i) {
    p_[i] *= i == deployed ? l_right : l_wrong;
    beta += p_[i];
  }
  for (auto& p : p_) p = std::max(p / beta, options_.floor);
  double total = 0;
  for (double p : p_) total += p;
  for (auto& p : p_) p /= total;
}

void BayesianConfidence::Reset() {
  std::fill(p_.begin(), p_.end(), 1.0 / size());
}

}  // namespace dtmr::recovery
