#pragma once
// Exact reachable polygons and the closed-set safety test (CGAL Epeck). Internal to reach/ and to
// the certificate writer: include it only in translation units that link dtmr::geometry_exact.
// The public, CGAL-free interface is reach/safe_set.hpp.
//
// Box k, the deviation tube at step k, is {p_k + s d_k + t perp(d_k) : |s| <= a_k, |t| <= b_k}:
//  - frame axes: d_k = (1, 0), a_k = sigma_x(k), b_k = sigma_y(k);
//  - frame plan-chord: d_k the plan's chord at step k (the exact difference of the plan's doubles,
//    (1, 0) if it is zero; reach::PlanChord), a_k and b_k doubles (within 1e-12 of the least)
//    with a_k^2 |d_k|^2 >= sigma_along(k)^2 and b_k^2 |d_k|^2 >= sigma_across(k)^2, checked
//    exactly: box k holds every point whose along and across deviations are within the sigmas.
// Piece k (k = 0..N-1) is hull(box k u box k+1) + F, F the footprint polygon (the robot's disc
// grown by the chord margin, circumscribed); the reachable set is the union of the pieces.
// Why this covers the robot's footprint between the samples: proofs/SOUNDNESS.md. Every
// coordinate is exact: nothing is rounded.
#include <CGAL/Bbox_2.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "geometry/exact.hpp"
#include "geometry/map.hpp"
#include "reach/interval_filter.hpp"
#include "reach/safe_set.hpp"

namespace dtmr::reach {

using geometry::ExactPoint;
using geometry::ExactPolygon;
using geometry::FT;

// Exact conversions between GMP rationals and Epeck numbers.
FT ToFt(const mpq_class& q);
mpq_class ToMpq(const FT& x);

namespace internal {
struct ExactFootprint {
  double radius = 0;
  mpq_class chord_margin;
  FootprintOptions options;
  FT grow;                   // r + m
  ExactPolygon polygon;      // strictly convex, counter-clockwise, around the origin
  std::array<FT, 4> bounds;  // of the polygon: xmin, ymin, xmax, ymax
  std::vector<geometry::Kernel::Vector_2> offsets, edges;  // its vertices and edges as vectors
  FastFootprint fast;  // the filter's double polygon containing it (equal for a disc)
};
}  // namespace internal

struct ReachableBox {  // {center + s d + t perp(d) : |s| <= a, |t| <= b}
  ExactPoint center;
  FT dx, dy, a, b;
};

// Where a vertex of a piece comes from: corner `corner` of box (step + box), plus footprint
// vertex `footprint`. Corners 0..3 are (-a, -b), (+a, -b), (+a, +b), (-a, +b) in the box's frame.
struct VertexSource {
  int box = 0, corner = 0, footprint = 0;
};

struct ReachablePiece {
  int step = 0;                       // joins boxes step and step + 1
  ExactPolygon hull;                  // convex, counter-clockwise (see ReachableSet::Hull)
  std::vector<VertexSource> sources;  // one per vertex of hull
  FT xmin, ymin, xmax, ymax;          // exact bounding box
  CGAL::Bbox_2 bbox;                  // outward-rounded double box of the same (a filter only)
  // Until the hull is needed: the hull of the two boxes, to be summed with the footprint.
  std::vector<ExactPoint> core;
  std::vector<VertexSource> core_sources;
};

// A point q of piece k written as q = (1 - lambda) from + lambda to + offset, with `from` in box
// k, `to` in box k + 1 and `offset` in the footprint: the certificate's collision witness.
struct PieceCoordinates {
  FT lambda;
  ExactPoint from, to, offset;
};

// Not for concurrent use: hulls are built lazily (copying or moving is fine).
class ReachableSet {
 public:
  // Throws std::invalid_argument for N < 1, mismatched lengths, negative or non-finite values.
  // With `pieces` >= 1 only pieces 0..pieces-1 are built (boxes 0..pieces, their chords still
  // taken from the whole prediction): the run-time loop's shorter safety horizon.
  static ReachableSet Build(const std::vector<geometry::Point2>& prediction,
                            const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                            TubeFrame frame, const Footprint& footprint, int pieces = -1);
  TubeFrame frame() const { return frame_; }
  const std::vector<ReachableBox>& boxes() const { return boxes_; }
  // Every piece with its hull built.
  const std::vector<ReachablePiece>& pieces() const;
  // The pieces with their bounding boxes; a hull may still be unbuilt (the sum of the boxes'
  // hull with the footprint is built on first use: most pieces are decided by their boxes).
  const std::vector<ReachablePiece>& bounds() const { return pieces_; }
  const ExactPolygon& Hull(int piece) const;
  const Footprint& footprint() const { return footprint_; }
  // The plan-chord scales a_k, b_k (doubles, see above); empty in frame axes.
  const std::vector<double>& scale_a() const { return scale_a_; }
  const std::vector<double>& scale_b() const { return scale_b_; }
  ExactPoint Corner(int box, int corner) const;
  // nullopt if q is not in piece k.
  std::optional<PieceCoordinates> Coordinates(int piece, const ExactPoint& q) const;

 private:
  explicit ReachableSet(Footprint footprint) : footprint_(std::move(footprint)) {}
  TubeFrame frame_ = TubeFrame::kAxes;
  Footprint footprint_;
  std::vector<ReachableBox> boxes_;
  mutable std::vector<ReachablePiece> pieces_;  // hulls built lazily (Hull); not shared
  std::vector<double> scale_a_, scale_b_;
};

// The free space: the workspace (convex or not) and the obstacles' convex parts, converted once.
// For certificates also the convex hull of the workspace, split into convex parts that are free
// (a convex partition of the workspace) or walls (of the pockets hull minus workspace).
class ExactFreeSpace {
 public:
  explicit ExactFreeSpace(const geometry::Map& map);
  struct Part {
    int obstacle = -1;     // its obstacle (-1: a part of the workspace's hull)
    int index = 0;         // its index among that obstacle's parts (or among the walls)
    ExactPolygon polygon;  // strictly convex, counter-clockwise
    FT xmin, ymin, xmax, ymax;
    CGAL::Bbox_2 bbox;
  };
  const ExactPolygon& workspace() const { return workspace_; }
  bool workspace_convex() const { return workspace_convex_; }
  const std::vector<Part>& parts() const { return parts_; }
  const ExactPolygon& hull() const { return hull_; }
  const std::vector<Part>& walls() const { return walls_; }
  const std::vector<ExactPolygon>& free_parts() const { return free_parts_; }
  // The same polygons in doubles, for the interval filter (reach/interval_filter.hpp).
  const internal::FastFreeSpace& fast() const { return fast_; }

 private:
  ExactPolygon workspace_, hull_;
  bool workspace_convex_ = false;
  std::vector<Part> parts_, walls_;
  std::vector<ExactPolygon> free_parts_;
  internal::FastFreeSpace fast_;
};

// a x + b y over the piece <= c <= a x + b y over the part; strict on one side for an obstacle
// part, possibly touching for a wall part (obstacle -1: the workspace is closed).
struct SeparationWitness {
  int piece = 0, obstacle = 0, part = 0;
  FT a, b, c;
};
// A point of piece `piece` inside obstacle `obstacle`, or (obstacle -1) outside the workspace.
struct CollisionWitness {
  int piece = 0, obstacle = -1, part = -1;
  ExactPoint point;
  PieceCoordinates where;
};

struct SafetyOptions {
  bool collect_witnesses = false;  // every separating line of pairs whose exact boxes meet
  bool stop_at_first_collision = true;
};

struct SafetyResult {
  Verdict verdict = Verdict::kUnknown;
  std::string summary;
  std::vector<SeparationWitness> separations;
  std::optional<CollisionWitness> collision;
  int box_rejections = 0;  // piece-part pairs decided by their bounding boxes
  int exact_tests = 0;     // piece-part pairs decided by the separating-axis test
};

// Exact closed-set test: kSafe iff every piece lies in the closed workspace and meets no closed
// obstacle part (touching is a collision). Bounding boxes first, then a separating-axis test on
// the edge normals of both convex polygons with exact orientation predicates.
SafetyResult CheckReachableSet(const ReachableSet& set, const ExactFreeSpace& free_space,
                               const SafetyOptions& options = {});

namespace internal {

// CheckReachableSet's one-line summary of a collision ("unsafe: piece k (steps k-k+1) ...").
std::string UnsafeSummary(const CollisionWitness& collision);

// Piece k of the set that ReachableSet::Build makes of these inputs, decided on its own and
// exactly: built from boxes k and k + 1 alone (the same chords, scales and hull as in the whole
// set) and tested as CheckReachableSet tests it (default options). The collision witness and the
// summary name piece k. Inputs as validated by ValidateTube.
SafetyResult CheckPieceExactly(const std::vector<geometry::Point2>& prediction,
                               const std::vector<double>& sigma_a,
                               const std::vector<double>& sigma_b, TubeFrame frame,
                               const Footprint& footprint, const ExactFreeSpace& free_space,
                               int piece);

// The run-time safety decision of one tube (DecidePlan, SafeControllerSet): the interval filter
// first, piece by piece in order; each piece it cannot prove safe is decided by CheckPieceExactly,
// and the first unsafe one ends the decision. The verdict is CheckReachableSet's on
// ReachableSet::Build(..., pieces), and so is the summary of an unsafe verdict (the first
// collision in the same order); a safe summary counts what decided the pairs. With
// `use_filter` false (or inputs the filter cannot take) the whole set is decided exactly.
struct TubeDecision {
  Verdict verdict = Verdict::kSafe;
  int pieces = 0, parts = 0;
  FilterCounts filter;  // pieces proved by the filter, and how
  int exact_pieces = 0, exact_box_rejections = 0, exact_tests = 0;
  std::string unsafe_summary;  // CheckReachableSet's, for an unsafe verdict
  std::string Summary() const;
};
TubeDecision DecideTube(const std::vector<geometry::Point2>& prediction,
                        const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                        TubeFrame frame, const Footprint& footprint,
                        const ExactFreeSpace& free_space, int pieces = -1, bool use_filter = true);
// The same decision, the filter's scratch taken from `filter` (TubeFilter::Reset): with the
// filter's buffers grown, a tube the filter proves safe piece by piece allocates nothing.
TubeDecision DecideTube(const std::vector<geometry::Point2>& prediction,
                        const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                        TubeFrame frame, const Footprint& footprint,
                        const ExactFreeSpace& free_space, int pieces, bool use_filter,
                        TubeFilter* filter);

}  // namespace internal

}  // namespace dtmr::reach
