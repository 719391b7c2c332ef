#pragma once
// The map: a workspace polygon and obstacle polygons, validated exactly, with each obstacle and
// the workspace split into convex parts. Every set is closed: a robot disc that touches an
// obstacle or the workspace boundary has collided.
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry/polygon.hpp"

namespace dtmr::geometry {

// Raised by Map::Create for an invalid map; `obstacle_index()` is -1 for the workspace.
class MapError : public std::invalid_argument {
 public:
  MapError(int obstacle_index, const std::string& reason)
      : std::invalid_argument(reason), obstacle_index_(obstacle_index) {}
  int obstacle_index() const { return obstacle_index_; }

 private:
  int obstacle_index_;
};

struct ConvexPart {
  int obstacle = -1;  // index of the obstacle it comes from (-1: a part of the workspace)
  Polygon2 polygon;   // convex, counter-clockwise
  Box2 box;
};

class Map {
 public:
  // Validates exactly (CGAL Epeck on the exact values of the doubles): at least three vertices,
  // simple, counter-clockwise, every coordinate finite, every obstacle inside the closed
  // workspace. Throws MapError naming the offending polygon.
  static Map Create(Polygon2 workspace, std::vector<Polygon2> obstacles);

  const Polygon2& workspace() const { return workspace_; }
  const std::vector<Polygon2>& obstacles() const { return obstacles_; }
  // Convex parts of all obstacles (an exact optimal convex partition of each non-convex one).
  const std::vector<ConvexPart>& obstacle_parts() const { return obstacle_parts_; }
  // Convex parts of the workspace polygon (their union is the workspace).
  const std::vector<ConvexPart>& workspace_parts() const { return workspace_parts_; }
  const Box2& bounds() const { return bounds_; }

 private:
  Polygon2 workspace_;
  std::vector<Polygon2> obstacles_;
  std::vector<ConvexPart> obstacle_parts_;
  std::vector<ConvexPart> workspace_parts_;
  Box2 bounds_{};
};

}  // namespace dtmr::geometry
