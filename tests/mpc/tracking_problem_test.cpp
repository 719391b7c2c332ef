#include "mpc/tracking_problem.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "geometry/map.hpp"
#include "mpc/obstacle_halfplanes.hpp"

namespace dtmr::mpc {
namespace {

FailureModel AllFailures() {
  FailureTransform a{FailureTransform::Type::kSpeedSteeringLoss};
  a.gain = 0.4;
  FailureTransform b{FailureTransform::Type::kIce};
  b.spin_rate = -0.15;
  b.traction = 0.85;
  FailureTransform c{FailureTransform::Type::kWind};
  c.wind_x = 0.1;
  c.wind_y = -0.3;
  FailureTransform d{FailureTransform::Type::kSteeringLoss};
  d.fraction = 0.3;
  return FailureModel::Compose({a, b, c, d});
}

TEST(DiscreteStepTest, MatchesFineRk4Integration) {
  const FailureModel m = AllFailures();
  for (double w : {0.0, 1e-7, 0.3, -1.0, 1.0}) {
    const State x(0.3, -0.2, 2.9);
    const Input u(0.8, w);
    const State exact = m.Integrate(x, u, 0.1, 200);
    const State ours = DiscreteNext(m, x, u, 0.1);
    EXPECT_LT((exact - ours).cwiseAbs().maxCoeff(), 1e-12) << "omega " << w;
    EXPECT_LT((EvaluateDiscreteStep(m, x, u, 0.1, false).next - ours).norm(), 1e-15);
  }
}

TEST(DiscreteStepTest, DerivativesMatchFiniteDifferences) {
  const FailureModel m = AllFailures();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> th(-3.0, 3.0), v(0.0, 1.5), w(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const State x(0.1, 0.2, th(rng));
    const Input u(v(rng), trial % 5 == 0 ? 1e-9 : w(rng));
    const DiscreteStep d = EvaluateDiscreteStep(m, x, u, 0.1, true);
    const double eps = 1e-6;
    for (int j = 0; j < 3; ++j) {
      State xp = x, xm = x;
      Input up = u, um = u;
      if (j == 0) {
        xp[2] += eps, xm[2] -= eps;
      } else {
        up[j - 1] += eps, um[j - 1] -= eps;
      }
      const DiscreteStep p = EvaluateDiscreteStep(m, xp, up, 0.1, true);
      const DiscreteStep q = EvaluateDiscreteStep(m, xm, um, 0.1, true);
      const State fd = (p.next - q.next) / (2 * eps);
      EXPECT_LT((fd - d.jacobian.col(j)).cwiseAbs().maxCoeff(), 1e-8);
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d hd = (p.jacobian.row(i) - q.jacobian.row(i)).transpose() / (2 * eps);
        EXPECT_LT((hd - d.hessian[i].col(j)).cwiseAbs().maxCoeff(), 1e-7) << "component " << i;
      }
    }
    for (int i = 0; i < 3; ++i) EXPECT_LT((d.hessian[i] - d.hessian[i].transpose()).norm(), 1e-14);
  }
}

// The Lagrangian's curvature from one stage, in one product, equals the weighted sum of the three
// component Hessians (which the finite-difference test above checks).
TEST(DiscreteStepTest, WeightedHessianIsTheSumOfTheComponents) {
  const FailureModel m = AllFailures();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> th(-3.0, 3.0), v(0.0, 1.5), w(-1.0, 1.0), l(-50, 50);
  for (int trial = 0; trial < 200; ++trial) {
    const State x(0.1, 0.2, th(rng));
    const Input u(v(rng), trial % 7 == 0 ? 1e-9 : w(rng));
    const double weights[3] = {l(rng), l(rng), l(rng)};
    const DiscreteStep d = EvaluateDiscreteStep(m, x, u, 0.1, true);
    const Eigen::Matrix3d sum =
        weights[0] * d.hessian[0] + weights[1] * d.hessian[1] + weights[2] * d.hessian[2];
    const Eigen::Matrix3d one = WeightedStepHessian(m, x, u, 0.1, weights);
    EXPECT_LT((one - sum).cwiseAbs().maxCoeff(), 1e-12 * (1 + sum.cwiseAbs().maxCoeff()));
    EXPECT_LT((one - one.transpose()).cwiseAbs().maxCoeff(),
              1e-13 * (1 + sum.cwiseAbs().maxCoeff()));
  }
}

class ProblemTest : public ::testing::Test {
 protected:
  ProblemTest() : problem_(8, 0.1, Limits(), AllFailures(), Options(), 2) {
    for (int k = 0; k <= 8; ++k) {
      ReferenceSample r;
      r.x = 0.1 * k, r.y = 0.05 * k, r.theta = 0.3 + 0.01 * k, r.v = 0.9, r.omega = 0.1;
      if (k >= 6) {  // the path has ended: the last stages hold the goal, their heading free
        r.x = 0.6, r.y = 0.3, r.theta = 0.36, r.v = r.omega = 0.0;
        r.finished = true;
      }
      problem_.SetReference(k, r);
    }
    for (int k = 1; k <= 8; ++k) {
      problem_.SetHalfPlane(k, 0, HalfPlane{0.6, 0.8, 0.2});
      problem_.SetHalfPlane(k, 1, HalfPlane{-1.0, 0.0, -3.0});
    }
    problem_.SetInitialState(State(0.05, -0.02, 0.25));
    problem_.SetPreviousInput(Input(0.7, -0.2));
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> uni(-1, 1);
    z_.resize(problem_.num_variables());
    for (auto& v : z_) v = uni(rng);
  }
  static TrackingOptions Options() {
    TrackingOptions o;
    o.rd_v = 3.0;
    o.q_theta_at_goal = 0.3;  // unlike q_theta and q_terminal_theta, so a mix-up shows
    return o;
  }
  static RobotLimits Limits() {  // with acceleration limits: their rows are in every check
    RobotLimits l;
    l.a_max = 0.5;
    l.alpha_max = 2.0;
    return l;
  }
  TrackingProblem problem_;
  std::vector<double> z_;
};

TEST_F(ProblemTest, GradientMatchesFiniteDifferences) {
  std::vector<double> g(problem_.num_variables());
  problem_.ObjectiveGradient(z_.data(), g.data());
  for (int i = 0; i < problem_.num_variables(); ++i) {
    auto zp = z_, zm = z_;
    zp[i] += 1e-6, zm[i] -= 1e-6;
    const double fd = (problem_.Objective(zp.data()) - problem_.Objective(zm.data())) / 2e-6;
    EXPECT_NEAR(g[i], fd, 1e-4 * (1 + std::abs(fd))) << i;
  }
}

TEST_F(ProblemTest, JacobianAndHessianMatchFiniteDifferences) {
  const int n = problem_.num_variables();
  const int m = problem_.num_equalities() + problem_.num_inequalities();
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(m, n);
  std::vector<double> jv(problem_.jacobian_nonzeros());
  problem_.JacobianValues(z_.data(), jv.data());
  for (int e = 0; e < problem_.jacobian_nonzeros(); ++e) {
    jac(problem_.jacobian_rows()[e], problem_.jacobian_cols()[e]) += jv[e];
  }
  std::vector<double> cp(m), cm(m);
  for (int i = 0; i < n; ++i) {
    auto zp = z_, zm = z_;
    zp[i] += 1e-6, zm[i] -= 1e-6;
    problem_.Constraints(zp.data(), cp.data());
    problem_.Constraints(zm.data(), cm.data());
    for (int r = 0; r < m; ++r)
      EXPECT_NEAR(jac(r, i), (cp[r] - cm[r]) / 2e-6, 1e-6) << r << "," << i;
  }
  // Lagrangian Hessian against finite differences of the Lagrangian gradient.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> uni(-2, 2);
  std::vector<double> lambda(m);
  for (auto& l : lambda) l = uni(rng);
  const double sigma = 0.7;
  Eigen::MatrixXd hess = Eigen::MatrixXd::Zero(n, n);
  std::vector<double> hv(problem_.hessian_nonzeros());
  problem_.HessianValues(z_.data(), sigma, lambda.data(), hv.data());
  for (int e = 0; e < problem_.hessian_nonzeros(); ++e) {
    const int r = problem_.hessian_rows()[e], c = problem_.hessian_cols()[e];
    ASSERT_GE(r, c);
    hess(r, c) += hv[e];
    if (r != c) hess(c, r) += hv[e];
  }
  auto lagrangian_gradient = [&](const std::vector<double>& z) {
    Eigen::VectorXd g(n);
    problem_.ObjectiveGradient(z.data(), g.data());
    g *= sigma;
    std::vector<double> v(problem_.jacobian_nonzeros());
    problem_.JacobianValues(z.data(), v.data());
    for (int e = 0; e < problem_.jacobian_nonzeros(); ++e) {
      g[problem_.jacobian_cols()[e]] += lambda[problem_.jacobian_rows()[e]] * v[e];
    }
    return g;
  };
  for (int i = 0; i < n; ++i) {
    auto zp = z_, zm = z_;
    zp[i] += 1e-6, zm[i] -= 1e-6;
    const Eigen::VectorXd fd = (lagrangian_gradient(zp) - lagrangian_gradient(zm)) / 2e-6;
    EXPECT_LT((fd - hess.col(i)).cwiseAbs().maxCoeff(), 1e-5) << "column " << i;
  }
}

TEST_F(ProblemTest, HeadingsBeyondThePathsEndHaveTheirOwnWeightUnderADrift) {
  // The fixture's model drifts (its wind). At the reference with zero slacks the objective is
  // the input terms alone; a heading error d at stage k adds its stage's heading weight times
  // d^2.
  std::vector<double> z(problem_.num_variables(), 0.0);
  for (int k = 0; k <= 8; ++k) {
    const ReferenceSample& r = problem_.reference(k);
    const int xi = TrackingProblem::StateIndex(k);
    z[xi] = r.x, z[xi + 1] = r.y, z[xi + 2] = r.theta;
  }
  const double base = problem_.Objective(z.data());
  const TrackingOptions& o = problem_.options();
  for (const auto& [k, weight] : std::vector<std::pair<int, double>>{
           {3, o.q_theta}, {6, o.q_theta_at_goal}, {8, o.q_theta_at_goal}}) {
    auto zk = z;
    zk[TrackingProblem::StateIndex(k) + 2] += 0.5;
    EXPECT_NEAR(problem_.Objective(zk.data()) - base, weight * 0.25, 1e-12) << k;
    EXPECT_EQ(problem_.HeadingWeight(k), weight) << k;
  }
  // Only a model that drifts frees the heading there: without a drift the path's weights stay.
  EXPECT_TRUE(problem_.model().Drifts());
  FailureTransform ice{FailureTransform::Type::kIce};
  ice.spin_rate = -0.3;
  TrackingProblem still(8, 0.1, Limits(), FailureModel::Compose({ice}), Options(), 2);
  for (int k = 0; k <= 8; ++k) still.SetReference(k, problem_.reference(k));
  EXPECT_FALSE(still.model().Drifts());
  EXPECT_EQ(still.HeadingWeight(6), o.q_theta);
  EXPECT_EQ(still.HeadingWeight(8), o.q_terminal_theta);
}

TEST_F(ProblemTest, ConstraintsAndJacobianTogetherEqualsThemSeparately) {
  const int m = problem_.num_equalities() + problem_.num_inequalities();
  std::vector<double> c1(m), c2(m), j1(problem_.jacobian_nonzeros()), j2(j1.size());
  problem_.Constraints(z_.data(), c1.data());
  problem_.JacobianValues(z_.data(), j1.data());
  problem_.ConstraintsAndJacobian(z_.data(), c2.data(), j2.data());
  EXPECT_EQ(c1, c2);
  EXPECT_EQ(j1, j2);
}

TEST_F(ProblemTest, ConvexifiedHessianIsExactWhereBlocksArePsdAndPsdOtherwise) {
  const int n = problem_.num_variables(), nnz = problem_.hessian_nonzeros();
  auto dense = [&](const std::vector<double>& v) {
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
    for (int e = 0; e < nnz; ++e) {
      const int r = problem_.hessian_rows()[e], c = problem_.hessian_cols()[e];
      h(r, c) += v[e];
      if (r != c) h(c, r) += v[e];
    }
    return h;
  };
  for (double scale : {0.01, 100.0}) {
    std::vector<double> lambda(problem_.num_equalities());
    for (std::size_t i = 0; i < lambda.size(); ++i) lambda[i] = scale * std::sin(1.0 + i);
    std::vector<double> exact(nnz), convex(nnz);
    problem_.HessianValues(z_.data(), 1.0, lambda.data(), exact.data());
    problem_.ConvexifiedHessianValues(z_.data(), lambda.data(), 1e-9, convex.data());
    const Eigen::MatrixXd he = dense(exact), hc = dense(convex);
    if (scale < 1) {
      EXPECT_LT((he - hc).cwiseAbs().maxCoeff(), 1e-9);
    } else {
      EXPECT_GT((he - hc).cwiseAbs().maxCoeff(), 1e-3);
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(hc);
    EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-9) << "scale " << scale;
  }
}

TEST_F(ProblemTest, RolloutSatisfiesTheDynamicsAndFillFromInputsIsFeasible) {
  std::vector<Input> inputs(8, Input(0.8, 0.4));
  std::vector<double> z(problem_.num_variables());
  problem_.FillFromInputs(inputs, z.data());
  std::vector<double> c(problem_.num_equalities() + problem_.num_inequalities());
  problem_.Constraints(z.data(), c.data());
  for (int r = 0; r < problem_.num_equalities(); ++r) EXPECT_NEAR(c[r], 0.0, 1e-15);
  for (int r = problem_.num_equalities(); r < static_cast<int>(c.size()); ++r) {
    EXPECT_GE(c[r], -1e-15);
  }
}

TEST(ObstacleHalfPlanesTest, HalfPlanesSeparateTheParts) {
  const geometry::Map map = geometry::Map::Create({{-5, -5}, {5, -5}, {5, 5}, {-5, 5}},
                                                  {{{1, -1}, {2, -1}, {2, 1}, {1, 1}}});
  const double pad = 0.35;
  ObstacleHalfPlanes planes(map, pad);
  ASSERT_EQ(planes.num_pieces(), 5);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uni(-4.9, 4.9);
  for (int trial = 0; trial < 500; ++trial) {
    const double px = uni(rng), py = uni(rng);
    double dist;
    const HalfPlane h = planes.ForPiece(0, px, py, &dist);
    EXPECT_NEAR(std::hypot(h.nx, h.ny), 1.0, 1e-12);
    // Every vertex of the part is on the blocked side, at least `pad` from the boundary line.
    for (const auto& v : map.obstacle_parts()[0].polygon) {
      EXPECT_LE(h.nx * v.x + h.ny * v.y, h.lb - pad + 1e-12);
    }
    const bool inside = px >= 1 && px <= 2 && py >= -1 && py <= 1;
    if (inside) {
      EXPECT_LE(dist, 0.0);
    } else {
      EXPECT_NEAR(h.nx * px + h.ny * py - (h.lb - pad), dist, 1e-12);
    }
  }
  HalfPlane out[5];
  planes.Nearest(0.0, 0.0, 5, out);  // the block (distance 1) first, then the walls (5)
  EXPECT_NEAR(out[0].nx, -1.0, 1e-12);
  EXPECT_NEAR(out[0].lb, -1.0 + pad, 1e-12);
  for (int j = 1; j < 5; ++j)
    EXPECT_NEAR(out[j].lb - (out[j].nx * 0 + out[j].ny * 0), -5 + pad, 1e-12);
}

TEST(ObstacleHalfPlanesTest, NearestSelectsExactlyWhatAFullScanSelects) {
  // Nearest prunes convex parts by their bounding boxes; the selection (pieces, order, values)
  // must be that of ForPiece on every piece and a stable selection by distance.
  std::vector<geometry::Polygon2> blocks;
  for (int i = 0; i < 10; ++i) {
    const double x0 = -8.0 + 1.7 * i, y0 = i % 2 ? 0.4 : -2.6;
    blocks.push_back({{x0, y0}, {x0 + 1.0, y0}, {x0 + 1.0, y0 + 2.2}, {x0 + 0.3, y0 + 2.5}});
  }
  blocks.push_back({{-3, 3.5}, {-2, 3.5}, {-2, 4.5}, {-3, 4.5}});  // a duplicate distance pattern
  blocks.push_back({{2, 3.5}, {3, 3.5}, {3, 4.5}, {2, 4.5}});
  const geometry::Map map =
      geometry::Map::Create({{-10, -5}, {10, -5}, {10, 5}, {0, 6}, {-10, 5}}, blocks);
  ObstacleHalfPlanes planes(map, 0.35);
  const int m = planes.num_pieces();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(-11, 11), uy(-6, 7);
  std::vector<HalfPlane> got(m), want(m);
  std::vector<double> d(m);
  for (int trial = 0; trial < 4000; ++trial) {
    // Random points, points on the symmetry axis (ties) and points on a vertex.
    double px = ux(rng), py = uy(rng);
    if (trial % 7 == 0) px = 0.0, py = 4.0;
    if (trial % 11 == 0) px = blocks[trial % 10][1].x, py = blocks[trial % 10][1].y;
    const int count = 1 + trial % 6;
    for (int i = 0; i < m; ++i) want[i] = planes.ForPiece(i, px, py, &d[i]);
    std::vector<int> order(m);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return d[a] < d[b]; });
    planes.Nearest(px, py, count, got.data());
    for (int j = 0; j < count; ++j) {
      const HalfPlane& w = want[order[j]];
      EXPECT_EQ(got[j].nx, w.nx) << trial << " " << j;
      EXPECT_EQ(got[j].ny, w.ny) << trial << " " << j;
      EXPECT_EQ(got[j].lb, w.lb) << trial << " " << j;
    }
  }
}

TEST(TrackingOptionsTest, RejectsBadWeights) {
  TrackingOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.r_v = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("r_v"), std::string::npos);
  o = TrackingOptions{};
  o.q_pos = -1;
  EXPECT_FALSE(o.IsValid(&why));
  o = TrackingOptions{};
  o.max_obstacles = -1;
  EXPECT_FALSE(o.IsValid(&why));
  o = TrackingOptions{};
  o.q_theta_at_goal = 0;  // > 0 keeps the Hessian definite
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("q_theta_at_goal"), std::string::npos);
}

}  // namespace
}  // namespace dtmr::mpc
