// The sparse SQP back end: Gauss-Newton SQP on the multiple-shooting NLP. The objective is
// quadratic, so its Hessian is the constant Gauss-Newton Hessian of the QP subproblems (positive
// definite on inputs and slacks); each QP is solved by the interior point of
// interior_point_qp.hpp, whose KKT structure is analysed once here. Globalisation: backtracking
// on the l1 merit function f + nu (|c_eq|_1 + sum max(0, -c_in)); RTI takes the full step of one
// QP. A fixed point of the iteration (d = 0) is a KKT point of the NLP whatever the Hessian.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/throw.hpp"
#include "mpc/interior_point_qp.hpp"
#include "mpc/nlp_solver.hpp"

namespace dtmr::mpc {
namespace internal {
namespace {

constexpr double kBoundInf = 1e19;

class SqpSolver final : public NlpSolver {
 public:
  SqpSolver(const TrackingProblem& p, const SqpOptions& options)
      : options_(options),
        n_(p.num_variables()),
        m_eq_(p.num_equalities()),
        m_in_(p.num_inequalities()),
        qp_(MakeQp(p, options)),
        jac_rows_(p.jacobian_rows()),
        jac_cols_(p.jacobian_cols()) {
    for (Eigen::VectorXd* v : {&z_, &grad_, &lower_, &upper_, &l_, &u_, &trial_, &residual_}) {
      v->setZero(n_);
    }
    c_.setZero(m_eq_ + m_in_);
    neg_lambda_.setZero(m_eq_);
    c_trial_.setZero(m_eq_ + m_in_);
    jac_.setZero(p.jacobian_nonzeros());
    hess_.setZero(p.hessian_nonzeros());
    b_.setZero(m_eq_);
    h_.setZero(m_in_);
  }

  NlpResult Solve(const TrackingProblem& p, NlpSolution* s) override {
    DTMR_THROW_UNLESS(
        p.num_variables() == n_ && p.num_equalities() == m_eq_ && p.num_inequalities() == m_in_,
        "problem structure differs from the one the SQP was built for");
    NlpResult result;
    // Per solve: u_0's bounds carry the acceleration limits against the previous input.
    p.VariableBounds(lower_.data(), upper_.data());
    z_ = s->z.cwiseMax(lower_).cwiseMin(upper_);
    // Multipliers for the curvature: the given ones, else none (Gauss-Newton first step).
    if (s->has_multipliers) {
      neg_lambda_ = -s->lambda_eq;
    } else {
      neg_lambda_.setZero();
    }
    double nu = 0.0;  // merit penalty, non-decreasing within a solve
    int first_qp_iterations = 0;
    const int max_it = options_.rti ? 1 : options_.max_iterations;
    p.ObjectiveGradient(z_.data(), grad_.data());
    p.Constraints(z_.data(), c_.data());
    p.JacobianValues(z_.data(), jac_.data());
    for (result.iterations = 0; result.iterations < max_it;) {
      // Lagrangian f - lambda' c: HessianValues takes the coefficients of +c, hence -lambda.
      p.ConvexifiedHessianValues(z_.data(), neg_lambda_.data(), options_.min_eigenvalue,
                                 hess_.data());
      b_ = -c_.head(m_eq_);
      h_ = -c_.tail(m_in_);
      l_ = lower_ - z_;
      u_ = upper_ - z_;
      // From the second iteration on, the QP starts from the previous QP's multipliers, with a
      // budget of the first QP's iterations; should that not suffice, it is solved cold.
      const bool warm_qp = result.iterations > 0;
      qp_.set_warm_start(warm_qp);
      qp_.set_iteration_limit(warm_qp ? first_qp_iterations : 0);
      QpStatus qs = qp_.Solve(hess_.data(), grad_.data(), jac_.data(), b_.data(),
                              jac_.data() + split_, h_.data(), l_.data(), u_.data());
      result.inner_iterations += qp_.iterations();
      if (qs != QpStatus::kSolved && warm_qp) {
        qp_.set_warm_start(false);
        qp_.set_iteration_limit(0);
        qs = qp_.Solve(hess_.data(), grad_.data(), jac_.data(), b_.data(), jac_.data() + split_,
                       h_.data(), l_.data(), u_.data());
        result.inner_iterations += qp_.iterations();
      }
      if (!warm_qp) first_qp_iterations = std::max(4, qp_.iterations());
      ++result.iterations;
      if (qs != QpStatus::kSolved) {
        result.status = NlpStatus::kFailed;
        result.message = qs == QpStatus::kMaxIterations ? "QP: interior point did not converge"
                                                        : "QP: factorisation failed";
        return result;
      }
      const Eigen::VectorXd& d = qp_.primal();
      double alpha = 1.0;
      if (!options_.rti) {
        nu = std::max(nu,
                      1.1 * std::max(MaxAbs(qp_.lambda()), MaxAbs(qp_.inequality_multipliers())));
        const double f0 = p.Objective(z_.data());
        const double v0 = Violation(c_);
        const double phi0 = f0 + nu * v0;
        const double slope = grad_.dot(d) - nu * v0;
        for (int ls = 0; ls < 12; ++ls) {
          trial_ = z_ + alpha * d;
          p.Constraints(trial_.data(), c_trial_.data());
          const double phi = p.Objective(trial_.data()) + nu * Violation(c_trial_);
          if (phi <= phi0 + 1e-4 * alpha * std::min(slope, 0.0)) break;
          alpha *= 0.5;
        }
      }
      z_ += alpha * d;
      neg_lambda_ = -qp_.lambda();
      z_ = z_.cwiseMax(lower_).cwiseMin(upper_);  // removes round-off beyond the bounds
      if (!z_.allFinite()) {
        result.status = NlpStatus::kFailed;
        result.message = "non-finite iterate";
        return result;
      }
      // Derivatives at the new point serve the KKT test and the next QP.
      p.ObjectiveGradient(z_.data(), grad_.data());
      p.Constraints(z_.data(), c_.data());
      p.JacobianValues(z_.data(), jac_.data());
      if (KktSatisfied()) {
        result.status = NlpStatus::kConverged;
        break;
      }
      result.status = NlpStatus::kMaxIterations;
    }
    s->z = z_;
    s->lambda_eq = qp_.lambda();
    s->lambda_in = qp_.inequality_multipliers();
    s->z_lower = qp_.lower_multipliers();
    s->z_upper = qp_.upper_multipliers();
    s->has_multipliers = true;
    return result;
  }

 private:
  // KKT test at z_ with the last QP's multipliers: primal infeasibility <= tol, stationarity
  // and complementarity <= tol (1 + largest multiplier), the scaling Ipopt applies too.
  bool KktSatisfied() {
    const double tol = options_.tolerance;
    if (MaxAbs(c_.head(m_eq_)) > tol) return false;
    for (int i = 0; i < m_in_; ++i) {
      if (c_[m_eq_ + i] < -tol) return false;
    }
    const Eigen::VectorXd& lam = qp_.lambda();
    const Eigen::VectorXd& y = qp_.inequality_multipliers();
    const Eigen::VectorXd& zl = qp_.lower_multipliers();
    const Eigen::VectorXd& zu = qp_.upper_multipliers();
    const double scale = 1.0 + std::max({MaxAbs(lam), MaxAbs(y), MaxAbs(zl), MaxAbs(zu)});
    residual_ = grad_ - zl + zu;
    const auto& rows = jac_rows_;
    const auto& cols = jac_cols_;
    for (std::size_t e = 0; e < rows.size(); ++e) {
      const int r = rows[e];
      residual_[cols[e]] -= jac_[e] * (r < m_eq_ ? lam[r] : y[r - m_eq_]);
    }
    if (MaxAbs(residual_) > tol * scale) return false;
    for (int i = 0; i < m_in_; ++i) {
      if (std::abs(y[i] * c_[m_eq_ + i]) > tol * scale) return false;
    }
    for (int i = 0; i < n_; ++i) {
      if (lower_[i] > -kBoundInf && std::abs(zl[i] * (z_[i] - lower_[i])) > tol * scale) {
        return false;
      }
      if (upper_[i] < kBoundInf && std::abs(zu[i] * (upper_[i] - z_[i])) > tol * scale) {
        return false;
      }
    }
    return true;
  }

  static double MaxAbs(const Eigen::VectorXd& v) {
    return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff();
  }
  double Violation(const Eigen::VectorXd& c) const {
    double v = c.head(m_eq_).cwiseAbs().sum();
    for (int i = 0; i < m_in_; ++i) v += std::max(0.0, -c[m_eq_ + i]);
    return v;
  }

  InteriorPointQp MakeQp(const TrackingProblem& p, const SqpOptions& options) {
    const auto& jr = p.jacobian_rows();
    const auto& jc = p.jacobian_cols();
    split_ = 0;
    while (split_ < static_cast<int>(jr.size()) && jr[split_] < p.num_equalities()) ++split_;
    for (int e = split_; e < static_cast<int>(jr.size()); ++e) {
      DTMR_THROW_UNLESS(jr[e] >= p.num_equalities(), "Jacobian rows must list equalities first");
    }
    std::vector<int> ar(jr.begin(), jr.begin() + split_), ac(jc.begin(), jc.begin() + split_);
    std::vector<int> gr(jr.begin() + split_, jr.end()), gc(jc.begin() + split_, jc.end());
    for (int& r : gr) r -= p.num_equalities();
    std::vector<double> lo(p.num_variables()), up(p.num_variables());
    p.VariableBounds(lo.data(), up.data());
    std::vector<bool> has_lo(lo.size()), has_up(up.size());
    for (std::size_t i = 0; i < lo.size(); ++i) {
      has_lo[i] = lo[i] > -kBoundInf;
      has_up[i] = up[i] < kBoundInf;
    }
    QpOptions qo;
    qo.max_iterations = options.qp_max_iterations;
    qo.tolerance = options.qp_tolerance;
    return InteriorPointQp(p.num_variables(), p.hessian_rows(), p.hessian_cols(),
                           p.num_equalities(), ar, ac, p.num_inequalities(), gr, gc, has_lo, has_up,
                           qo);
  }

  SqpOptions options_;
  int n_, m_eq_, m_in_;
  int split_ = 0;
  InteriorPointQp qp_;
  std::vector<int> jac_rows_, jac_cols_;
  Eigen::VectorXd z_, grad_, lower_, upper_, l_, u_, trial_, c_, c_trial_, jac_, hess_, b_, h_,
      neg_lambda_, residual_;
};

}  // namespace

}  // namespace internal

bool SqpOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(tolerance > 0)) return fail("tolerance must be > 0");
  if (qp_max_iterations < 1) return fail("qp_max_iterations must be >= 1");
  if (!(qp_tolerance > 0)) return fail("qp_tolerance must be > 0");
  return true;
}

namespace internal {

void NlpSolution::Resize(const TrackingProblem& p) {
  z.setZero(p.num_variables());
  lambda_eq.setZero(p.num_equalities());
  lambda_in.setZero(p.num_inequalities());
  z_lower.setZero(p.num_variables());
  z_upper.setZero(p.num_variables());
  has_multipliers = false;
}

std::unique_ptr<NlpSolver> MakeSqpSolver(const TrackingProblem& problem,
                                         const SqpOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid SQP options: " << why);
  return std::make_unique<SqpSolver>(problem, options);
}

double KktResidual::Max() const {
  return std::max({stationarity, primal, complementarity, dual});
}

KktResidual ComputeKktResidual(const TrackingProblem& p, const NlpSolution& s) {
  const int n = p.num_variables(), me = p.num_equalities(), mi = p.num_inequalities();
  Eigen::VectorXd g(n), c(me + mi), jv(p.jacobian_nonzeros()), lo(n), up(n);
  p.ObjectiveGradient(s.z.data(), g.data());
  p.Constraints(s.z.data(), c.data());
  p.JacobianValues(s.z.data(), jv.data());
  p.VariableBounds(lo.data(), up.data());
  Eigen::VectorXd r = g - s.z_lower + s.z_upper;
  for (int e = 0; e < p.jacobian_nonzeros(); ++e) {
    const int row = p.jacobian_rows()[e];
    const double lam = row < me ? s.lambda_eq[row] : s.lambda_in[row - me];
    r[p.jacobian_cols()[e]] -= jv[e] * lam;
  }
  KktResidual k;
  k.stationarity = r.cwiseAbs().maxCoeff();
  k.primal = c.head(me).cwiseAbs().maxCoeff();
  for (int i = 0; i < mi; ++i) {
    k.primal = std::max(k.primal, -c[me + i]);
    k.complementarity = std::max(k.complementarity, std::abs(s.lambda_in[i] * c[me + i]));
    k.dual = std::max(k.dual, -s.lambda_in[i]);
  }
  for (int i = 0; i < n; ++i) {
    if (lo[i] > -kBoundInf) {
      k.primal = std::max(k.primal, lo[i] - s.z[i]);
      k.complementarity = std::max(k.complementarity, std::abs(s.z_lower[i] * (s.z[i] - lo[i])));
    }
    if (up[i] < kBoundInf) {
      k.primal = std::max(k.primal, s.z[i] - up[i]);
      k.complementarity = std::max(k.complementarity, std::abs(s.z_upper[i] * (up[i] - s.z[i])));
    }
    k.dual = std::max({k.dual, -s.z_lower[i], -s.z_upper[i]});
  }
  return k;
}

}  // namespace internal
}  // namespace dtmr::mpc
