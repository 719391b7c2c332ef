#include "reach/safe_set.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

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

// A plan the reachability stage can use: two positions or more, all finite.
bool UsablePrediction(const std::vector<geometry::Point2>& prediction) {
  bool finite = prediction.size() >= 2;
  for (const auto& p : prediction) finite = finite && std::isfinite(p.x) && std::isfinite(p.y);
  return finite;
}

}  // namespace

PlanChecker::PlanChecker() : filter_(std::make_unique<internal::TubeFilter>()) {}
PlanChecker::~PlanChecker() = default;

Verdict PlanChecker::Decide(const std::string& controller,
                            const std::vector<geometry::Point2>& prediction, bool usable,
                            const std::vector<std::string>& plausible_failures,
                            const DeviationBounds& bounds,
                            const std::map<std::string, Footprint>& footprints,
                            const FreeSpace& free_space, int check_steps, std::string* summary) {
  constexpr std::size_t kMaxFailures = 64;  // the loop's plausible sets are 64-bit masks
  DTMR_THROW_UNLESS(
      plausible_failures.size() <= kMaxFailures,
      "at most " << kMaxFailures << " plausible failures, got " << plausible_failures.size());
  if (!usable || !UsablePrediction(prediction)) {
    summary->assign("no usable, finite plan");
    return Verdict::kNumericalFailure;
  }
  std::array<const std::vector<geometry::Point2>*, kMaxFailures> same;
  same.fill(&prediction);
  return Decide(
      controller,
      std::span<const std::vector<geometry::Point2>* const>(same.data(), plausible_failures.size()),
      usable, plausible_failures, bounds, footprints, free_space, check_steps, summary);
}

Verdict PlanChecker::Decide(const std::string& controller,
                            std::span<const std::vector<geometry::Point2>* const> predictions,
                            bool usable, const std::vector<std::string>& plausible_failures,
                            const DeviationBounds& bounds,
                            const std::map<std::string, Footprint>& footprints,
                            const FreeSpace& free_space, int check_steps, std::string* summary) {
  DTMR_THROW_UNLESS(predictions.size() == plausible_failures.size(),
                    predictions.size() << " predictions for " << plausible_failures.size()
                                       << " plausible failures");
  for (const auto& f : plausible_failures) {
    DTMR_THROW_UNLESS(footprints.count(f), "no footprint (chord margin) for failure " << f);
  }
  Verdict verdict = Verdict::kSafe;
  summary->assign("safe under every plausible failure");
  bool finite = usable;
  for (const auto* prediction : predictions) finite = finite && UsablePrediction(*prediction);
  if (!finite) {
    summary->assign("no usable, finite plan");
    return Verdict::kNumericalFailure;
  }
  // A verdict worse than the controller's so far becomes its verdict, and its text the summary.
  auto worse = [&](Verdict v, const std::string& f) {
    if (Rank(v) <= Rank(verdict)) return false;
    verdict = v;
    summary->assign("under ").append(f).append(": ");
    return true;
  };
  for (std::size_t i = 0; i < plausible_failures.size(); ++i) {
    const std::string& f = plausible_failures[i];
    const std::vector<geometry::Point2>& prediction = *predictions[i];
    const PairBounds* b = bounds.FindForPlan(controller, f, prediction);
    if (!b || !b->Bounded() || b->sigma_x.size() != prediction.size()) {
      if (worse(Verdict::kUnknown, f)) {
        summary->append(!b ? "no bounds" : !b->Bounded() ? "unbounded sigma" : "horizon differs");
      }
      continue;
    }
    // The interval filter, then the exact test of the pieces it leaves open: the verdict (and an
    // unsafe summary) of Build + CheckReachableSet.
    const auto d =
        internal::DecideTube(prediction, b->sigma_x, b->sigma_y, bounds.frame(), footprints.at(f),
                             free_space.exact(), check_steps, true, filter_.get());
    exact_pieces_ += d.exact_pieces;
    if (worse(d.verdict, f)) summary->append(d.unsafe_summary);  // d.Summary() when not safe
    if (d.verdict == Verdict::kUnsafe) break;                    // cannot get better
  }
  return verdict;
}

SafeSetResult SafeControllerSet(const std::vector<CandidatePlan>& candidates,
                                const std::vector<std::string>& plausible_failures,
                                const DeviationBounds& bounds,
                                const std::map<std::string, Footprint>& footprints,
                                const FreeSpace& free_space, int check_steps) {
  for (const auto& f : plausible_failures) {
    DTMR_THROW_UNLESS(footprints.count(f), "no footprint (chord margin) for failure " << f);
  }
  PlanChecker checker;
  SafeSetResult out;
  for (const auto& c : candidates) {
    ControllerSafety s;
    s.controller = c.controller;
    s.verdict = checker.Decide(c.controller, c.prediction, c.usable, plausible_failures, bounds,
                               footprints, free_space, check_steps, &s.summary);
    if (s.verdict == Verdict::kSafe) out.safe.push_back(c.controller);
    out.controllers.push_back(std::move(s));
  }
  return out;
}

}  // namespace dtmr::reach
