#pragma once
// Exact reachable polygons and the closed-set safety test (CGAL Epeck; include only where needed).
//
// For a prediction x_p(0..N) and per-axis bounds sigma(0..N), box k is centred at x_p(k) with
// half-widths sigma_x(k) + s, sigma_y(k) + s, where s = robot radius + chord margin. Piece k
// (k = 0..N-1) is the convex hull of boxes k and k+1; the reachable set is the union of the pieces.
//
// Why this covers the robot's footprint (docs/certificates.md has the derivation):
//  - the true position at t + k dt lies in the box of half-widths sigma(k) (deviation bound);
//  - between samples the true path stays within the chord margin of the straight chord joining two
//    such positions, and the chord lies in the hull of the two sigma-boxes (convexity);
//  - the disc of radius r + m around any such point lies in the square of half-width r + m, and
//    growing both boxes by that square before the hull is the same as growing the hull (Minkowski
//    sums distribute over convex hulls). The square is a superset of the disc (it is the axis-
//    aligned bounding box of the disc), so the inflation is sound, and its corners are exact.
// Every coordinate is an exact sum of doubles: nothing is rounded.
#include <CGAL/Bbox_2.h>

#include <optional>
#include <string>
#include <vector>

#include "geometry/exact.hpp"
#include "geometry/map.hpp"

namespace dtmr::reach {

using geometry::ExactPoint;
using geometry::ExactPolygon;
using geometry::FT;

// dt^2 v w / 8: the largest distance between an arc driven for dt at speed <= v and turn rate
// <= w (lateral acceleration <= v w) and its chord. Exact on the doubles.
FT ChordMargin(double dt, double speed_bound, double turn_rate_bound);

// The motion bounds of a failure's effective model over one period, and its chord margin:
// |a| <= v_e |omega_e| with v_e = traction v <= traction v_max and
// |omega_e| <= steering omega_max max(1, |1 - speed_loss v_max|) + |yaw_drift| (the factor is
// linear in v, so its extremes are at v = 0 and v = v_max); wind adds no acceleration. Exact.
struct MotionBounds {
  FT dt, speed, turn_rate, chord_margin;
};
MotionBounds ComputeMotionBounds(double dt, double v_max, double omega_max, double traction,
                                 double steering, double speed_loss, double yaw_drift);

struct ReachableBox {
  ExactPoint center;
  FT half_x, half_y;
};

struct ReachablePiece {
  int step = 0;               // joins boxes step and step + 1
  ExactPolygon hull;          // convex, counter-clockwise
  FT xmin, ymin, xmax, ymax;  // exact bounding box
  CGAL::Bbox_2 bbox;          // outward-rounded double box of the same (a filter only)
};

class ReachableSet {
 public:
  // Throws std::invalid_argument for N < 1, mismatched lengths, negative or non-finite values.
  static ReachableSet Build(const std::vector<geometry::Point2>& prediction,
                            const std::vector<double>& sigma_x, const std::vector<double>& sigma_y,
                            double robot_radius, const FT& chord_margin);
  const std::vector<ReachableBox>& boxes() const { return boxes_; }
  const std::vector<ReachablePiece>& pieces() const { return pieces_; }
  // The exact interval of lambda in [0, 1] for which `q` lies in the box
  // (1 - lambda) B_k + lambda B_{k+1} (piece k is the union of those boxes); nullopt if q is
  // not in piece k.
  std::optional<FT> LambdaOf(int piece, const ExactPoint& q) const;

 private:
  std::vector<ReachableBox> boxes_;
  std::vector<ReachablePiece> pieces_;
};

// The free space: the workspace (convex or not) and the obstacles' convex parts, converted once.
class ExactFreeSpace {
 public:
  explicit ExactFreeSpace(const geometry::Map& map);
  struct Part {
    int obstacle = -1;
    ExactPolygon polygon;  // convex, counter-clockwise
    FT xmin, ymin, xmax, ymax;
    CGAL::Bbox_2 bbox;
  };
  const ExactPolygon& workspace() const { return workspace_; }
  bool workspace_convex() const { return workspace_convex_; }
  const std::vector<Part>& parts() const { return parts_; }

 private:
  ExactPolygon workspace_;
  bool workspace_convex_ = false;
  std::vector<Part> parts_;
};

enum class Verdict { kSafe, kUnsafe, kUnknown, kNumericalFailure };
const char* ToString(Verdict verdict);

// a x + b y over the piece <= c <= a x + b y over the part, strict on one side.
struct SeparationWitness {
  int piece = 0, part = 0;
  FT a, b, c;
};
// A point of piece `piece` (with its lambda) inside obstacle part `part`, or, for part == -1,
// outside the workspace.
struct CollisionWitness {
  int piece = 0, part = -1;
  ExactPoint point;
  FT lambda;
};

struct SafetyOptions {
  bool collect_witnesses = false;  // every separation line of pairs whose exact boxes meet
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

}  // namespace dtmr::reach
