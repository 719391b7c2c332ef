#pragma once
// The interior point's Newton system for the multiple-shooting tracking problem, solved by a
// Riccati recursion over its stages instead of a general sparse factorisation.
//
// The structure (TrackingProblem's layout): per stage k the state x_k (3), the input u_k (2,
// k < N) and the slack s_k (k >= 1); the Hessian couples (x_k, u_k) within a stage, u_k with
// u_{k-1} (the rate terms) and s_k with itself; the equalities are x_0 = .. and
// x_{k+1} - A_k x_k - B_k u_k = .. (the identity on x_{k+1} is checked); every general inequality
// row touches either one stage's state and slack (obstacle rows) or u_k and u_{k-1} (rate rows).
// The pattern is checked against this structure when the system is built.
//
// Per Factorize: the rows' and bounds' weights are condensed into the stage blocks, each slack is
// eliminated (a scalar Schur complement onto its stage's state block), and the coupling of
// consecutive inputs is handled by the augmented state xi_k = (x_k, u_{k-1}) (5 states, 2
// inputs), for which the backward recursion
//
//   R^ = R + B~' P B~,  S^ = S + B~' P A~,  K = -R^{-1} S^,  P <- Q + A~' P A~ + S^' K
//
// gives the cost-to-go P_k (B~ = [B; I], A~ = [A 0; 0 0]). Solve is one backward pass for the
// linear terms and one forward pass for the primal step and the equality multipliers (the
// gradient of the cost-to-go in x_k). The equalities are eliminated exactly (no delta
// regularisation); the primal diagonal gets rho + extra as in the sparse system. Fixed-size Eigen
// blocks, every array sized in the constructor: Factorize and Solve allocate nothing.
//
// Cost: O(N) with 5 x 5 blocks, against a general sparse LDL' of the 456-row KKT system at N = 50.
// Factorize fails (returns false) if a reduced input block R^ or a slack pivot is not positive,
// which for the positive semidefinite Hessians of the SQP happens only through round-off.
#include <memory>
#include <vector>

#include "mpc/kkt_system.hpp"
#include "mpc/tracking_problem.hpp"

namespace dtmr::mpc::internal {

// The Riccati system for `problem`'s layout and the QP patterns the SQP derives from it
// (Hessian lower triangle, equality and general-inequality Jacobian patterns with rows numbered
// from 0 within each). Throws std::invalid_argument if a pattern entry leaves the structure.
std::unique_ptr<KktSystem> MakeRiccatiKkt(
    const TrackingProblem& problem, const std::vector<int>& h_rows, const std::vector<int>& h_cols,
    const std::vector<int>& a_rows, const std::vector<int>& a_cols, const std::vector<int>& g_rows,
    const std::vector<int>& g_cols, double regularization);

}  // namespace dtmr::mpc::internal
