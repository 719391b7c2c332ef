#include "recovery/evidence.hpp"

#include <algorithm>
#include <cmath>

#include "common/throw.hpp"
#include "trees/samples.hpp"

namespace dtmr::recovery {

ConfirmedDetection::ConfirmedDetection(int confirm, int nominal)
    : confirm_(confirm), nominal_(nominal) {
  DTMR_THROW_UNLESS(confirm >= 1, "detection confirmation must be >= 1 window, got " << confirm);
}

int ConfirmedDetection::Update(int label) {
  const bool alarm = detection_ >= 0 && detection_ != nominal_;
  if (detection_ < 0 || alarm == (label != nominal_)) {
    detection_ = label;  // the first window, or the same kind: at once
    streak_ = 0;
    return detection_;
  }
  if (++streak_ >= confirm_) {
    detection_ = label;
    streak_ = 0;
  }
  return detection_;
}

RecentPlausibleSets::RecentPlausibleSets(int count) : ring_(count, 0) {
  DTMR_THROW_UNLESS(count >= 1, "held sets must be >= 1 window, got " << count);
}

void RecentPlausibleSets::Push(std::uint64_t set) {
  ring_[next_] = set;
  next_ = (next_ + 1) % static_cast<int>(ring_.size());
  size_ = std::min(size_ + 1, static_cast<int>(ring_.size()));
}

std::uint64_t RecentPlausibleSets::Union(std::uint64_t before_any) const {
  if (size_ == 0) return before_any;
  std::uint64_t out = 0;
  for (int k = 0; k < size_; ++k) out |= ring_[k];
  return out;
}

EvidenceBuffer::EvidenceBuffer(int lag) : lag_(lag), ring_(lag) {
  DTMR_THROW_UNLESS(lag >= 1, "deviation lag must be >= 1, got " << lag);
  for (auto& p : ring_) p.plan.reserve(lag + 1);
}

const PeriodLog& EvidenceBuffer::Ago(int k) const {
  return ring_[static_cast<std::size_t>((pushed_ - k) % lag_)];
}

Evidence EvidenceBuffer::Current(const mpc::State& observed) const {
  Evidence e;
  if (pushed_ < lag_) return e;
  e.available = true;
  const PeriodLog& start = Ago(lag_);
  e.controller = start.controller;
  bool one_controller = start.controller >= 0;
  for (int k = 1; k < lag_ && one_controller; ++k)
    one_controller = Ago(k).controller == start.controller;
  e.clean = one_controller && start.plan.size() > static_cast<std::size_t>(lag_);
  if (!e.clean) return e;
  const auto& plan = start.plan;
  const mpc::State& predicted = plan[lag_];
  e.alpha = {observed[0] - predicted[0], observed[1] - predicted[1],
             trees::WrapAngle(observed[2] - predicted[2])};
  e.planned_turn = predicted[2] - plan[0][2];
  for (int k = 0; k < lag_; ++k) e.planned_distance += (plan[k + 1] - plan[k]).head<2>().norm();
  const double c = std::cos(predicted[2]), s = std::sin(predicted[2]);
  e.along = c * e.alpha[0] + s * e.alpha[1];
  e.across = -s * e.alpha[0] + c * e.alpha[1];
  return e;
}

void EvidenceBuffer::Push(const PeriodLog& period) {
  PeriodLog& slot = ring_[static_cast<std::size_t>(pushed_ % lag_)];
  slot.controller = period.controller;
  const std::size_t keep = std::min(period.plan.size(), static_cast<std::size_t>(lag_) + 1);
  slot.plan.assign(period.plan.begin(), period.plan.begin() + keep);
  ++pushed_;
}

void EvidenceBuffer::Reset() {
  pushed_ = 0;
  for (auto& p : ring_) {
    p.controller = -1;
    p.plan.clear();
  }
}

}  // namespace dtmr::recovery
