#pragma once
// The run-time controller library (the scenario's controllers and the stop), each solved only in
// the periods it is a candidate: a controller that did not solve in the previous period starts
// cold (a warm start shifted by one period is stale after a gap), and every controller is told
// the input the plant applied, so that its rate costs and acceleration limits start from the
// robot's real input. Shared by the training episodes and the run-time loop, so that plans are
// made the same way in both.
#include <memory>
#include <string>
#include <vector>

#include "mpc/controller.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

class ControllerBank {
 public:
  // Keeps a reference to `scenario` (through its controllers), which must outlive the bank.
  explicit ControllerBank(const sim::Scenario& scenario);
  ControllerBank(const ControllerBank&) = delete;
  ControllerBank& operator=(const ControllerBank&) = delete;

  int size() const { return static_cast<int>(controllers_.size()); }
  const std::string& name(int c) const { return names_[c]; }
  const std::vector<std::string>& names() const { return names_; }
  int Find(const std::string& name) const;  // -1 if absent
  int stop() const { return stop_; }        // the index of the built-in stop
  const std::string& stop_name() const { return names_[stop_]; }

  // Plans controller c at period `period` from the observed state with the reference at
  // `reference_time`.
  mpc::Plan Solve(int c, int period, const mpc::State& observed, double reference_time);
  // The stop's plan from `start`, braking from the input `previous` held over the period before:
  // what the stop would plan if the robot reached `start` (a driving plan's backup). Changes no
  // controller's state.
  mpc::Plan StopPlanFrom(const mpc::State& start, const mpc::Input& previous) const;
  // The input the plant applied over period `period`.
  void NotifyApplied(int period, const mpc::Input& applied);
  const mpc::Input& last_applied() const { return last_applied_; }
  // Forgets every warm start and the last input (a new episode).
  void Reset();

 private:
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<mpc::Controller>> controllers_;
  std::vector<int> last_solved_;
  mpc::Input last_applied_ = mpc::Input::Zero();  // the robot starts at rest
  int stop_ = -1;
  mpc::RobotLimits limits_;
  double dt_ = 0;
  int horizon_steps_ = 0;
};

}  // namespace dtmr::recovery
