#pragma once
// The fast path of the run-time safety decision (internal to reach/, CGAL-free): a filter in
// double precision with outward rounding that may only answer "this piece is safe" or "don't
// know". A piece it calls safe is safe in the exact sense of CheckReachableSet (every exact piece
// lies in the closed workspace and meets no closed obstacle part); every other piece is decided by
// the exact path (reach::DecidePlan, reach::SafeControllerSet). So the verdicts, and the summaries
// of unsafe verdicts, are those of the exact path; nothing is decided on a rounded value.
//
// What is exact and what is not:
//  - Inputs are the same doubles as the exact path's (prediction, sigmas, map vertices, the disc
//    footprint's vertices); they are exact dyadic rationals.
//  - Every derived quantity is enclosed: each floating-point result is widened outward by at least
//    one unit in the last place (internal::RoundUp / RoundDown, sound in any IEEE rounding mode),
//    or carries an a-priori error bound (SupportUpper). The filter works on a superset of each
//    exact piece: chord scales a_k, b_k are replaced by upper bounds of the exact path's doubles
//    (reach::PlanChord, ChordScale), the chord d_k by an interval enclosure, the square
//    footprint's half-width r + m by the double above it. Safety is monotone in the set, so a safe
//    superset proves the exact piece safe.
//  - "Safe" for a piece is proved by support functions: piece k is hull(B_k u B_k+1) + F, so
//    h(u) = max(h_Bk(u), h_Bk+1(u)) + h_F(u) for any direction u. An obstacle part P is missed if
//    some double direction u (any approximation of an edge normal: the test is rigorous for the
//    u it uses) has upper(h_piece(u)) + upper(h_P(-u)) < 0; the workspace contains the piece if
//    its outward-rounded bounding box does (convex workspace, or one convex part of a non-convex
//    one), or if every workspace edge's interval normal bounds the piece from outside.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "geometry/map.hpp"
#include "geometry/polygon.hpp"
#include "reach/deviation_bounds.hpp"

namespace dtmr::reach::internal {

// x rounded outward by at least one ulp: RoundUp(fl(z)) >= z and RoundDown(fl(z)) <= z for the
// exact result z of any one IEEE operation, in any rounding mode (|x| 2^-52 is at least the
// spacing on either side of x; 2^-1074 covers zero and subnormals).
inline double RoundUp(double x) {
  return x + (std::fabs(x) * 0x1p-52 + 0x1p-1074);
}
inline double RoundDown(double x) {
  return x - (std::fabs(x) * 0x1p-52 + 0x1p-1074);
}

// A closed interval [lo, hi] of reals, with outward-rounded arithmetic.
struct Interval {
  double lo = 0, hi = 0;
  static Interval Exact(double x) { return {x, x}; }
};
inline Interval operator+(const Interval& a, const Interval& b) {
  return {RoundDown(a.lo + b.lo), RoundUp(a.hi + b.hi)};
}
inline Interval operator-(const Interval& a, const Interval& b) {
  return {RoundDown(a.lo - b.hi), RoundUp(a.hi - b.lo)};
}
inline Interval operator-(const Interval& a) {
  return {-a.hi, -a.lo};  // exact
}
// Each product is rounded outward on its own: the bound of the extreme exact product is then the
// extreme of the rounded bounds (no monotonicity of the rounding is needed).
inline Interval operator*(const Interval& a, const Interval& b) {
  const double p0 = a.lo * b.lo, p1 = a.lo * b.hi, p2 = a.hi * b.lo, p3 = a.hi * b.hi;
  const double lo0 = std::min(RoundDown(p0), RoundDown(p1)),
               lo1 = std::min(RoundDown(p2), RoundDown(p3));
  const double hi0 = std::max(RoundUp(p0), RoundUp(p1)), hi1 = std::max(RoundUp(p2), RoundUp(p3));
  return {std::min(lo0, lo1), std::max(hi0, hi1)};
}

// A convex polygon with exact double vertices (counter-clockwise), its outward edge normals
// (approximate doubles: directions to try, not exact normals) and its bounding box (exact).
struct FastPolygon {
  std::vector<double> x, y;
  std::vector<std::array<double, 2>> normals;
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;
  double max_abs_x = 0, max_abs_y = 0;  // max |x|, |y| over the vertices
  explicit FastPolygon(const geometry::Polygon2& counter_clockwise = {});
  int size() const { return static_cast<int>(x.size()); }
};

// The footprint as the filter sees it: a convex polygon that contains the exact footprint (equal
// to it for a disc, whose vertices are doubles), with an upper bound of its support function on
// each of its own edge normals.
struct FastFootprint {
  FastPolygon polygon;
  std::vector<double> normal_support;  // upper bound of h_F(normals[j])
};
FastFootprint MakeFastFootprint(const geometry::Polygon2& counter_clockwise_superset);

// The free space as the filter sees it, built from the same doubles as the exact free space:
// the workspace, its convex parts (when it is not convex) and the obstacles' convex parts in the
// order of ExactFreeSpace::parts(). `usable` is false if some coordinate is too large for the
// filter's error bounds (then the exact path decides everything).
struct FastFreeSpace {
  bool usable = false;
  bool workspace_convex = false;
  FastPolygon workspace;
  std::vector<FastPolygon> free_parts;  // a convex partition of a non-convex workspace
  std::vector<FastPolygon> parts;
  geometry::Box2 parts_box{0, 0, 0, 0};  // of all parts (broad phase)
};

// Checks a tube's inputs as ReachableSet::Build does (same conditions, same order) and returns the
// number of boxes it builds: all of them, or pieces + 1 if pieces >= 1. Throws
// std::invalid_argument.
std::size_t ValidateTube(const std::vector<geometry::Point2>& prediction,
                         const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                         int pieces);

// An upper bound of the double s that ChordScale (reachable_set.cpp) returns for a deviation
// sigma on a chord d with |d|^2 >= dd_lower > 0 (the exact box scale of the plan-chord frame).
double ChordScaleUpper(double sigma, double dd_lower);

// Counts of one filter run (what decided each piece-part pair of the proved pieces).
struct FilterCounts {
  int pieces_proved = 0;
  int pairs_by_boxes = 0;  // pairs whose outward-rounded bounding boxes are disjoint
  int pairs_by_axes = 0;   // pairs separated along a direction
};

// The filter of one tube (the inputs of ReachableSet::Build, already validated, with `boxes` its
// number of boxes), piece by piece. Keeps references to the footprint and the free space, which
// must outlive it (or the next Reset); not copyable (it holds per-tube scratch), and not for
// concurrent use.
class TubeFilter {
 public:
  // No tube yet (not usable); Reset gives it one.
  TubeFilter() = default;
  TubeFilter(const std::vector<geometry::Point2>& prediction, const std::vector<double>& sigma_a,
             const std::vector<double>& sigma_b, TubeFrame frame, const FastFootprint& footprint,
             const FastFreeSpace& free_space, std::size_t boxes);
  TubeFilter(const TubeFilter&) = delete;
  TubeFilter& operator=(const TubeFilter&) = delete;

  // The filter of another tube, as constructing it would be, in this filter's buffers: a filter
  // reused on tubes of at most as many boxes (and pieces of at most as many normals) allocates
  // nothing (the run-time loop's period, reach::PlanChecker).
  void Reset(const std::vector<geometry::Point2>& prediction, const std::vector<double>& sigma_a,
             const std::vector<double>& sigma_b, TubeFrame frame, const FastFootprint& footprint,
             const FastFreeSpace& free_space, std::size_t boxes);

  // Whether the filter can take this input at all (values within its range; plan chords in the
  // plan-chord frame not too short). If not, every piece goes to the exact path.
  bool usable() const { return usable_; }
  // True only if exact piece k (k < boxes - 1) lies in the closed workspace and meets no closed
  // obstacle part; false: don't know.
  bool ProvesSafe(int k, FilterCounts* counts);

 private:
  // Box k's four corners, each enclosed in an interval box (corners_[k]); false if some value is
  // out of the filter's range.
  bool EncloseBoxes(const std::vector<geometry::Point2>& prediction,
                    const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                    TubeFrame frame);
  bool ProvesPiece(int k, FilterCounts* counts);  // counts only this piece's pairs
  bool InWorkspace(int k, const geometry::Box2& box) const;
  bool Separated(int k, const FastPolygon& part, FilterCounts* counts);
  // Upper bound of the support function of piece k (without the footprint) in direction u.
  double CoreSupportUpper(int k, double ux, double uy) const;
  bool SeparatedAlong(int k, const FastPolygon& part, double ux, double uy, double footprint_upper);
  const std::vector<std::array<double, 2>>& CoreNormals(int k);

  struct BoxCorners {  // corner c in [lo_x[c], hi_x[c]] x [lo_y[c], hi_y[c]]
    std::array<double, 4> lo_x, hi_x, lo_y, hi_y;
  };
  const FastFootprint* footprint_ = nullptr;
  const FastFreeSpace* free_space_ = nullptr;
  std::size_t boxes_ = 0;
  bool usable_ = false;
  std::vector<BoxCorners> corners_;
  int normals_piece_ = -1;  // the piece of normals_ (built on demand)
  std::vector<std::array<double, 2>> normals_;
};

}  // namespace dtmr::reach::internal
