#pragma once
// A sparse convex QP solver: Mehrotra predictor-corrector primal-dual interior point for
//
//   min 1/2 d' H d + g' d   s.t.   A d = b,   G d >= h,   l <= d <= u,
//
// with fixed sparsity patterns given once. The inequalities (general rows and variable bounds)
// are condensed into the primal block, so each iteration factorises the quasi-definite matrix
//
//   K = [ H + G' W G + rho I     A'      ]      W = diag(y / t) > 0,
//       [ A                   -delta I   ]
//
// with SuiteSparse LDL: the AMD ordering and the symbolic analysis are done once in the
// constructor, each iteration refactorises numerically (quasi-definite matrices factorise stably
// under any symmetric permutation, so LDL needs no pivoting). Solve() allocates nothing.
// H must be positive semidefinite (the SQP passes its Gauss-Newton Hessian).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/class_semantics.hpp"

namespace dtmr::mpc::internal {

struct QpOptions {
  int max_iterations = 60;
  double tolerance = 1e-9;       // residuals (scaled) and complementarity
  double regularization = 1e-9;  // rho and delta of the quasi-definite matrix
  double step_fraction = 0.995;  // fraction of the step to the boundary
  double warm_floor = 1e-6;      // warm start: least slack and dual
  bool IsValid(std::string* why) const {
    const bool valid = max_iterations > 0 && tolerance > 0 && regularization > 0 &&
                       step_fraction > 0 && step_fraction < 1;
    if (!valid && why) {
      *why = "max_iterations, tolerance and regularization must be > 0, step_fraction in (0, 1)";
    }
    return valid;
  }
};

enum class QpStatus { kSolved, kMaxIterations, kFactorizationFailed, kNotFinite };

class InteriorPointQp {
 public:
  // Patterns as triplets: H lower triangle (row >= col), A (m_eq x n), G (m_in x n); duplicates
  // are allowed and summed. has_lower/has_upper mark the variables with finite bounds.
  InteriorPointQp(int n, const std::vector<int>& h_rows, const std::vector<int>& h_cols, int m_eq,
                  const std::vector<int>& a_rows, const std::vector<int>& a_cols, int m_in,
                  const std::vector<int>& g_rows, const std::vector<int>& g_cols,
                  const std::vector<bool>& has_lower, const std::vector<bool>& has_upper,
                  const QpOptions& options = {});
  // hv_, av_, gv_ point into the caller's arrays during one Solve only: moving is safe.
  DTMR_MOVE_ONLY(InteriorPointQp);

  // Values follow the patterns' order; l and u are read only where bounds exist.
  QpStatus Solve(const double* h_values, const double* g, const double* a_values, const double* b,
                 const double* g_values, const double* h, const double* l, const double* u);

  // Whether the next Solve starts from the last solved QP's duals (for a sequence of nearby QPs).
  // Warm starts of interior points pay off only for nearly identical QPs: callers cap them with
  // set_iteration_limit and fall back on a cold start.
  void set_warm_start(bool warm) { warm_start_ = warm; }
  // Iteration budget of the next solves (0: options.max_iterations).
  void set_iteration_limit(int limit) { iteration_limit_ = limit; }
  int iterations() const { return iterations_; }
  const Eigen::VectorXd& primal() const { return d_; }
  // Multipliers with H d + g - A' lambda - G' y - z_l + z_u = 0, y, z_l, z_u >= 0.
  const Eigen::VectorXd& lambda() const { return lambda_; }
  const Eigen::VectorXd& inequality_multipliers() const { return y_general_; }
  const Eigen::VectorXd& lower_multipliers() const { return z_lower_; }
  const Eigen::VectorXd& upper_multipliers() const { return z_upper_; }
  int kkt_dimension() const { return dim_; }
  int factor_nonzeros() const { return lnz_total_; }

 private:
  bool Factorize();
  void SolveKkt(Eigen::VectorXd& rhs);  // in place
  // Direction for complementarity target rc (per row); fills dd_, dlam_, dt_, dy_.
  bool Direction(const Eigen::VectorXd& rc);

  int n_, m_eq_, m_in_, m_rows_;  // m_rows_ = m_in_ + number of bounds
  QpOptions options_;
  std::vector<int> h_rows_, h_cols_, a_rows_, a_cols_, g_rows_, g_cols_;
  // Bound rows: variable, sign (+1 lower: d >= l, -1 upper: -d >= -u).
  std::vector<int> bound_var_;
  std::vector<double> bound_sign_;
  std::vector<int> lower_row_, upper_row_;  // row of variable i's bound, or -1
  // KKT in full symmetric CSC with fixed positions for every source entry.
  int dim_;
  std::vector<int> kp_, ki_;
  std::vector<double> kx_, kbase_;
  std::vector<int> pos_h_lo_, pos_h_up_;  // H entries (upper mirror -1 on the diagonal)
  std::vector<int> pos_a_lo_, pos_a_up_;
  std::vector<int> pos_diag_;  // diagonal positions
  // For every general row r, its pattern entries [g_begin_[r], g_begin_[r + 1]) and, for every
  // ordered pair of them, the KKT position (condensed G' W G block).
  std::vector<int> g_begin_, g_entry_, pair_begin_, pair_pos_, pair_a_, pair_b_;
  // LDL data.
  std::vector<int> lp_, parent_, lnz_, flag_, li_, pattern_, perm_, pinv_;
  std::vector<double> lx_, dfac_, ywork_;
  int lnz_total_ = 0;
  // Current values.
  const double* hv_ = nullptr;
  const double* av_ = nullptr;
  const double* gv_ = nullptr;
  // Iterates and work vectors (sized once).
  Eigen::VectorXd d_, lambda_, t_, y_, w_;
  Eigen::VectorXd rd_, rp_, rg_, rhs_, dd_, dlam_, dt_, dy_, dt_aff_, dy_aff_, rc_, gd_, hrow_;
  Eigen::VectorXd y_general_, z_lower_, z_upper_;
  int iterations_ = 0;
  bool warm_start_ = false, solved_ = false;
  int iteration_limit_ = 0;
};

}  // namespace dtmr::mpc::internal
