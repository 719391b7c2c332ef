#include "sim/reference_clock.hpp"

#include <algorithm>

namespace dtmr::sim {

double ProgressTracker::Update(const geometry::Point2& position) {
  progress_ =
      std::max(progress_, reference_->Project(position, progress_ - kBehind, progress_ + kAhead));
  return progress_;
}

double ProgressTracker::ReferenceTime() const {
  return progress_ / reference_->speed();
}

}  // namespace dtmr::sim
