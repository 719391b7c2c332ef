#pragma once
// The policies an episode can run under, by name: `none` (the nominal controller throughout),
// `dt-only` (the controller of the tree's single detection) and `full` with the kNN or the
// boundary-distance uncertainty scheme. The one place where policy names are parsed and printed
// (dtmr run, campaign, demo; campaign.csv and runs.csv).
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace dtmr::recovery {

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

}  // namespace dtmr::recovery
