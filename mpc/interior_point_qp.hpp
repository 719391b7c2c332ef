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
// by a KktSystem (kkt_system.hpp): by default SuiteSparse LDL, whose AMD ordering and symbolic
// analysis are done once in the constructor, each iteration refactorising numerically
// (quasi-definite matrices factorise stably under any symmetric permutation, so LDL needs no
// pivoting); or a structure-exploiting system given by the caller (the Riccati recursion of the
// tracking problem). Solve() allocates nothing.
// H must be positive semidefinite (the SQP passes its convexified Hessian).
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/class_semantics.hpp"
#include "mpc/kkt_system.hpp"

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

// The entries of a sparse matrix (triplet value indices) grouped by their output index, so that
// a product is one gathered sum per output (no scattered read-modify-write chains). The values
// are copied into group order once per matrix (SetValues), so a sum reads them contiguously.
// Where no group has more than kMaxPadded entries, the groups are stored padded to the longest one
// instead (zero values on an index of the same group), so that Multiply runs one fixed-length loop
// per output: no data-dependent branches (the padding adds exact zeros).
struct GroupedEntries {
  static constexpr int kMaxPadded = 4;
  int groups = 0;
  int width = 0;  // > 0: every group padded to this length, group i at [i * width, (i + 1) * width)
  std::vector<int> begin;         // unpadded: group i at [begin[i], begin[i + 1])
  std::vector<int> entry, index;  // per slot: the triplet entry (-1: padding) and x's index
  std::vector<double> value;      // value[p] = values[entry[p]] of the last SetValues (or 0)
  // Groups entries e by group_of[e], reading x[index_of[e]]; with `mirror`, also by index_of[e]
  // reading x[group_of[e]] where the two differ (a symmetric matrix from one triangle). `pad`:
  // padded where the groups are short enough.
  void Build(int groups, const std::vector<int>& group_of, const std::vector<int>& index_of,
             bool mirror, bool pad = true);
  void SetValues(const double* values) {
    for (std::size_t p = 0; p < entry.size(); ++p) value[p] = entry[p] < 0 ? 0.0 : values[entry[p]];
  }
  double Sum(int i, const double* x) const {
    const int first = width > 0 ? i * width : begin[i];
    const int last = width > 0 ? first + width : begin[i + 1];
    double s = 0.0;
    for (int p = first; p < last; ++p) s += value[p] * x[index[p]];
    return s;
  }
  // out[i] = Sum(i, x) for every group.
  void Multiply(const double* x, double* out) const;

 private:
  template <int kWidth>
  void MultiplyPadded(const double* x, double* out) const;
};

class InteriorPointQp {
 public:
  // Patterns as triplets: H lower triangle (row >= col), A (m_eq x n), G (m_in x n); duplicates
  // are allowed and summed. has_lower/has_upper mark the variables with finite bounds. `kkt`:
  // the linear algebra for these patterns, or null for SuiteSparse LDL.
  InteriorPointQp(int n, const std::vector<int>& h_rows, const std::vector<int>& h_cols, int m_eq,
                  const std::vector<int>& a_rows, const std::vector<int>& a_cols, int m_in,
                  const std::vector<int>& g_rows, const std::vector<int>& g_cols,
                  const std::vector<bool>& has_lower, const std::vector<bool>& has_upper,
                  const QpOptions& options = {}, std::unique_ptr<KktSystem> kkt = nullptr);
  // Movable, not copyable (it owns its KKT system); hv_, av_, gv_ point into the caller's arrays
  // during one Solve only, so moving is safe.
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
  // Multipliers for the next warm start in place of the last QP's (sizes m_eq, m_in, n, n).
  void SetWarmMultipliers(const double* lambda, const double* y_general, const double* z_lower,
                          const double* z_upper);
  int iterations() const { return iterations_; }
  const Eigen::VectorXd& primal() const { return d_; }
  // Multipliers with H d + g - A' lambda - G' y - z_l + z_u = 0, y, z_l, z_u >= 0.
  const Eigen::VectorXd& lambda() const { return lambda_; }
  const Eigen::VectorXd& inequality_multipliers() const { return y_general_; }
  const Eigen::VectorXd& lower_multipliers() const { return z_lower_; }
  const Eigen::VectorXd& upper_multipliers() const { return z_upper_; }
  int kkt_dimension() const { return dim_; }

 private:
  bool Factorize();
  // Direction for complementarity target rc (per row): rhs_ = [dd; -dlam], dt_, dy_.
  bool Direction(const Eigen::VectorXd& rc);
  // out[i] -= (row value of i's lower bound) - (row value of i's upper bound), rows over m_rows_.
  void SubtractBoundTerms(const double* rows, double* out) const;

  int n_, m_eq_, m_in_, m_rows_;  // m_rows_ = m_in_ + number of bounds
  QpOptions options_;
  // Bound rows: variable, sign (+1 lower: d >= l, -1 upper: -d >= -u).
  std::vector<int> bound_var_;
  std::vector<double> bound_sign_;
  std::vector<int> lower_row_, upper_row_;  // row of variable i's bound, or -1
  int dim_;
  // The products with G of the residuals and directions, by row and by column (H and A: the
  // KKT system's).
  GroupedEntries g_by_row_, g_by_col_;
  std::unique_ptr<KktSystem> kkt_;
  // Iterates and work vectors (sized once).
  Eigen::VectorXd d_, lambda_, t_, y_, w_, w_diag_, inv_t_;
  Eigen::VectorXd rd_, rp_, rg_, rhs_, dt_, dy_, dt_aff_, dy_aff_, rc_, q_, hrow_;
  Eigen::VectorXd y_general_, z_lower_, z_upper_;
  Eigen::VectorXd hd_, atl_, gty_, gd_;  // H d, A' lambda, G' (y or q), G d
  int iterations_ = 0;
  bool warm_start_ = false, solved_ = false;
  int iteration_limit_ = 0;
};

}  // namespace dtmr::mpc::internal
