#include "geometry/map.hpp"

#include <gtest/gtest.h>

#include "geometry/exact.hpp"

namespace dtmr::geometry {
namespace {

const Polygon2 kSquare{{0, 0}, {10, 0}, {10, 10}, {0, 10}};

std::string ErrorOf(const Polygon2& workspace, const std::vector<Polygon2>& obstacles, int* index) {
  try {
    Map::Create(workspace, obstacles);
  } catch (const MapError& e) {
    *index = e.obstacle_index();
    return e.what();
  }
  return "";
}

TEST(MapTest, AcceptsAValidMapAndKeepsCoordinates) {
  const Map map =
      Map::Create(kSquare, {{{1, 1}, {2, 1}, {2, 2}}, {{0, 5}, {3, 5}, {3, 6}, {0, 6}}});
  EXPECT_EQ(map.obstacles().size(), 2u);
  EXPECT_EQ(map.obstacles()[0][1], (Point2{2, 1}));
  EXPECT_EQ(map.obstacle_parts().size(), 2u);  // both convex
}

TEST(MapTest, RejectsClockwiseWorkspace) {
  int index = 99;
  const auto msg = ErrorOf({{0, 0}, {0, 10}, {10, 10}, {10, 0}}, {}, &index);
  EXPECT_EQ(index, -1);
  EXPECT_NE(msg.find("workspace is not counter-clockwise"), std::string::npos) << msg;
}

TEST(MapTest, RejectsSelfIntersectingObstacle) {
  int index = 99;
  const auto msg = ErrorOf(kSquare, {{{1, 1}, {3, 3}, {3, 1}, {1, 3}}}, &index);
  EXPECT_EQ(index, 0);
  EXPECT_NE(msg.find("obstacle 0 is not simple"), std::string::npos) << msg;
}

TEST(MapTest, RejectsObstacleOutsideWorkspace) {
  int index = 99;
  const auto msg =
      ErrorOf(kSquare, {{{1, 1}, {2, 1}, {2, 2}}, {{9, 9}, {11, 9}, {11, 11}}}, &index);
  EXPECT_EQ(index, 1);
  EXPECT_NE(msg.find("obstacle 1 is outside the workspace (vertex 1 at (11, 9))"),
            std::string::npos)
      << msg;
}

TEST(MapTest, RejectsObstacleWhoseEdgeLeavesANonConvexWorkspace) {
  // A U-shaped workspace; the obstacle's vertices are all inside but its top edge crosses the
  // notch.
  const Polygon2 u{{0, 0}, {10, 0}, {10, 10}, {6, 10}, {6, 4}, {4, 4}, {4, 10}, {0, 10}};
  int index = 99;
  const auto msg = ErrorOf(u, {{{1, 6}, {9, 6}, {9, 7}, {1, 7}}}, &index);
  EXPECT_EQ(index, 0);
  EXPECT_NE(msg.find("partly outside the workspace"), std::string::npos) << msg;
}

TEST(MapTest, ObstacleTouchingTheWallIsInside) {
  EXPECT_NO_THROW(Map::Create(kSquare, {{{0, 0}, {3, 0}, {3, 10}, {0, 10}}}));
}

TEST(MapTest, ConvexPartsOfANonConvexObstacleCoverItExactly) {
  const Polygon2 l{{1, 1}, {5, 1}, {5, 2}, {2, 2}, {2, 5}, {1, 5}};  // an L
  const Map map = Map::Create(kSquare, {l});
  ASSERT_GE(map.obstacle_parts().size(), 2u);
  FT area(0);
  for (const auto& part : map.obstacle_parts()) {
    const ExactPolygon p = ToExact(part.polygon);
    EXPECT_TRUE(p.is_convex());
    EXPECT_EQ(p.orientation(), CGAL::COUNTERCLOCKWISE);
    EXPECT_EQ(part.obstacle, 0);
    area += p.area();
  }
  EXPECT_EQ(area, ToExact(l).area());
}

}  // namespace
}  // namespace dtmr::geometry
