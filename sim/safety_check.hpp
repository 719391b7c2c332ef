#pragma once
// What makes a driving plan safe in the recovery loop's full policy: a scenario setting
// (`recovery.safety_check`) and a run option (`--safety-check`); recovery/policy.hpp names it with
// the policies. The one place where these names are defined, parsed and printed.
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace dtmr::sim {

// What makes a driving plan safe in the full policy (the stop itself is always checked until it
// is at rest, docs/recovery.md; recovery/policy.hpp names it with the policies):
//  - kHorizon: its reachable set over the safety horizon (the paper's check; the default);
//  - kHorizonAndBackup: that, and the stop from its step 1, grown by its tube there, to rest;
//  - kBackup: its step 1, and the stop from there to rest. Whatever the next period finds, a
//    checked stop remains, so the rest of the plan need not be safe: far less conservative near
//    obstacles, but a stop is no safe state under a drift (wind), where little passes;
//  - kHorizonOrBackup: either of the two. Every applied input has a continuation checked safe
//    over at least the safety horizon: the plan itself, or the stop from where it leads.
enum class SafetyCheck { kHorizon, kHorizonAndBackup, kBackup, kHorizonOrBackup };

inline constexpr std::array<SafetyCheck, 4> kAllSafetyChecks{
    SafetyCheck::kHorizon, SafetyCheck::kHorizonAndBackup, SafetyCheck::kBackup,
    SafetyCheck::kHorizonOrBackup};

// "horizon", "horizon-and-backup", "backup", "horizon-or-backup".
inline const char* ToString(SafetyCheck check) {
  switch (check) {
    case SafetyCheck::kHorizon:
      return "horizon";
    case SafetyCheck::kHorizonAndBackup:
      return "horizon-and-backup";
    case SafetyCheck::kBackup:
      return "backup";
    case SafetyCheck::kHorizonOrBackup:
      return "horizon-or-backup";
  }
  return "?";
}

inline std::optional<SafetyCheck> ParseSafetyCheck(std::string_view name) {
  for (SafetyCheck c : kAllSafetyChecks) {
    if (name == ToString(c)) return c;
  }
  return std::nullopt;
}

// "horizon, horizon-and-backup, backup, horizon-or-backup", for messages.
inline std::string SafetyCheckNames() {
  std::string out;
  for (SafetyCheck c : kAllSafetyChecks)
    out += (out.empty() ? "" : ", ") + std::string(ToString(c));
  return out;
}

}  // namespace dtmr::sim
