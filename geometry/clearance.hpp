#pragma once
// Fast double-precision clearance queries for the simulator and the MPC (not for safety
// verdicts: those go through geometry/exact.hpp or reach/). Rounding error is a few ulps of the
// coordinates; the exact counterparts are in ExactMap.
#include <vector>

#include "geometry/map.hpp"
#include "geometry/polygon.hpp"

namespace dtmr::geometry {

double PointSegmentDistance(const Point2& p, const Point2& a, const Point2& b);
double SegmentSegmentDistance(const Point2& a, const Point2& b, const Point2& c, const Point2& d);
// Non-strict inside test (points on the boundary are inside); even-odd rule with exact
// orientation signs for the usual cases.
bool PointInPolygon(const Point2& p, const Polygon2& polygon);

class ClearanceField {
 public:
  // `map` must outlive the field (it is kept by pointer). Copies share the map.
  explicit ClearanceField(const Map& map);
  explicit ClearanceField(Map&&) = delete;  // would keep a pointer to a temporary
  ClearanceField(const ClearanceField&) = default;
  ClearanceField& operator=(const ClearanceField&) = default;
  ClearanceField(ClearanceField&&) = default;
  ClearanceField& operator=(ClearanceField&&) = default;

  // Signed clearance of a point: distance to the nearest obstacle or workspace boundary, negative
  // (minus that distance) inside an obstacle or outside the workspace.
  double Signed(const Point2& p) const;
  // Clearance of a segment: the smallest distance from any of its points to an obstacle or to the
  // workspace boundary; <= 0 when it touches or enters an obstacle or leaves the workspace.
  double Segment(const Point2& a, const Point2& b) const;
  // The index of the obstacle nearest to p (-1: the workspace boundary is nearer).
  int NearestObstacle(const Point2& p) const;

 private:
  struct Edge {
    Point2 a, b;
    int obstacle;  // -1 for workspace edges
  };
  const Map* map_;
  std::vector<Edge> edges_;
};

}  // namespace dtmr::geometry
