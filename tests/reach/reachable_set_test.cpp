#include "reach/reachable_set.hpp"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>

#include "geometry/fcl_bridge.hpp"
#include "reach/prefilter.hpp"

namespace dtmr::reach {
namespace {

using geometry::Point2;
using geometry::Polygon2;

struct Arc {
  double x, y, theta, v, omega;
  Point2 At(double tau) const {
    if (std::abs(omega) < 1e-9)
      return {x + v * tau * std::cos(theta), y + v * tau * std::sin(theta)};
    const double r = v / omega;
    return {x + r * (std::sin(theta + omega * tau) - std::sin(theta)),
            y - r * (std::cos(theta + omega * tau) - std::cos(theta))};
  }
};

bool InAnyPiece(const ReachableSet& set, const Point2& p) {
  for (const auto& piece : set.pieces()) {
    if (geometry::ClosedContains(piece.hull, geometry::ToExact(p))) return true;
  }
  return false;
}

// Points of the footprint along the true path, including the arcs between samples, lie in the
// exact reachable set built from a prediction within sigma of the samples.
RC_GTEST_PROP(ReachableSetProperty, ContainsFootprintAlongArcs, ()) {
  const double v_max = *rc::gen::inRange(1, 30) / 10.0;
  const double w_max = *rc::gen::inRange(1, 30) / 10.0;
  const double dt = *rc::gen::inRange(1, 5) / 10.0;
  const double radius = *rc::gen::inRange(5, 50) / 100.0;
  const int n = *rc::gen::inRange(2, 12);
  auto unit = [] { return *rc::gen::inRange(0, 1000001) / 1e6; };
  std::vector<Arc> arcs;
  double x = 0, y = 0, th = unit() * 6.28;
  std::vector<Point2> truth;
  for (int k = 0; k < n; ++k) {
    Arc a{x, y, th, unit() * v_max, (2 * unit() - 1) * w_max};
    arcs.push_back(a);
    truth.push_back({x, y});
    const Point2 e = a.At(dt);
    x = e.x;
    y = e.y;
    th += a.omega * dt;
  }
  truth.push_back({x, y});
  std::vector<double> sx, sy;
  std::vector<Point2> prediction;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    sx.push_back(unit() * 0.5);
    sy.push_back(unit() * 0.5);
    prediction.push_back({truth[k].x + (2 * unit() - 1) * sx.back() * 0.999,
                          truth[k].y + (2 * unit() - 1) * sy.back() * 0.999});
  }
  const auto set = ReachableSet::Build(prediction, sx, sy, radius, ChordMargin(dt, v_max, w_max));
  RC_ASSERT(set.pieces().size() == static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    for (int s = 0; s < 8; ++s) {
      const Point2 c = arcs[k].At(unit() * dt);
      const double phi = unit() * 6.283185307179586, rho = unit() * radius * 0.999;
      const Point2 p{c.x + rho * std::cos(phi), c.y + rho * std::sin(phi)};
      RC_ASSERT(InAnyPiece(set, p));
    }
  }
}

// The worst case of the margin: a full-speed, full-turn arc whose chord is axis-aligned bulges
// away from the chord by almost dt^2 v w / 8; the footprint at the bulge is covered only thanks to
// the chord margin (without it the same point is outside, which shows the test can fail).
RC_GTEST_PROP(ReachableSetProperty, WorstCaseArcNeedsTheChordMargin, ()) {
  const double v = *rc::gen::inRange(5, 30) / 10.0;
  const double w = *rc::gen::inRange(5, 30) / 10.0 * (*rc::gen::arbitrary<bool>() ? 1 : -1);
  const double dt = *rc::gen::inRange(2, 6) / 10.0;
  const double radius = *rc::gen::inRange(5, 50) / 100.0;
  const Arc arc{0, 0, -w * dt / 2, v, w};
  const Point2 end = arc.At(dt);
  const Point2 mid = arc.At(dt / 2);
  const Point2 p{mid.x, mid.y + (mid.y < end.y ? -radius : radius)};
  const std::vector<double> zero{0, 0};
  const auto with =
      ReachableSet::Build({{0, 0}, end}, zero, zero, radius, ChordMargin(dt, v, std::abs(w)));
  RC_ASSERT(InAnyPiece(with, p));
  const auto without = ReachableSet::Build({{0, 0}, end}, zero, zero, radius, FT(0));
  RC_ASSERT(!InAnyPiece(without, p));
}

// LambdaOf is exact: a point of the piece gets a lambda whose box holds it; points of the
// inflated bounding box outside the hull get none.
RC_GTEST_PROP(ReachableSetProperty, LambdaWitnessesMembership, ()) {
  auto coord = [] { return *rc::gen::inRange(-5000, 5000) / 1000.0; };
  auto width = [] { return *rc::gen::inRange(0, 1000) / 1000.0; };
  const std::vector<Point2> pred{{coord(), coord()}, {coord(), coord()}};
  const std::vector<double> sx{width(), width()}, sy{width(), width()};
  const auto set = ReachableSet::Build(pred, sx, sy, 0.1, ChordMargin(0.1, 1, 1));
  const auto& piece = set.pieces()[0];
  for (int i = 0; i < 20; ++i) {
    const double u = *rc::gen::inRange(0, 1001) / 1000.0, v = *rc::gen::inRange(0, 1001) / 1000.0;
    const double x = CGAL::to_double(piece.xmin) * (1 - u) + CGAL::to_double(piece.xmax) * u;
    const double y = CGAL::to_double(piece.ymin) * (1 - v) + CGAL::to_double(piece.ymax) * v;
    const ExactPoint q(x, y);
    const auto lambda = set.LambdaOf(0, q);
    RC_ASSERT(lambda.has_value() == geometry::ClosedContains(piece.hull, q));
    if (lambda) {
      const auto& b0 = set.boxes()[0];
      const auto& b1 = set.boxes()[1];
      const FT l = *lambda;
      const FT cx = (1 - l) * b0.center.x() + l * b1.center.x();
      const FT cy = (1 - l) * b0.center.y() + l * b1.center.y();
      RC_ASSERT(CGAL::abs(q.x() - cx) <= (1 - l) * b0.half_x + l * b1.half_x);
      RC_ASSERT(CGAL::abs(q.y() - cy) <= (1 - l) * b0.half_y + l * b1.half_y);
    }
  }
}

geometry::Map BigMap(std::vector<Polygon2> obstacles) {
  return geometry::Map::Create({{-100, -100}, {100, -100}, {100, 100}, {-100, 100}},
                               std::move(obstacles));
}

TEST(ReachableSet, TouchingIsACollisionAndTheNextDoubleIsNot) {
  // Box 1 spans [0.5, 1.5] x [-0.5, 0.5]; an obstacle with a corner at (1.5, 0.5) touches it.
  const std::vector<Point2> pred{{0, 0}, {1, 0}};
  const std::vector<double> zero{0, 0};
  const auto set = ReachableSet::Build(pred, zero, zero, 0.5, FT(0));
  const ExactFreeSpace touching(BigMap({{{1.5, 0.5}, {3, 0.5}, {3, 3}, {1.5, 3}}}));
  const auto r = CheckReachableSet(set, touching);
  EXPECT_EQ(r.verdict, Verdict::kUnsafe) << r.summary;
  ASSERT_TRUE(r.collision);
  EXPECT_EQ(r.collision->point, ExactPoint(1.5, 0.5));
  const double x = std::nextafter(1.5, 2.0);
  const ExactFreeSpace apart(BigMap({{{x, 0.5}, {3, 0.5}, {3, 3}, {x, 3}}}));
  EXPECT_EQ(CheckReachableSet(set, apart).verdict, Verdict::kSafe);
  // Edge contact along a whole side is a collision too.
  const ExactFreeSpace edge(BigMap({{{-0.5, 0.5}, {1.5, 0.5}, {1.5, 2}, {-0.5, 2}}}));
  EXPECT_EQ(CheckReachableSet(set, edge).verdict, Verdict::kUnsafe);
}

TEST(ReachableSet, DiagonalPieceIsTheHullNotTheBoxes) {
  // The hull of two diagonal boxes covers the corridor between them.
  const std::vector<Point2> pred{{0, 0}, {4, 4}};
  const std::vector<double> zero{0, 0};
  const auto set = ReachableSet::Build(pred, zero, zero, 0.5, FT(0));
  ASSERT_EQ(set.pieces().size(), 1u);
  EXPECT_EQ(set.pieces()[0].hull.size(), 6u);
  EXPECT_TRUE(geometry::ClosedContains(set.pieces()[0].hull, ExactPoint(2, 2)));
  const ExactFreeSpace obstacle(BigMap({{{1.9, 1.9}, {2.1, 1.9}, {2.1, 2.1}, {1.9, 2.1}}}));
  const auto r = CheckReachableSet(set, obstacle);
  EXPECT_EQ(r.verdict, Verdict::kUnsafe);
  ASSERT_TRUE(r.collision);
  const auto lambda = set.LambdaOf(0, r.collision->point);
  ASSERT_TRUE(lambda);
  EXPECT_TRUE(*lambda >= 0 && *lambda <= 1);
  EXPECT_FALSE(set.LambdaOf(0, ExactPoint(4, 0)));
}

TEST(ReachableSet, LeavingTheWorkspaceIsUnsafeAlsoForANonConvexWorkspace) {
  // L-shaped workspace: the corner region (2..4, 2..4) is outside.
  const auto map = geometry::Map::Create({{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}}, {});
  const ExactFreeSpace free_space(map);
  EXPECT_FALSE(free_space.workspace_convex());
  const std::vector<double> s{0.1, 0.1};
  // Inside the lower arm.
  EXPECT_EQ(
      CheckReachableSet(ReachableSet::Build({{0.5, 1}, {3.5, 1}}, s, s, 0.3, FT(0)), free_space)
          .verdict,
      Verdict::kSafe);
  // Cuts the notch: both end boxes inside, the hull's middle outside.
  const auto cut = CheckReachableSet(
      ReachableSet::Build({{3.2, 1.2}, {1.2, 3.2}}, s, s, 0.3, FT(0)), free_space);
  EXPECT_EQ(cut.verdict, Verdict::kUnsafe);
  ASSERT_TRUE(cut.collision);
  EXPECT_EQ(cut.collision->part, -1);
}

TEST(ReachableSet, RejectsBadInput) {
  const std::vector<double> s{0.1, 0.1};
  EXPECT_THROW(ReachableSet::Build({{0, 0}}, {0.1}, {0.1}, 0.3, FT(0)), std::invalid_argument);
  EXPECT_THROW(ReachableSet::Build({{0, 0}, {1, 1}}, {0.1}, s, 0.3, FT(0)), std::invalid_argument);
  EXPECT_THROW(ReachableSet::Build({{0, 0}, {NAN, 1}}, s, s, 0.3, FT(0)), std::invalid_argument);
  EXPECT_THROW(ReachableSet::Build({{0, 0}, {1, 1}}, {-1, 0}, s, 0.3, FT(0)),
               std::invalid_argument);
  EXPECT_THROW(ChordMargin(0, 1, 1), std::invalid_argument);
}

TEST(ReachableSet, ChordMarginIsExact) {
  EXPECT_EQ(ChordMargin(0.5, 2, 1), FT(0.0625));
  EXPECT_EQ(ChordMargin(0.1, 1.5, 1) * FT(8), FT(0.1) * FT(0.1) * FT(1.5));
}

// The floating-point pre-filter never contradicts the exact verdict of a piece.
RC_GTEST_PROP(PreFilterProperty, NeverContradictsTheExactTest, ()) {
  std::vector<Polygon2> obstacles;
  const int m = *rc::gen::inRange(1, 6);
  auto coord = [](int lo, int hi) { return *rc::gen::inRange(lo * 1000, hi * 1000) / 1000.0; };
  for (int i = 0; i < m; ++i) {
    const double x = coord(-8, 8), y = coord(-8, 8), w = coord(0, 2) + 0.01, h = coord(0, 2) + 0.01;
    obstacles.push_back({{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}});
  }
  const auto map = BigMap(obstacles);
  const ExactFreeSpace free_space(map);
  const geometry::FclObstacleSet fcl(map);
  std::vector<Point2> pred;
  std::vector<double> sx, sy;
  for (int k = 0; k < 10; ++k) {
    pred.push_back({coord(-9, 9), coord(-9, 9)});
    sx.push_back(coord(0, 1));
    sy.push_back(coord(0, 1));
  }
  const double radius = 0.3;
  const FT margin = ChordMargin(0.1, 1.5, 1.0);
  const auto classes = PreFilterPieces(fcl, pred, sx, sy, radius + CGAL::to_double(margin));
  for (std::size_t k = 0; k + 1 < pred.size(); ++k) {
    const auto one = ReachableSet::Build({pred[k], pred[k + 1]}, {sx[k], sx[k + 1]},
                                         {sy[k], sy[k + 1]}, radius, margin);
    const Verdict exact = CheckReachableSet(one, free_space).verdict;
    if (classes[k] == PreFilterClass::kClearlyFar) RC_ASSERT(exact == Verdict::kSafe);
    if (classes[k] == PreFilterClass::kClearlyHitting) RC_ASSERT(exact == Verdict::kUnsafe);
  }
}

}  // namespace
}  // namespace dtmr::reach
