#pragma once
// The public face of reach/ (CGAL-free: the run-time loop and the CLI include it without CGAL's
// headers or -frounding-math). The exact machinery behind it is reach/reachable_set.hpp.
//
// The safe-controller set of the paper: controller c is safe iff, for every plausible failure f,
// its reachable set R_cf lies in the workspace and meets no obstacle. R_cf is c's prediction
// inflated by the deviation tube sigma[c][f] (in the bounds' frame, axes or plan-chord) and by
// the footprint of f: the robot's disc grown by f's chord margin, replaced by an exact polygon
// that contains it. Decided exactly (docs/certificates.md): an interval filter proves most pieces
// safe in microseconds and leaves every other piece to the exact test (reach/interval_filter.hpp);
// verdicts and unsafe summaries are those of the exact test alone.
#include <array>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <gmpxx.h>

#include "common/class_semantics.hpp"
#include "geometry/map.hpp"
#include "geometry/polygon.hpp"
#include "reach/deviation_bounds.hpp"

namespace dtmr::reach {

class ExactFreeSpace;
namespace internal {
struct ExactFootprint;
class TubeFilter;
}  // namespace internal

enum class Verdict { kSafe, kUnsafe, kUnknown, kNumericalFailure };
const char* ToString(Verdict verdict);

// The motion bounds of a failure's effective model over one period, and its chord margin, exact:
// |a| <= v_e |omega_e| with v_e = traction v <= traction v_max and
// |omega_e| <= steering omega_max max(1, |1 - speed_loss v_max|) + |yaw_drift| (the factor is
// linear in v, so its extremes are at v = 0 and v = v_max); wind adds no acceleration. The chord
// margin is geometry::ExactChordMargin(dt, speed, turn_rate).
struct MotionBounds {
  mpq_class dt, speed, turn_rate, chord_margin;
};
MotionBounds ComputeMotionBounds(double dt, double v_max, double omega_max, double traction,
                                 double steering, double speed_loss, double yaw_drift);

enum class FootprintShape { kDisc, kSquare };
const char* ToString(FootprintShape shape);  // "disc", "square"
bool ParseFootprintShape(const std::string& name, FootprintShape* shape);

struct FootprintOptions {
  FootprintShape shape = FootprintShape::kDisc;
  int sides = 16;  // kDisc: 8 to 16, a multiple of 4
  bool IsValid(std::string* why) const;
};

// The robot's disc of radius r grown by a chord margin m, as an exact convex polygon around the
// origin that contains the disc of radius r + m:
//   - kSquare: the square of half-width r + m (the disc's bounding box, exact);
//   - kDisc: a regular polygon circumscribed about the disc, edges tangent near the directions
//     2 pi i / sides (the axes among them, tilted by 1/512 rad so that no edge is parallel to an
//     axis), double coordinates, every edge line at distance >= r + m from the origin (verified
//     exactly when built). Its vertices are (1 / cos(pi / sides))(r + m) out, 2% at 16 sides,
//     against sqrt 2 for the square's corners; along the axes it reaches 1.0004 (r + m).
// A cheap-to-copy handle (the exact polygon is shared). Requires r + m > 0 for kDisc.
class Footprint {
 public:
  Footprint(double radius, const mpq_class& chord_margin, const FootprintOptions& options = {});
  double radius() const;
  const mpq_class& chord_margin() const;
  FootprintShape shape() const;
  std::string Name() const;  // "square", "disc16"
  // Vertices, counter-clockwise, as exact rationals.
  std::vector<std::array<mpq_class, 2>> Vertices() const;
  const internal::ExactFootprint& exact() const { return *impl_; }

 private:
  std::shared_ptr<const internal::ExactFootprint> impl_;
};

// The free space of a map, converted once to exact form (a cheap-to-copy handle).
class FreeSpace {
 public:
  explicit FreeSpace(const geometry::Map& map);
  const ExactFreeSpace& exact() const { return *impl_; }

 private:
  std::shared_ptr<const ExactFreeSpace> impl_;
};

struct PlanVerdict {
  Verdict verdict = Verdict::kUnknown;
  std::string summary;
};

// The verdict of one plan x_p(0..N) with its tube (half-widths along the frame's axes) and
// footprint: kSafe iff every piece lies in the closed workspace and meets no closed obstacle.
// Throws std::invalid_argument for mismatched lengths, N < 1 or negative / non-finite values.
PlanVerdict DecidePlan(const std::vector<geometry::Point2>& prediction,
                       const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                       TubeFrame frame, const Footprint& footprint, const FreeSpace& free_space);

struct CandidatePlan {
  std::string controller;
  std::vector<geometry::Point2> prediction;  // x_p(0..N)
  bool usable = true;                        // false: the solver gave no usable plan
};

struct ControllerSafety {
  std::string controller;
  Verdict verdict = Verdict::kUnknown;  // worst over the plausible failures
  std::string summary;                  // the deciding pair's summary
};

struct SafeSetResult {
  std::vector<std::string> safe;              // in candidate order
  std::vector<ControllerSafety> controllers;  // one per candidate
};

// `footprints` maps each plausible failure to its footprint (radius and chord margin). A
// controller is kNumericalFailure if its plan is unusable or not finite, kUnsafe if some pair is
// unsafe, kUnknown if some pair has no (bounded) sigma or the horizon differs, else kSafe. Throws
// std::invalid_argument if a plausible failure has no footprint. With `check_steps` >= 1 only the
// first check_steps pieces (steps 0..check_steps of the prediction and the bounds) are decided:
// the run-time loop's safety horizon. The tube frame is the bounds'.
SafeSetResult SafeControllerSet(const std::vector<CandidatePlan>& candidates,
                                const std::vector<std::string>& plausible_failures,
                                const DeviationBounds& bounds,
                                const std::map<std::string, Footprint>& footprints,
                                const FreeSpace& free_space, int check_steps = -1);

// SafeControllerSet one candidate at a time, into the caller's storage, with the interval filter's
// scratch kept from one call to the next: the run-time loop's check of each plan, every period.
// Once its buffers (and `summary`'s) have grown, a plan that the interval filter proves safe under
// every plausible failure is decided without a heap allocation; a piece the filter leaves to the
// exact test allocates (CGAL's exact numbers), and so does the text of an unsafe verdict. Not for
// concurrent use: one checker per thread.
class PlanChecker {
 public:
  PlanChecker();
  ~PlanChecker();
  DTMR_NO_COPY_NO_MOVE(PlanChecker);

  // The verdict and summary that SafeControllerSet gives the candidate {controller, prediction,
  // usable}, the summary written into `summary` (its buffer reused). Throws as it does. Adds to
  // exact_pieces() the pieces that went to the exact test.
  Verdict Decide(const std::string& controller, const std::vector<geometry::Point2>& prediction,
                 bool usable, const std::vector<std::string>& plausible_failures,
                 const DeviationBounds& bounds, const std::map<std::string, Footprint>& footprints,
                 const FreeSpace& free_space, int check_steps, std::string* summary);
  // The same with a prediction of its own under each plausible failure: predictions[i] is the
  // centre of the tube under plausible_failures[i] (the stop's plan rolled out in that failure's
  // model, docs/recovery.md). The verdicts combine as above, worst first.
  Verdict Decide(const std::string& controller,
                 std::span<const std::vector<geometry::Point2>* const> predictions, bool usable,
                 const std::vector<std::string>& plausible_failures, const DeviationBounds& bounds,
                 const std::map<std::string, Footprint>& footprints, const FreeSpace& free_space,
                 int check_steps, std::string* summary);
  // Pieces decided by the exact test so far (the filter could not prove them safe).
  long exact_pieces() const { return exact_pieces_; }

 private:
  std::unique_ptr<internal::TubeFilter> filter_;
  long exact_pieces_ = 0;
};

}  // namespace dtmr::reach
