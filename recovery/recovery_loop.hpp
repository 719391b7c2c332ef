#pragma once
// The run-time monitor-and-recover loop, one call per control period (sim::Policy::Act), usable
// from a robot's own loop as well as from the simulator:
//  1. alpha(t): the observation against the prediction the deployed controller made
//     deviation_steps periods ago; eta = ||alpha||, and the Bayesian confidence update of that
//     controller (met iff eta < eta*);
//  2. detection P(t) = T(alpha) with its explanation E(t);
//  3. the plausible set: kNN perturbation (the paper) or exact boundary distance, with the
//     operator's overrides (trust the detection; add failures);
//  4. the candidates (controllers tuned for a plausible failure, and any with confidence >= gamma)
//     solve their MPCs; each is safe iff its exact reachable polygon for every plausible failure
//     lies in free space;
//  5. selection by the paper's rule (recovery/selection.hpp); the fail-safe stop when no candidate
//     is safe, itself checked with a reachable set; if the stop is not safe either (a plausible
//     wind drifts a stopped robot), the candidate with the lowest worst-case deviation (best
//     effort, logged as such);
//  6. the chosen controller's first input is applied.
// Policy kDtOnly deploys the controller of the single detection: no uncertainty, no reachability,
// no validation (the paper's magenta path).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mpc/controller.hpp"
#include "recovery/confidence.hpp"
#include "recovery/model.hpp"
#include "recovery/selection.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

enum class Uncertainty { kKnn, kBoundary };
enum class Mode { kDtOnly, kFull };

struct RecoveryOptions {
  Mode mode = Mode::kFull;
  Uncertainty uncertainty = Uncertainty::kKnn;
  bool trust_detection = false;           // operator: the plausible set is the detection alone
  std::vector<std::string> add_failures;  // operator: always plausible
  double boundary_radius = 0;             // 0: the scenario's, else the model's median delta
};

// One control period, as logged to decisions.csv.
struct DecisionRecord {
  double t = 0;
  bool warmup = false;  // no prediction deviation_steps old yet: the nominal controller runs
  std::array<double, 3> alpha{};
  std::string alpha_controller;
  double eta = 0;
  std::string detection, explanation;
  std::vector<std::string> plausible, candidates, safe;
  std::vector<std::string> unsafe;  // "controller why" for each unsafe candidate
  std::string chosen;
  SelectionRule rule = SelectionRule::kLowestWorstCase;
  bool reset = false;
  bool fail_safe = false;
  std::string fail_safe_verdict;  // the stop's own reachable-set verdict
  // No candidate safe and the stop unsafe too: the most robust candidate was deployed.
  bool best_effort = false;
  std::vector<double> confidences;                // after this period's update, per controller
  std::vector<double> worst_case;                 // per candidate (same order as candidates)
  std::vector<std::optional<double>> latest_eta;  // per candidate
  double seconds = 0;                             // wall time of the whole period
};

class RecoveryLoop final : public sim::Policy {
 public:
  RecoveryLoop(const sim::Scenario& scenario, const Model& model, RecoveryOptions options);
  ~RecoveryLoop() override;

  std::string name() const override;
  sim::Action Act(const mpc::State& observed, double t) override;

  const std::vector<DecisionRecord>& decisions() const { return decisions_; }
  const std::vector<std::string>& controller_names() const { return controller_names_; }
  const BayesianConfidence& confidence() const { return confidence_; }

 private:
  struct Deployed {
    int controller = -1;  // -1: fail-safe stop
    std::vector<mpc::State> predicted;
  };
  std::uint64_t PlausibleMask(const double* alpha, int controller_code, int detection) const;
  std::string FailSafeVerdict(const mpc::State& observed, std::uint64_t plausible) const;
  void StopAction(const mpc::State& observed, sim::Action* action) const;
  // Solves controller c, cold if it did not solve in the previous period.
  mpc::Plan SolveController(int c, const mpc::State& observed, double t);
  // Tells every controller solved this period which input was applied.
  void NotifyApplied(const sim::Action& action);

  const sim::Scenario& scenario_;
  const Model& model_;
  RecoveryOptions options_;
  std::vector<std::string> controller_names_;  // scenario order; index = controller id
  std::vector<int> controller_code_;           // id -> tree controller code
  std::vector<int> controller_of_label_;       // tree label code -> controller id (-1: none)
  std::vector<std::unique_ptr<mpc::Controller>> controllers_;
  struct ExactState;  // CGAL types, kept out of this header
  std::unique_ptr<ExactState> exact_;
  double boundary_radius_ = 0;
  int safety_steps_ = 0;  // horizon steps whose reachable pieces are checked
  int nominal_ = 0;
  BayesianConfidence confidence_;
  std::vector<std::optional<double>> latest_eta_;
  int last_detection_ = -1;  // label code; -1 before the first detection
  std::uint64_t last_plausible_ = 0;
  int last_stop_period_ = -1;      // the latest period with a fail-safe stop
  std::vector<int> last_solved_;   // per controller, the latest period it solved in
  std::vector<Deployed> history_;  // per period
  std::vector<DecisionRecord> decisions_;
};

// decisions.csv (DESIGN.md): one row per control period.
std::string DecisionsCsv(const std::vector<DecisionRecord>& decisions,
                         const std::vector<std::string>& controller_names);

}  // namespace dtmr::recovery
