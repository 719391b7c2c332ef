#include "cli/options.hpp"

#include <charconv>
#include <cmath>

#include "common/exact_double.hpp"
#include "common/input_error.hpp"

namespace dtmr::cli {
namespace {

std::string Quoted(const std::string& s) {
  return "'" + s + "'";
}

// A bound for messages: integers in full ("1000000000", not "1e+09").
std::string Bound(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  return FormatDouble(v);
}

// Whole-string parse of a decimal integer into T; false on a sign T cannot hold, a fraction,
// trailing characters or overflow.
template <class T>
bool ParseInteger(const std::string& text, T* value) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;  // from_chars takes no '+'
  const auto [end, ec] = std::from_chars(first, last, *value);
  return ec == std::errc() && end == last && first != last;
}

}  // namespace

CLI::Validator IntegerIn(long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& input) -> std::string {
        long long v = 0;
        if (!ParseInteger(input, &v) || v < lo || v > hi) {
          return "must be an integer in " + range + ", got " + Quoted(input);
        }
        return {};
      },
      "INT in " + range);
}

CLI::Validator Seed() {
  const std::string range =
      "[0, " + std::to_string(std::numeric_limits<std::uint64_t>::max()) + "]";
  return CLI::Validator(
      [range](std::string& input) -> std::string {
        std::uint64_t v = 0;
        if (input.empty() || input[0] == '-' || !ParseInteger(input, &v)) {
          return "must be an integer in " + range + ", got " + Quoted(input);
        }
        return {};
      },
      "UINT64");
}

CLI::Validator NumberIn(double lo, double hi, bool lo_open, bool hi_open) {
  const std::string range =
      std::string(lo_open ? "(" : "[") + Bound(lo) + ", " +
      (std::isinf(hi) ? std::string("inf)") : Bound(hi) + (hi_open ? ")" : "]"));
  return CLI::Validator(
      [lo, hi, lo_open, hi_open, range](std::string& input) -> std::string {
        double v = 0;
        if (!ParseFiniteDouble(input, &v)) {
          return "must be a finite number in " + range + ", got " + Quoted(input);
        }
        if (v < lo || (lo_open && v == lo) || v > hi || (hi_open && v == hi)) {
          return "must be in " + range + ", got " + Quoted(input);
        }
        return {};
      },
      "NUMBER in " + range);
}

CLI::Validator OneOf(std::vector<std::string> names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return CLI::Validator(
      [names, list](std::string& input) -> std::string {
        for (const auto& n : names) {
          if (input == n) return {};
        }
        return "must be one of " + list + ", got " + Quoted(input);
      },
      "{" + list + "}");
}

CLI::Validator PolicyName(bool allow_full, bool allow_none) {
  std::vector<std::string> names;
  for (recovery::PolicyKind p : recovery::kAllPolicies) {
    if (allow_none || p != recovery::PolicyKind::kNone) names.push_back(recovery::ToString(p));
  }
  if (allow_full) names.insert(names.end() - 2, "full");
  return OneOf(names);
}

void CheckOnset(const sim::Scenario& scenario, double onset) {
  if (onset >= 0 && !(onset <= scenario.duration)) {
    throw InputError("command line", 0, "--onset",
                     "must be in [0, " + FormatDouble(scenario.duration) +
                         "] (the scenario's duration), got " + FormatDouble(onset));
  }
}

namespace {

constexpr reach::Estimator kEstimators[] = {reach::Estimator::kMax, reach::Estimator::kConformal,
                                            reach::Estimator::kJointConformal};
constexpr reach::TubeFrame kFrames[] = {reach::TubeFrame::kAxes, reach::TubeFrame::kPlanChord};

template <class Enum, std::size_t N>
std::vector<std::string> NamesOf(const Enum (&values)[N]) {
  std::vector<std::string> names;
  for (Enum v : values) names.push_back(reach::ToString(v));
  return names;
}

template <class Enum, std::size_t N>
Enum ParseNamed(const Enum (&values)[N], const std::string& name, const std::string& flag) {
  std::string list;
  for (Enum v : values) {
    if (name == reach::ToString(v)) return v;
    list += (list.empty() ? "" : ", ") + std::string(reach::ToString(v));
  }
  throw InputError("command line", 0, flag, "must be one of " + list + ", got '" + name + "'");
}

}  // namespace

CLI::Validator EstimatorName() {
  return OneOf(NamesOf(kEstimators));
}

CLI::Validator FrameName() {
  return OneOf(NamesOf(kFrames));
}

reach::Estimator ParseEstimator(const std::string& name, const std::string& flag) {
  return ParseNamed(kEstimators, name, flag);
}

reach::TubeFrame ParseFrame(const std::string& name, const std::string& flag) {
  return ParseNamed(kFrames, name, flag);
}

CLI::Validator UncertaintyName() {
  std::vector<std::string> names;
  for (recovery::Uncertainty u : recovery::kAllUncertainties) names.push_back(ToString(u));
  return OneOf(names);
}

CLI::Validator SafetyCheckName() {
  std::vector<std::string> names;
  for (recovery::SafetyCheck c : recovery::kAllSafetyChecks) names.push_back(ToString(c));
  return OneOf(names);
}

std::optional<recovery::SafetyCheck> ParseSafetyCheckFlag(const std::string& name) {
  if (name.empty()) return std::nullopt;
  const auto c = recovery::ParseSafetyCheck(name);
  if (!c) {  // SafetyCheckName() refuses it while parsing
    throw InputError("command line", 0, "--safety-check",
                     "must be one of " + recovery::SafetyCheckNames() + ", got '" + name + "'");
  }
  return *c;
}

void AddSafetyCheckOption(CLI::App* command, std::string* name) {
  command
      ->add_option("--safety-check", *name,
                   "What makes a driving plan safe: horizon (its reachable set over the safety "
                   "horizon), backup (its next step, and the stop or a hold from there), "
                   "horizon-and-backup (both), horizon-or-backup (either) (default: the "
                   "scenario's recovery.safety_check); docs/recovery.md")
      ->check(SafetyCheckName());
}

recovery::PolicyKind RunPolicyOf(const std::string& policy, const std::string& uncertainty) {
  if (policy == "full") {
    const auto u = recovery::ParseUncertainty(uncertainty);
    if (!u) {  // UncertaintyName() refuses it while parsing
      throw InputError("command line", 0, "--uncertainty",
                       "must be one of knn, boundary, got '" + uncertainty + "'");
    }
    return recovery::PolicyOf(recovery::Mode::kFull, *u);
  }
  const auto p = recovery::ParsePolicy(policy);
  if (!p) {  // PolicyName(true) refuses it while parsing; a caller that skipped that gets this
    throw InputError(
        "command line", 0, "--policy",
        "must be one of none, dt-only, full, full-knn, full-boundary, got '" + policy + "'");
  }
  return *p;
}

}  // namespace dtmr::cli
