#pragma once
// Command-line option checks shared by every dtmr command: each numeric flag gets a range that is
// checked by CLI11 while parsing, before any work starts, with the range in the message
// ("--seed: must be an integer in [0, 18446744073709551615], got '-3'"); names that select a mode
// (policies, estimators, metrics) are checked against their one list.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "reach/deviation_bounds.hpp"
#include "recovery/policy.hpp"
#include "sim/scenario.hpp"

namespace dtmr::cli {

// A decimal integer in [lo, hi] (no sign for lo >= 0, no fraction, no exponent, no overflow).
CLI::Validator IntegerIn(long long lo, long long hi);
// A seed: a decimal integer in [0, 2^64 - 1].
CLI::Validator Seed();
// A finite number in [lo, hi] ("nan", "inf" and overflow such as 1e400 are refused); with
// `lo_open` / `hi_open`, lo / hi itself is excluded.
CLI::Validator NumberIn(double lo, double hi, bool lo_open = false, bool hi_open = false);
// One of `names`, listed in the message.
CLI::Validator OneOf(std::vector<std::string> names);

// The policies of `dtmr campaign --policies` (none, dt-only, full-knn, full-boundary); `run`
// also accepts `full`, whose uncertainty scheme --uncertainty chooses.
// `allow_none` false: the loop's policies only (dtmr audit).
CLI::Validator PolicyName(bool allow_full, bool allow_none = true);
// knn, boundary.
CLI::Validator UncertaintyName();
// horizon, horizon-and-backup, backup, horizon-or-backup (recovery::SafetyCheck).
CLI::Validator SafetyCheckName();
// The safety check named by --safety-check (empty: none given, the scenario's); InputError
// naming the flag for anything else.
std::optional<recovery::SafetyCheck> ParseSafetyCheckFlag(const std::string& name);
// `--safety-check NAME` on `command`, stored as text in `name` (parsed by ParseSafetyCheckFlag).
void AddSafetyCheckOption(CLI::App* command, std::string* name);
// The policy named by `run --policy NAME [--uncertainty knn|boundary]`.
recovery::PolicyKind RunPolicyOf(const std::string& policy, const std::string& uncertainty);

// The deviation-bound estimators (max, conformal, joint-conformal) and tube frames (axes,
// plan-chord), named as reach::ToString names them.
CLI::Validator EstimatorName();
CLI::Validator FrameName();
// The estimator / frame named by `flag`; InputError naming the flag for anything else (the
// validators above refuse it while parsing).
reach::Estimator ParseEstimator(const std::string& name, const std::string& flag);
reach::TubeFrame ParseFrame(const std::string& name, const std::string& flag);

// An --onset given (>= 0) must lie in [0, the scenario's duration]; InputError otherwise.
void CheckOnset(const sim::Scenario& scenario, double onset);

// The largest --threads value (0: all cores).
inline constexpr int kMaxThreads = 1024;

}  // namespace dtmr::cli
