#include "mpc/riccati_kkt.hpp"

#include <cmath>

#include <Eigen/Core>

#include "common/throw.hpp"

namespace dtmr::mpc::internal {
namespace {

using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Mat25 = Eigen::Matrix<double, 2, 5>;
using Mat32 = Eigen::Matrix<double, 3, 2>;
using Mat52 = Eigen::Matrix<double, 5, 2>;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec5 = Eigen::Matrix<double, 5, 1>;

// Where a variable sits in the stage structure.
struct Role {
  enum Kind { kState, kInput, kSlack } kind;
  int stage, component;
};

// The stage blocks of the condensed primal matrix: h over (x_k, u_k) (both triangles; k = N has
// no input), c = d^2 / d u_k d u_{k-1}, hs the (x_k, s_k) column and sigma the s_k diagonal.
struct Blocks {
  Mat5 h = Mat5::Zero();
  Mat2 c = Mat2::Zero();
  Vec3 hs = Vec3::Zero();
  double sigma = 0.0;
};

// One destination of a matrix value; `mirror` (may be null, may equal `first`) receives it too.
struct Target {
  double* first = nullptr;
  double* mirror = nullptr;
};

class RiccatiKkt final : public KktSystem {
 public:
  RiccatiKkt(const TrackingProblem& p, const std::vector<int>& h_rows,
             const std::vector<int>& h_cols, const std::vector<int>& a_rows,
             const std::vector<int>& a_cols, const std::vector<int>& g_rows,
             const std::vector<int>& g_cols, double regularization);
  RiccatiKkt(const RiccatiKkt&) = delete;  // holds pointers into its own arrays
  RiccatiKkt& operator=(const RiccatiKkt&) = delete;

  void SetMatrices(const double* hv, const double* av, const double* gv) override;
  bool Factorize(const double* w_rows, const double* w_diag, double extra) override;
  void Solve(double* x) override;
  void MultiplyHessian(const double* d, double* out) const override;
  void MultiplyEquality(const double* d, double* out) const override;
  void MultiplyEqualityTransposed(const double* lambda, double* out) const override;

 private:
  Role RoleOf(int variable) const;
  // Position in the stage's (x, u) block of a state or input component.
  static int BlockIndex(const Role& r) {
    return r.kind == Role::kState ? r.component : 3 + r.component;
  }
  void MapHessian(const std::vector<int>& rows, const std::vector<int>& cols);
  void MapEqualities(const std::vector<int>& rows, const std::vector<int>& cols);
  void MapInequalities(const std::vector<int>& rows, const std::vector<int>& cols);
  // The destination of the (a, b) entry of the full symmetric matrix in `blocks` (a, b: roles).
  Target Destination(std::vector<Blocks>& blocks, const Role& a, const Role& b, bool pair) const;
  bool Backward();

  int n_stages_;  // N
  int num_vars_, num_eq_;
  double regularization_;
  std::vector<Role> roles_;
  std::vector<int> state_, input_, slack_;  // first variable index of x_k, u_k, s_k (-1: none)

  std::vector<Blocks> base_, work_;  // k = 0..N
  std::vector<Mat3> a_;              // d F / d x_k: dynamics x_{k+1} = A x_k + B u_k + ..
  std::vector<Mat32> b_;
  // Gathering maps: H entries into base_, A entries into a_/b_ (or identity checks), and the
  // pairs of every general row into work_ (with the gv entries whose product they take).
  std::vector<Target> h_target_;
  std::vector<double*> a_target_;  // null: an identity entry, checked to be 1
  std::vector<int> identity_entries_;
  struct RowPair {
    Target target;
    int ga, gb;
  };
  std::vector<int> row_begin_;
  std::vector<RowPair> row_pairs_;
  std::vector<double*> diag_target_, base_diag_;  // per variable, its diagonal in work_, base_

  const double* gv_ = nullptr;
  bool identity_ok_ = true;

  // Factorisation: cost-to-go P_k of the augmented state, gain K_k, the inverse of R^_k.
  std::vector<Mat5> p_;
  std::vector<Mat25> k_;
  std::vector<Mat2> rinv_;         // R^_k^{-1}
  std::vector<double> inv_sigma_;  // 1 / sigma_k of the condensed slack diagonal (k >= 1)
  // Solve work.
  std::vector<Vec5> pv_;
  std::vector<Vec2> kappa_;
  std::vector<Vec3> f_state_;
};

RiccatiKkt::RiccatiKkt(const TrackingProblem& p, const std::vector<int>& h_rows,
                       const std::vector<int>& h_cols, const std::vector<int>& a_rows,
                       const std::vector<int>& a_cols, const std::vector<int>& g_rows,
                       const std::vector<int>& g_cols, double regularization)
    : n_stages_(p.horizon_steps()),
      num_vars_(p.num_variables()),
      num_eq_(p.num_equalities()),
      regularization_(regularization) {
  const int n = n_stages_;
  DTMR_THROW_UNLESS(num_eq_ == 3 * (n + 1), "equalities must be x_0 and one block per stage");
  roles_.assign(num_vars_, Role{Role::kSlack, -1, -1});
  state_.assign(n + 1, -1);
  input_.assign(n + 1, -1);
  slack_.assign(n + 1, -1);
  std::vector<char> seen(num_vars_, 0);
  auto assign = [&](int index, Role role) {
    DTMR_THROW_UNLESS(index >= 0 && index < num_vars_ && !seen[index],
                      "variable " << index << " out of range or twice in the layout");
    seen[index] = 1;
    roles_[index] = role;
  };
  for (int k = 0; k <= n; ++k) {
    state_[k] = TrackingProblem::StateIndex(k);
    for (int i = 0; i < 3; ++i) assign(state_[k] + i, {Role::kState, k, i});
    if (k < n) {
      input_[k] = TrackingProblem::InputIndex(k);
      for (int i = 0; i < 2; ++i) assign(input_[k] + i, {Role::kInput, k, i});
    }
    if (k >= 1) {
      slack_[k] = p.SlackIndex(k);
      assign(slack_[k], {Role::kSlack, k, 0});
    }
  }
  for (int i = 0; i < num_vars_; ++i) {
    DTMR_THROW_UNLESS(seen[i], "variable " << i << " is not in the stage layout");
  }
  base_.resize(n + 1);
  work_.resize(n + 1);
  a_.assign(n, Mat3::Zero());
  b_.assign(n, Mat32::Zero());
  p_.assign(n + 1, Mat5::Zero());
  k_.assign(n, Mat25::Zero());
  rinv_.assign(n, Mat2::Zero());
  inv_sigma_.assign(n + 1, 0.0);
  pv_.assign(n + 1, Vec5::Zero());
  kappa_.assign(n, Vec2::Zero());
  f_state_.assign(n + 1, Vec3::Zero());

  diag_target_.resize(num_vars_);
  base_diag_.resize(num_vars_);
  for (int i = 0; i < num_vars_; ++i) {
    diag_target_[i] = Destination(work_, roles_[i], roles_[i], false).first;
    base_diag_[i] = Destination(base_, roles_[i], roles_[i], false).first;
  }
  MapHessian(h_rows, h_cols);
  MapEqualities(a_rows, a_cols);
  MapInequalities(g_rows, g_cols);
}

Role RiccatiKkt::RoleOf(int variable) const {
  DTMR_THROW_UNLESS(variable >= 0 && variable < num_vars_, "variable " << variable);
  return roles_[variable];
}

// For a != b (or pair = true: an unordered pair of two entries, which may be the same variable)
// the symmetric matrix receives the value at (a, b) and (b, a); the blocks store h fully, but hs
// and c once for both.
Target RiccatiKkt::Destination(std::vector<Blocks>& blocks, const Role& a, const Role& b,
                               bool pair) const {
  const bool same = a.kind == b.kind && a.stage == b.stage && a.component == b.component;
  const bool both_ways = pair || !same;
  if (a.kind != Role::kSlack && b.kind != Role::kSlack && a.stage == b.stage) {
    Mat5& h = blocks[a.stage].h;
    double* first = &h(BlockIndex(a), BlockIndex(b));
    return {first, both_ways ? &h(BlockIndex(b), BlockIndex(a)) : nullptr};
  }
  if (a.kind == Role::kSlack && b.kind == Role::kSlack && a.stage == b.stage) {
    double* s = &blocks[a.stage].sigma;
    return {s, both_ways ? s : nullptr};
  }
  if (a.kind == Role::kSlack && b.kind == Role::kState && a.stage == b.stage) {
    return {&blocks[a.stage].hs[b.component], nullptr};
  }
  if (b.kind == Role::kSlack && a.kind == Role::kState && a.stage == b.stage) {
    return {&blocks[a.stage].hs[a.component], nullptr};
  }
  if (a.kind == Role::kInput && b.kind == Role::kInput && std::abs(a.stage - b.stage) == 1) {
    const Role& later = a.stage > b.stage ? a : b;
    const Role& earlier = a.stage > b.stage ? b : a;
    return {&blocks[later.stage].c(later.component, earlier.component), nullptr};
  }
  DTMR_THROW_UNLESS(false, "matrix entry between variables of stages "
                               << a.stage << " and " << b.stage
                               << " is outside the stage structure");
  return {};
}

void RiccatiKkt::MapHessian(const std::vector<int>& rows, const std::vector<int>& cols) {
  DTMR_THROW_UNLESS(rows.size() == cols.size(), "Hessian pattern arrays differ in length");
  for (std::size_t e = 0; e < rows.size(); ++e) {
    h_target_.push_back(Destination(base_, RoleOf(rows[e]), RoleOf(cols[e]), false));
  }
}

void RiccatiKkt::MapEqualities(const std::vector<int>& rows, const std::vector<int>& cols) {
  DTMR_THROW_UNLESS(rows.size() == cols.size(), "equality pattern arrays differ in length");
  std::vector<int> identity_count(num_eq_, 0);
  for (std::size_t e = 0; e < rows.size(); ++e) {
    DTMR_THROW_UNLESS(rows[e] >= 0 && rows[e] < num_eq_, "equality row " << rows[e]);
    const int block = rows[e] / 3, i = rows[e] % 3;  // block 0: x_0, block k + 1: dynamics k
    const Role v = RoleOf(cols[e]);
    if (v.kind == Role::kState && v.stage == block && v.component == i) {
      identity_entries_.push_back(static_cast<int>(e));
      ++identity_count[rows[e]];
      a_target_.push_back(nullptr);
    } else if (block >= 1 && v.kind == Role::kState && v.stage == block - 1) {
      a_target_.push_back(&a_[block - 1](i, v.component));
    } else if (block >= 1 && v.kind == Role::kInput && v.stage == block - 1) {
      a_target_.push_back(&b_[block - 1](i, v.component));
    } else {
      DTMR_THROW_UNLESS(false, "equality entry (" << rows[e] << ", " << cols[e]
                                                  << ") is outside the stage structure");
    }
  }
  for (int r = 0; r < num_eq_; ++r) {
    DTMR_THROW_UNLESS(identity_count[r] == 1,
                      "equality row " << r << " needs one identity entry on its own state");
  }
}

void RiccatiKkt::MapInequalities(const std::vector<int>& rows, const std::vector<int>& cols) {
  DTMR_THROW_UNLESS(rows.size() == cols.size(), "inequality pattern arrays differ in length");
  int m = 0;
  for (int r : rows) m = std::max(m, r + 1);
  std::vector<std::vector<int>> entries(m);
  for (std::size_t e = 0; e < rows.size(); ++e) {
    DTMR_THROW_UNLESS(rows[e] >= 0, "inequality row " << rows[e]);
    entries[rows[e]].push_back(static_cast<int>(e));
  }
  row_begin_.assign(m + 1, 0);
  for (int r = 0; r < m; ++r) {
    const auto& list = entries[r];
    for (std::size_t p = 0; p < list.size(); ++p) {
      for (std::size_t q = p; q < list.size(); ++q) {
        const Role a = RoleOf(cols[list[p]]), b = RoleOf(cols[list[q]]);
        row_pairs_.push_back({Destination(work_, a, b, p != q), list[p], list[q]});
      }
    }
    row_begin_[r + 1] = static_cast<int>(row_pairs_.size());
  }
}

void RiccatiKkt::SetMatrices(const double* hv, const double* av, const double* gv) {
  gv_ = gv;
  for (Blocks& b : base_) b = Blocks{};
  for (std::size_t e = 0; e < h_target_.size(); ++e) {
    *h_target_[e].first += hv[e];
    if (h_target_[e].mirror != nullptr) *h_target_[e].mirror += hv[e];
  }
  for (int i = 0; i < num_vars_; ++i) *base_diag_[i] += regularization_;
  for (Mat3& a : a_) a.setZero();
  for (Mat32& b : b_) b.setZero();
  for (std::size_t e = 0; e < a_target_.size(); ++e) {
    if (a_target_[e] != nullptr) *a_target_[e] -= av[e];  // c = x_{k+1} - F: -A, -B in J
  }
  identity_ok_ = true;
  for (int e : identity_entries_) identity_ok_ = identity_ok_ && av[e] == 1.0;
}

bool RiccatiKkt::Factorize(const double* w_rows, const double* w_diag, double extra) {
  if (!identity_ok_) return false;
  work_ = base_;  // same sizes: no allocation
  for (int i = 0; i < num_vars_; ++i) *diag_target_[i] += w_diag[i] + extra;
  const int m = static_cast<int>(row_begin_.size()) - 1;
  for (int r = 0; r < m; ++r) {
    const double w = w_rows[r];
    for (int p = row_begin_[r]; p < row_begin_[r + 1]; ++p) {
      const RowPair& rp = row_pairs_[p];
      const double v = w * gv_[rp.ga] * gv_[rp.gb];
      *rp.target.first += v;
      if (rp.target.mirror != nullptr) *rp.target.mirror += v;
    }
  }
  // Slacks: a scalar Schur complement onto the stage's state block.
  for (int k = 1; k <= n_stages_; ++k) {
    Blocks& b = work_[k];
    if (!(b.sigma > 0.0) || !std::isfinite(b.sigma)) return false;
    inv_sigma_[k] = 1.0 / b.sigma;
    b.h.topLeftCorner<3, 3>().noalias() -= (b.hs * inv_sigma_[k]) * b.hs.transpose();
  }
  return Backward();
}

bool RiccatiKkt::Backward() {
  const int n = n_stages_;
  p_[n].setZero();
  p_[n].topLeftCorner<3, 3>() = work_[n].h.topLeftCorner<3, 3>();
  for (int k = n - 1; k >= 0; --k) {
    const Mat5& m = p_[k + 1];
    const Blocks& w = work_[k];
    const Mat3& a = a_[k];
    const Mat32& b = b_[k];
    // M B~ with B~ = [B; I].
    const Mat52 mb = m.leftCols<3>() * b + m.rightCols<2>();
    Mat2 rh = w.h.bottomRightCorner<2, 2>() + b.transpose() * mb.topRows<3>() + mb.bottomRows<2>();
    Mat25 sh;
    sh.leftCols<3>() = w.h.bottomLeftCorner<2, 3>() + mb.topRows<3>().transpose() * a;
    sh.rightCols<2>() = w.c;
    // The inverse of the symmetric part of R^ (2 x 2) by its adjugate: positive definite iff
    // r00 > 0 and det > 0 (one division, no square roots, on the recursion's critical path).
    const double r00 = rh(0, 0), r10 = 0.5 * (rh(1, 0) + rh(0, 1)), r11 = rh(1, 1);
    const double det = r00 * r11 - r10 * r10;
    if (!(r00 > 0.0) || !(det > 0.0) || !std::isfinite(det)) return false;
    const double inv_det = 1.0 / det;
    Mat2& ri = rinv_[k];
    ri << r11 * inv_det, -r10 * inv_det, -r10 * inv_det, r00 * inv_det;
    // K = -R^{-1} S^.
    Mat25& gain = k_[k];
    gain.noalias() = -ri * sh;
    // P = [Q~ + A' M_xx A, 0; 0, 0] + S^' K, symmetrised.
    Mat5 next = sh.transpose() * gain;
    next.topLeftCorner<3, 3>().noalias() += a.transpose() * m.topLeftCorner<3, 3>() * a;
    next.topLeftCorner<3, 3>() += w.h.topLeftCorner<3, 3>();
    p_[k] = 0.5 * (next + next.transpose());
    if (!p_[k].allFinite()) return false;
  }
  return true;
}

void RiccatiKkt::Solve(double* x) {
  const int n = n_stages_;
  const double* e = x + num_vars_;  // equality right-hand sides, block k at e + 3 k
  // Linear terms with the slacks eliminated.
  for (int k = 0; k <= n; ++k) {
    Vec3 f = Eigen::Map<const Vec3>(x + state_[k]);
    if (k >= 1) f -= work_[k].hs * (x[slack_[k]] * inv_sigma_[k]);
    f_state_[k] = f;
  }
  // Backward: linear term of the cost-to-go.
  pv_[n].setZero();
  pv_[n].head<3>() = f_state_[n];
  for (int k = n - 1; k >= 0; --k) {
    const Mat5& m = p_[k + 1];
    const Vec5 v = pv_[k + 1] - m.leftCols<3>() * Eigen::Map<const Vec3>(e + 3 * (k + 1));
    const Vec2 fu =
        Eigen::Map<const Vec2>(x + input_[k]) + b_[k].transpose() * v.head<3>() + v.tail<2>();
    kappa_[k].noalias() = rinv_[k] * fu;
    Vec5 pk = k_[k].transpose() * fu;
    pk.head<3>() += f_state_[k] + a_[k].transpose() * v.head<3>();
    pv_[k] = pk;
  }
  // Forward: the primal step from x_0 = e_0 (the augmented state starts with u_{-1} = 0), and
  // the equality multipliers as the gradient of the cost-to-go in x_k (the adjoint of the
  // dynamics): lambda_k = (P_k xi_k - p_k)_x; y = -lambda out. The multipliers overwrite e,
  // so each block is written after it was read.
  double* y = x + num_vars_;
  Vec5 xi;
  xi << Eigen::Map<const Vec3>(e), 0.0, 0.0;
  for (int k = 0; k < n; ++k) {
    const Vec2 u = k_[k] * xi + kappa_[k];
    const Vec3 next = a_[k] * xi.head<3>() + b_[k] * u + Eigen::Map<const Vec3>(e + 3 * (k + 1));
    Eigen::Map<Vec3>(y + 3 * k) = pv_[k].head<3>() - p_[k].topRows<3>() * xi;
    Eigen::Map<Vec3>(x + state_[k]) = xi.head<3>();
    Eigen::Map<Vec2>(x + input_[k]) = u;
    xi << next, u;
  }
  Eigen::Map<Vec3>(x + state_[n]) = xi.head<3>();
  Eigen::Map<Vec3>(y + 3 * n) = pv_[n].head<3>() - p_[n].topLeftCorner<3, 3>() * xi.head<3>();
  // Slacks.
  for (int k = 1; k <= n; ++k) {
    const Blocks& b = work_[k];
    x[slack_[k]] = (x[slack_[k]] - b.hs.dot(Eigen::Map<const Vec3>(x + state_[k]))) * inv_sigma_[k];
  }
}

// The products use the gathered blocks (base_ holds rho on its diagonal, taken out here) and the
// identity entries of A, which SetMatrices checked (Factorize fails otherwise).
void RiccatiKkt::MultiplyHessian(const double* d, double* out) const {
  const int n = n_stages_;
  const double rho = regularization_;
  for (int k = 0; k <= n; ++k) {
    const Blocks& b = base_[k];
    const Eigen::Map<const Vec3> dx(d + state_[k]);
    Eigen::Map<Vec3> ox(out + state_[k]);
    if (k < n) {
      Vec5 v;
      v << dx, Eigen::Map<const Vec2>(d + input_[k]);
      const Vec5 r = b.h * v - rho * v;
      ox = r.head<3>();
      Eigen::Map<Vec2>(out + input_[k]) = r.tail<2>();
      if (k >= 1) {  // u_k with u_{k-1}: out_{u_k} += c u_{k-1}, out_{u_{k-1}} += c' u_k
        Eigen::Map<Vec2>(out + input_[k]) += b.c * Eigen::Map<const Vec2>(d + input_[k - 1]);
        Eigen::Map<Vec2>(out + input_[k - 1]) +=
            b.c.transpose() * Eigen::Map<const Vec2>(d + input_[k]);
      }
    } else {
      ox = b.h.topLeftCorner<3, 3>() * dx - rho * dx;
    }
    if (k >= 1) {
      const double ds = d[slack_[k]];
      out[slack_[k]] = (b.sigma - rho) * ds + b.hs.dot(dx);
      ox += b.hs * ds;
    }
  }
}

void RiccatiKkt::MultiplyEquality(const double* d, double* out) const {
  Eigen::Map<Vec3>(out + 0) = Eigen::Map<const Vec3>(d + state_[0]);
  for (int k = 0; k < n_stages_; ++k) {
    Eigen::Map<Vec3>(out + 3 * (k + 1)) = Eigen::Map<const Vec3>(d + state_[k + 1]) -
                                          a_[k] * Eigen::Map<const Vec3>(d + state_[k]) -
                                          b_[k] * Eigen::Map<const Vec2>(d + input_[k]);
  }
}

void RiccatiKkt::MultiplyEqualityTransposed(const double* lambda, double* out) const {
  const int n = n_stages_;
  for (int k = 0; k <= n; ++k) {
    Vec3 x = Eigen::Map<const Vec3>(lambda + 3 * k);
    if (k < n) {
      const Eigen::Map<const Vec3> next(lambda + 3 * (k + 1));
      x -= a_[k].transpose() * next;
      Eigen::Map<Vec2>(out + input_[k]) = -(b_[k].transpose() * next);
    }
    Eigen::Map<Vec3>(out + state_[k]) = x;
    if (k >= 1) out[slack_[k]] = 0.0;
  }
}

}  // namespace

std::unique_ptr<KktSystem> MakeRiccatiKkt(
    const TrackingProblem& problem, const std::vector<int>& h_rows, const std::vector<int>& h_cols,
    const std::vector<int>& a_rows, const std::vector<int>& a_cols, const std::vector<int>& g_rows,
    const std::vector<int>& g_cols, double regularization) {
  return std::make_unique<RiccatiKkt>(problem, h_rows, h_cols, a_rows, a_cols, g_rows, g_cols,
                                      regularization);
}

}  // namespace dtmr::mpc::internal
