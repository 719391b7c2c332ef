#include "reach/safe_set.hpp"

#include <algorithm>
#include <cmath>

#include "common/throw.hpp"
#include "reach/reachable_set.hpp"

namespace dtmr::reach {

namespace {

// Worse verdicts override better ones: safe < unknown < unsafe < numerical failure.
int Rank(Verdict v) {
  switch (v) {
    case Verdict::kSafe:
      return 0;
    case Verdict::kUnknown:
      return 1;
    case Verdict::kUnsafe:
      return 2;
    case Verdict::kNumericalFailure:
      return 3;
  }
  return 3;
}

}  // namespace

SafeSetResult SafeControllerSet(const std::vector<CandidatePlan>& candidates,
                                const std::vector<std::string>& plausible_failures,
                                const DeviationBounds& bounds,
                                const std::map<std::string, Footprint>& footprints,
                                const FreeSpace& free_space, int check_steps) {
  for (const auto& f : plausible_failures) {
    DTMR_THROW_UNLESS(footprints.count(f), "no footprint (chord margin) for failure " << f);
  }
  SafeSetResult out;
  for (const auto& c : candidates) {
    ControllerSafety s;
    s.controller = c.controller;
    s.verdict = Verdict::kSafe;
    s.summary = "safe under every plausible failure";
    bool finite = c.usable && c.prediction.size() >= 2;
    for (const auto& p : c.prediction) finite = finite && std::isfinite(p.x) && std::isfinite(p.y);
    if (!finite) {
      s.verdict = Verdict::kNumericalFailure;
      s.summary = "no usable, finite plan";
    }
    for (std::size_t i = 0; i < plausible_failures.size() && finite; ++i) {
      const std::string& f = plausible_failures[i];
      const PairBounds* b = bounds.FindForPlan(c.controller, f, c.prediction);
      Verdict v;
      std::string why;  // built only for a verdict that becomes the controller's
      if (!b || !b->Bounded() || b->sigma_x.size() != c.prediction.size()) {
        v = Verdict::kUnknown;
        why = "under " + f + ": " +
              (!b              ? "no bounds"
               : !b->Bounded() ? "unbounded sigma"
                               : "horizon differs");
      } else {
        // The interval filter, then the exact test of the pieces it leaves open: the verdict
        // (and an unsafe summary) of Build + CheckReachableSet.
        const auto d = internal::DecideTube(c.prediction, b->sigma_x, b->sigma_y, bounds.frame(),
                                            footprints.at(f), free_space.exact(), check_steps);
        v = d.verdict;
        if (Rank(v) > Rank(s.verdict)) why = "under " + f + ": " + d.Summary();
      }
      if (Rank(v) > Rank(s.verdict)) {
        s.verdict = v;
        s.summary = why;
      }
      if (v == Verdict::kUnsafe) break;  // cannot get better
    }
    if (s.verdict == Verdict::kSafe) out.safe.push_back(c.controller);
    out.controllers.push_back(std::move(s));
  }
  return out;
}

}  // namespace dtmr::reach
