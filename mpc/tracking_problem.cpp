#include "mpc/tracking_problem.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include <Eigen/Eigenvalues>

#include "common/throw.hpp"

namespace dtmr::mpc {
namespace {

constexpr double kInf = 1e20;

// S(a) = sin(a) / a and its first two derivatives; the Taylor series is used for |a| < 0.1,
// where the closed forms cancel (truncation error below 3e-15).
void Sinc(double a, double* s, double* ds, double* dds) {
  if (std::abs(a) < 0.1) {
    const double a2 = a * a;
    *s = 1.0 + a2 * (-1.0 / 6 + a2 * (1.0 / 120 + a2 * (-1.0 / 5040 + a2 / 362880)));
    *ds = a * (-1.0 / 3 + a2 * (1.0 / 30 + a2 * (-1.0 / 840 + a2 / 45360)));
    *dds = -1.0 / 3 + a2 * (1.0 / 10 + a2 * (-1.0 / 168 + a2 / 6480));
    return;
  }
  const double sa = std::sin(a), ca = std::cos(a);
  *s = sa / a;
  *ds = (a * ca - sa) / (a * a);
  *dds = ((2.0 - a * a) * sa - 2.0 * a * ca) / (a * a * a);
}

}  // namespace

bool TrackingOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  const std::pair<const char*, double> weights[] = {{"q_pos", q_pos},
                                                    {"q_theta", q_theta},
                                                    {"q_terminal", q_terminal},
                                                    {"q_terminal_theta", q_terminal_theta},
                                                    {"q_theta_at_goal", q_theta_at_goal},
                                                    {"r_v", r_v},
                                                    {"r_omega", r_omega},
                                                    {"rd_v", rd_v},
                                                    {"rd_omega", rd_omega},
                                                    {"slack_l1", slack_l1},
                                                    {"safety_margin", safety_margin}};
  for (const auto& [name, w] : weights) {
    if (!(std::isfinite(w) && w >= 0)) return fail(std::string(name) + " must be finite and >= 0");
  }
  // Strictly positive weights keep the objective Hessian positive definite on the inputs and
  // slacks, which the SQP's Gauss-Newton Hessian relies on.
  if (!(r_v > 0 && r_omega > 0)) return fail("r_v and r_omega must be > 0");
  if (!(std::isfinite(slack_l2) && slack_l2 > 0)) return fail("slack_l2 must be finite and > 0");
  if (!(q_pos > 0 && q_theta > 0 && q_theta_at_goal > 0))
    return fail("q_pos, q_theta and q_theta_at_goal must be > 0");
  if (max_obstacles < 0 || max_obstacles > 64) return fail("max_obstacles must be in [0, 64]");
  return true;
}

namespace {

// The closed-form step's pieces: the map in the outer variables z = (theta, v_e, a), their
// first and second derivatives, and the Jacobian of z in (theta, v, omega) and a's Hessian.
struct StepParts {
  State next;
  Eigen::Vector3d gp, gq;  // gradients of next.x, next.y in z
  Eigen::Matrix3d jin;     // d z / d (theta, v, omega)
  double a_vw = 0;         // d^2 a / d v d omega (a's only second derivative)
  double h = 0, ve = 0, s = 0, ds = 0, dds = 0, c = 0, sn = 0;
};

StepParts EvaluateStepParts(const FailureModel& model, const State& x, const Input& u, double h) {
  const double tau = model.traction(), st = model.steering(), ell = model.speed_loss();
  StepParts p;
  p.h = h;
  p.ve = tau * u[0];
  const double a = 0.5 * h * model.EffectiveTurnRate(u);
  const double a_v = -0.5 * h * st * ell * u[1];
  const double a_w = 0.5 * h * st * (1.0 - ell * u[0]);
  p.a_vw = -0.5 * h * st * ell;
  Sinc(a, &p.s, &p.ds, &p.dds);
  const double phi = x[2] + a;
  p.c = std::cos(phi), p.sn = std::sin(phi);
  const double ve = p.ve, s = p.s, ds = p.ds, c = p.c, sn = p.sn;
  p.next = State(x[0] + h * ve * s * c + h * model.wind_x(),
                 x[1] + h * ve * s * sn + h * model.wind_y(), x[2] + 2.0 * a);
  p.gp = Eigen::Vector3d(-h * ve * s * sn, h * s * c, h * ve * (ds * c - s * sn));
  p.gq = Eigen::Vector3d(h * ve * s * c, h * s * sn, h * ve * (ds * sn + s * c));
  p.jin << 1, 0, 0, 0, tau, 0, 0, a_v, a_w;
  return p;
}

// Hessians of next.x (wx = 1) and next.y in z, weighted: wx hp + wy hq.
Eigen::Matrix3d WeightedOuterHessian(const StepParts& p, double wx, double wy) {
  const double h = p.h, ve = p.ve, s = p.s, ds = p.ds, dds = p.dds, c = p.c, sn = p.sn;
  // hp and hq entry by entry: hp = d^2 (h ve s cos phi), hq = d^2 (h ve s sin phi).
  const double cs = wx * c + wy * sn, sc = wy * c - wx * sn;  // weighted cos and its derivative
  Eigen::Matrix3d m;
  m << -h * ve * s * cs, h * s * sc, h * ve * (ds * sc - s * cs),  //
      h * s * sc, 0, h * (ds * cs + s * sc),                       //
      h * ve * (ds * sc - s * cs), h * (ds * cs + s * sc),
      h * ve * (dds * cs + 2 * ds * sc - s * cs);
  return m;
}

Eigen::Matrix3d SecondDerivativeOfA(const StepParts& p) {
  Eigen::Matrix3d a2 = Eigen::Matrix3d::Zero();
  a2(1, 2) = a2(2, 1) = p.a_vw;
  return a2;
}

}  // namespace

DiscreteStep EvaluateDiscreteStep(const FailureModel& model, const State& x, const Input& u,
                                  double h, bool with_hessian) {
  const StepParts p = EvaluateStepParts(model, x, u, h);
  DiscreteStep out;
  out.next = p.next;
  out.jacobian.row(0) = p.gp.transpose() * p.jin;
  out.jacobian.row(1) = p.gq.transpose() * p.jin;
  out.jacobian.row(2) = Eigen::RowVector3d(1.0, 2.0 * p.jin(2, 1), 2.0 * p.jin(2, 2));
  if (!with_hessian) return out;
  const Eigen::Matrix3d a2 = SecondDerivativeOfA(p);
  out.hessian[0] = p.jin.transpose() * WeightedOuterHessian(p, 1, 0) * p.jin + p.gp[2] * a2;
  out.hessian[1] = p.jin.transpose() * WeightedOuterHessian(p, 0, 1) * p.jin + p.gq[2] * a2;
  out.hessian[2] = 2.0 * a2;
  return out;
}

Eigen::Matrix3d WeightedStepHessian(const FailureModel& model, const State& x, const Input& u,
                                    double h, const double* weights) {
  const StepParts p = EvaluateStepParts(model, x, u, h);
  const double w0 = weights[0], w1 = weights[1], w2 = weights[2];
  return p.jin.transpose() * WeightedOuterHessian(p, w0, w1) * p.jin +
         (w0 * p.gp[2] + w1 * p.gq[2] + 2.0 * w2) * SecondDerivativeOfA(p);
}

State DiscreteNext(const FailureModel& model, const State& x, const Input& u, double h) {
  const double ve = model.traction() * u[0];
  const double a = 0.5 * h * model.EffectiveTurnRate(u);
  double s, ds, dds;
  Sinc(a, &s, &ds, &dds);
  const double phi = x[2] + a;
  return State(x[0] + h * ve * s * std::cos(phi) + h * model.wind_x(),
               x[1] + h * ve * s * std::sin(phi) + h * model.wind_y(), x[2] + 2.0 * a);
}

TrackingProblem::TrackingProblem(int horizon_steps, double dt, const RobotLimits& limits,
                                 const FailureModel& model, const TrackingOptions& options,
                                 int obstacle_rows)
    : n_(horizon_steps),
      dt_(dt),
      limits_(limits),
      model_(model),
      drifts_(model.Drifts()),
      options_(options),
      m_obs_(obstacle_rows) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid tracking options: " << why);
  DTMR_THROW_UNLESS(horizon_steps >= 1 && dt > 0,
                    "need N >= 1 and dt > 0, got N=" << horizon_steps << " dt=" << dt);
  DTMR_THROW_UNLESS(obstacle_rows >= 0, "obstacle_rows must be >= 0, got " << obstacle_rows);
  DTMR_THROW_UNLESS(
      limits.v_max > 0 && limits.omega_max > 0,
      "need v_max > 0 and omega_max > 0, got " << limits.v_max << ", " << limits.omega_max);
  DTMR_THROW_UNLESS(limits.a_max > 0 && limits.alpha_max > 0,
                    "need a_max > 0 and alpha_max > 0 (infinity: no limit), got "
                        << limits.a_max << ", " << limits.alpha_max);
  num_vars_ = 5 * n_ + 3 + n_;
  if (std::isfinite(limits.a_max)) rate_components_.push_back(0);
  if (std::isfinite(limits.alpha_max)) rate_components_.push_back(1);
  ref_.assign(n_ + 1, ReferenceSample{});
  planes_.assign(n_ * m_obs_, HalfPlane{});

  // Jacobian pattern: x_0 rows, dynamics rows (14 entries per stage), obstacle rows (3 each).
  auto jac = [&](int r, int c) {
    jac_rows_.push_back(r);
    jac_cols_.push_back(c);
  };
  for (int i = 0; i < 3; ++i) jac(i, i);
  for (int k = 0; k < n_; ++k) {
    const int r = 3 + 3 * k, xk = StateIndex(k), xn = StateIndex(k + 1), uk = InputIndex(k);
    for (int i = 0; i < 2; ++i) {
      jac(r + i, xn + i);
      jac(r + i, xk + i);
      jac(r + i, xk + 2);
      jac(r + i, uk);
      jac(r + i, uk + 1);
    }
    jac(r + 2, xn + 2);
    jac(r + 2, xk + 2);
    jac(r + 2, uk);
    jac(r + 2, uk + 1);
  }
  const int me = num_equalities();
  for (int k = 1; k <= n_; ++k) {
    for (int j = 0; j < m_obs_; ++j) {
      const int r = me + InequalityRow(k, j);
      jac(r, StateIndex(k));
      jac(r, StateIndex(k) + 1);
      jac(r, SlackIndex(k));
    }
  }
  for (int k = 1; k < n_; ++k) {
    for (int c = 0; c < static_cast<int>(rate_components_.size()); ++c) {
      for (int side = 0; side < 2; ++side) {
        const int r = me + RateRow(k, c, side), i = rate_components_[c];
        jac(r, InputIndex(k) + i);
        jac(r, InputIndex(k - 1) + i);
      }
    }
  }

  // Hessian pattern (lower triangle).
  stage_hess_.resize(n_);
  for (int k = 0; k < n_; ++k) {
    const int xk = StateIndex(k), uk = InputIndex(k);
    StageHessian& s = stage_hess_[k];
    s.xx = HessianEntry(xk, xk);
    s.yy = HessianEntry(xk + 1, xk + 1);
    s.tt = HessianEntry(xk + 2, xk + 2);
    s.vt = HessianEntry(uk, xk + 2);
    s.vv = HessianEntry(uk, uk);
    s.wt = HessianEntry(uk + 1, xk + 2);
    s.wv = HessianEntry(uk + 1, uk);
    s.ww = HessianEntry(uk + 1, uk + 1);
    if (k >= 1) {
      s.v_prev = HessianEntry(uk, InputIndex(k - 1));
      s.w_prev = HessianEntry(uk + 1, InputIndex(k - 1) + 1);
    }
  }
  const int xn = StateIndex(n_);
  term_xx_ = HessianEntry(xn, xn);
  term_yy_ = HessianEntry(xn + 1, xn + 1);
  term_tt_ = HessianEntry(xn + 2, xn + 2);
  for (int k = 1; k <= n_; ++k) slack_hess_.push_back(HessianEntry(SlackIndex(k), SlackIndex(k)));
}

int TrackingProblem::HessianEntry(int r, int c) {
  hess_rows_.push_back(std::max(r, c));
  hess_cols_.push_back(std::min(r, c));
  return static_cast<int>(hess_rows_.size()) - 1;
}

double TrackingProblem::RateLimit(int component) const {
  return (component == 0 ? limits_.a_max : limits_.alpha_max) * dt_;
}

void TrackingProblem::SetPreviousInput(const Input& u) {
  DTMR_THROW_UNLESS(u.allFinite() && limits_.InBox(u),
                    "previous input (" << u[0] << ", " << u[1] << ") is outside the input box");
  u_prev_ = u;
  has_u_prev_ = true;
}

void TrackingProblem::VariableBounds(double* lower, double* upper) const {
  for (int i = 0; i < num_vars_; ++i) lower[i] = -kInf, upper[i] = kInf;
  for (int k = 0; k < n_; ++k) {
    const int u = InputIndex(k);
    lower[u] = 0.0;
    upper[u] = limits_.v_max;
    lower[u + 1] = -limits_.omega_max;
    upper[u + 1] = limits_.omega_max;
  }
  if (has_u_prev_) {
    // The k = 0 acceleration limits: the window around the previous input, within the box (the
    // previous input lies in the box, so the window meets it). The same arithmetic as
    // RobotLimits::Clamp, so that the bounds and the plant's clamp agree to the last bit.
    for (int c : rate_components_) {
      const double limit = RateLimit(c);
      const int u = InputIndex(0) + c;
      lower[u] = std::max(lower[u], u_prev_[c] - limit);
      upper[u] = std::min(upper[u], u_prev_[c] + limit);
    }
  }
  for (int k = 1; k <= n_; ++k) lower[SlackIndex(k)] = 0.0;
}

double TrackingProblem::Objective(const double* z) const {
  const TrackingOptions& o = options_;
  double f = 0.0;
  auto sq = [](double a) { return a * a; };
  for (int k = 0; k < n_; ++k) {
    const double* x = z + StateIndex(k);
    const double* u = z + InputIndex(k);
    const ReferenceSample& r = ref_[k];
    f += o.q_pos * (sq(x[0] - r.x) + sq(x[1] - r.y)) + HeadingWeight(k) * sq(x[2] - r.theta);
    f += o.r_v * sq(u[0] - r.v) + o.r_omega * sq(u[1] - r.omega);
    if (k >= 1) {
      const double* up = z + InputIndex(k - 1);
      f += o.rd_v * sq(u[0] - up[0]) + o.rd_omega * sq(u[1] - up[1]);
    } else if (has_u_prev_) {
      f += o.rd_v * sq(u[0] - u_prev_[0]) + o.rd_omega * sq(u[1] - u_prev_[1]);
    }
  }
  const double* x = z + StateIndex(n_);
  const ReferenceSample& r = ref_[n_];
  f += o.q_terminal * (sq(x[0] - r.x) + sq(x[1] - r.y)) + HeadingWeight(n_) * sq(x[2] - r.theta);
  for (int k = 1; k <= n_; ++k) {
    const double s = z[SlackIndex(k)];
    f += o.slack_l1 * s + o.slack_l2 * s * s;
  }
  return f;
}

void TrackingProblem::ObjectiveGradient(const double* z, double* g) const {
  const TrackingOptions& o = options_;
  for (int i = 0; i < num_vars_; ++i) g[i] = 0.0;
  for (int k = 0; k < n_; ++k) {
    const int xi = StateIndex(k), ui = InputIndex(k);
    const ReferenceSample& r = ref_[k];
    g[xi] += 2 * o.q_pos * (z[xi] - r.x);
    g[xi + 1] += 2 * o.q_pos * (z[xi + 1] - r.y);
    g[xi + 2] += 2 * HeadingWeight(k) * (z[xi + 2] - r.theta);
    g[ui] += 2 * o.r_v * (z[ui] - r.v);
    g[ui + 1] += 2 * o.r_omega * (z[ui + 1] - r.omega);
    if (k >= 1) {
      const int up = InputIndex(k - 1);
      const double dv = 2 * o.rd_v * (z[ui] - z[up]);
      const double dw = 2 * o.rd_omega * (z[ui + 1] - z[up + 1]);
      g[ui] += dv, g[up] -= dv;
      g[ui + 1] += dw, g[up + 1] -= dw;
    } else if (has_u_prev_) {
      g[ui] += 2 * o.rd_v * (z[ui] - u_prev_[0]);
      g[ui + 1] += 2 * o.rd_omega * (z[ui + 1] - u_prev_[1]);
    }
  }
  const int xn = StateIndex(n_);
  const ReferenceSample& r = ref_[n_];
  g[xn] += 2 * o.q_terminal * (z[xn] - r.x);
  g[xn + 1] += 2 * o.q_terminal * (z[xn + 1] - r.y);
  g[xn + 2] += 2 * HeadingWeight(n_) * (z[xn + 2] - r.theta);
  for (int k = 1; k <= n_; ++k) {
    const int si = SlackIndex(k);
    g[si] += o.slack_l1 + 2 * o.slack_l2 * z[si];
  }
}

void TrackingProblem::Constraints(const double* z, double* c) const {
  for (int i = 0; i < 3; ++i) c[i] = z[i] - x0_[i];
  for (int k = 0; k < n_; ++k) {
    const State x(z[StateIndex(k)], z[StateIndex(k) + 1], z[StateIndex(k) + 2]);
    const Input u(z[InputIndex(k)], z[InputIndex(k) + 1]);
    const State next = DiscreteNext(model_, x, u, dt_);
    for (int i = 0; i < 3; ++i) c[3 + 3 * k + i] = z[StateIndex(k + 1) + i] - next[i];
  }
  InequalityValues(z, c + num_equalities());
}

void TrackingProblem::InequalityValues(const double* z, double* ci) const {
  for (int k = 1; k <= n_; ++k) {
    const double px = z[StateIndex(k)], py = z[StateIndex(k) + 1], s = z[SlackIndex(k)];
    for (int j = 0; j < m_obs_; ++j) {
      const HalfPlane& h = planes_[InequalityRow(k, j)];
      ci[InequalityRow(k, j)] = h.nx * px + h.ny * py + s - h.lb;
    }
  }
  for (int k = 1; k < n_; ++k) {
    for (int c = 0; c < static_cast<int>(rate_components_.size()); ++c) {
      const int i = rate_components_[c];
      const double change = z[InputIndex(k) + i] - z[InputIndex(k - 1) + i];
      const double limit = RateLimit(i);
      ci[RateRow(k, c, 0)] = limit - change;
      ci[RateRow(k, c, 1)] = limit + change;
    }
  }
}

void TrackingProblem::JacobianValues(const double* z, double* v) const {
  ConstraintsAndJacobian(z, nullptr, v);
}

void TrackingProblem::ConstraintsAndJacobian(const double* z, double* c, double* v) const {
  if (c != nullptr) {
    // The dynamics residuals come from the same step evaluation below; the rest as Constraints.
    for (int i = 0; i < 3; ++i) c[i] = z[i] - x0_[i];
    InequalityValues(z, c + num_equalities());
  }
  int p = 0;
  for (int i = 0; i < 3; ++i) v[p++] = 1.0;
  for (int k = 0; k < n_; ++k) {
    const State x(z[StateIndex(k)], z[StateIndex(k) + 1], z[StateIndex(k) + 2]);
    const Input u(z[InputIndex(k)], z[InputIndex(k) + 1]);
    const DiscreteStep d = EvaluateDiscreteStep(model_, x, u, dt_, false);
    if (c != nullptr) {
      for (int i = 0; i < 3; ++i) c[3 + 3 * k + i] = z[StateIndex(k + 1) + i] - d.next[i];
    }
    for (int i = 0; i < 2; ++i) {
      v[p++] = 1.0;
      v[p++] = -1.0;
      v[p++] = -d.jacobian(i, 0);
      v[p++] = -d.jacobian(i, 1);
      v[p++] = -d.jacobian(i, 2);
    }
    v[p++] = 1.0;
    v[p++] = -d.jacobian(2, 0);
    v[p++] = -d.jacobian(2, 1);
    v[p++] = -d.jacobian(2, 2);
  }
  for (int k = 1; k <= n_; ++k) {
    for (int j = 0; j < m_obs_; ++j) {
      const HalfPlane& h = planes_[InequalityRow(k, j)];
      v[p++] = h.nx;
      v[p++] = h.ny;
      v[p++] = 1.0;
    }
  }
  for (int k = 1; k < n_; ++k) {
    for (std::size_t c = 0; c < rate_components_.size(); ++c) {
      v[p++] = -1.0;  // limit - (u_k - u_{k-1})
      v[p++] = 1.0;
      v[p++] = 1.0;  // limit + (u_k - u_{k-1})
      v[p++] = -1.0;
    }
  }
}

void TrackingProblem::HessianValues(const double* z, double sigma, const double* lambda,
                                    double* v) const {
  const TrackingOptions& o = options_;
  const int nnz = hessian_nonzeros();
  for (int i = 0; i < nnz; ++i) v[i] = 0.0;
  for (int k = 0; k < n_; ++k) {
    const StageHessian& s = stage_hess_[k];
    v[s.xx] += sigma * 2 * o.q_pos;
    v[s.yy] += sigma * 2 * o.q_pos;
    v[s.tt] += sigma * 2 * HeadingWeight(k);
    const bool rate_prev = k >= 1 || has_u_prev_;
    const bool rate_next = k + 1 < n_;
    const int rate_terms = (rate_prev ? 1 : 0) + (rate_next ? 1 : 0);
    v[s.vv] += sigma * (2 * o.r_v + 2 * o.rd_v * rate_terms);
    v[s.ww] += sigma * (2 * o.r_omega + 2 * o.rd_omega * rate_terms);
    if (k >= 1) {
      v[s.v_prev] -= sigma * 2 * o.rd_v;
      v[s.w_prev] -= sigma * 2 * o.rd_omega;
    }
    if (lambda != nullptr) {
      // c = x_{k+1} - F(x_k, u_k): curvature -sum_i lambda_i Hess(F_i) in (theta_k, v_k, omega_k).
      const State x(z[StateIndex(k)], z[StateIndex(k) + 1], z[StateIndex(k) + 2]);
      const Input u(z[InputIndex(k)], z[InputIndex(k) + 1]);
      const Eigen::Matrix3d hsum = -WeightedStepHessian(model_, x, u, dt_, lambda + 3 + 3 * k);
      v[s.tt] += hsum(0, 0);
      v[s.vt] += hsum(1, 0);
      v[s.vv] += hsum(1, 1);
      v[s.wt] += hsum(2, 0);
      v[s.wv] += hsum(2, 1);
      v[s.ww] += hsum(2, 2);
    }
  }
  v[term_xx_] += sigma * 2 * o.q_terminal;
  v[term_yy_] += sigma * 2 * o.q_terminal;
  v[term_tt_] += sigma * 2 * HeadingWeight(n_);
  for (int k = 1; k <= n_; ++k) v[slack_hess_[k - 1]] += sigma * 2 * o.slack_l2;
}

void TrackingProblem::ConvexifiedHessianValues(const double* z, const double* lambda,
                                               double min_eigenvalue, double* v) const {
  const TrackingOptions& o = options_;
  HessianValues(z, 1.0, nullptr, v);
  for (int k = 0; k < n_; ++k) {
    const StageHessian& s = stage_hess_[k];
    const State x(z[StateIndex(k)], z[StateIndex(k) + 1], z[StateIndex(k) + 2]);
    const Input u(z[InputIndex(k)], z[InputIndex(k) + 1]);
    Eigen::Matrix3d b = -WeightedStepHessian(model_, x, u, dt_, lambda + 3 + 3 * k);
    const Eigen::Vector3d diag(2 * HeadingWeight(k), 2 * o.r_v, 2 * o.r_omega);
    b.diagonal() += diag;
    // Positive definite blocks (the common case) stay exact; the others are projected. The test
    // is Sylvester's (leading minors positive; b is symmetric), in closed form.
    Eigen::Matrix3d p = b;
    const double minor2 = b(0, 0) * b(1, 1) - b(1, 0) * b(1, 0);
    if (!(b(0, 0) > 0 && minor2 > 0 && b.determinant() > 0)) {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(b);
      const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(min_eigenvalue);
      p = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
    }
    v[s.tt] += p(0, 0) - diag[0];
    v[s.vt] += p(1, 0);
    v[s.vv] += p(1, 1) - diag[1];
    v[s.wt] += p(2, 0);
    v[s.wv] += p(2, 1);
    v[s.ww] += p(2, 2) - diag[2];
  }
}

std::vector<State> TrackingProblem::Rollout(const std::vector<Input>& inputs) const {
  DTMR_THROW_UNLESS(static_cast<int>(inputs.size()) == n_,
                    "need " << n_ << " inputs, got " << inputs.size());
  std::vector<State> states(n_ + 1);
  states[0] = x0_;
  for (int k = 0; k < n_; ++k) states[k + 1] = DiscreteNext(model_, states[k], inputs[k], dt_);
  return states;
}

double TrackingProblem::RequiredSlack(int k, double px, double py) const {
  double s = 0.0;
  for (int j = 0; j < m_obs_; ++j) {
    const HalfPlane& h = planes_[InequalityRow(k, j)];
    s = std::max(s, h.lb - (h.nx * px + h.ny * py));
  }
  return s;
}

void TrackingProblem::FillFromInputs(const std::vector<Input>& inputs, double* z) const {
  // Rollout's states, computed in place (no allocation: the controller calls this every solve).
  DTMR_THROW_UNLESS(static_cast<int>(inputs.size()) == n_,
                    "need " << n_ << " inputs, got " << inputs.size());
  State x = x0_;
  for (int k = 0;; ++k) {
    for (int i = 0; i < 3; ++i) z[StateIndex(k) + i] = x[i];
    if (k == n_) break;
    x = DiscreteNext(model_, x, inputs[k], dt_);
  }
  for (int k = 0; k < n_; ++k) {
    z[InputIndex(k)] = inputs[k][0];
    z[InputIndex(k) + 1] = inputs[k][1];
  }
  for (int k = 1; k <= n_; ++k) {
    z[SlackIndex(k)] = RequiredSlack(k, z[StateIndex(k)], z[StateIndex(k) + 1]);
  }
}

}  // namespace dtmr::mpc
