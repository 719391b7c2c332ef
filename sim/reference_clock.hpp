#pragma once
// Path progress as the reference's clock. The controllers are handed the reference time
// tau = s / v_ref, with s the arc length of the robot's projection onto the reference path, so
// the reference waits while the robot is stopped (or slowed by a failure) and never runs ahead of
// it: a robot that resumes after a stop tracks the path from where it is, not a reference that
// has moved on to the goal. s is monotone and searched in a window around the last value, which
// keeps it on the right branch where the path comes close to itself (a chicane, an ellipse lap).
#include "geometry/polygon.hpp"
#include "mpc/reference.hpp"

namespace dtmr::sim {

class ProgressTracker {
 public:
  // The window searched around the last progress [m]: behind and ahead.
  static constexpr double kBehind = 0.5, kAhead = 2.0;

  // Keeps a reference to `reference`, which must outlive the tracker.
  explicit ProgressTracker(const mpc::Reference& reference) : reference_(&reference) {}
  ProgressTracker(const ProgressTracker&) = default;
  ProgressTracker& operator=(const ProgressTracker&) = default;

  // Advances the progress with a new position and returns it (unwrapped on closed paths).
  double Update(const geometry::Point2& position);
  double progress() const { return progress_; }
  // The reference time of the current progress.
  double ReferenceTime() const;
  void Reset() { progress_ = 0; }

 private:
  const mpc::Reference* reference_;
  double progress_ = 0;
};

}  // namespace dtmr::sim
