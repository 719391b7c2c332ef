#pragma once
// The two back ends of the tracking NMPC behind one internal interface: both solve the very same
// TrackingProblem from a given initial point (and, if present, multipliers) and return the
// primal-dual solution with the sign convention
//
//   grad f - J_eq' lambda_eq - J_in' lambda_in - z_lower + z_upper = 0,
//   lambda_in, z_lower, z_upper >= 0 (inequalities c_in >= 0, bounds l <= z <= u).
//
// The SQP uses the exact Lagrangian Hessian with each stage block projected onto the PSD cone
// (see TrackingProblem::ConvexifiedHessianValues), the Gauss-Newton Hessian when it has no
// multipliers yet.
#include <memory>
#include <string>

#include <Eigen/Core>

#include "common/class_semantics.hpp"
#include "mpc/tracking_problem.hpp"

namespace dtmr::mpc {

struct SqpOptions {
  int max_iterations = 10;  // SQP iterations per solve (RTI: always one)
  // KKT tolerance: primal infeasibility, and stationarity and complementarity relative to
  // 1 + the largest multiplier.
  double tolerance = 1e-6;
  bool rti = false;            // real-time iteration: one QP per control period, full step
  int qp_max_iterations = 60;  // interior-point iterations per QP
  // The interior point's relative tolerance; 0: the SQP's `tolerance`, which is what the KKT
  // test of the SQP can resolve (measured: 1e-8 instead of 1e-6 costs 2.9 -> 4.7 interior-point
  // iterations per solve and gives no fewer SQP iterations).
  double qp_tolerance = 0.0;
  double QpTolerance() const { return qp_tolerance > 0 ? qp_tolerance : tolerance; }
  // Floor of the eigenvalues of each stage's Hessian block (convexified exact Hessian).
  double min_eigenvalue = 1e-6;
  // The interior point's linear algebra: the Riccati recursion over the stages (riccati_kkt.hpp)
  // or a general sparse LDL' (SuiteSparse). Both solve the same Newton systems.
  enum class Kkt { kRiccati, kSparseLdl };
  Kkt kkt = Kkt::kRiccati;
  bool IsValid(std::string* why) const;
};

struct IpoptOptions {
  int max_iterations = 200;
  double tolerance = 1e-8;
  bool IsValid(std::string* why) const;
};

namespace internal {

struct NlpSolution {
  Eigen::VectorXd z, lambda_eq, lambda_in, z_lower, z_upper;
  bool has_multipliers = false;
  void Resize(const TrackingProblem& p);
};

enum class NlpStatus { kConverged, kMaxIterations, kFailed };

struct NlpResult {
  NlpStatus status = NlpStatus::kFailed;
  int iterations = 0;
  int inner_iterations = 0;  // SQP: interior-point iterations over all its QPs
  std::string message;
};

class NlpSolver {
 public:
  NlpSolver() = default;
  DTMR_NO_COPY_NO_MOVE(NlpSolver);  // solvers own factorisations / an Ipopt application
  virtual ~NlpSolver() = default;
  // `solution` holds the initial point (and multipliers if has_multipliers) and receives the
  // result. The problem's structure must be the one the solver was built for.
  virtual NlpResult Solve(const TrackingProblem& problem, NlpSolution* solution) = 0;
};

std::unique_ptr<NlpSolver> MakeSqpSolver(const TrackingProblem& problem, const SqpOptions& options);
// Ipopt with MUMPS; solves are serialised by a process-wide mutex (MUMPS is not thread-safe).
std::unique_ptr<NlpSolver> MakeIpoptSolver(const TrackingProblem& problem,
                                           const IpoptOptions& options);

// Max-norm KKT residual of a primal-dual point: stationarity, primal infeasibility (equalities,
// inequalities, bounds) and complementarity (|lambda_i c_i|, |z_l (z - l)|, |z_u (u - z)|), and
// the most negative multiplier (dual infeasibility).
struct KktResidual {
  double stationarity = 0, primal = 0, complementarity = 0, dual = 0;
  double Max() const;
};
KktResidual ComputeKktResidual(const TrackingProblem& problem, const NlpSolution& s);

}  // namespace internal
}  // namespace dtmr::mpc
