#include "sim/plant.hpp"

#include <algorithm>
#include <cmath>

namespace dtmr::sim {

Plant::Plant(const Scenario& scenario, mpc::FailureModel failure, double onset,
             const mpc::State& start, std::uint64_t seed)
    : scenario_(scenario), failure_(failure), onset_(onset), state_(start), random_(seed) {
  fine_.reserve(scenario.substeps + 1);
}

const mpc::FailureModel& Plant::ActiveModel() const {
  return FailureActive() ? failure_ : nominal_;
}

mpc::State Plant::Observe() {
  const auto& n = scenario_.noise;
  mpc::State z = state_;
  z[0] += random_.Normal(n.measurement_xy);
  z[1] += random_.Normal(n.measurement_xy);
  z[2] = mpc::WrapAngle(z[2] + random_.Normal(n.measurement_theta));
  return z;
}

const std::vector<mpc::State>& Plant::Step(const mpc::Input& u) {
  const auto& limits = scenario_.robot;
  applied_ = limits.Clamp(u, applied_, scenario_.dt);
  const int m = scenario_.substeps;
  const double h = scenario_.dt / m;
  const auto& n = scenario_.noise;
  const double sq = std::sqrt(scenario_.dt);
  const mpc::State w(random_.Normal(n.process_xy * sq), random_.Normal(n.process_xy * sq),
                     random_.Normal(n.process_theta * sq));
  fine_.clear();
  fine_.push_back(state_);
  mpc::State x = state_;
  for (int i = 0; i < m; ++i) {
    // The failure switches on at its onset, also within a period.
    const double t = (periods_ + static_cast<double>(i) / m) * scenario_.dt;
    const mpc::FailureModel& model = IsActiveAt(t) ? failure_ : nominal_;
    x = model.Rk4Step(x, applied_, h) + w / m;
    fine_.push_back(x);
  }
  x[2] = mpc::WrapAngle(x[2]);
  state_ = x;
  ++periods_;
  time_ = periods_ * scenario_.dt;
  return fine_;
}

}  // namespace dtmr::sim
