#include "geometry/exact.hpp"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>

#include "geometry/clearance.hpp"

namespace dtmr::geometry {
namespace {

TEST(ExactTest, DoubleConversionIsExact) {
  // 0.1 is not 1/10: the exact kernel keeps the double's dyadic value.
  const FT x(0.1);
  EXPECT_NE(x, FT(1) / FT(10));
  EXPECT_EQ(CGAL::to_double(x), 0.1);
  EXPECT_EQ(x * FT(std::ldexp(1.0, 60)), FT(std::ldexp(0.1, 60)));
}

TEST(ExactTest, TouchingCountsAsIntersecting) {
  const ExactPolygon a = ToExact({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
  const ExactPolygon vertex_touch = ToExact({{1, 1}, {2, 1}, {2, 2}});
  const ExactPolygon edge_touch = ToExact({{1, 0}, {2, 0}, {2, 1}, {1, 1}});
  const ExactPolygon apart = ToExact({{1.0000000001, 0}, {2, 0}, {2, 1}});
  EXPECT_TRUE(ClosedIntersect(a, vertex_touch));
  EXPECT_TRUE(ClosedIntersect(a, edge_touch));
  EXPECT_FALSE(ClosedIntersect(a, apart));
  EXPECT_EQ(SquaredDistance(a, vertex_touch), FT(0));
  EXPECT_GT(SquaredDistance(a, apart), FT(0));
  // Containment without boundary contact.
  EXPECT_TRUE(ClosedIntersect(a, ToExact({{0.4, 0.4}, {0.6, 0.4}, {0.6, 0.6}})));
}

TEST(ExactTest, SegmentClearanceAgainstMap) {
  const Map map =
      Map::Create({{0, 0}, {10, 0}, {10, 10}, {0, 10}}, {{{4, 4}, {6, 4}, {6, 6}, {4, 6}}});
  const ExactMap exact(map);
  // Passing 1 m below the obstacle, 2 m above the floor.
  EXPECT_EQ(exact.SquaredClearance(ExactSegment(ExactPoint(1, 2), ExactPoint(9, 3))),
            FT(1));  // nearest: the side walls, 1 m from either end point
  EXPECT_EQ(exact.SquaredClearance(ExactSegment(ExactPoint(1, 5), ExactPoint(9, 5))), FT(0));
  EXPECT_EQ(exact.SquaredClearance(ExactPoint(5, 5)), FT(0));   // inside the obstacle
  EXPECT_EQ(exact.SquaredClearance(ExactPoint(11, 5)), FT(0));  // outside the workspace
  EXPECT_EQ(exact.SquaredClearance(ExactPoint(2, 5)), FT(4));
}

// The double-precision ClearanceField agrees with the exact distances up to rounding.
RC_GTEST_PROP(ExactTest, DoubleClearanceMatchesExact, ()) {
  const Map map = Map::Create({{0, 0}, {10, 0}, {10, 8}, {0, 8}},
                              {{{2, 2}, {4, 2}, {3, 4}},
                               {{6, 1}, {8, 1}, {8, 3}, {6, 3}},
                               {{5, 5}, {9, 5}, {9, 6}, {6, 6}, {6, 7}, {5, 7}}});
  const ClearanceField field(map);
  const ExactMap exact(map);
  const auto coord = [](int lo, int hi) {
    return *rc::gen::map(rc::gen::inRange(lo * 1000, hi * 1000), [](int v) { return v / 1000.0; });
  };
  const Point2 a{coord(-1, 11), coord(-1, 9)};
  const Point2 b{coord(-1, 11), coord(-1, 9)};
  const double d = field.Segment(a, b);
  const double e =
      std::sqrt(CGAL::to_double(exact.SquaredClearance(ExactSegment(ToExact(a), ToExact(b)))));
  if (e == 0.0) {
    RC_ASSERT(d <= 1e-12);
  } else {
    RC_ASSERT(std::abs(d - e) <= 1e-12 * (1 + e));
  }
}

}  // namespace
}  // namespace dtmr::geometry
