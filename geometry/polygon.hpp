#pragma once
// Double-precision value types of the map. Every double is an exact dyadic rational, and
// geometry/exact.hpp converts these coordinates to CGAL Epeck numbers without rounding, so the
// exact queries decide on exactly the map that was written in the scenario.
#include <vector>

namespace dtmr::geometry {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const Point2&, const Point2&) = default;
};

// A simple polygon, vertices in counter-clockwise order, not repeated at the end.
using Polygon2 = std::vector<Point2>;

// Axis-aligned bounding box (closed).
struct Box2 {
  double xmin, ymin, xmax, ymax;
  bool Overlaps(const Box2& o) const {
    return xmin <= o.xmax && o.xmin <= xmax && ymin <= o.ymax && o.ymin <= ymax;
  }
};

Box2 BoundingBox(const Polygon2& polygon);

}  // namespace dtmr::geometry
