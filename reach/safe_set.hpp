#pragma once
// The safe-controller set of the paper: controller c is safe iff, for every plausible failure f,
// its reachable set R_cf (c's prediction inflated by sigma[c][f], the robot radius and f's chord
// margin) lies in the workspace and meets no obstacle. Decided exactly (CheckReachableSet).
#include <map>
#include <string>
#include <vector>

#include "reach/deviation_bounds.hpp"
#include "reach/reachable_set.hpp"

namespace dtmr::reach {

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

// `chord_margins` maps each plausible failure to its exact chord margin. A controller is
// kNumericalFailure if its plan is unusable or not finite, kUnsafe if some pair is unsafe,
// kUnknown if some pair has no (bounded) sigma or the horizon differs, else kSafe.
// Throws std::invalid_argument if a plausible failure has no chord margin. With
// `check_steps` >= 1 only the first check_steps pieces (steps 0..check_steps of the prediction and
// the bounds) are decided: the run-time loop's safety horizon.
SafeSetResult SafeControllerSet(const std::vector<CandidatePlan>& candidates,
                                const std::vector<std::string>& plausible_failures,
                                const DeviationBounds& bounds,
                                const std::map<std::string, FT>& chord_margins, double robot_radius,
                                const ExactFreeSpace& free_space, int check_steps = -1);

}  // namespace dtmr::reach
