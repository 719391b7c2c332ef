#pragma once
// The policies an episode can run under, by name: `none` (the nominal controller throughout),
// `dt-only` (the controller of the tree's single detection) and `full` with the kNN or the
// boundary-distance uncertainty scheme. The one place where policy, mode and uncertainty-scheme
// names are defined, parsed and printed (dtmr run, campaign, audit, demo; calibration.json,
// campaign.csv, runs.csv, audit.md).
#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "sim/safety_check.hpp"

namespace dtmr::recovery {

// How the recovery loop decides: from the tree's single detection, or the full method
// (plausible set, reachability, controller selection).
enum class Mode { kDtOnly, kFull };

// The uncertainty scheme of the plausible set: kNN perturbation or exact boundary distance.
enum class Uncertainty { kKnn, kBoundary };

inline constexpr std::array<Uncertainty, 2> kAllUncertainties{Uncertainty::kKnn,
                                                              Uncertainty::kBoundary};

// "knn", "boundary".
inline const char* ToString(Uncertainty scheme) {
  return scheme == Uncertainty::kKnn ? "knn" : "boundary";
}

inline std::optional<Uncertainty> ParseUncertainty(std::string_view name) {
  for (Uncertainty u : kAllUncertainties) {
    if (name == ToString(u)) return u;
  }
  return std::nullopt;
}

// What makes a driving plan safe in the full policy: defined with the scenario
// (sim/safety_check.hpp, `recovery.safety_check`), named here with the policies.
using sim::kAllSafetyChecks;
using sim::ParseSafetyCheck;
using sim::SafetyCheck;
using sim::SafetyCheckNames;
using sim::ToString;

enum class PolicyKind { kNone, kDtOnly, kFullKnn, kFullBoundary };

inline constexpr std::array<PolicyKind, 4> kAllPolicies{
    PolicyKind::kNone, PolicyKind::kDtOnly, PolicyKind::kFullKnn, PolicyKind::kFullBoundary};

// "none", "dt-only", "full-knn", "full-boundary".
inline const char* ToString(PolicyKind policy) {
  switch (policy) {
    case PolicyKind::kNone:
      return "none";
    case PolicyKind::kDtOnly:
      return "dt-only";
    case PolicyKind::kFullKnn:
      return "full-knn";
    case PolicyKind::kFullBoundary:
      return "full-boundary";
  }
  return "?";
}

inline std::optional<PolicyKind> ParsePolicy(std::string_view name) {
  for (PolicyKind p : kAllPolicies) {
    if (name == ToString(p)) return p;
  }
  return std::nullopt;
}

// "none, dt-only, full-knn, full-boundary", for messages.
inline std::string PolicyNames() {
  std::string out;
  for (PolicyKind p : kAllPolicies) out += (out.empty() ? "" : ", ") + std::string(ToString(p));
  return out;
}

inline bool IsFull(PolicyKind policy) {
  return policy == PolicyKind::kFullKnn || policy == PolicyKind::kFullBoundary;
}

// The recovery loop's policy (never kNone) and back.
inline PolicyKind PolicyOf(Mode mode, Uncertainty uncertainty) {
  if (mode == Mode::kDtOnly) return PolicyKind::kDtOnly;
  return uncertainty == Uncertainty::kKnn ? PolicyKind::kFullKnn : PolicyKind::kFullBoundary;
}
// kDtOnly for kNone and kDtOnly.
inline Mode ModeOf(PolicyKind policy) {
  return IsFull(policy) ? Mode::kFull : Mode::kDtOnly;
}
// The scheme of a full policy; kKnn (unused by the loop) otherwise.
inline Uncertainty UncertaintyOf(PolicyKind policy) {
  return policy == PolicyKind::kFullBoundary ? Uncertainty::kBoundary : Uncertainty::kKnn;
}

}  // namespace dtmr::recovery
