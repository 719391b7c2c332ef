// FCL's floating-point answers against CGAL's exact ones on random discs. FCL (its own GJK
// solver, distance tolerance 1e-12) may differ from the exact distance by at most
// kTolerance, and may disagree on collision only for discs that are within kTolerance of contact.
#include "geometry/fcl_bridge.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "geometry/exact.hpp"

namespace dtmr::geometry {
namespace {

constexpr double kTolerance = 1e-9;  // metres (measured: max 7e-12 m over these 3000 discs)

double ExactObstacleDistance(const Map& map, const Point2& c) {
  FT best(-1);
  for (const auto& part : map.obstacle_parts()) {
    const ExactPolygon p = ToExact(part.polygon);
    const FT d = ClosedContains(p, ToExact(c)) ? FT(0) : SquaredDistanceToBoundary(ToExact(c), p);
    if (best < FT(0) || d < best) best = d;
  }
  return std::sqrt(CGAL::to_double(best));
}

TEST(FclBridgeTest, AgreesWithExactDistancesOnRandomDiscs) {
  const Map map = Map::Create({{0, 0}, {20, 0}, {20, 10}, {0, 10}},
                              {{{2, 2}, {5, 2}, {4, 5}},
                               {{8, 1}, {11, 1}, {11, 4}, {8, 4}},
                               {{13, 5}, {18, 5}, {18, 6}, {15, 6}, {15, 9}, {13, 9}},
                               {{3, 7}, {6, 6.5}, {7, 8}, {4, 9}}});
  const FclObstacleSet fcl(map);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ux(0, 20), uy(0, 10), ur(0.05, 1.0);
  double max_error = 0;
  int collisions = 0, disagreements = 0;
  for (int i = 0; i < 3000; ++i) {
    const Point2 c{ux(rng), uy(rng)};
    const double r = ur(rng);
    const double exact = ExactObstacleDistance(map, c) - r;  // < 0: overlap (depth not compared)
    const double approx = fcl.Distance(c, r);
    const bool exact_hit = exact <= 0;
    const bool fcl_hit = fcl.Collides(c, r);
    collisions += exact_hit;
    if (exact_hit != fcl_hit) {
      ++disagreements;
      EXPECT_LE(std::abs(exact), kTolerance)
          << "FCL and CGAL disagree far from contact at (" << c.x << ", " << c.y << "), r = " << r;
    }
    if (!exact_hit) {
      max_error = std::max(max_error, std::abs(approx - exact));
      EXPECT_NEAR(approx, exact, kTolerance) << "at (" << c.x << ", " << c.y << "), r = " << r;
    } else {
      EXPECT_LE(approx, kTolerance);
    }
  }
  EXPECT_GT(collisions, 100);  // the sample exercises both verdicts
  RecordProperty("max_distance_error_m", std::to_string(max_error));
  RecordProperty("collision_disagreements", disagreements);
  std::printf(
      "FCL vs CGAL: max distance error %.3g m over 3000 discs, %d collision disagreements\n",
      max_error, disagreements);
}

}  // namespace
}  // namespace dtmr::geometry
