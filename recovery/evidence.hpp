#pragma once
// The monitor's evidence, one definition for training and run time.
//
// alpha(t) = x_obs(t) - x_p,t-L(L): the observation at period t against the prediction that the
// controller deployed at t - L made for t (dtheta wrapped to (-pi, pi]); L = deviation_steps. The
// paper compares "the predicted state of the MPC and the observed state" without saying how old
// the prediction is; one period of deviation is at the noise level here, a second's worth shows
// the failure.
//
// A window [t - L, t] means one thing only if one controller was deployed over all of it: the
// inputs that moved the robot were that controller's replans, as in every training window. A
// window that spans a switch (another controller, or the stop) compares the state with a
// prediction whose inputs were never applied; such windows are not clean, are never trained on,
// and at run time give no new evidence (the loop holds the last clean evidence, docs/recovery.md).
// The buffer keeps the last L periods only (constant memory over any run).
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "mpc/controller.hpp"

namespace dtmr::recovery {

// What the evidence needs of a past period.
struct PeriodLog {
  int controller = -1;           // deployed over the period (library index), -1: none
  std::vector<mpc::State> plan;  // its plan made at the period's start (x_p(0..N))
};

struct Evidence {
  bool available = false;         // L periods are logged
  bool clean = false;             // one controller over the whole window and a plan of > L states
  int controller = -1;            // the controller that made the prediction (at t - L)
  std::array<double, 3> alpha{};  // dx, dy, dtheta
  // The window's context, from the compared plan: the heading change and the path length it
  // commanded over the window, and alpha's position part in the frame of the predicted heading.
  double planned_turn = 0;       // theta_p(L) - theta_p(0) [rad]
  double planned_distance = 0;   // sum of |p(k+1) - p(k)| for k < L [m]
  double along = 0, across = 0;  // [m]
};

// eta = ||alpha||, the performance the Bayesian confidence compares with eta* (one definition for
// the loop and for the matched eta* of training).
inline double Eta(const std::array<double, 3>& alpha) {
  return std::sqrt(alpha[0] * alpha[0] + alpha[1] * alpha[1] + alpha[2] * alpha[2]);
}

// The label of the clean window ending at t that spans `window` seconds: the failure that acted
// over all of it. `nominal` if the onset is at or after t, `failure` if at or before t - window,
// -1 if the window spans the onset (it is neither). One rule for the training windows, the loop's
// calibration windows and the audit (1e-9 s absorbs the periods' rounding).
inline int WindowLabel(double t, double window, double onset, int nominal, int failure) {
  if (onset >= t - 1e-9) return nominal;
  if (onset <= t - window + 1e-9) return failure;
  return -1;
}

// The monitor's detection over time: an alarm with confirmation. The detection is either the
// nominal label or a failure label; it crosses between the two only once the tree has given the
// other kind at `confirm` clean windows in a row (nominal -> a failure: `confirm` failure labels
// in a row, whichever; a failure -> nominal: `confirm` nominal labels in a row), and then takes
// the last label. While a failure is detected, the detection follows the tree's failure label at
// once (within the failure family the tree's confusions are the evidence's, not noise to hold
// back). The first clean window's label is taken at once: before it there is no detection to
// keep. confirm = 1 is the paper's monitor: every clean window's label at once.
class ConfirmedDetection {
 public:
  // `nominal`: the nominal label's code (-1: none, every label is a failure).
  ConfirmedDetection(int confirm, int nominal);
  // The tree's label at a clean window; returns the detection (a label code).
  int Update(int label);
  int current() const { return detection_; }  // -1 before the first clean window

 private:
  int confirm_;
  int nominal_;
  int detection_ = -1;
  int streak_ = 0;  // clean windows in a row of the other kind than the detection
};

// The plausible sets (label bit masks) of the last `count` clean windows, and their union: the
// set a period of held evidence takes (recovery.held_sets). A set that misses the true failure
// tends to be the one that makes the loop switch, and is then held for a whole window; the union
// keeps an isolated miss from being held. Constant memory.
class RecentPlausibleSets {
 public:
  explicit RecentPlausibleSets(int count);
  void Push(std::uint64_t set);
  // The union of the sets pushed last (up to `count`); `before_any` if none was pushed.
  std::uint64_t Union(std::uint64_t before_any) const;

 private:
  std::vector<std::uint64_t> ring_;
  int size_ = 0;
  int next_ = 0;
};

class EvidenceBuffer {
 public:
  explicit EvidenceBuffer(int lag);
  int lag() const { return lag_; }
  // The evidence at the current period, from its observation (before the period is pushed).
  Evidence Current(const mpc::State& observed) const;
  // Logs the period just decided. Only the first L + 1 plan states are kept.
  void Push(const PeriodLog& period);
  void Reset();

 private:
  const PeriodLog& Ago(int k) const;  // k periods before the current one, 1 <= k <= L
  int lag_;
  std::vector<PeriodLog> ring_;
  long pushed_ = 0;
};

}  // namespace dtmr::recovery
