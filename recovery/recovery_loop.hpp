#pragma once
// The run-time monitor-and-recover loop, one call per control period (sim::Policy::Act), usable
// from a robot's own loop as well as from the simulator. Each period:
//  1. Evidence (recovery/evidence.hpp): if the window [t - L, t] is clean (one controller
//     deployed over all of it), alpha(t), eta = ||alpha|| and the Bayesian confidence update of
//     that controller, the tree's label T(alpha) with its explanation, the monitor's detection
//     (that label once it has come recovery.detection_confirm clean windows in a row:
//     ConfirmedDetection), and the calibrated plausible set (recovery/calibration.hpp) plus the
//     tree's label, with the operator's overrides. Otherwise the last clean evidence is held;
//     before the first clean window every failure is plausible.
//  2. Dwell: the deployed controller (or the stop) is kept for `dwell` periods after it was
//     chosen, as long as it stays safe: every choice is followed by one clean evidence window.
//  3. Candidates (controllers tuned for a plausible failure, any with confidence >= gamma, and the
//     deployed one) solve their MPCs; a candidate is safe iff its plan is deployable (the solver
//     converged) and its exact reachable set is in free space for every plausible failure, over
//     the safety horizon or, by RecoveryOptions::safety_check, up to its backup stop.
//  4. Selection by the paper's rule (recovery/selection.hpp). With no safe candidate, the stop
//     (mpc::BrakeController), if its own reachable set under every plausible failure is safe
//     until it is at rest and no plausible failure drifts (under wind rest is no fixed point:
//     the stop is then no fail-safe, nor a backup); else the safe hold (scenario
//     `recovery.holds`: a controller holding a waiting reference point against a drift) with the
//     smallest worst case; else any other library controller that is safe (the fallback); else
//     nothing is safe: the period is logged as kNoSafeAction, and the stop is applied, or while
//     a drifting failure is plausible (the stop then surely moves) the plan of a controller that
//     models the drift whose reachable set is proven clear for the most steps
//     (SelectLongestClear).
//  5. The chosen plan's first input is applied; the period is pushed to the evidence buffer.
// Policy kDtOnly deploys the controller of the tree's label at the last clean window (the
// paper's monitor, whatever recovery.detection_confirm): no uncertainty, no reachability, no
// validation (the paper's magenta path).
// Memory is bounded: the evidence buffer keeps L periods; decision records are streamed to
// `on_decision` and kept only if `keep_decisions`.
//
// Allocation (issue 13): the loop owns the period's storage (the candidates' plans and
// positions, the decision record, the reachability check's scratch) and reuses it, so that once
// it has grown in the first periods, a period of ActInto with an action reused from the period
// before allocates nothing on the heap, with keep_decisions false and no on_decision (or one
// that does not allocate), as long as the interval filter proves every piece of the period's
// reachable sets safe (tests/recovery/period_allocation_test.cpp: policy kFull, both schemes).
// What still allocates: keeping records (keep_decisions copies each one); Act, which returns a
// new action and so a new plan (its inputs and states); a piece that the filter leaves to the
// exact test (CGAL's exact numbers: every unsafe verdict, pieces near contact, and tubes the
// filter cannot take, such as a backup stop plan whose chords shrink as it comes to rest, in the
// plan-chord frame) and the text of such a verdict; the first use of a backup footprint grown by a
// new margin (a cache); a hold's backup plan (ControllerBank::HoldPlanFrom); a controller without
// an in-place solve (pure pursuit); and an explanation, list entry or reason longer than its buffer
// so far. exact_pieces() counts the pieces decided exactly.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mpc/controller.hpp"
#include "reach/safe_set.hpp"
#include "recovery/calibration.hpp"
#include "recovery/confidence.hpp"
#include "recovery/controller_bank.hpp"
#include "recovery/evidence.hpp"
#include "recovery/model.hpp"
#include "recovery/selection.hpp"
#include "sim/reference_clock.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

struct RecoveryOptions {
  Mode mode = Mode::kFull;
  Uncertainty uncertainty = Uncertainty::kKnn;
  bool trust_detection = false;           // operator: the plausible set is the detection alone
  std::vector<std::string> add_failures;  // operator: always plausible
  double plausible_alpha = 0;             // miscoverage of the plausible sets; 0: the scenario's
  // What makes a driving plan safe (recovery/policy.hpp). The backup checks are not the default
  // because the stop is no safe state under a drift failure: on the corridor under wind the
  // horizon+backup check made the loop stop where the wind then pushed it into the wall
  // (benchmarks/RESULTS.md); a backup that holds against a plausible drift is the missing piece.
  // Unset: the scenario's recovery.safety_check.
  std::optional<SafetyCheck> safety_check;
  // Threads that solve the period's candidate MPCs at once (the loop's own, the caller's
  // included): 1, the default, solves them one after the other in the caller, as a campaign
  // that runs episodes in parallel wants; 0: one per hardware thread. The plans, and so every
  // decision, are the same for every thread count (each solve touches only its own controller).
  int solve_threads = 1;
  bool keep_decisions = true;  // keep every record in decisions()
  std::function<void(const struct DecisionRecord&)> on_decision;  // called once per period
  // Whether the options are valid (plausible_alpha 0 or in (0, 1), solve_threads >= 0); if not
  // and `why` is given, the reason. (add_failures against the model is checked by the loop.)
  bool IsValid(std::string* why) const;
};

// Where the period's evidence came from.
enum class EvidenceSource { kNone, kFresh, kHeld };
const char* ToString(EvidenceSource source);  // "none", "fresh", "held"

// One control period, as logged to decisions.csv. The loop refills one record every period,
// keeping its buffers: a field added here is reset in ClearRecord (recovery_loop.cpp).
struct DecisionRecord {
  double t = 0;
  EvidenceSource evidence = EvidenceSource::kNone;
  std::string evidence_note;  // why it was held, if it was
  std::array<double, 3> alpha{};
  std::string alpha_controller;
  double eta = 0;
  // The monitor's detection (held over windows that span a switch), and the tree's own label at
  // this period's clean window with its explanation (empty when the evidence is held); they
  // differ while a new label waits for recovery.detection_confirm windows in a row.
  std::string detection, tree_detection, explanation;
  std::vector<std::string> plausible, candidates, safe;
  std::vector<std::string> unsafe;  // "controller why" for each unsafe candidate
  std::string chosen;
  SelectionRule rule = SelectionRule::kLowestWorstCase;
  bool reset = false;
  bool stopped = false;      // the stop was applied
  std::string stop_verdict;  // the stop's own verdict, when it was examined
  // kNoSafeAction: the steps the applied plan's own reachable set is proven clear (no certificate:
  // the stop, or under a plausible drift SelectLongestClear's choice); -1 otherwise.
  int clear_steps = -1;
  mpc::SolveStatus status = mpc::SolveStatus::kConverged;  // of the applied plan
  std::vector<double> confidences;                         // after this period, per controller
  std::vector<double> worst_case;                          // per candidate (candidates' order)
  std::vector<std::optional<double>> latest_eta;           // per candidate
  double seconds = 0;                                      // wall time of the whole period
};

class RecoveryLoop final : public sim::Policy {
 public:
  // Keeps references to `scenario` and `model`, which must outlive the loop.
  RecoveryLoop(const sim::Scenario& scenario, const Model& model, RecoveryOptions options);
  ~RecoveryLoop() override;
  RecoveryLoop(const RecoveryLoop&) = delete;
  RecoveryLoop& operator=(const RecoveryLoop&) = delete;

  std::string name() const override;
  // ActInto into a new action.
  sim::Action Act(const mpc::State& observed, double t) override;
  // One period, its action written into `action`, whose storage (the plan's) is reused: with an
  // action reused across periods, the allocation-free period of the header comment.
  void ActInto(const mpc::State& observed, double t, sim::Action* action);
  void NotifyApplied(const mpc::Input& applied) override;

  const std::vector<DecisionRecord>& decisions() const { return decisions_; }
  // The library (the scenario's controllers, their holds, then the stop); confidences cover the
  // scenario's controllers only.
  const std::vector<std::string>& controller_names() const { return bank_.names(); }
  // The controllers that carry a confidence (the library without the fail-safes), in order.
  std::vector<std::string> confidence_names() const {
    return {bank_.names().begin(), bank_.names().begin() + bank_.num_controllers()};
  }
  const BayesianConfidence& confidence() const { return confidence_; }
  // Fail-safe/drive changes so far (the stop or a hold followed by a drive, or the reverse).
  int toggles() const { return toggles_; }
  // The performance threshold of the confidence: the scenario's recovery.eta_star, or with
  // `eta_star: auto` the model's matched eta*.
  double eta_star() const { return eta_star_; }
  int periods() const { return period_; }
  // Pieces of reachable sets decided by the exact test so far (the interval filter left them
  // open); the periods that had one allocated inside CGAL.
  long exact_pieces() const;

 private:
  struct Candidate;
  class PeriodCandidates;  // the candidates examined in one period (recovery_loop.cpp)
  struct ExactState;       // CGAL types, kept out of this header
  struct Workspace;        // the period's storage, reused across periods (recovery_loop.cpp)

  // The calibrated set at a clean window, plus the tree's label there and the operator's failures.
  std::uint64_t PlausibleMask(const Evidence& e, int code, int tree_label) const;
  void UpdateEvidence(const mpc::State& observed, DecisionRecord* rec);
  // The period's candidates, in the workspace.
  const std::vector<int>& CandidateControllers();
  // The safety decision of controller c's plan, solved this period into out->plan.
  void Evaluate(int c, const std::vector<std::string>& plausible, Candidate* out);
  // The exact safety decision of one plan under every plausible failure over `steps` steps, its
  // summary written into `why`.
  reach::Verdict CheckPlan(const std::string& controller,
                           const std::vector<geometry::Point2>& prediction,
                           const std::vector<std::string>& plausible,
                           const std::map<std::string, reach::Footprint>& footprints, int steps,
                           std::string* why);
  // CheckPlan over steps 0..1 with the first period's tubes (reach::DeviationBounds::FirstPeriod):
  // the part of a driving plan that the backup check answers for by itself.
  reach::Verdict CheckFirstPeriod(const std::string& controller,
                                  const std::vector<geometry::Point2>& prediction,
                                  const std::vector<std::string>& plausible, std::string* why);
  // CheckPlan for a plan of the stop: under each plausible failure its inputs rolled out in that
  // failure's model are the centre of the stop's tube (docs/recovery.md, "The stop under each
  // failure").
  reach::Verdict CheckStop(const mpc::Plan& stop, const std::vector<std::string>& plausible,
                           const std::map<std::string, reach::Footprint>& footprints, int steps,
                           std::string* why);
  // The text of the tree's explanation (formatted once per leaf).
  const std::string& LeafExplanation(const trees::Explanation& e);
  // Turns a safe driving candidate unsafe (or unknown) when neither the stop from its plan's
  // step 1, grown by its tube there, is safe to rest, nor a hold from there over the horizon.
  void CheckBackup(int c, const std::vector<geometry::Point2>& prediction,
                   const std::vector<std::string>& plausible, Candidate* out);
  const std::map<std::string, reach::Footprint>& GrownFootprints(double margin);
  int SelectFull(const mpc::State& observed, DecisionRecord* rec, mpc::Plan* plan);
  // Of the stop and the holds that are safe, the one with the smallest worst-case tube under the
  // plausible failures (the stop on a tie); -1 if none is safe.
  int SelectFailSafe(PeriodCandidates& candidates, const std::vector<std::string>& plausible) const;
  int SelectDtOnly(const mpc::State& observed, DecisionRecord* rec, mpc::Plan* plan);
  double WorstCase(int c, const std::vector<std::string>& plausible) const;
  // Controller c as the paper's selection rule sees it (recovery/selection.hpp), `safe` given.
  CandidateState SelectionState(int c, bool safe, const std::vector<std::string>& plausible) const;
  // The first plausible failure under which rest is no fixed point (a drift: wind), or nullptr.
  const std::string* DriftingFailure(const std::vector<std::string>& plausible) const;
  // Nothing is safe (kNoSafeAction) and a drifting failure is plausible. The members searched are,
  // while a drift the tree detected stays plausible (detected_drift_), the controllers and holds
  // that plan with its model (a plan made without the drift is carried by it), if one of them has
  // a deployable plan; else the whole library (every controller, hold and the stop). Of the
  // members, those whose own reachable sets are proven clear for the most steps (ClearFor); among
  // the controllers of those the paper's rule chooses, else a hold or the stop of those. If no
  // member is proven clear even for one step: the first drift-modelling member with a deployable
  // plan, else the stop. Logged with the steps.
  int SelectLongestClear(PeriodCandidates& evaluate, DecisionRecord* rec, mpc::Plan* plan);
  // Whether the first `steps` pieces of the candidate's reachable set (its plan with its own tube,
  // every plausible failure) are decided safe, exactly; false beyond its ClearHorizon or if the
  // plan is not deployable. Monotone: clear for k steps implies clear for fewer.
  bool ClearFor(const Candidate& e, const std::vector<std::string>& plausible, int steps);
  // The longest clear prefix of a candidate known to be clear for `known` steps (0: nothing
  // known), by bisection up to its ClearHorizon.
  int ClearPrefix(const Candidate& e, const std::vector<std::string>& plausible, int known);
  // The steps a candidate's clear prefix is measured up to: the safety horizon, the stop's until
  // it is at rest (its plan's length if it does not come to rest).
  int ClearHorizon(const Candidate& e) const;

  const sim::Scenario& scenario_;
  const Model& model_;
  RecoveryOptions options_;
  ControllerBank bank_;
  std::vector<int> controller_code_;      // library index -> tree controller code
  std::vector<int> controller_of_label_;  // tree label code -> library index (-1: none)
  std::unique_ptr<ExactState> exact_;
  std::vector<std::string> drifting_;  // the labels whose model drifts (rest is no fixed point)
  std::vector<char> label_drifts_;     // [tree label code]: its model drifts (drifting_, by code)
  std::vector<mpc::FailureModel> label_models_;  // [tree label code]: its failure model
  std::vector<int> planning_label_;  // library index -> the label its plans are made with (-1)
  std::unique_ptr<Workspace> work_;
  DecisionRecord record_;                           // this period's, refilled every period
  std::vector<std::string> explanation_of_leaf_;    // [tree node]: its text ("": not yet)
  std::vector<std::vector<double>> set_threshold_;  // [tree controller code][label]: q_cy
  // Uncertainty::kBoundary: per tree controller code the radii q_cy (1 + 16 eps), prepared once.
  std::vector<trees::BoundaryDistanceQuery::Radii> set_radii_;
  int safety_steps_ = 0;
  SafetyCheck safety_check_ = SafetyCheck::kHorizon;  // options_' or the scenario's
  double eta_star_ = 0;
  int dwell_periods_ = 0;
  int nominal_ = 0;
  BayesianConfidence confidence_;
  std::vector<std::optional<double>> latest_eta_;
  EvidenceBuffer evidence_;
  ConfirmedDetection detection_filter_;  // the scenario's recovery.detection_confirm
  RecentPlausibleSets recent_sets_;  // the last recovery.held_sets.<scheme> clean windows' (full)
  sim::ProgressTracker progress_;
  int last_detection_ = -1;   // the monitor's (confirmed) label code; -1 before the first window
  int last_tree_label_ = -1;  // the tree's label at the last clean window (dt-only acts on it)
  // A drifting failure the tree detected at a clean window, while every set since keeps it
  // plausible (-1: none); the longest-clear choice resists it (SelectLongestClear).
  int detected_drift_ = -1;
  std::uint64_t last_plausible_ = 0;
  int deployed_ = -1;       // library index of the controller applied last period
  int deployed_since_ = 0;  // the period it was chosen in
  int period_ = 0;
  int toggles_ = 0;
  std::vector<DecisionRecord> decisions_;
};

// decisions.csv (README): one row per control period.
std::string DecisionsCsvHeader(const std::vector<std::string>& controller_names);
std::string DecisionsCsvRow(const DecisionRecord& d);
std::string DecisionsCsv(const std::vector<DecisionRecord>& decisions,
                         const std::vector<std::string>& controller_names);

}  // namespace dtmr::recovery
