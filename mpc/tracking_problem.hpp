#pragma once
// The tracking NMPC as one nonlinear program, shared by the Ipopt and the SQP back ends.
//
// Variables (multiple shooting), n = 3 (N + 1) + 2 N + N:
//   x_k = (x, y, theta) for k = 0..N, u_k = (v, omega) for k = 0..N-1, one obstacle slack s_k >= 0
//   for each stage k = 1..N.
// Objective (every weight may differ per controller):
//   sum_{k<N} q_pos |p_k - p_ref,k|^2 + q_theta (theta_k - theta_ref,k)^2
//             + r_v (v_k - v_ref,k)^2 + r_omega (omega_k - omega_ref,k)^2
//             + rd_v (v_k - v_{k-1})^2 + rd_omega (omega_k - omega_{k-1})^2      (u_{-1}: last
//             input)
//   + q_terminal |p_N - p_ref,N|^2 + q_terminal_theta (theta_N - theta_ref,N)^2
//   + sum_{k>=1} slack_l1 s_k + slack_l2 s_k^2.
// The objective is quadratic, so its Hessian is constant; the reference headings are unwrapped
// to be continuous, so no angle wrapping enters the cost.
// Equalities: x_0 = observed state; x_{k+1} = F(x_k, u_k), the exact discretisation of the
// FailureModel's dynamics with the input held over dt (closed form, see DiscreteStep).
// Inequalities (linear): for each stage k >= 1 and each of its `obstacle_rows` selected obstacle
// half-planes, n_kj . p_k + s_k >= lb_kj. The half-planes are chosen before a solve (see
// obstacle_halfplanes.hpp) and fixed during it, so both back ends solve the very same problem.
// Acceleration limits (RobotLimits::a_max, alpha_max; only the finite ones), hard and linear:
//   a_max dt - (v_k - v_{k-1}) >= 0 and a_max dt + (v_k - v_{k-1}) >= 0 for k = 1..N-1, likewise
//   omega with alpha_max, two inequality rows each after the obstacle rows; for k = 0 against the
//   previous applied input (SetPreviousInput) they tighten u_0's bounds to the window
//   [u_prev - a_max dt, u_prev + a_max dt], so that the structure stays fixed whether or not a
//   previous input is known. Without one (ClearPreviousInput) u_0 has its box bounds only: callers
//   that set limits must tell the problem the applied input. u_k = u_{k-1} is always admissible,
//   so the rows never make the problem infeasible. With both limits infinite there are no rows.
// Bounds: 0 <= v <= v_max, |omega| <= omega_max, s >= 0; states are free.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mpc/reference.hpp"
#include "mpc/unicycle.hpp"

namespace dtmr::mpc {

struct TrackingOptions {
  double q_pos = 10.0;            // position error weight [1/m^2]
  double q_theta = 1.0;           // heading error weight [1/rad^2]
  double q_terminal = 50.0;       // terminal position error weight
  double q_terminal_theta = 5.0;  // terminal heading error weight
  double r_v = 1.0;               // speed deviation from the reference feed-forward
  double r_omega = 0.5;           // turn-rate deviation from the reference feed-forward
  double rd_v = 5.0;              // speed rate (v_k - v_{k-1})^2
  double rd_omega = 5.0;          // turn-rate rate
  double slack_l1 = 1000.0;       // exact-penalty weight on the obstacle slacks [1/m]
  double slack_l2 = 10000.0;      // quadratic penalty on the slacks [1/m^2]
  double safety_margin = 0.05;    // padding beyond the robot radius [m]
  int max_obstacles = 4;          // half-planes per stage (nearest convex parts / walls)
  // Heading weight (stages and terminal) where the reference has reached the path's end, for a
  // controller whose model drifts (moves a robot at rest: a wind): a robot held at the goal
  // against a drift must face into it, not along the path's last segment (with the path's
  // heading weight the SQP oscillated between the two and did not converge on the final
  // approach under a wind). Without a drift the path's weights stay: free there, the heading let
  // a robot that stopped short of the goal rest beside it (turning gains nothing at first), a
  // local minimum. > 0 keeps the Hessian definite.
  double q_theta_at_goal = 1e-4;
  bool IsValid(std::string* why) const;
};

// The closed-form one-step map of the canonical model with the input held over h, and its first
// and second derivatives with respect to (theta, v, omega). With omega_e constant the unicycle
// integrates exactly: with a = omega_e h / 2 and S(a) = sin(a) / a,
//   x+ = x + h v_e S(a) cos(theta + a) + h wind_x,  y+ = ... sin ...,  theta+ = theta + 2 a.
struct DiscreteStep {
  State next;
  // d next / d (theta, v, omega): rows x, y, theta.
  Eigen::Matrix3d jacobian;
  // Hessians of next.x, next.y, next.theta with respect to (theta, v, omega).
  Eigen::Matrix3d hessian[3];
};
DiscreteStep EvaluateDiscreteStep(const FailureModel& model, const State& x, const Input& u,
                                  double h, bool with_hessian);
// sum_i weights[i] hessian[i] of EvaluateDiscreteStep (the curvature the Lagrangian takes from
// one stage's dynamics), with one product instead of three.
Eigen::Matrix3d WeightedStepHessian(const FailureModel& model, const State& x, const Input& u,
                                    double h, const double* weights);
// The state after one step (same closed form, no derivatives).
State DiscreteNext(const FailureModel& model, const State& x, const Input& u, double h);

struct HalfPlane {
  double nx = 0.0, ny = 0.0;  // unit normal pointing into the free side
  double lb = -1e3;           // n . p >= lb (the padding included)
};

class TrackingProblem {
 public:
  TrackingProblem(int horizon_steps, double dt, const RobotLimits& limits,
                  const FailureModel& model, const TrackingOptions& options, int obstacle_rows);

  int horizon_steps() const { return n_; }
  double dt() const { return dt_; }
  int obstacle_rows() const { return m_obs_; }
  const FailureModel& model() const { return model_; }
  const TrackingOptions& options() const { return options_; }
  const RobotLimits& limits() const { return limits_; }

  // Sizes and layout.
  int num_variables() const { return num_vars_; }
  int num_equalities() const { return 3 * (n_ + 1); }
  int num_inequalities() const { return n_ * m_obs_ + num_rate_rows(); }
  // Acceleration-limit rows: 2 per limited input component and stage k = 1..N-1.
  int num_rate_rows() const { return 2 * (n_ - 1) * static_cast<int>(rate_components_.size()); }
  static int StateIndex(int k) { return 5 * k; }                // k = 0..N
  static int InputIndex(int k) { return 5 * k + 3; }            // k = 0..N-1
  int SlackIndex(int k) const { return 5 * n_ + 3 + (k - 1); }  // k = 1..N
  int InequalityRow(int k, int j) const { return (k - 1) * m_obs_ + j; }
  // The input components with an acceleration limit (0: v, 1: omega), in row order.
  const std::vector<int>& rate_components() const { return rate_components_; }
  // Row of the limit on rate_components()[c] between u_{k-1} and u_k (k = 1..N-1); side 0:
  // limit - (u_k - u_{k-1}) >= 0, side 1: limit + (u_k - u_{k-1}) >= 0.
  int RateRow(int k, int c, int side) const {
    return n_ * m_obs_ + 2 * ((k - 1) * static_cast<int>(rate_components_.size()) + c) + side;
  }
  // The largest change of input component i (0: v, 1: omega) over one period, or infinity.
  double RateLimit(int component) const;

  // Per-solve data.
  void SetInitialState(const State& x0) { x0_ = x0; }
  const State& initial_state() const { return x0_; }
  // The input applied in the previous period (rate cost and acceleration limits on u_0), or
  // none after a reset. It must lie in the input box (the plant only applies such inputs).
  void SetPreviousInput(const Input& u);
  void ClearPreviousInput() { has_u_prev_ = false; }
  bool has_previous_input() const { return has_u_prev_; }
  const Input& previous_input() const { return u_prev_; }
  // References for stages 0..N; headings must already be continuous (unwrapped).
  void SetReference(int k, const ReferenceSample& r) { ref_[k] = r; }
  const ReferenceSample& reference(int k) const { return ref_[k]; }
  // The heading weight of stage k (k = N: the terminal one): q_theta_at_goal where the
  // reference has reached the path's end and the model drifts, else q_theta (q_terminal_theta
  // at N).
  double HeadingWeight(int k) const {
    if (ref_[k].finished && drifts_) return options_.q_theta_at_goal;
    return k == n_ ? options_.q_terminal_theta : options_.q_theta;
  }
  void SetHalfPlane(int k, int j, const HalfPlane& h) { planes_[InequalityRow(k, j)] = h; }
  const HalfPlane& half_plane(int k, int j) const { return planes_[InequalityRow(k, j)]; }

  // Variable bounds (+-1e20 for none).
  void VariableBounds(double* lower, double* upper) const;
  double Objective(const double* z) const;
  void ObjectiveGradient(const double* z, double* grad) const;
  // Constraint values: equalities (residuals, = 0) then inequalities (n.p + s - lb, >= 0).
  void Constraints(const double* z, double* c) const;

  // Constraint Jacobian (equalities then inequalities) in a fixed sparse pattern.
  int jacobian_nonzeros() const { return static_cast<int>(jac_rows_.size()); }
  const std::vector<int>& jacobian_rows() const { return jac_rows_; }
  const std::vector<int>& jacobian_cols() const { return jac_cols_; }
  void JacobianValues(const double* z, double* values) const;
  // Constraints and JacobianValues together, from one evaluation of each stage's step (the same
  // values as the two separately).
  void ConstraintsAndJacobian(const double* z, double* c, double* values) const;

  // Hessian of the Lagrangian sigma f + sum lambda_i c_i (lower triangle, row >= col), fixed
  // pattern. Only the equalities are curved; lambda_eq == nullptr gives sigma times the constant
  // objective Hessian (the Gauss-Newton Hessian of the SQP).
  int hessian_nonzeros() const { return static_cast<int>(hess_rows_.size()); }
  const std::vector<int>& hessian_rows() const { return hess_rows_; }
  const std::vector<int>& hessian_cols() const { return hess_cols_; }
  void HessianValues(const double* z, double sigma, const double* lambda_eq, double* values) const;
  // The same Hessian (sigma = 1) made positive semidefinite for the SQP: the objective's rate
  // terms are PSD as they stand, and each stage's block in (theta_k, v_k, omega_k) (its diagonal
  // cost terms plus the dynamics curvature), unless positive definite, is projected onto
  // eigenvalues >= min_eigenvalue.
  // Where every block is already PSD this is the exact Hessian.
  void ConvexifiedHessianValues(const double* z, const double* lambda_eq, double min_eigenvalue,
                                double* values) const;

  // The states the model predicts for `inputs` from the initial state (the closed form above).
  std::vector<State> Rollout(const std::vector<Input>& inputs) const;
  // Fills z from a rollout of `inputs`, with the least slacks that satisfy the half-planes.
  void FillFromInputs(const std::vector<Input>& inputs, double* z) const;
  // The smallest slack that satisfies stage k's half-planes at position (px, py).
  double RequiredSlack(int k, double px, double py) const;

 private:
  int HessianEntry(int r, int c);                            // registers (r, c) at build time
  void InequalityValues(const double* z, double* ci) const;  // the inequality part of Constraints

  int n_;
  double dt_;
  RobotLimits limits_;
  FailureModel model_;
  bool drifts_ = false;  // the model moves a robot at rest (HeadingWeight)
  TrackingOptions options_;
  int m_obs_;
  int num_vars_;
  State x0_ = State::Zero();
  Input u_prev_ = Input::Zero();
  bool has_u_prev_ = false;
  std::vector<ReferenceSample> ref_;
  std::vector<HalfPlane> planes_;
  std::vector<int> rate_components_;

  std::vector<int> jac_rows_, jac_cols_;
  std::vector<int> hess_rows_, hess_cols_;
  // Per stage k < N, positions in the Hessian value array.
  struct StageHessian {
    int xx, yy, tt;                // state diagonals
    int vv, ww;                    // input diagonals
    int vt, wt, wv;                // dynamics curvature couplings (theta, v, omega)
    int v_prev = -1, w_prev = -1;  // rate coupling with u_{k-1} (k >= 1)
  };
  std::vector<StageHessian> stage_hess_;
  int term_xx_, term_yy_, term_tt_;
  std::vector<int> slack_hess_;  // k = 1..N at [k - 1]
};

}  // namespace dtmr::mpc
