#pragma once
// The plant: the true robot, with a failure injected at an onset time, process noise on the
// state and measurement noise on what the controllers observe.
#include <cstdint>
#include <vector>

#include "common/class_semantics.hpp"
#include "mpc/unicycle.hpp"
#include "sim/random.hpp"
#include "sim/scenario.hpp"

namespace dtmr::sim {

class Plant {
 public:
  // `scenario` must outlive the plant (it is kept by reference).
  Plant(const Scenario& scenario, mpc::FailureModel failure, double onset, const mpc::State& start,
        std::uint64_t seed);
  Plant(Scenario&&, mpc::FailureModel, double, const mpc::State&,
        std::uint64_t) = delete;  // would keep a reference to a temporary
  DTMR_NO_COPY_NO_MOVE(Plant);

  const mpc::State& state() const { return state_; }
  double time() const { return time_; }
  bool FailureActive() const { return IsActiveAt(time_); }
  // The model in force now (nominal before the onset).
  const mpc::FailureModel& ActiveModel() const;

  // The state as sensed: true state plus measurement noise.
  mpc::State Observe();
  // Clamps u to the robot's limits (the input box and, if the scenario sets them, the acceleration
  // limits relative to the previously applied input; the robot starts at rest) and applies it for
  // one control period dt, integrating with RK4 at dt / substeps; process noise enters after each
  // period, spread linearly over its sub-steps so the fine path stays continuous. Returns the fine
  // path: substeps + 1 states from the state before to the state after the period.
  const std::vector<mpc::State>& Step(const mpc::Input& u);
  // The input actually applied in the last Step (after clamping); zero before the first.
  const mpc::Input& applied() const { return applied_; }

 private:
  // Onset comparisons allow 1e-9 s so that an onset on a period boundary (t = k dt) is met exactly.
  bool IsActiveAt(double t) const { return t >= onset_ - 1e-9; }

  const Scenario& scenario_;
  mpc::FailureModel failure_;
  mpc::FailureModel nominal_;
  double onset_;
  mpc::State state_;
  double time_ = 0.0;  // = periods_ * dt, never accumulated
  long periods_ = 0;
  Random random_;
  mpc::Input applied_ = mpc::Input::Zero();
  std::vector<mpc::State> fine_;
};

}  // namespace dtmr::sim
