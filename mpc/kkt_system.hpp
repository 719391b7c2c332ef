#pragma once
// The linear algebra of the interior-point QP (interior_point_qp.hpp): the condensed,
// quasi-definite Newton system
//
//   [ H + G' W G + D + rho I     A'      ] [ d ]   [ r1 ]
//   [ A                       -delta I   ] [ y ] = [ r2 ]
//
// with W = diag(w_rows) on the general inequality rows G and D = diag(w_diag) on the variables
// (the condensed bound rows). Two implementations: a general sparse LDL' (SuiteSparse, any
// pattern) and a Riccati recursion for the stage structure of the multiple-shooting tracking
// problem (riccati_kkt.hpp), which eliminates the equalities exactly (delta = 0).
namespace dtmr::mpc::internal {

class KktSystem {
 public:
  virtual ~KktSystem() = default;
  // The values of H (lower triangle), A and G in the patterns the system was built for, for the
  // QP about to be solved. The arrays must stay valid until the next SetMatrices.
  virtual void SetMatrices(const double* h_values, const double* a_values,
                           const double* g_values) = 0;
  // Factorises the matrix for these weights, with `extra` added to the primal regularisation
  // (and to delta). False if it fails or the inertia is not (n positive, m_eq negative).
  virtual bool Factorize(const double* w_rows, const double* w_diag, double extra) = 0;
  // Solves in place with the last factorisation: x = [r1; r2] in, [d; y] out.
  virtual void Solve(double* x) = 0;
  // Products with the matrices of the last SetMatrices (the interior point's residuals):
  // out = H d (both triangles, no regularisation), out = A d, out = A' lambda.
  virtual void MultiplyHessian(const double* d, double* out) const = 0;
  virtual void MultiplyEquality(const double* d, double* out) const = 0;
  virtual void MultiplyEqualityTransposed(const double* lambda, double* out) const = 0;
};

}  // namespace dtmr::mpc::internal
