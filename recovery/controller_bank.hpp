#pragma once
// The run-time controller library (the scenario's controllers, their holds and the stop), each
// solved only in the periods it is a candidate: a controller that did not solve in the previous
// period starts cold (a warm start shifted by one period is stale after a gap), and every
// controller is told
// the input the plant applied, so that its rate costs and acceleration limits start from the
// robot's real input. Shared by the training episodes and the run-time loop, so that plans are
// made the same way in both.
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "mpc/controller.hpp"
#include "mpc/solve_pool.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

class ControllerBank {
 public:
  // Keeps a reference to `scenario` (through its controllers), which must outlive the bank.
  // SolveEach runs on `solve_threads` threads (the caller's included; 1: in the caller).
  explicit ControllerBank(const sim::Scenario& scenario, int solve_threads = 1);
  ~ControllerBank();
  DTMR_NO_COPY_NO_MOVE(ControllerBank);

  int size() const { return static_cast<int>(controllers_.size()); }
  const std::string& name(int c) const { return names_[c]; }
  const std::vector<std::string>& names() const { return names_; }
  int Find(const std::string& name) const;  // -1 if absent
  int stop() const { return stop_; }        // the index of the built-in stop
  const std::string& stop_name() const { return names_[stop_]; }
  // The scenario's controllers come first (indices below this), then the holds, then the stop.
  int num_controllers() const { return num_controllers_; }
  // A hold or the stop: a fail-safe, not a corrective controller (no confidence).
  bool IsFailSafe(int c) const { return c >= num_controllers_; }
  bool IsHold(int c) const { return c >= num_controllers_ && c < stop_; }

  // Plans controller c at period `period` from the observed state with the reference at
  // `reference_time`. A hold waits at an anchor set when it starts (it did not solve in the
  // previous period): the reference point where braking from the last applied speed ends
  // (HoldAnchor); its plan and the realised hold then aim at the same point.
  mpc::Plan Solve(int c, int period, const mpc::State& observed, double reference_time);
  // Solve into `plan`, reusing its storage (an MPC's warm solve then allocates nothing).
  void SolveInto(int c, int period, const mpc::State& observed, double reference_time,
                 mpc::Plan* plan);
  // SolveInto(controllers[i], ..., &plans[i]) for every i, at once on the bank's threads. Each
  // solve touches only its own controller's state, so the plans are those of Solve one after the
  // other, in any order, bit for bit, whatever the thread count. The controllers must differ.
  void SolveEach(std::span<const int> controllers, int period, const mpc::State& observed,
                 double reference_time, mpc::Plan* plans);
  int solve_threads() const { return pool_.threads(); }
  // The stop's plan from `start`, braking from the input `previous` held over the period before:
  // what the stop would plan if the robot reached `start` (a driving plan's backup). Changes no
  // controller's state.
  mpc::Plan StopPlanFrom(const mpc::State& start, const mpc::Input& previous) const;
  // StopPlanFrom into `plan`, reusing its storage (no allocation once it has held a plan of the
  // horizon). The stop's own solve (Solve, SolveInto, SolveEach) is this plan from the observed
  // state after the last applied input: the plan of mpc::BrakeController::Solve, bit for bit.
  void StopPlanInto(const mpc::State& start, const mpc::Input& previous, mpc::Plan* plan) const;
  // Hold h's plan from `start` after the input `previous`, with the reference at
  // `reference_time` (anchored as a starting hold is), solved cold by a copy of the hold kept
  // for this (a driving plan's backup where the stop drifts). Changes no library controller's
  // state.
  mpc::Plan HoldPlanFrom(int h, const mpc::State& start, const mpc::Input& previous,
                         double reference_time);
  // The input the plant applied over period `period`.
  void NotifyApplied(int period, const mpc::Input& applied);
  const mpc::Input& last_applied() const { return last_applied_; }
  // Forgets every warm start and the last input (a new episode).
  void Reset();
  // The reference time a hold starting at `reference_time` after the speed `speed` waits at: the
  // braking reach v^2 / (2 a_max) further along the reference (none without an acceleration
  // limit).
  double HoldAnchor(double reference_time, double speed) const;

 private:
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<mpc::Controller>> controllers_;
  std::vector<std::unique_ptr<mpc::Controller>> backup_holds_;  // [h - num_controllers_]
  std::vector<int> last_solved_;
  std::vector<double> hold_anchor_;  // per controller: a hold's reference time while it holds
  mpc::Input last_applied_ = mpc::Input::Zero();  // the robot starts at rest
  int stop_ = -1;
  int num_controllers_ = 0;
  mpc::RobotLimits limits_;
  double dt_ = 0;
  int horizon_steps_ = 0;
  double reference_speed_ = 0;
  mpc::SolvePool pool_;
};

}  // namespace dtmr::recovery
