#pragma once
// Floating-point pre-filter of reachable pieces against the obstacles (FCL, GJK in doubles). It
// may only ever say "clearly far" or "clearly hitting", with a tolerance well above FCL's 1e-6 m
// and the double rounding of the inputs; everything else is "undecided". It never decides a safe
// verdict: CheckReachableSet is exact and always runs for a "safe" answer. A "clearly hitting"
// piece can end a run-time safety check early (dropping a controller is the conservative side).
#include <string>
#include <vector>

#include "geometry/fcl_bridge.hpp"
#include "geometry/polygon.hpp"

namespace dtmr::reach {

enum class PreFilterClass { kClearlyFar, kClearlyHitting, kUndecided };

struct PreFilterOptions {
  double tolerance = 1e-4;  // [m] margin on both answers
  bool IsValid(std::string* why) const {
    if (tolerance > 0) return true;
    if (why) *why = "tolerance must be > 0";
    return false;
  }
};

// One class per piece k (boxes k and k+1, half-widths sigma + robot_radius + chord_margin).
// Clearly far: the disc that encloses the piece is farther than `tolerance` from every obstacle.
// Clearly hitting: the disc inscribed in box k, shrunk by `tolerance`, collides with an obstacle.
std::vector<PreFilterClass> PreFilterPieces(const geometry::FclObstacleSet& obstacles,
                                            const std::vector<geometry::Point2>& prediction,
                                            const std::vector<double>& sigma_x,
                                            const std::vector<double>& sigma_y, double grow,
                                            const PreFilterOptions& options = {});

}  // namespace dtmr::reach
