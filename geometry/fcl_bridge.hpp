#pragma once
// FCL bridge: the obstacles' convex parts as FCL prisms and the robot footprint as a sphere in the
// z = 0 plane, for fast floating-point proximity checks. Its answers are approximate (FCL's GJK
// with a distance tolerance of 1e-12, double rounding; tests/geometry/fcl_bridge_test.cpp measured
// a largest error of 7e-12 m against CGAL's exact distances and allows 1e-9 m): a pre-filter or a
// simulator check, never a safety verdict. Covers obstacles only; the workspace boundary is checked
// by ClearanceField or exactly by ExactMap.
#include <memory>

#include "geometry/map.hpp"
#include "geometry/polygon.hpp"

namespace dtmr::geometry {

class FclObstacleSet {
 public:
  explicit FclObstacleSet(const Map& map);
  ~FclObstacleSet();
  FclObstacleSet(const FclObstacleSet&) = delete;  // owns FCL geometry: move only
  FclObstacleSet& operator=(const FclObstacleSet&) = delete;
  FclObstacleSet(FclObstacleSet&&) noexcept;
  FclObstacleSet& operator=(FclObstacleSet&&) noexcept;

  // Distance from the disc (center, radius) to the nearest obstacle part; 0 or negative (the
  // penetration depth estimate is not used) when they collide. +infinity with no obstacles.
  double Distance(const Point2& center, double radius) const;
  bool Collides(const Point2& center, double radius) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dtmr::geometry
