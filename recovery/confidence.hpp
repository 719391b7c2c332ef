#pragma once
// The controller confidence of the paper: a probability mass function over the controllers,
// uniform at first, updated by recursive Bayes from whether the deployed controller met the
// performance criterion eta < eta*.
//
// The hypotheses are "controller i is the right one for the failure at hand". After deploying
// controller d and observing rho (met or missed), the likelihood of rho is
//   Pr(met | d is right) = p_good,  Pr(met | another controller is right) = p_bad
// (and 1 - p for a miss), so Pr(c_i | rho) = Pr(rho | c_i) Pr(c_i) / beta with beta normalising.
#include <string>
#include <vector>

namespace dtmr::recovery {

struct ConfidenceOptions {
  double p_good = 0.8;  // Pr(eta < eta* | deployed controller is right)
  double p_bad = 0.3;   // Pr(eta < eta* | deployed controller is wrong)
  // Keeps every probability above this floor so that a long run of misses cannot make a
  // controller's confidence exactly zero (it could then never be learned again).
  double floor = 1e-6;
  bool IsValid(std::string* why) const;
};

class BayesianConfidence {
 public:
  BayesianConfidence(int num_controllers, ConfidenceOptions options);

  void Update(int deployed, bool met);
  void Reset();  // back to uniform
  double operator[](int i) const { return p_[i]; }
  const std::vector<double>& values() const { return p_; }
  int size() const { return static_cast<int>(p_.size()); }

 private:
  ConfidenceOptions options_;
  std::vector<double> p_;
};

}  // namespace dtmr::recovery
