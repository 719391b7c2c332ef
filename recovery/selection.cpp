#include "recovery/selection.hpp"

namespace dtmr::recovery {

const char* ToString(SelectionRule rule) {
  switch (rule) {
    case SelectionRule::kFailSafe:
      return "fail_safe";
    case SelectionRule::kConfident:
      return "confident";
    case SelectionRule::kResetLowestEta:
      return "reset_lowest_eta";
    case SelectionRule::kLowestWorstCase:
      return "lowest_worst_case";
    case SelectionRule::kDetection:
      return "detection";
    case SelectionRule::kDwell:
      return "dwell";
    case SelectionRule::kFallback:
      return "fallback";
    case SelectionRule::kNoSafeAction:
      return "no_safe_action";
    case SelectionRule::kWarmup:
      return "warmup";
  }
  return "unknown";
}

Selection SelectController(const std::vector<CandidateState>& candidates, double gamma,
                           double eta_star) {
  Selection s;
  // Pick the best by `better`, breaking ties towards the lower controller index.
  auto best = [&](auto eligible, auto key) {
    const CandidateState* chosen = nullptr;
    for (const auto& c : candidates) {
      if (!c.safe || !eligible(c)) continue;
      if (!chosen || key(c) < key(*chosen) ||
          (key(c) == key(*chosen) && c.controller < chosen->controller)) {
        chosen = &c;
      }
    }
    return chosen;
  };
  bool any_safe = false, all_missed = true;
  for (const auto& c : candidates) {
    if (!c.safe) continue;
    any_safe = true;
    all_missed = all_missed && c.latest_eta && *c.latest_eta > eta_star;
  }
  if (!any_safe) return s;

  if (const auto* c = best([&](const CandidateState& x) { return x.confidence >= gamma; },
                           [](const CandidateState& x) { return -x.confidence; })) {
    s.rule = SelectionRule::kConfident;
    s.controller = c->controller;
    return s;
  }
  if (all_missed) {
    const auto* c = best([](const CandidateState&) { return true; },
                         [](const CandidateState& x) { return *x.latest_eta; });
    s.rule = SelectionRule::kResetLowestEta;
    s.controller = c->controller;
    s.reset_confidences = true;
    return s;
  }
  const auto* c =
      best([&](const CandidateState& x) { return !x.latest_eta || *x.latest_eta <= eta_star; },
           [](const CandidateState& x) { return x.worst_case_deviation; });
  s.rule = SelectionRule::kLowestWorstCase;
  s.controller = c->controller;
  return s;
}

}  // namespace dtmr::recovery
