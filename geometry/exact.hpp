#pragma once
// Exact 2-D geometry on CGAL's Epeck kernel. Include this header only in translation units that
// need exact arithmetic: it pulls in CGAL (slow to compile). Everything here is exact: coordinates
// come from doubles without rounding (a double is a dyadic rational) and every predicate and
// squared distance is computed on the exact values.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>

#include <optional>
#include <vector>

#include "geometry/map.hpp"
#include "geometry/polygon.hpp"

namespace dtmr::geometry {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using FT = Kernel::FT;
using ExactPoint = Kernel::Point_2;
using ExactSegment = Kernel::Segment_2;
using ExactPolygon = CGAL::Polygon_2<Kernel>;

inline ExactPoint ToExact(const Point2& p) {
  return ExactPoint(FT(p.x), FT(p.y));
}
ExactPolygon ToExact(const Polygon2& polygon);

// Closed-set tests: touching counts as intersecting (unlike CGAL's regularized Booleans).
bool ClosedContains(const ExactPolygon& polygon, const ExactPoint& point);
bool ClosedIntersect(const ExactPolygon& a, const ExactPolygon& b);
bool ClosedIntersect(const ExactSegment& s, const ExactPolygon& polygon);

// A point of the boundary of `inner` outside the closed simple polygon `outer`, or nullopt if
// the whole boundary lies in `outer` (then so does `inner`: `outer` has no holes). Each edge is
// cut wherever it meets the boundary of `outer`; between two cuts an edge is wholly in or out,
// so the cut points and the midpoints between them decide exactly.
std::optional<ExactPoint> BoundaryPointOutside(const ExactPolygon& inner,
                                               const ExactPolygon& outer);

// Squared Euclidean distances between closed sets (0 when they meet).
FT SquaredDistance(const ExactSegment& s, const ExactPolygon& polygon);
FT SquaredDistance(const ExactPolygon& a, const ExactPolygon& b);
// Distance from a point to the polygon's boundary (also 0 on the boundary; inside/outside is
// asked separately with ClosedContains).
FT SquaredDistanceToBoundary(const ExactPoint& p, const ExactPolygon& polygon);
FT SquaredDistanceToBoundary(const ExactSegment& s, const ExactPolygon& polygon);

// The map with its polygons converted once.
class ExactMap {
 public:
  explicit ExactMap(const Map& map);
  const ExactPolygon& workspace() const { return workspace_; }
  const std::vector<ExactPolygon>& obstacles() const { return obstacles_; }

  // Squared clearance of a segment swept by a point: the smallest squared distance to any
  // obstacle or to the workspace boundary; 0 if the segment touches or enters an obstacle or
  // leaves the closed workspace. A disc of radius r swept along `s` is collision-free iff the
  // result is > r^2.
  FT SquaredClearance(const ExactSegment& s) const;
  FT SquaredClearance(const ExactPoint& p) const;

 private:
  ExactPolygon workspace_;
  std::vector<ExactPolygon> obstacles_;
};

}  // namespace dtmr::geometry
