// The Ipopt back end (the reference): a TNLP over the TrackingProblem with its exact sparse
// Jacobian and Lagrangian Hessian, warm-started from the given primal point and multipliers.
#include <mutex>
#include <string>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "common/class_semantics.hpp"
#include "common/throw.hpp"
#include "mpc/nlp_solver.hpp"

namespace dtmr::mpc {
namespace internal {
namespace {

// MUMPS (Debian's sequential build) is not thread-safe: one Ipopt solve at a time per process.
std::mutex& IpoptMutex() {
  static std::mutex m;
  return m;
}

class TrackingTnlp final : public Ipopt::TNLP {
 public:
  TrackingTnlp(const TrackingProblem& p, NlpSolution* s) : p_(p), s_(s) {}
  DTMR_NO_COPY_NO_MOVE(TrackingTnlp);  // refers to one solve's problem and solution

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = p_.num_variables();
    m = p_.num_equalities() + p_.num_inequalities();
    nnz_jac = p_.jacobian_nonzeros();
    nnz_h = p_.hessian_nonzeros();
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m,
                       Ipopt::Number* gl, Ipopt::Number* gu) override {
    (void)n;
    p_.VariableBounds(xl, xu);
    for (Ipopt::Index i = 0; i < m; ++i) {
      gl[i] = 0.0;
      gu[i] = i < p_.num_equalities() ? 0.0 : 2e19;
    }
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* zl, Ipopt::Number* zu, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override {
    const int me = p_.num_equalities();
    if (init_x) {
      for (Ipopt::Index i = 0; i < n; ++i) x[i] = s_->z[i];
    }
    if (init_z) {
      for (Ipopt::Index i = 0; i < n; ++i) zl[i] = s_->z_lower[i], zu[i] = s_->z_upper[i];
    }
    if (init_lambda) {  // Ipopt: grad f + J' lambda - z_L + z_U = 0
      for (Ipopt::Index i = 0; i < m; ++i) {
        lambda[i] = -(i < me ? s_->lambda_eq[i] : s_->lambda_in[i - me]);
      }
    }
    return true;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = p_.Objective(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    p_.ObjectiveGradient(x, g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    p_.Constraints(x, g);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index nele,
                  Ipopt::Index* rows, Ipopt::Index* cols, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (Ipopt::Index e = 0; e < nele; ++e) {
        rows[e] = p_.jacobian_rows()[e];
        cols[e] = p_.jacobian_cols()[e];
      }
    } else {
      p_.JacobianValues(x, values);
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number sigma, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index nele, Ipopt::Index* rows,
              Ipopt::Index* cols, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (Ipopt::Index e = 0; e < nele; ++e) {
        rows[e] = p_.hessian_rows()[e];
        cols[e] = p_.hessian_cols()[e];
      }
    } else {
      // Ipopt's Lagrangian is sigma f + sum lambda_i g_i, the convention of HessianValues.
      p_.HessianValues(x, sigma, lambda, values);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* zl, const Ipopt::Number* zu, Ipopt::Index m,
                         const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    const int me = p_.num_equalities();
    for (Ipopt::Index i = 0; i < n; ++i) {
      s_->z[i] = x[i];
      s_->z_lower[i] = zl[i];
      s_->z_upper[i] = zu[i];
    }
    for (Ipopt::Index i = 0; i < m; ++i) {
      if (i < me) {
        s_->lambda_eq[i] = -lambda[i];
      } else {
        s_->lambda_in[i - me] = -lambda[i];
      }
    }
    s_->has_multipliers = true;
  }

 private:
  const TrackingProblem& p_;
  NlpSolution* s_;
};

class IpoptSolver final : public NlpSolver {
 public:
  explicit IpoptSolver(const IpoptOptions& options) : app_(IpoptApplicationFactory()) {
    auto o = app_->Options();
    o->SetIntegerValue("print_level", 0);
    o->SetStringValue("sb", "yes");
    o->SetStringValue("linear_solver", "mumps");
    o->SetStringValue("hessian_approximation", "exact");
    o->SetIntegerValue("max_iter", options.max_iterations);
    o->SetNumericValue("tol", options.tolerance);
    o->SetStringValue("mu_strategy", "monotone");
    // Exact bounds: no relaxation, so the returned inputs and slacks satisfy them as given.
    o->SetNumericValue("bound_relax_factor", 0.0);
    const Ipopt::ApplicationReturnStatus st = app_->Initialize();
    DTMR_THROW_UNLESS(st == Ipopt::Solve_Succeeded, "Ipopt failed to initialise: " << st);
  }

  NlpResult Solve(const TrackingProblem& p, NlpSolution* s) override {
    std::lock_guard<std::mutex> lock(IpoptMutex());
    auto o = app_->Options();
    if (s->has_multipliers) {
      // The settings of PITFALLS.md that made warm starts work.
      o->SetStringValue("warm_start_init_point", "yes");
      o->SetNumericValue("mu_init", 1e-4);
      o->SetNumericValue("warm_start_bound_push", 1e-6);
      o->SetNumericValue("warm_start_mult_bound_push", 1e-6);
      o->SetNumericValue("warm_start_slack_bound_push", 1e-6);
    } else {
      o->SetStringValue("warm_start_init_point", "no");
      o->SetNumericValue("mu_init", 0.1);
    }
    Ipopt::SmartPtr<Ipopt::TNLP> tnlp = new TrackingTnlp(p, s);
    const Ipopt::ApplicationReturnStatus st = app_->OptimizeTNLP(tnlp);
    NlpResult r;
    r.iterations = Ipopt::IsValid(app_->Statistics()) ? app_->Statistics()->IterationCount() : 0;
    r.message = "Ipopt status " + std::to_string(static_cast<int>(st));
    switch (st) {
      case Ipopt::Solve_Succeeded:
      case Ipopt::Solved_To_Acceptable_Level:
        r.status = NlpStatus::kConverged;
        break;
      case Ipopt::Maximum_Iterations_Exceeded:
      case Ipopt::Maximum_CpuTime_Exceeded:
        r.status = NlpStatus::kMaxIterations;
        break;
      default:
        r.status = NlpStatus::kFailed;
    }
    return r;
  }

 private:
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
};

}  // namespace

}  // namespace internal

bool IpoptOptions::IsValid(std::string* why) const {
  if (max_iterations < 1) {
    if (why) *why = "max_iterations must be >= 1";
    return false;
  }
  if (!(tolerance > 0)) {
    if (why) *why = "tolerance must be > 0";
    return false;
  }
  return true;
}

namespace internal {

std::unique_ptr<NlpSolver> MakeIpoptSolver(const TrackingProblem&, const IpoptOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid Ipopt options: " << why);
  return std::make_unique<IpoptSolver>(options);
}

}  // namespace internal
}  // namespace dtmr::mpc
