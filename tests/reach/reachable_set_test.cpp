#include "reach/reachable_set.hpp"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>

#include "geometry/chord_margin.hpp"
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

Footprint Square(double radius, const mpq_class& margin = 0) {
  return Footprint(radius, margin, {FootprintShape::kSquare});
}

Footprint Disc(double radius, const mpq_class& margin = 0, int sides = 16) {
  return Footprint(radius, margin, {FootprintShape::kDisc, sides});
}

ReachableSet Axes(const std::vector<Point2>& pred, const std::vector<double>& sx,
                  const std::vector<double>& sy, const Footprint& f) {
  return ReachableSet::Build(pred, sx, sy, TubeFrame::kAxes, f);
}

bool InAnyPiece(const ReachableSet& set, const Point2& p) {
  for (const auto& piece : set.pieces()) {
    if (geometry::ClosedContains(piece.hull, geometry::ToExact(p))) return true;
  }
  return false;
}

// A random unicycle path of n arcs of length dt and its sample points.
struct Path {
  std::vector<Arc> arcs;
  std::vector<Point2> truth;
};
Path RandomPath(int n, double v_max, double w_max, double dt) {
  auto unit = [] { return *rc::gen::inRange(0, 1000001) / 1e6; };
  Path p;
  double x = 0, y = 0, th = unit() * 6.28;
  for (int k = 0; k < n; ++k) {
    Arc a{x, y, th, unit() * v_max, (2 * unit() - 1) * w_max};
    p.arcs.push_back(a);
    p.truth.push_back({x, y});
    const Point2 e = a.At(dt);
    x = e.x;
    y = e.y;
    th += a.omega * dt;
  }
  p.truth.push_back({x, y});
  return p;
}

// Points of the footprint along the true path, including the arcs between samples, lie in the
// exact reachable set built from a prediction within sigma of the samples: in both frames and
// with both footprints (in plan-chord, sigma bounds the deviation along and across the chord).
RC_GTEST_PROP(ReachableSetProperty, ContainsFootprintAlongArcs, ()) {
  const double v_max = *rc::gen::inRange(1, 30) / 10.0;
  const double w_max = *rc::gen::inRange(1, 30) / 10.0;
  const double dt = *rc::gen::inRange(1, 5) / 10.0;
  const double radius = *rc::gen::inRange(5, 50) / 100.0;
  const int n = *rc::gen::inRange(2, 12);
  const bool chord = *rc::gen::arbitrary<bool>(), disc = *rc::gen::arbitrary<bool>();
  auto unit = [] { return *rc::gen::inRange(0, 1000001) / 1e6; };
  const Path path = RandomPath(n, v_max, w_max, dt);
  std::vector<double> sa, sb;
  std::vector<Point2> prediction;
  for (std::size_t k = 0; k < path.truth.size(); ++k) {
    sa.push_back(unit() * 0.5);
    sb.push_back(unit() * 0.5);
    // The prediction in axes frame; in plan-chord the truth is placed from it below.
    prediction.push_back({path.truth[k].x + (2 * unit() - 1) * sa.back() * 0.999,
                          path.truth[k].y + (2 * unit() - 1) * sb.back() * 0.999});
  }
  std::vector<Point2> truth = path.truth;
  if (chord) {  // move each true sample to a deviation within the sigmas along / across the chord
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const Point2 d = PlanChord(prediction, k);
      const double len = std::hypot(d.x, d.y), s = (2 * unit() - 1) * sa[k] * 0.999,
                   t = (2 * unit() - 1) * sb[k] * 0.999;
      truth[k] = {prediction[k].x + (s * d.x - t * d.y) / len,
                  prediction[k].y + (s * d.y + t * d.x) / len};
    }
  }
  const mpq_class margin = geometry::ExactChordMargin(dt, v_max, w_max);
  const auto set =
      ReachableSet::Build(prediction, sa, sb, chord ? TubeFrame::kPlanChord : TubeFrame::kAxes,
                          disc ? Disc(radius, margin) : Square(radius, margin));
  RC_ASSERT(set.pieces().size() == static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    // An arc between the (moved) samples: the same turn, rescaled and rotated onto the chord.
    const Arc& a = path.arcs[k];
    const Point2 a0 = path.truth[k], a1 = path.truth[k + 1], b0 = truth[k], b1 = truth[k + 1];
    const double ux = a1.x - a0.x, uy = a1.y - a0.y, wx = b1.x - b0.x, wy = b1.y - b0.y;
    const double uu = ux * ux + uy * uy;
    if (chord && uu < 1e-12) continue;
    for (int s = 0; s < 8; ++s) {
      Point2 c = a.At(unit() * dt);
      if (chord) {  // similarity taking a0 -> b0, a1 -> b1 (scale <= 1 + the sigma slack)
        const double cr = ((c.x - a0.x) * ux + (c.y - a0.y) * uy) / uu,
                     ci = ((c.y - a0.y) * ux - (c.x - a0.x) * uy) / uu;
        const double scale = std::sqrt((wx * wx + wy * wy) / uu);
        if (scale > 1) continue;  // the chord margin holds for paths no faster than v_max
        c = {b0.x + cr * wx - ci * wy, b0.y + cr * wy + ci * wx};
      }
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
  const mpq_class margin = geometry::ExactChordMargin(dt, v, std::abs(w));
  RC_ASSERT(InAnyPiece(Axes({{0, 0}, end}, zero, zero, Square(radius, margin)), p));
  RC_ASSERT(!InAnyPiece(Axes({{0, 0}, end}, zero, zero, Square(radius)), p));
  RC_ASSERT(InAnyPiece(Axes({{0, 0}, end}, zero, zero, Disc(radius, margin)), p));
}

// Coordinates are exact: a point of the piece gets (lambda, from, to, offset) with from in box
// k, to in box k + 1 and offset in the footprint that add up to it; points of the bounding box
// outside the piece get none.
RC_GTEST_PROP(ReachableSetProperty, CoordinatesWitnessMembership, ()) {
  auto coord = [] { return *rc::gen::inRange(-5000, 5000) / 1000.0; };
  auto width = [] { return *rc::gen::inRange(0, 1000) / 1000.0; };
  const std::vector<Point2> pred{{coord(), coord()}, {coord(), coord()}, {coord(), coord()}};
  const std::vector<double> sa{width(), width(), width()}, sb{width(), width(), width()};
  const bool chord = *rc::gen::arbitrary<bool>(), disc = *rc::gen::arbitrary<bool>();
  const mpq_class margin = geometry::ExactChordMargin(0.1, 1, 1);
  const auto set =
      ReachableSet::Build(pred, sa, sb, chord ? TubeFrame::kPlanChord : TubeFrame::kAxes,
                          disc ? Disc(0.1, margin) : Square(0.1, margin));
  const auto& piece = set.pieces()[0];
  const auto& f = set.footprint().exact().polygon;
  auto in_box = [&](int k, const ExactPoint& p) {
    const auto& b = set.boxes()[k];
    const FT dd = b.dx * b.dx + b.dy * b.dy, ex = p.x() - b.center.x(), ey = p.y() - b.center.y();
    return CGAL::abs(ex * b.dx + ey * b.dy) <= b.a * dd &&
           CGAL::abs(ey * b.dx - ex * b.dy) <= b.b * dd;
  };
  for (int i = 0; i < 20; ++i) {
    const double u = *rc::gen::inRange(0, 1001) / 1000.0, v = *rc::gen::inRange(0, 1001) / 1000.0;
    const double x = CGAL::to_double(piece.xmin) * (1 - u) + CGAL::to_double(piece.xmax) * u;
    const double y = CGAL::to_double(piece.ymin) * (1 - v) + CGAL::to_double(piece.ymax) * v;
    const ExactPoint q(x, y);
    const auto c = set.Coordinates(0, q);
    RC_ASSERT(c.has_value() == geometry::ClosedContains(piece.hull, q));
    if (!c) continue;
    RC_ASSERT(c->lambda >= 0 && c->lambda <= 1);
    RC_ASSERT(in_box(0, c->from) && in_box(1, c->to));
    RC_ASSERT(geometry::ClosedContains(f, c->offset));
    RC_ASSERT((1 - c->lambda) * c->from.x() + c->lambda * c->to.x() + c->offset.x() == q.x());
    RC_ASSERT((1 - c->lambda) * c->from.y() + c->lambda * c->to.y() + c->offset.y() == q.y());
  }
}

// Every edge line of a disc footprint is at distance >= r + m from the centre, exactly, and the
// polygon is tight: its vertices lie within (1 / cos(pi / n)) (r + m) (1 + 1e-12).
TEST(Footprint, TheDiscPolygonIsCircumscribedExactly) {
  for (int sides : {8, 12, 16}) {
    for (double r : {0.05, 0.3, 1.7}) {
      const mpq_class m = geometry::ExactChordMargin(0.1, 1.5, 1.3);
      const Footprint f = Disc(r, m, sides);
      const auto v = f.Vertices();
      ASSERT_EQ(v.size(), static_cast<std::size_t>(sides));
      EXPECT_EQ(f.Name(), "disc" + std::to_string(sides));
      const mpq_class g = mpq_class(r) + m;
      for (std::size_t i = 0; i < v.size(); ++i) {
        const auto& a = v[i];
        const auto& b = v[(i + 1) % v.size()];
        const mpq_class cross = a[0] * b[1] - a[1] * b[0];
        const mpq_class dx = b[0] - a[0], dy = b[1] - a[1];
        EXPECT_GT(cross, 0);
        EXPECT_GE(cross * cross, g * g * (dx * dx + dy * dy));
        EXPECT_LE(std::hypot(a[0].get_d(), a[1].get_d()),
                  g.get_d() / std::cos(M_PI / sides) * (1 + 1e-12));
      }
    }
  }
  const auto square = Square(0.3, mpq_class(1, 100)).Vertices();
  ASSERT_EQ(square.size(), 4u);
  EXPECT_EQ(square[2][0], mpq_class(0.3) + mpq_class(1, 100));
  EXPECT_THROW(Disc(0.3, 0, 10), std::invalid_argument);
  EXPECT_THROW(Disc(0, 0), std::invalid_argument);
  EXPECT_THROW(Square(-1), std::invalid_argument);
}

// The one definition of the chord margin: exact, and the simulator's double is the smallest
// double above it.
TEST(ChordMargin, TheDoubleIsTheExactValueRoundedUp) {
  EXPECT_EQ(geometry::ExactChordMargin(0.5, 2, 1), mpq_class(1, 16));
  EXPECT_EQ(geometry::ExactChordMargin(0.1, 1.5, 1) * 8, mpq_class(0.1) * mpq_class(0.1) * 1.5);
  for (double h : {0.001, 0.01, 0.1, 0.37}) {
    for (double v : {0.1, 1.0, 1.5, 2.3}) {
      for (double w : {0.05, 1.0, 1.9}) {
        const mpq_class exact = geometry::ExactChordMargin(h, v, w);
        const double d = geometry::ChordMargin(h, v, w);
        EXPECT_GE(mpq_class(d), exact);
        EXPECT_LT(mpq_class(std::nextafter(d, 0.0)), exact);
      }
    }
  }
  EXPECT_THROW(geometry::ExactChordMargin(0, 1, 1), std::invalid_argument);
  EXPECT_THROW(geometry::ExactChordMargin(0.1, -1, 1), std::invalid_argument);
  EXPECT_THROW(geometry::ChordMargin(0.1, NAN, 1), std::invalid_argument);
}

geometry::Map BigMap(std::vector<Polygon2> obstacles) {
  return geometry::Map::Create({{-100, -100}, {100, -100}, {100, 100}, {-100, 100}},
                               std::move(obstacles));
}

TEST(ReachableSet, TouchingIsACollisionAndTheNextDoubleIsNot) {
  // Box 1 spans [0.5, 1.5] x [-0.5, 0.5]; an obstacle with a corner at (1.5, 0.5) touches it.
  const std::vector<Point2> pred{{0, 0}, {1, 0}};
  const std::vector<double> zero{0, 0};
  const auto set = Axes(pred, zero, zero, Square(0.5));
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
  // The disc polygon is inside the square: the same corner obstacle is clear of it.
  EXPECT_EQ(CheckReachableSet(Axes(pred, zero, zero, Disc(0.5)), touching).verdict, Verdict::kSafe);
}

TEST(ReachableSet, DiagonalPieceIsTheHullNotTheBoxes) {
  // The hull of two diagonal boxes covers the corridor between them.
  const std::vector<Point2> pred{{0, 0}, {4, 4}};
  const std::vector<double> zero{0, 0};
  const auto set = Axes(pred, zero, zero, Square(0.5));
  ASSERT_EQ(set.pieces().size(), 1u);
  EXPECT_EQ(set.pieces()[0].hull.size(), 6u);
  EXPECT_TRUE(geometry::ClosedContains(set.pieces()[0].hull, ExactPoint(2, 2)));
  const ExactFreeSpace obstacle(BigMap({{{1.9, 1.9}, {2.1, 1.9}, {2.1, 2.1}, {1.9, 2.1}}}));
  const auto r = CheckReachableSet(set, obstacle);
  EXPECT_EQ(r.verdict, Verdict::kUnsafe);
  ASSERT_TRUE(r.collision);
  const auto c = set.Coordinates(0, r.collision->point);
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->lambda >= 0 && c->lambda <= 1);
  EXPECT_FALSE(set.Coordinates(0, ExactPoint(4, 0)));
}

// At a diagonal heading the plan-chord tube with a disc footprint is narrower than the axes box
// with a square: an obstacle 0.45 m across the diagonal from the plan (sigma 0.1, r 0.3) is
// clear of the first and inside the second (0.1 sqrt 2 + 0.3 sqrt 2 = 0.57 > 0.45).
TEST(ReachableSet, PlanChordDiscIsTighterAtDiagonalHeadings) {
  const std::vector<Point2> pred{{0, 0}, {1, 1}, {2, 2}};
  const std::vector<double> s{0.1, 0.1, 0.1};
  const double off = 0.45 / std::sqrt(2.0);  // across the diagonal, at the middle sample
  const ExactFreeSpace obstacle(BigMap({{{1 + off, 1 - off},
                                         {1 + off + 0.5, 1 - off - 0.5},
                                         {1 + off + 1, 1 - off},
                                         {1 + off + 0.5, 1 - off + 0.5}}}));
  EXPECT_EQ(CheckReachableSet(Axes(pred, s, s, Square(0.3)), obstacle).verdict, Verdict::kUnsafe);
  const auto tight = ReachableSet::Build(pred, s, s, TubeFrame::kPlanChord, Disc(0.3));
  EXPECT_EQ(CheckReachableSet(tight, obstacle).verdict, Verdict::kSafe);
  // The scales hold the sigmas exactly on the chord (1, 1): a^2 |d|^2 >= sigma^2.
  for (double a : tight.scale_a()) EXPECT_GE(mpq_class(a) * mpq_class(a) * 2, mpq_class(0.1) * 0.1);
}

TEST(ReachableSet, LeavingTheWorkspaceIsUnsafeAlsoForANonConvexWorkspace) {
  // L-shaped workspace: the corner region (2..4, 2..4) is outside.
  const auto map = geometry::Map::Create({{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}}, {});
  const ExactFreeSpace free_space(map);
  EXPECT_FALSE(free_space.workspace_convex());
  // The hull is the pentagon without (4, 4); the pocket is the triangle (4, 2), (2, 2), (2, 4):
  // one wall part, free parts covering the L.
  EXPECT_EQ(free_space.hull().size(), 5u);
  ASSERT_EQ(free_space.walls().size(), 1u);
  FT area = 0;
  for (const auto& p : free_space.free_parts()) area += p.area();
  EXPECT_EQ(area, FT(12));
  EXPECT_EQ(free_space.walls()[0].polygon.area(), FT(2));
  const std::vector<double> s{0.1, 0.1};
  // Inside the lower arm; the witnesses include a (touching allowed) line for the wall part.
  SafetyOptions with_witnesses;
  with_witnesses.collect_witnesses = true;
  const auto inside =
      CheckReachableSet(Axes({{0.5, 1}, {3.5, 1}}, s, s, Square(0.3)), free_space, with_witnesses);
  EXPECT_EQ(inside.verdict, Verdict::kSafe);
  // Cuts the notch: both end boxes inside, the hull's middle outside.
  const auto cut = CheckReachableSet(Axes({{3.2, 1.2}, {1.2, 3.2}}, s, s, Square(0.3)), free_space);
  EXPECT_EQ(cut.verdict, Verdict::kUnsafe);
  ASSERT_TRUE(cut.collision);
  EXPECT_EQ(cut.collision->obstacle, -1);
}

TEST(ReachableSet, RejectsBadInput) {
  const std::vector<double> s{0.1, 0.1};
  const Footprint f = Square(0.3);
  EXPECT_THROW(Axes({{0, 0}}, {0.1}, {0.1}, f), std::invalid_argument);
  EXPECT_THROW(Axes({{0, 0}, {1, 1}}, {0.1}, s, f), std::invalid_argument);
  EXPECT_THROW(Axes({{0, 0}, {NAN, 1}}, s, s, f), std::invalid_argument);
  EXPECT_THROW(Axes({{0, 0}, {1, 1}}, {-1, 0}, s, f), std::invalid_argument);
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
  const mpq_class margin = geometry::ExactChordMargin(0.1, 1.5, 1.0);
  const auto classes = PreFilterPieces(fcl, pred, sx, sy, radius + margin.get_d() * (1 + 1e-12));
  for (std::size_t k = 0; k + 1 < pred.size(); ++k) {
    const auto one = Axes({pred[k], pred[k + 1]}, {sx[k], sx[k + 1]}, {sy[k], sy[k + 1]},
                          Square(radius, margin));
    const Verdict exact = CheckReachableSet(one, free_space).verdict;
    if (classes[k] == PreFilterClass::kClearlyFar) RC_ASSERT(exact == Verdict::kSafe);
    if (classes[k] == PreFilterClass::kClearlyHitting) RC_ASSERT(exact == Verdict::kUnsafe);
  }
}

}  // namespace
}  // namespace dtmr::reach
