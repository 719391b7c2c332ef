#pragma once
// The tracking NMPC controller: one TrackingProblem for the failure model it is built for, solved
// each period by the Ipopt or the SQP back end, warm-started from the previous solution shifted
// by one period. The plan's states are the model rollout of the plan's inputs (the closed-form
// discretisation of the controller's FailureModel), so they are the controller's predictions
// x_p(0..N) whatever the back end's residual.
#include <memory>
#include <string>
#include <vector>

#include "geometry/map.hpp"
#include "mpc/controller.hpp"
#include "mpc/mpc_backend.hpp"
#include "mpc/nlp_solver.hpp"
#include "mpc/obstacle_halfplanes.hpp"
#include "mpc/reference.hpp"
#include "mpc/tracking_problem.hpp"

namespace dtmr::mpc {

struct MpcOptions {
  MpcBackend backend = MpcBackend::kSqp;
  int horizon_steps = 50;
  double dt = 0.1;
  TrackingOptions tracking;
  SqpOptions sqp;
  IpoptOptions ipopt;
  // A converged plan whose rolled-out trajectory needs a slack above this is kInfeasibleSoft.
  double slack_tolerance = 1e-3;  // [m]
  // A hold manoeuvre: every stage tracks the reference point of time t with zero feed-forward
  // speed and turn rate, so the robot brakes to that point and stays there, working against a
  // drift its model knows (a wind controller holding against the wind). A fail-safe where a stop
  // is none (docs/recovery.md).
  bool hold = false;
  bool IsValid(std::string* why) const;
};

class MpcController final : public Controller {
 public:
  // `reference` must outlive the controller (it is kept by reference; the map is converted).
  MpcController(std::string name, const Reference& reference, const geometry::Map& map,
                const RobotLimits& limits, FailureModel model, MpcOptions options);
  MpcController(std::string, Reference&&, const geometry::Map&, const RobotLimits&, FailureModel,
                MpcOptions) = delete;  // would keep a reference to a temporary
  ~MpcController() override;

  const std::string& name() const override { return name_; }
  const FailureModel& model() const override { return problem_.model(); }
  Plan Solve(const State& observed, double t) override;
  void SolveInto(const State& observed, double t, Plan* plan) override;
  void Reset() override;
  void NotifyApplied(const Input& applied) override;

  const MpcOptions& options() const { return options_; }
  // The problem of the last Solve (its references and half-planes), and its primal-dual solution.
  const TrackingProblem& problem() const { return problem_; }
  const internal::NlpSolution& last_solution() const { return solution_; }
  // Whether the next Solve starts from a shifted previous solution.
  bool warm() const { return warm_; }
  // Interior-point iterations of the last SQP solve (0 for Ipopt).
  int last_inner_iterations() const { return last_inner_iterations_; }

 private:
  void SetUpStages(const State& observed, double t);
  void ShiftWarmStart(const State& observed);
  void ColdStart(const State& observed);
  // Clamps the inputs of z sequentially from the previous input (RobotLimits::Clamp).
  void MakeInputsAdmissible(Eigen::VectorXd* z) const;
  double dt() const { return problem_.dt(); }

  std::string name_;
  const Reference& reference_;
  MpcOptions options_;
  TrackingProblem problem_;
  ObstacleHalfPlanes planes_;
  std::unique_ptr<internal::NlpSolver> solver_;
  internal::NlpSolution solution_, previous_;
  bool warm_ = false;
  int last_inner_iterations_ = 0;
  bool has_previous_input_ = false;
  Input previous_input_ = Input::Zero();
  std::vector<HalfPlane> stage_planes_;
  Eigen::VectorXd rolled_;  // the plan's rollout in the NLP layout
};

}  // namespace dtmr::mpc
