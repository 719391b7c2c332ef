#include "mpc/interior_point_qp.hpp"

#include <random>

#include <gtest/gtest.h>
#include <Eigen/LU>

#include "common/testing/allocation_counter.hpp"
#include "mpc/nlp_solver.hpp"
#include "mpc/riccati_kkt.hpp"
#include "mpc/tracking_problem.hpp"

namespace dtmr::mpc::internal {
namespace {

TEST(InteriorPointQpTest, BoundActiveOneDimensional) {
  // min (d - 1)^2 s.t. d <= 0.5: d = 0.5, z_u = 1.
  InteriorPointQp qp(1, {0}, {0}, 0, {}, {}, 0, {}, {}, {false}, {true});
  const double hv = 2.0, g = -2.0, u = 0.5;
  ASSERT_EQ(qp.Solve(&hv, &g, nullptr, nullptr, nullptr, nullptr, nullptr, &u), QpStatus::kSolved);
  EXPECT_NEAR(qp.primal()[0], 0.5, 1e-8);
  EXPECT_NEAR(qp.upper_multipliers()[0], 1.0, 1e-7);
}

TEST(InteriorPointQpTest, RandomQpsSatisfyKkt) {
  std::mt19937 rng(11);
  std::normal_distribution<double> nd;
  const int n = 12, me = 4, mi = 6;
  // Dense patterns (lower triangle for H).
  std::vector<int> hr, hc, ar, ac, gr, gc;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) hr.push_back(i), hc.push_back(j);
  }
  for (int i = 0; i < me; ++i) {
    for (int j = 0; j < n; ++j) ar.push_back(i), ac.push_back(j);
  }
  for (int i = 0; i < mi; ++i) {
    for (int j = 0; j < n; ++j) gr.push_back(i), gc.push_back(j);
  }
  std::vector<bool> has_l(n), has_u(n);
  for (int i = 0; i < n; ++i) has_l[i] = i % 2 == 0, has_u[i] = i % 3 == 0;
  InteriorPointQp qp(n, hr, hc, me, ar, ac, mi, gr, gc, has_l, has_u);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd m = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return nd(rng); });
    Eigen::MatrixXd h = m * m.transpose() / n;
    if (trial % 2) h.topLeftCorner(3, 3).setZero();  // only semidefinite
    Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(me, n, [&] { return nd(rng); });
    Eigen::MatrixXd gm = Eigen::MatrixXd::NullaryExpr(mi, n, [&] { return nd(rng); });
    Eigen::VectorXd g = Eigen::VectorXd::NullaryExpr(n, [&] { return nd(rng); });
    // A feasible point d0 inside the box makes the QP feasible.
    Eigen::VectorXd d0 = 0.1 * Eigen::VectorXd::NullaryExpr(n, [&] { return nd(rng); });
    Eigen::VectorXd b = a * d0, hv_in = gm * d0 - Eigen::VectorXd::Constant(mi, 0.2);
    Eigen::VectorXd l = d0 - Eigen::VectorXd::Constant(n, 0.5),
                    u = d0 + Eigen::VectorXd::Constant(n, 0.5);
    std::vector<double> hv, av, gv;
    for (std::size_t e = 0; e < hr.size(); ++e) hv.push_back(h(hr[e], hc[e]));
    for (std::size_t e = 0; e < ar.size(); ++e) av.push_back(a(ar[e], ac[e]));
    for (std::size_t e = 0; e < gr.size(); ++e) gv.push_back(gm(gr[e], gc[e]));
    ASSERT_EQ(qp.Solve(hv.data(), g.data(), av.data(), b.data(), gv.data(), hv_in.data(), l.data(),
                       u.data()),
              QpStatus::kSolved);
    const Eigen::VectorXd& d = qp.primal();
    const Eigen::VectorXd r = h * d + g - a.transpose() * qp.lambda() -
                              gm.transpose() * qp.inequality_multipliers() -
                              qp.lower_multipliers() + qp.upper_multipliers();
    EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT((a * d - b).cwiseAbs().maxCoeff(), 1e-8);
    const Eigen::VectorXd slack = gm * d - hv_in;
    EXPECT_GT(slack.minCoeff(), -1e-8);
    EXPECT_LT(slack.cwiseProduct(qp.inequality_multipliers()).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_GE(qp.inequality_multipliers().minCoeff(), 0.0);
    for (int i = 0; i < n; ++i) {
      if (has_l[i]) {
        EXPECT_GE(d[i], l[i] - 1e-8);
      } else {
        EXPECT_EQ(qp.lower_multipliers()[i], 0.0);
      }
      if (has_u[i]) {
        EXPECT_LE(d[i], u[i] + 1e-8);
      }
    }
    EXPECT_LT(qp.iterations(), 40);
  }
}

TEST(InteriorPointQpTest, IterationCapIsReported) {
  QpOptions o;
  o.max_iterations = 1;
  InteriorPointQp qp(2, {0, 1}, {0, 1}, 0, {}, {}, 1, {0, 0}, {0, 1}, {true, true}, {false, false},
                     o);
  const double hv[] = {1, 1}, g[] = {-3, -3}, gv[] = {-1, -1}, h[] = {-2}, l[] = {0, 0};
  EXPECT_EQ(qp.Solve(hv, g, nullptr, nullptr, gv, h, l, nullptr), QpStatus::kMaxIterations);
}

TEST(InteriorPointQpTest, WarmStartOnANearbyQpGivesTheSameSolutionInFewerIterations) {
  // min 1/2 |x - c|^2 s.t. x0 + x1 >= 1, x >= 0. As in the SQP, the second QP is written in the
  // step d = x - x1 from the first solution x1 (so d = 0 is where the warm duals belong), and c
  // has moved slightly.
  auto make = [] {
    return InteriorPointQp(2, {0, 1}, {0, 1}, 0, {}, {}, 1, {0, 0}, {0, 1}, {true, true},
                           {false, false});
  };
  InteriorPointQp warm = make(), cold = make();
  const double hv[] = {1, 1}, gv[] = {1, 1};
  const double g1[] = {-0.2, -0.3}, h1[] = {1}, l1[] = {0, 0};
  ASSERT_EQ(warm.Solve(hv, g1, nullptr, nullptr, gv, h1, l1, nullptr), QpStatus::kSolved);
  const Eigen::Vector2d x1 = warm.primal();
  const Eigen::Vector2d c2(0.2001, 0.2999);
  const Eigen::Vector2d g2 = x1 - c2;
  const double h2[] = {1 - x1.sum()}, l2[] = {-x1[0], -x1[1]};
  warm.set_warm_start(true);
  ASSERT_EQ(warm.Solve(hv, g2.data(), nullptr, nullptr, gv, h2, l2, nullptr), QpStatus::kSolved);
  ASSERT_EQ(cold.Solve(hv, g2.data(), nullptr, nullptr, gv, h2, l2, nullptr), QpStatus::kSolved);
  EXPECT_LT((warm.primal() - cold.primal()).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_NEAR(x1[0] + warm.primal()[0], 0.4501, 1e-8);  // projection of c2 onto x0 + x1 = 1
  EXPECT_LT(warm.iterations(), cold.iterations());
  // An iteration limit is honoured and reported.
  cold.set_iteration_limit(2);
  EXPECT_EQ(cold.Solve(hv, g1, nullptr, nullptr, gv, h1, l1, nullptr), QpStatus::kMaxIterations);
}

// A tracking problem with obstacle rows, both acceleration limits and a previous input, and a
// point z with multipliers, for the KKT systems below.
struct TrackingQpCase {
  TrackingProblem problem;
  std::vector<double> z, lambda;
  // lb_shift moves the half-planes' offsets (uniform in [-1, 1] + lb_shift) away from the path.
  explicit TrackingQpCase(int n, double lb_shift = 0.0)
      : problem(n, 0.1, Limits(), FailureModel::Compose({Loss()}), TrackingOptions{}, 3) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> uni(-1, 1);
    for (int k = 0; k <= n; ++k) {
      ReferenceSample r;
      r.x = 0.1 * k, r.y = 0.02 * k, r.theta = 0.2, r.v = 1.0, r.omega = 0.1;
      problem.SetReference(k, r);
    }
    for (int k = 1; k <= n; ++k) {
      for (int j = 0; j < 3; ++j) {
        const double a = uni(rng) * M_PI;
        problem.SetHalfPlane(k, j, HalfPlane{std::cos(a), std::sin(a), uni(rng) + lb_shift});
      }
    }
    problem.SetInitialState(State(0.0, 0.1, 0.2));
    problem.SetPreviousInput(Input(0.5, 0.1));
    z.resize(problem.num_variables());
    for (double& v : z) v = uni(rng);
    lambda.resize(problem.num_equalities());
    for (double& l : lambda) l = 5.0 * uni(rng);
  }
  // The Jacobian at z split into the equality and the inequality pattern (rows from 0).
  struct Split {
    std::vector<int> ar, ac;
    std::vector<double> av;
    std::vector<int> gr, gc;
    std::vector<double> gv;
  };
  Split SplitJacobian() const {
    std::vector<double> jv(problem.jacobian_nonzeros());
    problem.JacobianValues(z.data(), jv.data());
    const int me = problem.num_equalities();
    Split s;
    for (int e = 0; e < problem.jacobian_nonzeros(); ++e) {
      const int r = problem.jacobian_rows()[e];
      (r < me ? s.ar : s.gr).push_back(r < me ? r : r - me);
      (r < me ? s.ac : s.gc).push_back(problem.jacobian_cols()[e]);
      (r < me ? s.av : s.gv).push_back(jv[e]);
    }
    return s;
  }
  static RobotLimits Limits() {
    RobotLimits l;
    l.a_max = 1.0;
    l.alpha_max = 2.0;
    return l;
  }
  static FailureTransform Loss() {
    FailureTransform t{FailureTransform::Type::kSpeedSteeringLoss};
    t.gain = 0.3;
    return t;
  }
};

TEST(RiccatiKktTest, SolvesTheSameNewtonSystemsAsSparseLdl) {
  // The condensed Newton system of the SQP's QP at a random point with random positive weights:
  // the Riccati recursion and SuiteSparse LDL give the same solution, which satisfies the
  // (unregularised) system.
  TrackingQpCase c(12);
  const TrackingProblem& p = c.problem;
  const int n = p.num_variables(), me = p.num_equalities(), mi = p.num_inequalities();
  std::vector<double> hv(p.hessian_nonzeros());
  p.ConvexifiedHessianValues(c.z.data(), c.lambda.data(), 1e-6, hv.data());
  const auto& [ar, ac, av, gr, gc, gv] = c.SplitJacobian();
  const double rho = 1e-9;
  auto riccati = MakeRiccatiKkt(p, p.hessian_rows(), p.hessian_cols(), ar, ac, gr, gc, rho);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> uni(-1, 1), decades(-6, 6);
  Eigen::VectorXd w_rows(mi), w_diag(n);
  for (int trial = 0; trial < 5; ++trial) {
    for (int r = 0; r < mi; ++r) w_rows[r] = std::pow(10.0, decades(rng));
    for (int i = 0; i < n; ++i) w_diag[i] = trial % 2 ? std::pow(10.0, decades(rng)) : 0.0;
    Eigen::VectorXd rhs(n + me);
    for (int i = 0; i < n + me; ++i) rhs[i] = uni(rng);
    riccati->SetMatrices(hv.data(), av.data(), gv.data());
    ASSERT_TRUE(riccati->Factorize(w_rows.data(), w_diag.data(), 0.0));
    Eigen::VectorXd x = rhs;
    riccati->Solve(x.data());
    // The residual of the system with the true matrices (delta = 0, rho on the primal).
    Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n + me, n + me);
    for (int e = 0; e < p.hessian_nonzeros(); ++e) {
      const int r = p.hessian_rows()[e], col = p.hessian_cols()[e];
      k(r, col) += hv[e];
      if (r != col) k(col, r) += hv[e];
    }
    for (std::size_t e = 0; e < ar.size(); ++e) {
      k(n + ar[e], ac[e]) += av[e];
      k(ac[e], n + ar[e]) += av[e];
    }
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(mi, n);
    for (std::size_t e = 0; e < gr.size(); ++e) g(gr[e], gc[e]) += gv[e];
    k.topLeftCorner(n, n) += g.transpose() * w_rows.asDiagonal() * g;
    k.topLeftCorner(n, n).diagonal() += w_diag + Eigen::VectorXd::Constant(n, rho);
    const Eigen::VectorXd residual = k * x - rhs;
    EXPECT_LT(residual.cwiseAbs().maxCoeff(),
              1e-8 * (1 + k.cwiseAbs().maxCoeff() * x.cwiseAbs().maxCoeff()))
        << "trial " << trial;
    // Against the dense solution of the same matrix.
    const Eigen::VectorXd dense = k.lu().solve(rhs);
    EXPECT_LT((dense - x).cwiseAbs().maxCoeff(), 1e-6 * (1 + dense.cwiseAbs().maxCoeff()))
        << "trial " << trial;
    // The products of the residuals: H d, A d, A' lambda with the true matrices.
    const Eigen::VectorXd d = rhs.head(n), lambda = rhs.tail(me);
    Eigen::VectorXd hd(n), ad(me), atl(n);
    riccati->MultiplyHessian(d.data(), hd.data());
    riccati->MultiplyEquality(d.data(), ad.data());
    riccati->MultiplyEqualityTransposed(lambda.data(), atl.data());
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n), a = Eigen::MatrixXd::Zero(me, n);
    for (int e = 0; e < p.hessian_nonzeros(); ++e) {
      const int r = p.hessian_rows()[e], col = p.hessian_cols()[e];
      h(r, col) += hv[e];
      if (r != col) h(col, r) += hv[e];
    }
    for (std::size_t e = 0; e < ar.size(); ++e) a(ar[e], ac[e]) += av[e];
    EXPECT_LT((hd - h * d).cwiseAbs().maxCoeff(), 1e-12 * (1 + h.cwiseAbs().maxCoeff()));
    EXPECT_LT((ad - a * d).cwiseAbs().maxCoeff(), 1e-12 * (1 + a.cwiseAbs().maxCoeff()));
    EXPECT_LT((atl - a.transpose() * lambda).cwiseAbs().maxCoeff(),
              1e-12 * (1 + a.cwiseAbs().maxCoeff()));
  }
}

TEST(RiccatiKktTest, SqpGivesTheSameSolutionWithEitherKktSystem) {
  TrackingQpCase c(30, -1.5);
  NlpSolution first, second;
  for (auto [kkt, s] : {std::pair{SqpOptions::Kkt::kRiccati, &first},
                        std::pair{SqpOptions::Kkt::kSparseLdl, &second}}) {
    SqpOptions o;
    o.kkt = kkt;
    o.max_iterations = 50;
    o.tolerance = 1e-9;
    auto solver = MakeSqpSolver(c.problem, o);
    s->Resize(c.problem);
    c.problem.FillFromInputs(std::vector<Input>(30, Input(0.5, 0.1)), s->z.data());
    const NlpResult r = solver->Solve(c.problem, s);
    EXPECT_EQ(r.status, NlpStatus::kConverged) << r.iterations << " " << r.message;
  }
  EXPECT_GT(first.lambda_in.maxCoeff(), 1e-3);  // some obstacle or rate row is active
  EXPECT_LT((first.z - second.z).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((first.lambda_eq - second.lambda_eq).cwiseAbs().maxCoeff(),
            1e-6 * (1 + second.lambda_eq.cwiseAbs().maxCoeff()));
}

TEST(RiccatiKktTest, RejectsAPatternOutsideTheStageStructure) {
  TrackingQpCase c(5);
  const TrackingProblem& p = c.problem;
  // A Hessian entry between x_1 and x_3.
  const auto s = c.SplitJacobian();
  std::vector<int> hr = p.hessian_rows(), hc = p.hessian_cols();
  EXPECT_NO_THROW(MakeRiccatiKkt(p, hr, hc, s.ar, s.ac, s.gr, s.gc, 1e-9));
  hr.push_back(TrackingProblem::StateIndex(3));
  hc.push_back(TrackingProblem::StateIndex(1));
  EXPECT_THROW(MakeRiccatiKkt(p, hr, hc, s.ar, s.ac, s.gr, s.gc, 1e-9), std::invalid_argument);
  // An inequality row on the states of two stages.
  std::vector<int> gr = s.gr, gc = s.gc;
  gr.push_back(0);
  gc.push_back(TrackingProblem::StateIndex(4));
  EXPECT_THROW(MakeRiccatiKkt(p, p.hessian_rows(), p.hessian_cols(), s.ar, s.ac, gr, gc, 1e-9),
               std::invalid_argument);
  // A dynamics row without its identity entry.
  std::vector<int> ar(s.ar.begin() + 1, s.ar.end()), ac(s.ac.begin() + 1, s.ac.end());
  EXPECT_THROW(MakeRiccatiKkt(p, p.hessian_rows(), p.hessian_cols(), ar, ac, s.gr, s.gc, 1e-9),
               std::invalid_argument);
}

TEST(InteriorPointQpTest, SqpSolveAllocatesNothing) {
  // A full SQP solve (its QPs, evaluations and line search) on an N = 50 problem.
  TrackingProblem p(50, 0.1, RobotLimits{}, FailureModel{}, TrackingOptions{}, 3);
  for (int k = 0; k <= 50; ++k) {
    ReferenceSample r;
    r.x = 0.1 * k, r.v = 1.0;
    p.SetReference(k, r);
  }
  for (int k = 1; k <= 50; ++k) {
    p.SetHalfPlane(k, 0, HalfPlane{0.0, -1.0, -0.3});    // y <= 0.3 ...
    p.SetHalfPlane(k, 1, HalfPlane{0.0, 1.0, -2.0});     // y >= -2
    p.SetHalfPlane(k, 2, HalfPlane{-1.0, 0.0, -100.0});  // far
  }
  p.SetInitialState(State(0.0, 0.5, 0.0));  // ... violated at the start: slacks are used
  SqpOptions o;
  auto solver = MakeSqpSolver(p, o);
  NlpSolution s;
  s.Resize(p);
  std::vector<Input> inputs(50, Input(1.0, 0.0));
  p.FillFromInputs(inputs, s.z.data());
  const long before = test_support::HeapAllocations();
  const NlpResult r = solver->Solve(p, &s);
  const long after = test_support::HeapAllocations();
  EXPECT_NE(r.status, NlpStatus::kFailed);
  EXPECT_GT(r.inner_iterations, 0);
  EXPECT_EQ(after - before, 0);
  // The counter does see allocations.
  const std::vector<double> probe(8);
  EXPECT_GT(test_support::HeapAllocations(), after);
}

}  // namespace
}  // namespace dtmr::mpc::internal
