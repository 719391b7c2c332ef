#pragma once
// The paper's controller-selection rule, as a pure function so that it can be tested and so that
// a decisions log can be replayed against it.
//
// Over the candidates (controllers tuned for a plausible failure, plus any controller whose
// confidence has reached gamma):
//  1. no candidate is safe                      -> fail-safe (the loop's own step, below);
//  2. a safe controller has confidence >= gamma -> deploy it (the most confident such one);
//  3. every safe controller has been deployed and missed eta* at its latest deployment
//                                               -> reset the confidences to uniform and deploy
//                                                  the safe controller with the lowest latest eta;
//  4. otherwise                                 -> among the safe controllers not known to miss,
//                                                  the one with the lowest worst-case deviation
//                                                  over the plausible failures.
// Ties break towards the lower controller index (the scenario's order).
#include <optional>
#include <string>
#include <vector>

namespace dtmr::recovery {

// How the run-time loop decided a period. The first four are the paper's rule; the rest are the
// loop's own steps (recovery/recovery_loop.hpp):
//   kDwell         the deployed controller (or the stop) kept within its dwell time, still safe;
//   kFailSafe      no candidate safe: the stop, whose own reachable set is safe;
//   kFallback      the stop is not safe either: another library controller that is;
//   kNoSafeAction  nothing is safe: the stop is applied and the period is logged as such;
//   kDetection     the dt-only policy (the detection's controller, no checks);
//   kWarmup        dt-only before its first clean evidence window (the nominal controller).
enum class SelectionRule {
  kFailSafe,
  kConfident,
  kResetLowestEta,
  kLowestWorstCase,
  kDetection,
  kDwell,
  kFallback,
  kNoSafeAction,
  kWarmup,
};
const char* ToString(SelectionRule rule);

struct CandidateState {
  int controller = -1;
  bool safe = false;
  double worst_case_deviation = 0;  // max over plausible failures of the bound's worst step [m]
  double confidence = 0;
  std::optional<double> latest_eta;  // at its latest deployment; empty if never deployed
};

struct Selection {
  SelectionRule rule = SelectionRule::kFailSafe;
  int controller = -1;  // -1: no safe candidate (the loop's fail-safe step decides)
  bool reset_confidences = false;
};

Selection SelectController(const std::vector<CandidateState>& candidates, double gamma,
                           double eta_star);

}  // namespace dtmr::recovery
