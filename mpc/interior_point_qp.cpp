#include "mpc/interior_point_qp.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/throw.hpp"

extern "C" {
#include <amd.h>
#include <ldl.h>  // 5.12 has no extern "C" guard of its own
}

namespace dtmr::mpc::internal {
namespace {

double MaxAbs(const Eigen::VectorXd& v) {
  return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff();
}

// Largest alpha in (0, 1] with v + alpha dv >= 0.
double StepToBoundary(const Eigen::VectorXd& v, const Eigen::VectorXd& dv) {
  double alpha = 1.0;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (dv[i] < 0) alpha = std::min(alpha, -v[i] / dv[i]);
  }
  return alpha;
}

}  // namespace

InteriorPointQp::InteriorPointQp(int n, const std::vector<int>& h_rows,
                                 const std::vector<int>& h_cols, int m_eq,
                                 const std::vector<int>& a_rows, const std::vector<int>& a_cols,
                                 int m_in, const std::vector<int>& g_rows,
                                 const std::vector<int>& g_cols, const std::vector<bool>& has_lower,
                                 const std::vector<bool>& has_upper, const QpOptions& options)
    : n_(n),
      m_eq_(m_eq),
      m_in_(m_in),
      options_(options),
      h_rows_(h_rows),
      h_cols_(h_cols),
      a_rows_(a_rows),
      a_cols_(a_cols),
      g_rows_(g_rows),
      g_cols_(g_cols) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid QP options: " << why);
  DTMR_THROW_UNLESS(h_rows.size() == h_cols.size() && a_rows.size() == a_cols.size() &&
                        g_rows.size() == g_cols.size(),
                    "pattern row and column arrays differ in length");
  DTMR_THROW_UNLESS(
      static_cast<int>(has_lower.size()) == n && static_cast<int>(has_upper.size()) == n,
      "bound masks must have " << n << " entries");
  lower_row_.assign(n, -1);
  upper_row_.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    if (has_lower[i]) {
      lower_row_[i] = m_in + static_cast<int>(bound_var_.size());
      bound_var_.push_back(i);
      bound_sign_.push_back(1.0);
    }
    if (has_upper[i]) {
      upper_row_[i] = m_in + static_cast<int>(bound_var_.size());
      bound_var_.push_back(i);
      bound_sign_.push_back(-1.0);
    }
  }
  m_rows_ = m_in + static_cast<int>(bound_var_.size());
  dim_ = n + m_eq;

  // General rows grouped: entries of row r are g_entry_[g_begin_[r] .. g_begin_[r + 1]).
  g_begin_.assign(m_in + 1, 0);
  for (int r : g_rows) {
    DTMR_THROW_UNLESS(r >= 0 && r < m_in, "inequality row " << r << " out of range");
    ++g_begin_[r + 1];
  }
  for (int r = 0; r < m_in; ++r) g_begin_[r + 1] += g_begin_[r];
  g_entry_.resize(g_rows.size());
  {
    std::vector<int> next(g_begin_.begin(), g_begin_.end() - 1);
    for (int e = 0; e < static_cast<int>(g_rows.size()); ++e) g_entry_[next[g_rows[e]]++] = e;
  }

  // The KKT pattern (both triangles).
  std::vector<std::pair<int, int>> entries;  // (col, row)
  for (int i = 0; i < dim_; ++i) entries.emplace_back(i, i);
  for (std::size_t e = 0; e < h_rows.size(); ++e) {
    DTMR_THROW_UNLESS(h_rows[e] >= h_cols[e] && h_rows[e] < n && h_cols[e] >= 0,
                      "Hessian entry (" << h_rows[e] << ", " << h_cols[e] << ") not lower");
    entries.emplace_back(h_cols[e], h_rows[e]);
    entries.emplace_back(h_rows[e], h_cols[e]);
  }
  for (std::size_t e = 0; e < a_rows.size(); ++e) {
    DTMR_THROW_UNLESS(a_rows[e] >= 0 && a_rows[e] < m_eq && a_cols[e] >= 0 && a_cols[e] < n,
                      "equality entry (" << a_rows[e] << ", " << a_cols[e] << ") out of range");
    entries.emplace_back(a_cols[e], n + a_rows[e]);
    entries.emplace_back(n + a_rows[e], a_cols[e]);
  }
  for (int r = 0; r < m_in; ++r) {
    for (int p = g_begin_[r]; p < g_begin_[r + 1]; ++p) {
      for (int q = g_begin_[r]; q < g_begin_[r + 1]; ++q) {
        entries.emplace_back(g_cols[g_entry_[p]], g_cols[g_entry_[q]]);
      }
    }
  }
  std::sort(entries.begin(), entries.end());
  entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
  kp_.assign(dim_ + 1, 0);
  ki_.resize(entries.size());
  for (std::size_t e = 0; e < entries.size(); ++e) {
    ++kp_[entries[e].first + 1];
    ki_[e] = entries[e].second;
  }
  for (int c = 0; c < dim_; ++c) kp_[c + 1] += kp_[c];
  auto pos = [&](int row, int col) {
    const auto first = ki_.begin() + kp_[col], last = ki_.begin() + kp_[col + 1];
    return static_cast<int>(std::lower_bound(first, last, row) - ki_.begin());
  };
  kx_.assign(entries.size(), 0.0);
  kbase_.assign(entries.size(), 0.0);
  pos_diag_.resize(dim_);
  for (int i = 0; i < dim_; ++i) pos_diag_[i] = pos(i, i);
  for (std::size_t e = 0; e < h_rows.size(); ++e) {
    pos_h_lo_.push_back(pos(h_rows[e], h_cols[e]));
    pos_h_up_.push_back(h_rows[e] == h_cols[e] ? -1 : pos(h_cols[e], h_rows[e]));
  }
  for (std::size_t e = 0; e < a_rows.size(); ++e) {
    pos_a_lo_.push_back(pos(n + a_rows[e], a_cols[e]));
    pos_a_up_.push_back(pos(a_cols[e], n + a_rows[e]));
  }
  pair_begin_.assign(m_in + 1, 0);
  for (int r = 0; r < m_in; ++r) {
    for (int p = g_begin_[r]; p < g_begin_[r + 1]; ++p) {
      for (int q = g_begin_[r]; q < g_begin_[r + 1]; ++q) {
        pair_pos_.push_back(pos(g_cols[g_entry_[p]], g_cols[g_entry_[q]]));
        pair_a_.push_back(g_entry_[p]);
        pair_b_.push_back(g_entry_[q]);
      }
    }
    pair_begin_[r + 1] = static_cast<int>(pair_pos_.size());
  }

  // Symbolic analysis, once: AMD ordering on the full pattern, then the elimination tree.
  perm_.resize(dim_);
  pinv_.resize(dim_);
  double control[AMD_CONTROL], info[AMD_INFO];
  amd_defaults(control);
  const int amd_status = amd_order(dim_, kp_.data(), ki_.data(), perm_.data(), control, info);
  DTMR_THROW_UNLESS(amd_status == AMD_OK, "AMD ordering failed with status " << amd_status);
  lp_.resize(dim_ + 1);
  parent_.resize(dim_);
  lnz_.resize(dim_);
  flag_.resize(dim_);
  pattern_.resize(dim_);
  ldl_symbolic(dim_, kp_.data(), ki_.data(), lp_.data(), parent_.data(), lnz_.data(), flag_.data(),
               perm_.data(), pinv_.data());
  lnz_total_ = lp_[dim_];
  li_.resize(std::max(1, lnz_total_));
  lx_.resize(std::max(1, lnz_total_));
  dfac_.resize(dim_);
  ywork_.resize(dim_);

  for (Eigen::VectorXd* v : {&d_, &rd_, &dd_, &gd_}) v->setZero(n);
  for (Eigen::VectorXd* v : {&lambda_, &rp_, &dlam_}) v->setZero(m_eq);
  for (Eigen::VectorXd* v : {&t_, &y_, &w_, &rg_, &dt_, &dy_, &dt_aff_, &dy_aff_, &rc_, &hrow_}) {
    v->setZero(m_rows_);
  }
  rhs_.setZero(dim_);
  y_general_.setZero(m_in);
  z_lower_.setZero(n);
  z_upper_.setZero(n);
}

bool InteriorPointQp::Factorize() {
  // Late iterations make W span many decades; should the factorisation lose the quasi-definite
  // inertia, it is repeated with a larger regularisation. Only the search direction changes: the
  // residuals are always computed with the true matrices.
  for (const double extra : {0.0, 1e-8, 1e-6, 1e-4}) {
    std::copy(kbase_.begin(), kbase_.end(), kx_.begin());
    if (extra > 0) {
      for (int i = 0; i < dim_; ++i) kx_[pos_diag_[i]] += i < n_ ? extra : -extra;
    }
    for (std::size_t b = 0; b < bound_var_.size(); ++b) {
      kx_[pos_diag_[bound_var_[b]]] += w_[m_in_ + static_cast<int>(b)];
    }
    for (int r = 0; r < m_in_; ++r) {
      const double w = w_[r];
      for (int p = pair_begin_[r]; p < pair_begin_[r + 1]; ++p) {
        kx_[pair_pos_[p]] += w * gv_[pair_a_[p]] * gv_[pair_b_[p]];
      }
    }
    const int done =
        ldl_numeric(dim_, kp_.data(), ki_.data(), kx_.data(), lp_.data(), parent_.data(),
                    lnz_.data(), li_.data(), lx_.data(), dfac_.data(), ywork_.data(),
                    pattern_.data(), flag_.data(), perm_.data(), pinv_.data());
    if (done != dim_) continue;
    // Quasi-definite inertia: n positive pivots, m_eq negative ones.
    int positive = 0;
    bool finite = true;
    for (int i = 0; i < dim_; ++i) {
      finite = finite && std::isfinite(dfac_[i]);
      if (dfac_[i] > 0) ++positive;
    }
    if (finite && positive == n_) return true;
  }
  return false;
}

void InteriorPointQp::SolveKkt(Eigen::VectorXd& x) {
  ldl_perm(dim_, ywork_.data(), x.data(), perm_.data());
  ldl_lsolve(dim_, ywork_.data(), lp_.data(), li_.data(), lx_.data());
  ldl_dsolve(dim_, ywork_.data(), dfac_.data());
  ldl_ltsolve(dim_, ywork_.data(), lp_.data(), li_.data(), lx_.data());
  ldl_permt(dim_, x.data(), ywork_.data(), perm_.data());
}

bool InteriorPointQp::Direction(const Eigen::VectorXd& rc) {
  // rhs = -r_d - G' ((rc + y o r_g) / t);  -r_p.
  rhs_.head(n_) = -rd_;
  for (int r = 0; r < m_in_; ++r) {
    const double q = (rc[r] + y_[r] * rg_[r]) / t_[r];
    for (int p = g_begin_[r]; p < g_begin_[r + 1]; ++p) {
      const int e = g_entry_[p];
      rhs_[g_cols_[e]] -= gv_[e] * q;
    }
  }
  for (std::size_t b = 0; b < bound_var_.size(); ++b) {
    const int r = m_in_ + static_cast<int>(b);
    rhs_[bound_var_[b]] -= bound_sign_[b] * (rc[r] + y_[r] * rg_[r]) / t_[r];
  }
  rhs_.tail(m_eq_) = -rp_;
  SolveKkt(rhs_);
  dd_ = rhs_.head(n_);
  dlam_ = -rhs_.tail(m_eq_);
  // dt = G dd + r_g, dy = -(rc + y o dt) / t.
  dt_ = rg_;
  for (std::size_t e = 0; e < g_rows_.size(); ++e) dt_[g_rows_[e]] += gv_[e] * dd_[g_cols_[e]];
  for (std::size_t b = 0; b < bound_var_.size(); ++b) {
    dt_[m_in_ + static_cast<int>(b)] += bound_sign_[b] * dd_[bound_var_[b]];
  }
  dy_ = -(rc.array() + y_.array() * dt_.array()) / t_.array();
  return dd_.allFinite() && dlam_.allFinite() && dy_.allFinite();
}

QpStatus InteriorPointQp::Solve(const double* hv, const double* g, const double* av,
                                const double* b, const double* gv, const double* h, const double* l,
                                const double* u) {
  hv_ = hv, av_ = av, gv_ = gv;
  std::fill(kbase_.begin(), kbase_.end(), 0.0);
  for (std::size_t e = 0; e < h_rows_.size(); ++e) {
    kbase_[pos_h_lo_[e]] += hv[e];
    if (pos_h_up_[e] >= 0) kbase_[pos_h_up_[e]] += hv[e];
  }
  for (int i = 0; i < dim_; ++i) {
    kbase_[pos_diag_[i]] += i < n_ ? options_.regularization : -options_.regularization;
  }
  for (std::size_t e = 0; e < a_rows_.size(); ++e) {
    kbase_[pos_a_lo_[e]] += av[e];
    kbase_[pos_a_up_[e]] += av[e];
  }
  for (int r = 0; r < m_in_; ++r) hrow_[r] = h[r];
  for (std::size_t k = 0; k < bound_var_.size(); ++k) {
    const int i = bound_var_[k];
    hrow_[m_in_ + static_cast<int>(k)] = bound_sign_[k] > 0 ? l[i] : -u[i];
  }
  const Eigen::Map<const Eigen::VectorXd> gvec(g, n_), bvec(b, m_eq_);
  const double scale_d = 1.0 + MaxAbs(gvec), scale_p = 1.0 + MaxAbs(bvec);
  const double scale_g = 1.0 + MaxAbs(hrow_);

  // Start: d = 0, slacks pushed to at least 1, unit duals except for bounds whose variable's
  // gradient pushes against them (the slacks' l1 weight): there the dual starts at that gradient,
  // which saves the iterations that would grow it from 1.
  d_.setZero();
  if (warm_start_ && solved_) {
    // Warm: the previous QP's multipliers (a nearby QP of the same SQP solve); slacks and duals
    // are only kept off zero by warm_floor.
    const double floor = options_.warm_floor;
    for (int r = 0; r < m_rows_; ++r) {
      t_[r] = std::max(-hrow_[r], floor);
      y_[r] = std::max(y_[r], floor);
    }
  } else {
    lambda_.setZero();
    for (int r = 0; r < m_rows_; ++r) {
      t_[r] = std::max(-hrow_[r], 1.0);
      y_[r] = 1.0;
    }
    for (std::size_t k = 0; k < bound_var_.size(); ++k) {
      const int r = m_in_ + static_cast<int>(k);
      y_[r] = std::max(1.0, bound_sign_[k] * g[bound_var_[k]]);
    }
  }
  solved_ = false;
  const double m_rows = std::max(1, m_rows_);
  const int max_iterations = iteration_limit_ > 0 ? iteration_limit_ : options_.max_iterations;
  for (iterations_ = 0; iterations_ < max_iterations; ++iterations_) {
    // Residuals.
    rd_ = gvec;
    for (std::size_t e = 0; e < h_rows_.size(); ++e) {
      const int r = h_rows_[e], c = h_cols_[e];
      rd_[r] += hv[e] * d_[c];
      if (r != c) rd_[c] += hv[e] * d_[r];
    }
    rp_ = -bvec;
    for (std::size_t e = 0; e < a_rows_.size(); ++e) {
      rp_[a_rows_[e]] += av[e] * d_[a_cols_[e]];
      rd_[a_cols_[e]] -= av[e] * lambda_[a_rows_[e]];
    }
    rg_ = -t_ - hrow_;
    for (std::size_t e = 0; e < g_rows_.size(); ++e) {
      rg_[g_rows_[e]] += gv[e] * d_[g_cols_[e]];
      rd_[g_cols_[e]] -= gv[e] * y_[g_rows_[e]];
    }
    for (std::size_t k = 0; k < bound_var_.size(); ++k) {
      const int r = m_in_ + static_cast<int>(k), i = bound_var_[k];
      rg_[r] += bound_sign_[k] * d_[i];
      rd_[i] -= bound_sign_[k] * y_[r];
    }
    const double mu = t_.dot(y_) / m_rows;
    if (!std::isfinite(mu) || !rd_.allFinite()) return QpStatus::kNotFinite;
    // Relative residuals; complementarity relative to the gradient's scale like stationarity.
    const double error = std::max(
        {MaxAbs(rd_) / scale_d, MaxAbs(rp_) / scale_p, MaxAbs(rg_) / scale_g, mu / scale_d});
    if (error <= options_.tolerance) break;
    w_ = y_.cwiseQuotient(t_);
    if (!Factorize()) {
      // At the very end W spans too many decades to factorise; an iterate within 100 times the
      // tolerance is accepted then (as Ipopt's acceptable level), else the QP failed.
      if (error <= 100.0 * options_.tolerance) break;
      return QpStatus::kFactorizationFailed;
    }
    // Predictor (affine scaling).
    rc_ = t_.cwiseProduct(y_);
    if (!Direction(rc_)) return QpStatus::kNotFinite;
    const double alpha_aff = std::min(StepToBoundary(t_, dt_), StepToBoundary(y_, dy_));
    const double mu_aff = (t_ + alpha_aff * dt_).dot(y_ + alpha_aff * dy_) / m_rows;
    const double sigma = std::pow(mu_aff / mu, 3);
    // Corrector with centring.
    dt_aff_ = dt_;
    dy_aff_ = dy_;
    rc_ = (t_.array() * y_.array() + dt_aff_.array() * dy_aff_.array() - sigma * mu).matrix();
    if (!Direction(rc_)) return QpStatus::kNotFinite;
    const double alpha = std::min(
        1.0, options_.step_fraction * std::min(StepToBoundary(t_, dt_), StepToBoundary(y_, dy_)));
    d_ += alpha * dd_;
    lambda_ += alpha * dlam_;
    t_ += alpha * dt_;
    y_ += alpha * dy_;
  }
  y_general_ = y_.head(m_in_);
  for (int i = 0; i < n_; ++i) {
    z_lower_[i] = lower_row_[i] >= 0 ? y_[lower_row_[i]] : 0.0;
    z_upper_[i] = upper_row_[i] >= 0 ? y_[upper_row_[i]] : 0.0;
  }
  solved_ = iterations_ < max_iterations;
  return solved_ ? QpStatus::kSolved : QpStatus::kMaxIterations;
}

}  // namespace dtmr::mpc::internal
