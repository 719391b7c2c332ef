#include "reach/safe_set.hpp"

#include <algorithm>

#include <cmath>

#include "common/throw.hpp"

namespace dtmr::reach {

SafeSetResult SafeControllerSet(const std::vector<CandidatePlan>& candidates,
                                const std::vector<std::string>& plausible_failures,
                                const DeviationBounds& bounds,
                                const std::map<std::string, FT>& chord_margins, double robot_radius,
                                const ExactFreeSpace& free_space, int check_steps) {
  for (const auto& f : plausible_failures) {
    DTMR_THROW_UNLESS(chord_margins.count(f), "no chord margin for failure " << f);
  }
  // Worse verdicts override better ones: safe < unknown < unsafe < numerical failure.
  auto rank = [](Verdict v) {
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
  };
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
      const PairBounds* b = bounds.Find(c.controller, f);
      Verdict v;
      std::string why;
      if (bounds.frame() != TubeFrame::kAxes) {
        v = Verdict::kUnknown;
        why = "under " + f + ": this geometry decides axis-aligned tubes only";
      } else if (!b || !b->Bounded() || b->sigma_x.size() != c.prediction.size()) {
        v = Verdict::kUnknown;
        why = "under " + f + ": " +
              (!b              ? "no bounds"
               : !b->Bounded() ? "unbounded sigma"
                               : "horizon differs");
      } else {
        const std::size_t n = check_steps >= 1
                                  ? std::min<std::size_t>(c.prediction.size(), check_steps + 1)
                                  : c.prediction.size();
        const std::vector<geometry::Point2> points(c.prediction.begin(), c.prediction.begin() + n);
        const std::vector<double> sx(b->sigma_x.begin(), b->sigma_x.begin() + n);
        const std::vector<double> sy(b->sigma_y.begin(), b->sigma_y.begin() + n);
        const auto set = ReachableSet::Build(points, sx, sy, robot_radius, chord_margins.at(f));
        const auto r = CheckReachableSet(set, free_space);
        v = r.verdict;
        why = "under " + f + ": " + r.summary;
      }
      if (rank(v) > rank(s.verdict)) {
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
