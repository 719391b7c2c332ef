#pragma once
// `dtmr audit`: the assumptions a "safe" verdict rests on, measured on fresh episodes under the
// run-time conditions (a random onset after the start, the recovery loop switching controllers
// and stopping), with seeds disjoint from training and calibration:
//   - tubes: the share of deployed plans that leave their deviation tube at some step while their
//     controller stays deployed and their failure acts, per controller-failure pair and overall,
//     for each estimator of the model (bounds-max/-conformal/-joint-conformal.json);
//   - plausible sets: the share of clean windows whose true failure is in the set, per failure,
//     for both schemes at the stated miscoverage; the held set during windows that span a switch;
//     coverage against mean set size over a grid of levels;
//   - the monitor: false alarms (a failure detected while nominal acts) and detection delays
//     (onset to the true failure in the plausible set, and to the detection).
// Every rate comes with a Wilson 95% interval; a rate "exceeds its level" when the whole
// interval lies beyond it (AuditReport::exceeded): the tubes overall for each estimator with a
// level, and the joint-conformal tubes pair by pair too (their level is per pair), the sets per
// failure, the false alarms.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/job_runner.hpp"
#include "common/statistics.hpp"
#include "reach/deviation_bounds.hpp"
#include "recovery/calibration.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

struct AuditOptions {
  int episodes = 200;  // fresh episodes (the failure labels take turns)
  std::uint64_t seed = 777;
  int threads = 0;
  Mode mode = Mode::kFull;
  Uncertainty uncertainty = Uncertainty::kKnn;
  double plausible_alpha = 0;               // 0: the scenario's
  std::optional<SafetyCheck> safety_check;  // RecoveryOptions::safety_check (unset: the scenario's)
  // The tubes audited, by estimator name ("max", "conformal", "joint-conformal"); the loop itself
  // decides with the model's bounds.json.
  std::map<std::string, reach::DeviationBounds> tubes;
  std::function<void(int, int)> progress;
  // When set, every episode that did not reach the goal is written there for replay
  // (DIR/episode-NNN-failure-outcome/: trajectory.csv, summary.json, trajectory.svg, plans.csv,
  // decisions.csv and its figures).
  std::string replay_dir;
  // Where the episodes' results are recorded for a resumed run (common/job_runner.hpp); RunAudit
  // appends what the episodes depend on to the caller's run id (which names the model).
  JobRecordOptions record;
  bool IsValid(std::string* why) const;
};

// One audited episode: how to reproduce it and how it ended.
struct EpisodeOutcome {
  int index = 0;
  std::string failure;
  std::uint64_t seed = 0;
  double onset = 0;     // +inf for nominal
  mpc::State start{};   // the jittered start it ran from
  std::string outcome;  // "goal", "collided", "stuck", or "timeout" (moving at the end)
  double end_time = 0, collision_time = -1, min_clearance = 0;
  int periods = 0, stopped_periods = 0, toggles = 0;
  int no_safe_action = 0, fallback = 0;  // periods the loop logged as such
  std::string last_rule;                 // the rule of the last period (the one before an impact)
};

// A count and its Wilson interval.
struct Rate {
  long k = 0, n = 0;
  Interval Wilson() const { return n > 0 ? WilsonInterval(k, n) : Interval{}; }
};

struct AuditReport {
  int episodes = 0, collided = 0, reached_goal = 0, stuck = 0;
  double plausible_alpha = 0, false_alarm_target = 0;
  // Tubes: [estimator][(controller, failure)] plans that left / plans; "*" for all pairs.
  std::map<std::string, std::map<std::pair<std::string, std::string>, Rate>> tube_violations;
  std::map<std::string, double> tube_alpha;  // the estimator's stated miscoverage (0 for max)
  // Plausible sets: [scheme][failure] windows whose failure was not in the set / windows.
  std::array<std::map<std::string, Rate>, 2> set_misses;
  std::array<double, 2> mean_set_size{};
  // The set in force during windows that span a switch (held) against clean windows.
  Rate held_misses, fresh_misses;
  // Coverage and mean set size per scheme over a grid of miscoverage levels.
  std::vector<double> levels;
  std::array<std::vector<double>, 2> level_coverage, level_size;
  // Monitor.
  Rate false_alarms;  // periods before the onset with a failure detected (the monitor's)
  // Clean windows before the onset at which the tree's own label is a failure (the monitor's
  // detection before recovery.detection_confirm; the two coincide when it is 1 but for the
  // periods of held evidence, which only the first counts).
  Rate tree_false_alarms;
  std::map<std::string, std::vector<double>> set_delays, detection_delays;  // per failure [s]
  // Which stated levels are exceeded beyond their interval, one line each.
  std::vector<std::string> exceeded;
  std::vector<EpisodeOutcome> outcomes;  // in episode order
};

AuditReport RunAudit(const sim::Scenario& scenario, const Model& model,
                     const AuditOptions& options);

// audit.md, audit.csv (metric,scope,k,n,rate,lo,hi,level,exceeded) and audit-sets.csv (scheme,
// alpha, coverage, mean set size).
std::string AuditMarkdown(const sim::Scenario& scenario, const AuditReport& report,
                          const AuditOptions& options);
std::string AuditCsv(const AuditReport& report);
std::string AuditSetsCsv(const AuditReport& report);
// audit-episodes.csv: one row per episode (EpisodeOutcome; the onset cell is empty for nominal).
std::string AuditEpisodesCsv(const AuditReport& report);
// Coverage against mean set size for both schemes (SVG).
std::string AuditSetsSvg(const AuditReport& report, const std::string& title);

}  // namespace dtmr::recovery
