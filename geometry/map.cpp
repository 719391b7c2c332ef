// Exact validation and convex partition of the map (CGAL Epeck).
#include "geometry/map.hpp"

#include <CGAL/Partition_traits_2.h>
#include <CGAL/intersections.h>
#include <CGAL/partition_2.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <list>
#include <sstream>

#include "geometry/exact.hpp"

namespace dtmr::geometry {

Box2 BoundingBox(const Polygon2& polygon) {
  Box2 b{polygon.at(0).x, polygon.at(0).y, polygon.at(0).x, polygon.at(0).y};
  for (const auto& p : polygon) {
    b.xmin = std::min(b.xmin, p.x);
    b.xmax = std::max(b.xmax, p.x);
    b.ymin = std::min(b.ymin, p.y);
    b.ymax = std::max(b.ymax, p.y);
  }
  return b;
}

namespace {

using PartitionTraits = CGAL::Partition_traits_2<Kernel>;

void ValidatePolygon(const Polygon2& polygon, int index) {
  const std::string what = index < 0 ? "workspace" : "obstacle " + std::to_string(index);
  if (polygon.size() < 3) {
    throw MapError(index, what + " has " + std::to_string(polygon.size()) +
                              " vertices; a polygon needs at least 3");
  }
  for (const auto& p : polygon) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      throw MapError(index, what + " has a non-finite coordinate");
    }
  }
  const ExactPolygon exact = ToExact(polygon);
  if (!exact.is_simple()) {
    throw MapError(index, what + " is not simple (its edges cross, touch or repeat a vertex)");
  }
  if (exact.orientation() != CGAL::COUNTERCLOCKWISE) {
    throw MapError(index, what + " is not counter-clockwise (list its vertices anticlockwise)");
  }
}

std::vector<Polygon2> ConvexPieces(const Polygon2& polygon) {
  const ExactPolygon exact = ToExact(polygon);
  if (exact.is_convex()) return {polygon};
  // The partition only reuses input vertices, so each part maps back to the original doubles.
  std::list<PartitionTraits::Polygon_2> parts;
  PartitionTraits::Polygon_2 input;
  for (const auto& p : exact) input.push_back(p);
  if (polygon.size() <= 40) {
    CGAL::optimal_convex_partition_2(input.vertices_begin(), input.vertices_end(),
                                     std::back_inserter(parts));
  } else {
    CGAL::approx_convex_partition_2(input.vertices_begin(), input.vertices_end(),
                                    std::back_inserter(parts));
  }
  std::vector<Polygon2> out;
  for (const auto& part : parts) {
    Polygon2 piece;
    for (auto v = part.vertices_begin(); v != part.vertices_end(); ++v) {
      // Find the original vertex: exact comparison against the converted input.
      for (std::size_t i = 0; i < polygon.size(); ++i) {
        if (exact[i] == *v) {
          piece.push_back(polygon[i]);
          break;
        }
      }
    }
    out.push_back(std::move(piece));
  }
  return out;
}

}  // namespace

Map Map::Create(Polygon2 workspace, std::vector<Polygon2> obstacles) {
  ValidatePolygon(workspace, -1);
  const ExactPolygon exact_workspace = ToExact(workspace);
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const int index = static_cast<int>(i);
    ValidatePolygon(obstacles[i], index);
    const ExactPolygon exact = ToExact(obstacles[i]);
    // Inside the closed workspace: first a vertex test (for the clearer message), then the
    // exact boundary test.
    for (std::size_t k = 0; k < exact.size(); ++k) {
      if (!ClosedContains(exact_workspace, exact[k])) {
        std::ostringstream os;
        os << "obstacle " << i << " is outside the workspace (vertex " << k << " at ("
           << obstacles[i][k].x << ", " << obstacles[i][k].y << "))";
        throw MapError(index, os.str());
      }
    }
    if (BoundaryPointOutside(exact, exact_workspace)) {
      throw MapError(index, "obstacle " + std::to_string(i) + " is partly outside the workspace");
    }
  }
  Map map;
  map.bounds_ = BoundingBox(workspace);
  for (auto& piece : ConvexPieces(workspace)) {
    map.workspace_parts_.push_back({-1, piece, BoundingBox(piece)});
  }
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    for (auto& piece : ConvexPieces(obstacles[i])) {
      map.obstacle_parts_.push_back({static_cast<int>(i), piece, BoundingBox(piece)});
    }
  }
  map.workspace_ = std::move(workspace);
  map.obstacles_ = std::move(obstacles);
  return map;
}

}  // namespace dtmr::geometry
