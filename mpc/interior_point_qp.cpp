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

// Whether every entry is finite: x * 0 is 0 for finite x and NaN otherwise, so the sum is 0
// exactly if all are finite (Eigen's vectorised sum instead of a test per entry).
bool AllFinite(const Eigen::VectorXd& v) {
  return (v.array() * 0.0).sum() == 0.0;
}

double MaxAbs(const Eigen::VectorXd& v) {
  return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff();
}

// Largest alpha in (0, 1] with t + alpha dt >= 0 and y + alpha dy >= 0 (same sizes). A ratio is
// taken only where the current alpha would cross zero (few entries: no division per entry).
double StepToBoundary(const Eigen::VectorXd& t, const Eigen::VectorXd& dt, const Eigen::VectorXd& y,
                      const Eigen::VectorXd& dy) {
  double alpha = 1.0;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (t[i] + alpha * dt[i] < 0) alpha = std::min(alpha, -t[i] / dt[i]);
    if (y[i] + alpha * dy[i] < 0) alpha = std::min(alpha, -y[i] / dy[i]);
  }
  return alpha;
}

// The general sparse KKT system: the full symmetric pattern in CSC with a fixed position for
// every source entry, AMD ordering and LDL symbolic analysis once, ldl_numeric per Factorize.
class SparseLdlKkt final : public KktSystem {
 public:
  SparseLdlKkt(int n, const std::vector<int>& h_rows, const std::vector<int>& h_cols, int m_eq,
               const std::vector<int>& a_rows, const std::vector<int>& a_cols, int m_in,
               const std::vector<int>& g_cols, const std::vector<int>& g_begin,
               const std::vector<int>& g_entry, double regularization);
  SparseLdlKkt(const SparseLdlKkt&) = delete;
  SparseLdlKkt& operator=(const SparseLdlKkt&) = delete;

  void SetMatrices(const double* hv, const double* av, const double* gv) override;
  bool Factorize(const double* w_rows, const double* w_diag, double extra) override;
  void Solve(double* x) override;
  void MultiplyHessian(const double* d, double* out) const override {
    for (int i = 0; i < n_; ++i) out[i] = h_by_row_.Sum(i, d);
  }
  void MultiplyEquality(const double* d, double* out) const override {
    for (int r = 0; r < m_eq_; ++r) out[r] = a_by_row_.Sum(r, d);
  }
  void MultiplyEqualityTransposed(const double* lambda, double* out) const override {
    for (int i = 0; i < n_; ++i) out[i] = a_by_col_.Sum(i, lambda);
  }

 private:
  int n_, m_eq_, m_in_, dim_;
  GroupedEntries h_by_row_, a_by_row_, a_by_col_;  // H (both triangles) by row, A by row, column
  double regularization_;
  std::vector<int> kp_, ki_;
  std::vector<double> kx_, kbase_;
  std::vector<int> pos_h_lo_, pos_h_up_;  // H entries (upper mirror -1 on the diagonal)
  std::vector<int> pos_a_lo_, pos_a_up_;
  std::vector<int> pos_diag_;  // diagonal positions
  // For every general row r and every ordered pair of its entries, the KKT position (the
  // condensed G' W G block): pairs [pair_begin_[r], pair_begin_[r + 1]).
  std::vector<int> pair_begin_, pair_pos_, pair_a_, pair_b_;
  std::vector<int> lp_, parent_, lnz_, flag_, li_, pattern_, perm_, pinv_;
  std::vector<double> lx_, dfac_, ywork_;
  const double* gv_ = nullptr;
};

SparseLdlKkt::SparseLdlKkt(int n, const std::vector<int>& h_rows, const std::vector<int>& h_cols,
                           int m_eq, const std::vector<int>& a_rows, const std::vector<int>& a_cols,
                           int m_in, const std::vector<int>& g_cols,
                           const std::vector<int>& g_begin, const std::vector<int>& g_entry,
                           double regularization)
    : n_(n), m_eq_(m_eq), m_in_(m_in), dim_(n + m_eq), regularization_(regularization) {
  h_by_row_.Build(n, h_rows, h_cols, true);
  a_by_row_.Build(m_eq, a_rows, a_cols, false);
  a_by_col_.Build(n, a_cols, a_rows, false);
  std::vector<std::pair<int, int>> entries;  // (col, row)
  for (int i = 0; i < dim_; ++i) entries.emplace_back(i, i);
  for (std::size_t e = 0; e < h_rows.size(); ++e) {
    entries.emplace_back(h_cols[e], h_rows[e]);
    entries.emplace_back(h_rows[e], h_cols[e]);
  }
  for (std::size_t e = 0; e < a_rows.size(); ++e) {
    entries.emplace_back(a_cols[e], n + a_rows[e]);
    entries.emplace_back(n + a_rows[e], a_cols[e]);
  }
  for (int r = 0; r < m_in; ++r) {
    for (int p = g_begin[r]; p < g_begin[r + 1]; ++p) {
      for (int q = g_begin[r]; q < g_begin[r + 1]; ++q) {
        entries.emplace_back(g_cols[g_entry[p]], g_cols[g_entry[q]]);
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
    for (int p = g_begin[r]; p < g_begin[r + 1]; ++p) {
      for (int q = g_begin[r]; q < g_begin[r + 1]; ++q) {
        pair_pos_.push_back(pos(g_cols[g_entry[p]], g_cols[g_entry[q]]));
        pair_a_.push_back(g_entry[p]);
        pair_b_.push_back(g_entry[q]);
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
  const int lnz_total = lp_[dim_];
  li_.resize(std::max(1, lnz_total));
  lx_.resize(std::max(1, lnz_total));
  dfac_.resize(dim_);
  ywork_.resize(dim_);
}

void SparseLdlKkt::SetMatrices(const double* hv, const double* av, const double* gv) {
  gv_ = gv;
  h_by_row_.SetValues(hv);
  a_by_row_.SetValues(av);
  a_by_col_.SetValues(av);
  std::fill(kbase_.begin(), kbase_.end(), 0.0);
  for (std::size_t e = 0; e < pos_h_lo_.size(); ++e) {
    kbase_[pos_h_lo_[e]] += hv[e];
    if (pos_h_up_[e] >= 0) kbase_[pos_h_up_[e]] += hv[e];
  }
  for (int i = 0; i < dim_; ++i) {
    kbase_[pos_diag_[i]] += i < n_ ? regularization_ : -regularization_;
  }
  for (std::size_t e = 0; e < pos_a_lo_.size(); ++e) {
    kbase_[pos_a_lo_[e]] += av[e];
    kbase_[pos_a_up_[e]] += av[e];
  }
}

bool SparseLdlKkt::Factorize(const double* w_rows, const double* w_diag, double extra) {
  std::copy(kbase_.begin(), kbase_.end(), kx_.begin());
  for (int i = 0; i < dim_; ++i) {
    if (i < n_) {
      kx_[pos_diag_[i]] += w_diag[i] + extra;
    } else if (extra > 0) {
      kx_[pos_diag_[i]] -= extra;
    }
  }
  for (int r = 0; r < m_in_; ++r) {
    const double w = w_rows[r];
    for (int p = pair_begin_[r]; p < pair_begin_[r + 1]; ++p) {
      kx_[pair_pos_[p]] += w * gv_[pair_a_[p]] * gv_[pair_b_[p]];
    }
  }
  const int done = ldl_numeric(dim_, kp_.data(), ki_.data(), kx_.data(), lp_.data(), parent_.data(),
                               lnz_.data(), li_.data(), lx_.data(), dfac_.data(), ywork_.data(),
                               pattern_.data(), flag_.data(), perm_.data(), pinv_.data());
  if (done != dim_) return false;
  // Quasi-definite inertia: n positive pivots, m_eq negative ones.
  int positive = 0;
  for (int i = 0; i < dim_; ++i) {
    if (!std::isfinite(dfac_[i])) return false;
    if (dfac_[i] > 0) ++positive;
  }
  return positive == n_;
}

void SparseLdlKkt::Solve(double* x) {
  ldl_perm(dim_, ywork_.data(), x, perm_.data());
  ldl_lsolve(dim_, ywork_.data(), lp_.data(), li_.data(), lx_.data());
  ldl_dsolve(dim_, ywork_.data(), dfac_.data());
  ldl_ltsolve(dim_, ywork_.data(), lp_.data(), li_.data(), lx_.data());
  ldl_permt(dim_, x, ywork_.data(), perm_.data());
}

}  // namespace

void GroupedEntries::Build(int num_groups, const std::vector<int>& group_of,
                           const std::vector<int>& index_of, bool mirror, bool pad) {
  groups = num_groups;
  begin.assign(groups + 1, 0);
  const int m = static_cast<int>(group_of.size());
  for (int e = 0; e < m; ++e) {
    ++begin[group_of[e] + 1];
    if (mirror && group_of[e] != index_of[e]) ++begin[index_of[e] + 1];
  }
  width = 0;
  for (int i = 0; i < groups; ++i) width = std::max(width, begin[i + 1]);
  for (int i = 0; i < groups; ++i) begin[i + 1] += begin[i];
  if (width > kMaxPadded || !pad) width = 0;
  if (width > 0) width = std::max(width, 1);
  // Slot of the q-th entry of group i.
  auto slot = [&](int i, int q) { return width > 0 ? i * width + q : begin[i] + q; };
  const std::size_t slots = width > 0 ? static_cast<std::size_t>(groups) * width : begin[groups];
  entry.assign(slots, -1);
  index.assign(slots, -1);
  value.assign(slots, 0.0);
  std::vector<int> filled(groups, 0);
  for (int e = 0; e < m; ++e) {
    int p = slot(group_of[e], filled[group_of[e]]++);
    entry[p] = e, index[p] = index_of[e];
    if (mirror && group_of[e] != index_of[e]) {
      p = slot(index_of[e], filled[index_of[e]]++);
      entry[p] = e, index[p] = group_of[e];
    }
  }
  if (width == 0) return;
  // Padding reads an index of the group itself (a non-finite x spreads no further than there).
  for (int i = 0; i < groups; ++i) {
    for (int q = filled[i]; q < width; ++q)
      index[slot(i, q)] = filled[i] > 0 ? index[slot(i, 0)] : 0;
  }
}

template <int kWidth>
void GroupedEntries::MultiplyPadded(const double* x, double* out) const {
  const double* v = value.data();
  const int* ix = index.data();
  for (int i = 0; i < groups; ++i, v += kWidth, ix += kWidth) {
    double s = 0.0;
    for (int q = 0; q < kWidth; ++q) s += v[q] * x[ix[q]];
    out[i] = s;
  }
}

void GroupedEntries::Multiply(const double* x, double* out) const {
  switch (width) {
    case 1:
      return MultiplyPadded<1>(x, out);
    case 2:
      return MultiplyPadded<2>(x, out);
    case 3:
      return MultiplyPadded<3>(x, out);
    case 4:
      return MultiplyPadded<4>(x, out);
    default:
      for (int i = 0; i < groups; ++i) out[i] = Sum(i, x);
  }
}

InteriorPointQp::InteriorPointQp(int n, const std::vector<int>& h_rows,
                                 const std::vector<int>& h_cols, int m_eq,
                                 const std::vector<int>& a_rows, const std::vector<int>& a_cols,
                                 int m_in, const std::vector<int>& g_rows,
                                 const std::vector<int>& g_cols, const std::vector<bool>& has_lower,
                                 const std::vector<bool>& has_upper, const QpOptions& options,
                                 std::unique_ptr<KktSystem> kkt)
    : n_(n), m_eq_(m_eq), m_in_(m_in), options_(options), kkt_(std::move(kkt)) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid QP options: " << why);
  DTMR_THROW_UNLESS(h_rows.size() == h_cols.size() && a_rows.size() == a_cols.size() &&
                        g_rows.size() == g_cols.size(),
                    "pattern row and column arrays differ in length");
  DTMR_THROW_UNLESS(
      static_cast<int>(has_lower.size()) == n && static_cast<int>(has_upper.size()) == n,
      "bound masks must have " << n << " entries");
  for (std::size_t e = 0; e < h_rows.size(); ++e) {
    DTMR_THROW_UNLESS(h_rows[e] >= h_cols[e] && h_rows[e] < n && h_cols[e] >= 0,
                      "Hessian entry (" << h_rows[e] << ", " << h_cols[e] << ") not lower");
  }
  for (std::size_t e = 0; e < a_rows.size(); ++e) {
    DTMR_THROW_UNLESS(a_rows[e] >= 0 && a_rows[e] < m_eq && a_cols[e] >= 0 && a_cols[e] < n,
                      "equality entry (" << a_rows[e] << ", " << a_cols[e] << ") out of range");
  }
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

  for (std::size_t e = 0; e < g_rows.size(); ++e) {
    DTMR_THROW_UNLESS(g_rows[e] >= 0 && g_rows[e] < m_in && g_cols[e] >= 0 && g_cols[e] < n,
                      "inequality entry (" << g_rows[e] << ", " << g_cols[e] << ") out of range");
  }
  g_by_row_.Build(m_in, g_rows, g_cols, false);
  g_by_col_.Build(n, g_cols, g_rows, false);
  if (!kkt_) {
    GroupedEntries rows;  // unpadded: each row's entries
    rows.Build(m_in, g_rows, g_cols, false, false);
    kkt_ = std::make_unique<SparseLdlKkt>(n, h_rows, h_cols, m_eq, a_rows, a_cols, m_in, g_cols,
                                          rows.begin, rows.entry, options.regularization);
  }

  for (Eigen::VectorXd* v : {&d_, &rd_, &w_diag_, &hd_, &atl_, &gty_}) v->setZero(n);
  gd_.setZero(m_in);
  for (Eigen::VectorXd* v : {&lambda_, &rp_}) v->setZero(m_eq);
  for (Eigen::VectorXd* v :
       {&t_, &y_, &w_, &inv_t_, &rg_, &dt_, &dy_, &dt_aff_, &dy_aff_, &rc_, &q_, &hrow_}) {
    v->setZero(m_rows_);
  }
  rhs_.setZero(dim_);
  y_general_.setZero(m_in);
  z_lower_.setZero(n);
  z_upper_.setZero(n);
}

void InteriorPointQp::SetWarmMultipliers(const double* lambda, const double* y_general,
                                         const double* z_lower, const double* z_upper) {
  for (int r = 0; r < m_eq_; ++r) lambda_[r] = lambda[r];
  for (int r = 0; r < m_in_; ++r) y_[r] = y_general[r];
  for (int i = 0; i < n_; ++i) {
    if (lower_row_[i] >= 0) y_[lower_row_[i]] = z_lower[i];
    if (upper_row_[i] >= 0) y_[upper_row_[i]] = z_upper[i];
  }
  solved_ = true;
}

bool InteriorPointQp::Factorize() {
  // Late iterations make W span many decades; should the factorisation lose the quasi-definite
  // inertia, it is repeated with a larger regularisation. Only the search direction changes: the
  // residuals are always computed with the true matrices.
  w_diag_.setZero();
  for (std::size_t b = 0; b < bound_var_.size(); ++b) {
    w_diag_[bound_var_[b]] += w_[m_in_ + static_cast<int>(b)];
  }
  for (const double extra : {0.0, 1e-8, 1e-6, 1e-4}) {
    if (kkt_->Factorize(w_.data(), w_diag_.data(), extra)) return true;
  }
  return false;
}

void InteriorPointQp::SubtractBoundTerms(const double* rows, double* out) const {
  // Lower rows (sign +1) subtract, upper rows add; a variable's lower row precedes its upper
  // one, so each sum is taken in the order of the per-variable form -lower + upper.
  for (std::size_t b = 0; b < bound_var_.size(); ++b) {
    out[bound_var_[b]] -= bound_sign_[b] * rows[m_in_ + static_cast<int>(b)];
  }
}

bool InteriorPointQp::Direction(const Eigen::VectorXd& rc) {
  // rhs = -r_d - G' q - (bound rows) with q = (rc + y o r_g) / t;  -r_p.
  q_ = (rc.array() + y_.array() * rg_.array()) * inv_t_.array();
  g_by_col_.Multiply(q_.data(), gty_.data());  // G' q over the general rows (q's head)
  for (int i = 0; i < n_; ++i) rhs_[i] = -rd_[i] - gty_[i];
  SubtractBoundTerms(q_.data(), rhs_.data());
  rhs_.tail(m_eq_) = -rp_;
  // Solved in place: rhs_ = [dd; -dlam] (read there, no copies).
  kkt_->Solve(rhs_.data());
  const double* dd = rhs_.data();
  // dt = G dd + r_g, dy = -(rc + y o dt) / t.
  g_by_row_.Multiply(dd, gd_.data());
  for (int r = 0; r < m_in_; ++r) dt_[r] = rg_[r] + gd_[r];
  for (std::size_t b = 0; b < bound_var_.size(); ++b) {
    const int r = m_in_ + static_cast<int>(b);
    dt_[r] = rg_[r] + bound_sign_[b] * dd[bound_var_[b]];
  }
  dy_ = -(rc.array() + y_.array() * dt_.array()) * inv_t_.array();
  return AllFinite(rhs_) && AllFinite(dy_);
}

QpStatus InteriorPointQp::Solve(const double* hv, const double* g, const double* av,
                                const double* b, const double* gv, const double* h, const double* l,
                                const double* u) {
  kkt_->SetMatrices(hv, av, gv);
  g_by_row_.SetValues(gv);
  g_by_col_.SetValues(gv);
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
    // Residuals: r_d = H d + g - A' lambda - G' y - z_l + z_u, r_p = A d - b, r_g = G d - t - h.
    kkt_->MultiplyHessian(d_.data(), hd_.data());
    kkt_->MultiplyEqualityTransposed(lambda_.data(), atl_.data());
    g_by_col_.Multiply(y_.data(), gty_.data());
    for (int i = 0; i < n_; ++i) rd_[i] = g[i] + hd_[i] - atl_[i] - gty_[i];
    SubtractBoundTerms(y_.data(), rd_.data());
    kkt_->MultiplyEquality(d_.data(), rp_.data());
    rp_ -= bvec;
    g_by_row_.Multiply(d_.data(), gd_.data());
    for (int r = 0; r < m_in_; ++r) rg_[r] = gd_[r] - t_[r] - hrow_[r];
    for (std::size_t k = 0; k < bound_var_.size(); ++k) {
      const int r = m_in_ + static_cast<int>(k);
      rg_[r] = bound_sign_[k] * d_[bound_var_[k]] - t_[r] - hrow_[r];
    }
    const double mu = t_.dot(y_) / m_rows;
    if (!std::isfinite(mu) || !AllFinite(rd_)) return QpStatus::kNotFinite;
    // Relative residuals; complementarity relative to the gradient's scale like stationarity.
    const double error = std::max(
        {MaxAbs(rd_) / scale_d, MaxAbs(rp_) / scale_p, MaxAbs(rg_) / scale_g, mu / scale_d});
    if (error <= options_.tolerance) break;
    inv_t_ = t_.cwiseInverse();
    w_ = y_.cwiseProduct(inv_t_);
    if (!Factorize()) {
      // At the very end W spans too many decades to factorise; an iterate within 100 times the
      // tolerance is accepted then (as Ipopt's acceptable level), else the QP failed.
      if (error <= 100.0 * options_.tolerance) break;
      return QpStatus::kFactorizationFailed;
    }
    // Predictor (affine scaling).
    rc_ = t_.cwiseProduct(y_);
    if (!Direction(rc_)) return QpStatus::kNotFinite;
    const double alpha_aff = StepToBoundary(t_, dt_, y_, dy_);
    const double mu_aff = (t_ + alpha_aff * dt_).dot(y_ + alpha_aff * dy_) / m_rows;
    const double sigma = std::pow(mu_aff / mu, 3);
    // Corrector with centring (the affine directions kept by swapping buffers).
    dt_aff_.swap(dt_);
    dy_aff_.swap(dy_);
    rc_ = (t_.array() * y_.array() + dt_aff_.array() * dy_aff_.array() - sigma * mu).matrix();
    if (!Direction(rc_)) return QpStatus::kNotFinite;
    const double alpha = std::min(1.0, options_.step_fraction * StepToBoundary(t_, dt_, y_, dy_));
    d_ += alpha * rhs_.head(n_);
    lambda_ -= alpha * rhs_.tail(m_eq_);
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
