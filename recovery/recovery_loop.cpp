#include "recovery/recovery_loop.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string_view>
#include <thread>
#include <tuple>

#include "common/class_semantics.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/throw.hpp"
#include "mpc/brake_controller.hpp"
#include "reach/safe_set.hpp"
#include "recovery/calibration.hpp"
#include "recovery/training_episode.hpp"
#include "sim/controller_factory.hpp"

namespace dtmr::recovery {

namespace {

// A CSV cell: commas (which split cells) become spaces.
std::string Cell(std::string text) {
  std::replace(text.begin(), text.end(), ',', ' ');
  return text;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ';';
    out += Cell(n);
  }
  return out;
}

// RecoveryOptions::solve_threads: 0 is one per hardware thread (at least 1).
int SolveThreads(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

// The room a new text of a record's list, a candidate's reason or the record's own texts starts
// with: a reason ("under f3: unsafe: piece 4 (steps 4-5) meets obstacle 2 ...") is ~120 characters.
constexpr std::size_t kTextCapacity = 256;

// The record's lists of names and reasons are refilled every period: their strings go to `spare`
// when a list is cleared and come back from it when one grows, so that their buffers are kept.
void ClearTexts(std::vector<std::string>* list, std::vector<std::string>* spare) {
  for (auto& text : *list) spare->push_back(std::move(text));
  list->clear();
}

std::string& AddText(std::vector<std::string>* list, std::vector<std::string>* spare) {
  if (spare->empty()) {
    list->emplace_back().reserve(kTextCapacity);
  } else {
    list->push_back(std::move(spare->back()));
    spare->pop_back();
    list->back().clear();
  }
  return list->back();
}

// Every field of `r` as a new record has it, its buffers kept (the loop's record of the period).
void ClearRecord(DecisionRecord* r, std::vector<std::string>* spare) {
  r->t = 0;
  r->evidence = EvidenceSource::kNone;
  r->evidence_note.clear();
  r->alpha = {};
  r->alpha_controller.clear();
  r->eta = 0;
  r->detection.clear();
  r->tree_detection.clear();
  r->explanation.clear();
  for (auto* list : {&r->plausible, &r->candidates, &r->safe, &r->unsafe}) ClearTexts(list, spare);
  r->chosen.clear();
  r->rule = SelectionRule::kLowestWorstCase;
  r->reset = false;
  r->stopped = false;
  r->stop_verdict.clear();
  r->clear_steps = -1;
  r->status = mpc::SolveStatus::kConverged;
  r->confidences.clear();
  r->worst_case.clear();
  r->latest_eta.clear();
  r->seconds = 0;
}

// The explanation text of every leaf that a point of its box and a controller of its set reach,
// formatted once by the tree itself (the records then copy it): [node], "" for inner nodes and
// for a leaf no point was found for (formatted when first reached).
std::vector<std::string> LeafExplanations(const trees::DecisionTree& tree) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  struct Path {
    int node = 0;
    std::array<double, trees::kNumAxes> lower{-kInf, -kInf, -kInf}, upper{kInf, kInf, kInf};
    std::uint64_t controllers = ~std::uint64_t{0};
  };
  const auto& nodes = tree.nodes();
  std::vector<std::string> out(nodes.size());
  const std::uint64_t all = tree.num_controllers() >= 64
                                ? ~std::uint64_t{0}
                                : (std::uint64_t{1} << tree.num_controllers()) - 1;
  std::vector<Path> stack(1);
  while (!stack.empty()) {
    const Path path = stack.back();
    stack.pop_back();
    const trees::TreeNode& n = nodes[path.node];
    if (!n.is_leaf()) {
      Path left = path, right = path;
      left.node = n.left;
      right.node = n.right;
      if (n.feature == trees::kControllerFeature) {
        left.controllers &= n.left_controllers;
        right.controllers &= ~n.left_controllers;
      } else {
        left.upper[n.feature] = std::min(path.upper[n.feature], n.threshold);
        right.lower[n.feature] = std::max(path.lower[n.feature], n.threshold);
      }
      stack.push_back(left);
      stack.push_back(right);
      continue;
    }
    std::array<double, trees::kNumAxes> x{};  // lower < x <= upper
    bool inside = (path.controllers & all) != 0;
    for (int a = 0; a < trees::kNumAxes; ++a) {
      x[a] = std::isfinite(path.upper[a])   ? path.upper[a]
             : std::isfinite(path.lower[a]) ? std::nextafter(path.lower[a], kInf)
                                            : 0.0;
      inside = inside && path.lower[a] < x[a] && x[a] <= path.upper[a];
    }
    if (!inside) continue;
    const trees::Explanation e = tree.Explain(x.data(), std::countr_zero(path.controllers & all));
    if (e.leaf == path.node) out[path.node] = tree.ExplanationText(e);
  }
  return out;
}

}  // namespace

const char* ToString(EvidenceSource source) {
  switch (source) {
    case EvidenceSource::kNone:
      return "none";
    case EvidenceSource::kFresh:
      return "fresh";
    case EvidenceSource::kHeld:
      return "held";
  }
  return "?";
}

struct RecoveryLoop::ExactState {
  reach::FreeSpace free_space;
  std::map<std::string, reach::Footprint> footprints;  // per failure label: radius + chord margin
  // The backup checks' footprints, grown by a margin in whole millimetres: [margin mm][label].
  std::map<long, std::map<std::string, reach::Footprint>> grown;
};

struct RecoveryLoop::Candidate {
  int controller = -1;
  mpc::Plan plan;
  bool deployable = false;
  reach::Verdict verdict = reach::Verdict::kUnknown;
  std::string why;
  bool safe() const { return deployable && verdict == reach::Verdict::kSafe; }
};

// The period's storage, kept from one period to the next (the header's allocation note).
struct RecoveryLoop::Workspace {
  enum Stage : char { kNone, kSolved, kExamined };
  // Room for `library` controllers' plans of `horizon` steps: a controller first examined late
  // (the stop) then allocates nothing either.
  Workspace(int library, int labels, int horizon) : slots(library), stage(library, kNone) {
    for (mpc::Plan* p : {&plan, &backup}) Reserve(horizon, p);
    for (auto& c : slots) Reserve(horizon, &c.plan);
    positions.reserve(horizon + 1);
    backup_positions.reserve(horizon + 1);
    log.plan.reserve(horizon + 1);
    batch.reserve(library);
    to_solve.reserve(library);
    candidates.reserve(2 * library + 1);  // CandidateControllers before it removes duplicates
    states.reserve(library);
    for (auto& c : slots) c.why.reserve(kTextCapacity);
    horizon_why.reserve(kTextCapacity);
    backup_why.reserve(kTextCapacity);
    hold_why.reserve(kTextCapacity);
    clear_why.reserve(kTextCapacity);
    clear_positions.reserve(horizon + 1);
    stop_states.reserve(horizon + 1);
    stop_positions.resize(labels);
    for (auto& p : stop_positions) p.reserve(horizon + 1);
    stop_predictions.reserve(labels);
    tied.reserve(library);
    spare_texts.reserve(4 * library + 64);
  }
  static void Reserve(int horizon, mpc::Plan* p) {
    p->inputs.reserve(horizon);
    p->states.reserve(horizon + 1);
  }
  std::vector<Candidate> slots;        // [controller]: its candidate this period, its plan included
  std::vector<Stage> stage;            // [controller]: how far it got this period
  std::vector<mpc::Plan> batch;        // the plans of one SolveEach (swapped with the slots' plans)
  std::vector<int> to_solve;           // the controllers of that SolveEach
  std::vector<int> candidates;         // CandidateControllers()
  std::vector<CandidateState> states;  // SelectFull's
  std::vector<geometry::Point2> positions, backup_positions;  // a plan's x-y, a backup's
  mpc::Plan plan;                                             // the plan applied this period
  mpc::Plan backup;                                           // CheckBackup's stop plan
  PeriodLog log;  // the period as pushed to the evidence buffer
  std::string horizon_why, backup_why, hold_why;
  std::vector<geometry::Point2> clear_positions;  // SelectLongestClear's plan positions
  std::string clear_why;                          // and its (unused) verdict texts
  std::vector<char> tied;                         // [member]: among the longest clear
  std::vector<mpc::State> stop_states;  // CheckStop's: the stop rolled out in one failure's model
  std::vector<std::vector<geometry::Point2>> stop_positions;           // [plausible i]: its x-y
  std::vector<const std::vector<geometry::Point2>*> stop_predictions;  // [plausible i]
  std::vector<std::string> spare_texts;  // the record's texts kept for their buffers (AddText)
  reach::PlanChecker checker;
};

bool RecoveryOptions::IsValid(std::string* why) const {
  std::string reason;
  if (plausible_alpha != 0 && !(plausible_alpha > 0 && plausible_alpha < 1)) {
    reason = "plausible_alpha must be 0 (the scenario's) or in (0, 1), got " +
             FormatDouble(plausible_alpha);
  }
  if (solve_threads < 0) {
    reason = "solve_threads must be >= 0 (0: one per hardware thread), got " +
             std::to_string(solve_threads);
  }
  if (why) *why = reason;
  return reason.empty();
}

RecoveryLoop::RecoveryLoop(const sim::Scenario& scenario, const Model& model,
                           RecoveryOptions options)
    : scenario_(scenario),
      model_(model),
      options_(std::move(options)),
      bank_(scenario, SolveThreads(options_.solve_threads)),
      confidence_(static_cast<int>(scenario.controllers.size()),
                  {scenario.recovery.p_meet_given_good, scenario.recovery.p_meet_given_bad}),
      evidence_(model.deviation_steps()),
      detection_filter_(scenario.recovery.detection_confirm, model.LabelCode("nominal")),
      recent_sets_(options_.uncertainty == Uncertainty::kBoundary
                       ? scenario.recovery.held_sets.boundary
                       : scenario.recovery.held_sets.knn),
      progress_(scenario.reference) {
  std::string why;
  DTMR_THROW_UNLESS(options_.IsValid(&why), "invalid recovery options: " << why);
  controller_of_label_.assign(model.tree().num_labels(), -1);
  for (int c = 0; c < bank_.size(); ++c) {
    controller_code_.push_back(model.ControllerCode(bank_.name(c)));
    if (controller_code_.back() < 0) {
      throw InputError(scenario.file, 0, "controllers." + bank_.name(c),
                       "controller is not in the model");
    }
  }
  for (std::size_t c = 0; c < scenario.controllers.size(); ++c) {
    const auto& spec = scenario.controllers[c];
    const int label = model.LabelCode(spec.model);
    if (label >= 0 && controller_of_label_[label] < 0) controller_of_label_[label] = c;
    if (spec.name == scenario.nominal_controller) nominal_ = static_cast<int>(c);
  }
  for (const auto& f : options_.add_failures) {
    DTMR_THROW_UNLESS(model.LabelCode(f) >= 0, "the model has no failure '" << f << "'");
  }
  // Exact free space and, per failure the model knows, the chord margin of its motion bounds.
  exact_.reset(new ExactState{reach::FreeSpace(scenario.map), {}, {}});
  for (const auto& label : model.tree().label_names()) {
    const mpc::FailureModel m = scenario.ModelOf(label);
    label_models_.push_back(m);
    label_drifts_.push_back(m.Drifts());  // rest is no fixed point under it
    if (m.Drifts()) drifting_.push_back(label);
    exact_->footprints.emplace(
        label, reach::Footprint(scenario.robot.radius,
                                reach::ComputeMotionBounds(
                                    scenario.dt, scenario.robot.v_max, scenario.robot.omega_max,
                                    m.traction(), m.steering(), m.speed_loss(), m.yaw_drift())
                                    .chord_margin));
  }
  for (int c = 0; c < bank_.size(); ++c) {
    planning_label_.push_back(model.LabelCode(sim::PlanningModelName(scenario, bank_.name(c))));
  }
  latest_eta_.resize(scenario.controllers.size());
  safety_steps_ = scenario.SafetyHorizonSteps();
  safety_check_ = options_.safety_check.value_or(scenario.recovery.safety_check);
  eta_star_ = scenario.recovery.eta_star;
  if (scenario.recovery.eta_star_auto) {
    eta_star_ = model.matched_eta_star();
    if (!(eta_star_ > 0)) {
      throw InputError((std::filesystem::path(model.directory()) / "manifest.json").string(), 0,
                       "matched_eta_star",
                       "the scenario's recovery.eta_star is auto, and the model has no matched "
                       "eta* (train it again with this version of dtmr)");
    }
  }
  dwell_periods_ =
      scenario.recovery.dwell > 0
          ? std::max(1, static_cast<int>(std::lround(scenario.recovery.dwell / scenario.dt)))
          : model.deviation_steps();
  const double a =
      options_.plausible_alpha > 0 ? options_.plausible_alpha : scenario.recovery.plausible_alpha;
  DTMR_THROW_UNLESS(a > 0 && a < 1, "plausible-set miscoverage must be in (0, 1), got " << a);
  const long needed = reach::MinimumCalibrationSize(a);
  if (model.plausible().MinimumLabelCount() < needed) {
    throw InputError(
        (std::filesystem::path(model.directory()) / "calibration.json").string(), 0, "scores",
        "plausible sets at miscoverage " + FormatDouble(a) + " need at least " +
            std::to_string(needed) + " calibration windows per failure; the model has " +
            std::to_string(model.plausible().MinimumLabelCount()) +
            " (train with more training.calibration_episodes, or choose a larger miscoverage)");
  }
  set_threshold_ = model.plausible().Thresholds(options_.uncertainty, a);
  if (options_.uncertainty == Uncertainty::kBoundary) {
    set_radii_.resize(set_threshold_.size());
    for (std::size_t c = 0; c < set_threshold_.size(); ++c) {
      DTMR_THROW_UNLESS(static_cast<int>(set_threshold_[c].size()) == model.tree().num_labels(),
                        "one plausible-set threshold per label");
      std::vector<double> radii(set_threshold_[c].size());
      std::transform(set_threshold_[c].begin(), set_threshold_[c].end(), radii.begin(),
                     ThresholdRadius);
      model.set_boundary().PrepareRadii(radii.data(), &set_radii_[c]);
    }
  }
  work_ = std::make_unique<Workspace>(bank_.size(), static_cast<int>(label_models_.size()),
                                      scenario.HorizonSteps());
  explanation_of_leaf_ = LeafExplanations(model.tree());
  std::size_t longest = kTextCapacity;
  for (const auto& text : explanation_of_leaf_) longest = std::max(longest, text.size());
  record_.explanation.reserve(longest);
  for (auto* text : {&record_.evidence_note, &record_.stop_verdict}) text->reserve(kTextCapacity);
  for (auto* list : {&record_.plausible, &record_.candidates, &record_.safe, &record_.unsafe}) {
    list->reserve(std::max(bank_.size(), model.tree().num_labels()));
  }
  record_.confidences.reserve(scenario.controllers.size());
  record_.worst_case.reserve(bank_.size());
  record_.latest_eta.reserve(bank_.size());
  // Before the first clean window nothing is known: every failure is plausible.
  last_plausible_ = model.tree().num_labels() >= 64
                        ? ~std::uint64_t{0}
                        : (std::uint64_t{1} << model.tree().num_labels()) - 1;
}

RecoveryLoop::~RecoveryLoop() = default;

std::string RecoveryLoop::name() const {
  return ToString(PolicyOf(options_.mode, options_.uncertainty));
}

long RecoveryLoop::exact_pieces() const {
  return work_->checker.exact_pieces();
}

const std::string& RecoveryLoop::LeafExplanation(const trees::Explanation& e) {
  std::string& text = explanation_of_leaf_[e.leaf];
  if (text.empty()) text = model_.tree().ExplanationText(e);  // never empty once formatted
  return text;
}

std::uint64_t RecoveryLoop::PlausibleMask(const Evidence& e, int code, int tree_label) const {
  std::uint64_t mask = std::uint64_t{1} << tree_label;
  if (!options_.trust_detection && options_.uncertainty == Uncertainty::kBoundary) {
    // The same set as comparing every label's distance with its radius, without finding every
    // label's distance: the search stops once each label is known in or out.
    mask |= model_.set_boundary().LabelsWithin(e.alpha.data(), code, set_radii_[code]);
  } else if (!options_.trust_detection) {
    double scores[trees::kMaxLabels];
    LabelScores(options_.uncertainty, model_.knn(), model_.set_boundary(), e.alpha.data(), code,
                scores);
    for (int y = 0; y < model_.tree().num_labels(); ++y) {
      if (WithinThreshold(scores[y], set_threshold_[code][y])) mask |= std::uint64_t{1} << y;
    }
  }
  for (const auto& f : options_.add_failures) mask |= std::uint64_t{1} << model_.LabelCode(f);
  return mask;
}

void RecoveryLoop::UpdateEvidence(const mpc::State& observed, DecisionRecord* rec) {
  const Evidence e = evidence_.Current(observed);
  const auto& labels = model_.tree().label_names();
  if (e.clean) {
    const int code = controller_code_[e.controller];
    rec->evidence = EvidenceSource::kFresh;
    rec->alpha = e.alpha;
    rec->alpha_controller = bank_.name(e.controller);
    rec->eta = Eta(e.alpha);
    // The fail-safes are no corrective measures: they have no confidence.
    if (!bank_.IsFailSafe(e.controller)) {
      latest_eta_[e.controller] = rec->eta;
      if (options_.mode == Mode::kFull) {
        confidence_.Update(e.controller, rec->eta < eta_star_);
      }
    }
    const int tree_label = model_.tree().Predict(e.alpha.data(), code);
    rec->tree_detection = labels[tree_label];
    rec->explanation = LeafExplanation(model_.tree().Explain(e.alpha.data(), code));
    last_tree_label_ = tree_label;
    last_detection_ = detection_filter_.Update(tree_label);
    // The set takes the tree's label at this window, not the filtered detection: the filter
    // delays what the monitor reports, never what the safety check must consider.
    if (options_.mode == Mode::kFull) {
      last_plausible_ = PlausibleMask(e, code, tree_label);
      recent_sets_.Push(last_plausible_);
      if (label_drifts_[tree_label]) detected_drift_ = tree_label;
    }
  } else {
    // Held: the union of the last clean windows' sets (recovery.held_sets; the ring holds them).
    last_plausible_ = recent_sets_.Union(last_plausible_);
    rec->evidence = last_detection_ < 0 ? EvidenceSource::kNone : EvidenceSource::kHeld;
    rec->evidence_note = !e.available ? "fewer than one window of periods so far"
                                      : "the window spans a controller switch";
  }
  // The drift detected stays detected while the sets keep it plausible.
  if (detected_drift_ >= 0 && !((last_plausible_ >> detected_drift_) & 1)) detected_drift_ = -1;
  if (last_detection_ >= 0) rec->detection = labels[last_detection_];
  for (std::uint64_t m = last_plausible_; m; m &= m - 1) {
    AddText(&rec->plausible, &work_->spare_texts) = labels[std::countr_zero(m)];
  }
}

double RecoveryLoop::WorstCase(int c, const std::vector<std::string>& plausible) const {
  double worst = 0;
  for (const auto& f : plausible) {
    const auto* b = model_.bounds().Find(bank_.name(c), f);
    if (!b) continue;
    for (std::size_t j = 0; j < b->sigma_x.size() && j <= static_cast<std::size_t>(safety_steps_);
         ++j) {
      worst = std::max(worst, std::hypot(b->sigma_x[j], b->sigma_y[j]));
    }
  }
  return worst;
}

namespace {

// The plan's positions x_p(0..N), into `out` (its storage reused).
void FillPositions(const mpc::Plan& plan, std::vector<geometry::Point2>* out) {
  out->clear();
  for (const auto& x : plan.states) out->push_back({x[0], x[1]});
}

// The steps a stop plan is checked over: until it is at rest (its inputs exactly zero from there
// on), and at least `safety_steps` (a robot at rest still drifts under wind or spins on ice);
// -1 if it does not come to rest within its horizon (a stop that cannot be checked to its end).
int StopCheckSteps(const mpc::Plan& plan, int safety_steps) {
  for (std::size_t k = 0; k < plan.inputs.size(); ++k) {
    if (plan.inputs[k].isZero(0)) return std::max(safety_steps, static_cast<int>(k));
  }
  return -1;
}

// The stop's verdict under a plausible drift, into `why` (its storage reused).
void AssignStopDrifts(const std::string& failure, std::string* why) {
  why->assign("no fail-safe under ").append(failure).append(": its drift moves a robot at rest");
}

}  // namespace

reach::Verdict RecoveryLoop::CheckPlan(const std::string& controller,
                                       const std::vector<geometry::Point2>& prediction,
                                       const std::vector<std::string>& plausible,
                                       const std::map<std::string, reach::Footprint>& fp, int steps,
                                       std::string* why) {
  return work_->checker.Decide(controller, prediction, true, plausible, model_.bounds(), fp,
                               exact_->free_space, steps, why);
}

reach::Verdict RecoveryLoop::CheckFirstPeriod(const std::string& controller,
                                              const std::vector<geometry::Point2>& prediction,
                                              const std::vector<std::string>& plausible,
                                              std::string* why) {
  return work_->checker.Decide(controller, prediction, true, plausible,
                               model_.first_period_bounds(), exact_->footprints, exact_->free_space,
                               1, why);
}

reach::Verdict RecoveryLoop::CheckStop(const mpc::Plan& stop,
                                       const std::vector<std::string>& plausible,
                                       const std::map<std::string, reach::Footprint>& fp, int steps,
                                       std::string* why) {
  Workspace& w = *work_;
  DTMR_THROW_UNLESS(plausible.size() <= w.stop_positions.size() && !stop.states.empty(),
                    plausible.size()
                        << " plausible failures, " << w.stop_positions.size()
                        << " labels; a stop plan of " << stop.states.size() << " states");
  w.stop_predictions.clear();
  for (std::size_t i = 0; i < plausible.size(); ++i) {
    const int label = model_.LabelCode(plausible[i]);
    DTMR_THROW_UNLESS(label >= 0, "the model has no failure '" << plausible[i] << "'");
    mpc::BrakeController::Rollout(label_models_[label], stop.states[0], stop.inputs, scenario_.dt,
                                  &w.stop_states);
    w.stop_positions[i].clear();
    for (const auto& x : w.stop_states) w.stop_positions[i].push_back({x[0], x[1]});
    w.stop_predictions.push_back(&w.stop_positions[i]);
  }
  return w.checker.Decide(bank_.stop_name(), w.stop_predictions, true, plausible, model_.bounds(),
                          fp, exact_->free_space, steps, why);
}

const std::map<std::string, reach::Footprint>& RecoveryLoop::GrownFootprints(double margin) {
  // Whole millimetres, rounded up: the grown disc contains the disc grown by `margin`.
  const long mm = static_cast<long>(std::ceil(margin * 1000));
  auto it = exact_->grown.find(mm);
  if (it != exact_->grown.end()) return it->second;
  if (exact_->grown.size() > 4096) exact_->grown.clear();  // bounded memory
  std::map<std::string, reach::Footprint> grown;
  const double radius =
      std::nextafter(scenario_.robot.radius + mm / 1000.0, std::numeric_limits<double>::infinity());
  for (const auto& [label, f] : exact_->footprints) {
    grown.emplace(label, reach::Footprint(radius, f.chord_margin()));
  }
  return exact_->grown.emplace(mm, std::move(grown)).first->second;
}

void RecoveryLoop::CheckBackup(int c, const std::vector<geometry::Point2>& prediction,
                               const std::vector<std::string>& plausible, Candidate* out) {
  // Where the robot may be after one period: the plan's step 1, within c's tube there.
  double margin = 0;
  for (const auto& f : plausible) {
    const reach::PairBounds* b =
        model_.first_period_bounds().FindForPlan(bank_.name(c), f, prediction);
    if (!b || !b->Bounded() || b->sigma_x.size() < 2) {
      out->verdict = reach::Verdict::kUnknown;
      out->why.assign("backup stop: no bounded tube of ").append(bank_.name(c)).append(" under ");
      out->why.append(f);
      return;
    }
    margin = std::max(margin, std::nextafter(std::hypot(b->sigma_x[1], b->sigma_y[1]),
                                             std::numeric_limits<double>::infinity()));
  }
  if (!(margin < 100)) {  // a tube this wide decides nothing (and bounds the cache key)
    out->verdict = reach::Verdict::kUnknown;
    out->why.assign("backup stop: the tube at step 1 is wider than 100 m");
    return;
  }
  const std::map<std::string, reach::Footprint>& grown = GrownFootprints(margin);
  reach::Verdict verdict = reach::Verdict::kUnknown;
  std::string& why = work_->backup_why;
  int steps = -1;  // the backup stop's check steps; -1: no stop to check
  if (const std::string* d = DriftingFailure(plausible)) {
    verdict = reach::Verdict::kUnsafe;  // no stop plan is needed to say so
    AssignStopDrifts(*d, &why);
  } else {
    bank_.StopPlanInto(out->plan.states[1], out->plan.inputs[0], &work_->backup);
    steps = StopCheckSteps(work_->backup, safety_steps_);
    why.assign("braking after one period outlasts the horizon");
  }
  const mpc::Plan& backup = work_->backup;
  if (steps >= 0) {
    verdict = CheckStop(backup, plausible, grown, steps, &why);
    if (verdict == reach::Verdict::kSafe) return;
  }
  // Where the stop is no backup (it drifts), a hold from the same place may be: checked over the
  // safety horizon, its footprint grown the same way (for a hold, whose plan is re-solved from
  // the real state, the growth is an approximation, docs/recovery.md).
  if (bank_.num_controllers() < bank_.stop()) {
    sim::ProgressTracker ahead = progress_;
    ahead.Update({out->plan.states[1][0], out->plan.states[1][1]});
    for (int h = bank_.num_controllers(); h < bank_.stop(); ++h) {
      const mpc::Plan hold =
          bank_.HoldPlanFrom(h, out->plan.states[1], out->plan.inputs[0], ahead.ReferenceTime());
      if (!IsDeployable(hold.status) || hold.inputs.empty()) continue;
      FillPositions(hold, &work_->backup_positions);
      if (CheckPlan(bank_.name(h), work_->backup_positions, plausible, grown, safety_steps_,
                    &work_->hold_why) == reach::Verdict::kSafe) {
        return;
      }
    }
    why += " (and no hold from there is safe)";
  }
  out->verdict = verdict;
  out->why.assign("backup stop after one period: ").append(why);
}

void RecoveryLoop::Evaluate(int c, const std::vector<std::string>& plausible, Candidate* out) {
  out->controller = c;
  out->verdict = reach::Verdict::kUnknown;
  out->why.clear();
  out->deployable = IsDeployable(out->plan.status) && !out->plan.inputs.empty();
  if (!out->deployable) {
    out->why.assign("plan not converged (").append(mpc::ToString(out->plan.status)).append(")");
    return;
  }
  const bool stop = c == bank_.stop();
  const int steps = stop ? StopCheckSteps(out->plan, safety_steps_) : safety_steps_;
  if (steps < 0) {
    out->verdict = reach::Verdict::kUnknown;
    out->why.assign("braking outlasts the plan's horizon");
    return;
  }
  if (const std::string* d = stop ? DriftingFailure(plausible) : nullptr) {
    out->verdict = reach::Verdict::kUnsafe;
    AssignStopDrifts(*d, &out->why);
    return;
  }
  // A fail-safe answers for itself: the stop until it is at rest, a hold over the safety horizon.
  if (stop) {
    out->verdict = CheckStop(out->plan, plausible, exact_->footprints, steps, &out->why);
    return;
  }
  std::vector<geometry::Point2>& prediction = work_->positions;
  FillPositions(out->plan, &prediction);
  if (bank_.IsFailSafe(c)) {
    out->verdict =
        CheckPlan(bank_.name(c), prediction, plausible, exact_->footprints, steps, &out->why);
    return;
  }
  const SafetyCheck check = safety_check_;
  // The horizon argument: the plan's own tube over the safety horizon.
  if (check != SafetyCheck::kBackup) {
    out->verdict =
        CheckPlan(bank_.name(c), prediction, plausible, exact_->footprints, steps, &out->why);
    const bool safe = out->verdict == reach::Verdict::kSafe;
    if (check == SafetyCheck::kHorizon || (check == SafetyCheck::kHorizonOrBackup && safe)) {
      return;
    }
    if (check == SafetyCheck::kHorizonAndBackup) {
      if (safe) CheckBackup(c, prediction, plausible, out);
      return;
    }
  }
  // The backup argument: its first period, and the stop (or a hold) from where that leads, which
  // answers for the rest.
  std::string& horizon_why = work_->horizon_why;
  horizon_why = out->why;
  out->verdict = CheckFirstPeriod(bank_.name(c), prediction, plausible, &out->why);
  if (out->verdict == reach::Verdict::kSafe) CheckBackup(c, prediction, plausible, out);
  if (!out->safe() && !horizon_why.empty()) out->why.insert(0, "; ").insert(0, horizon_why);
}

const std::vector<int>& RecoveryLoop::CandidateControllers() {
  std::vector<int>& out = work_->candidates;
  out.clear();
  for (std::uint64_t m = last_plausible_; m; m &= m - 1) {
    const int c = controller_of_label_[std::countr_zero(m)];
    if (c >= 0) out.push_back(c);
  }
  for (int c = 0; c < confidence_.size(); ++c) {
    if (confidence_[c] >= scenario_.recovery.gamma) out.push_back(c);
  }
  if (deployed_ >= 0 && !bank_.IsFailSafe(deployed_)) out.push_back(deployed_);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The controllers examined in one period, each at most once (its plan solved and checked), and
// recorded in the period's decision record in the order examined. The references handed out stay
// valid for the period: room for the whole library is reserved. Solve() solves the MPCs of
// controllers about to be examined at once (on the bank's threads); a controller examined
// without it is solved when it is examined. Either way each controller is solved once, from the
// same state, so the plans do not depend on which.
class RecoveryLoop::PeriodCandidates {
 public:
  PeriodCandidates(RecoveryLoop& loop, const mpc::State& observed, DecisionRecord* rec)
      : loop_(loop), work_(*loop.work_), observed_(observed), rec_(rec) {
    work_.stage.assign(loop.bank_.size(), Workspace::kNone);
  }
  DTMR_NO_COPY_NO_MOVE(PeriodCandidates);

  // Solves the MPCs of those of `controllers` not yet solved or examined, at once.
  void Solve(const std::vector<int>& controllers) {
    std::vector<int>& to_solve = work_.to_solve;
    to_solve.clear();
    for (int c : controllers) {
      if (work_.stage[c] == Workspace::kNone) to_solve.push_back(c);
    }
    // Into the slots' plans (their storage reused): lent to the bank's array and taken back.
    std::vector<mpc::Plan>& batch = work_.batch;
    batch.resize(to_solve.size());
    for (std::size_t i = 0; i < to_solve.size(); ++i) {
      std::swap(batch[i], work_.slots[to_solve[i]].plan);
    }
    loop_.bank_.SolveEach(to_solve, loop_.period_, observed_, loop_.progress_.ReferenceTime(),
                          batch.data());
    for (std::size_t i = 0; i < to_solve.size(); ++i) {
      std::swap(batch[i], work_.slots[to_solve[i]].plan);
      work_.stage[to_solve[i]] = Workspace::kSolved;
    }
  }

  const Candidate& operator()(int c) {
    Candidate& e = work_.slots[c];
    if (work_.stage[c] == Workspace::kExamined) return e;
    if (work_.stage[c] != Workspace::kSolved) {
      loop_.bank_.SolveInto(c, loop_.period_, observed_, loop_.progress_.ReferenceTime(), &e.plan);
    }
    const std::vector<std::string>& plausible = rec_->plausible;
    loop_.Evaluate(c, plausible, &e);
    work_.stage[c] = Workspace::kExamined;
    const ControllerBank& bank = loop_.bank_;
    std::vector<std::string>* spare = &work_.spare_texts;
    AddText(&rec_->candidates, spare) = bank.name(c);
    if (e.safe()) {
      AddText(&rec_->safe, spare) = bank.name(c);
    } else {
      AddText(&rec_->unsafe, spare).append(bank.name(c)).append(" ").append(e.why);
    }
    rec_->worst_case.push_back(c == bank.stop() ? 0.0 : loop_.WorstCase(c, plausible));
    rec_->latest_eta.push_back(bank.IsFailSafe(c) ? std::nullopt : loop_.latest_eta_[c]);
    return e;
  }

 private:
  RecoveryLoop& loop_;
  Workspace& work_;
  const mpc::State& observed_;
  DecisionRecord* rec_;
};

int RecoveryLoop::SelectFailSafe(PeriodCandidates& evaluate,
                                 const std::vector<std::string>& plausible) const {
  int best = -1;
  auto consider = [&](int f) {
    if (!evaluate(f).safe()) return;
    if (best < 0 || WorstCase(f, plausible) < WorstCase(best, plausible)) best = f;
  };
  consider(bank_.stop());  // first: it is kept on a tie
  for (int h = bank_.num_controllers(); h < bank_.stop(); ++h) consider(h);
  return best;
}

CandidateState RecoveryLoop::SelectionState(int c, bool safe,
                                            const std::vector<std::string>& plausible) const {
  CandidateState s;
  s.controller = c;
  s.safe = safe;
  s.worst_case_deviation = WorstCase(c, plausible);
  s.confidence = confidence_[c];
  s.latest_eta = latest_eta_[c];
  return s;
}

const std::string* RecoveryLoop::DriftingFailure(const std::vector<std::string>& plausible) const {
  for (const auto& f : plausible) {
    if (std::find(drifting_.begin(), drifting_.end(), f) != drifting_.end()) return &f;
  }
  return nullptr;
}

bool RecoveryLoop::ClearFor(const Candidate& e, const std::vector<std::string>& plausible,
                            int steps) {
  if (!e.deployable || steps > ClearHorizon(e)) return false;
  if (e.controller == bank_.stop()) {
    return CheckStop(e.plan, plausible, exact_->footprints, steps, &work_->clear_why) ==
           reach::Verdict::kSafe;
  }
  FillPositions(e.plan, &work_->clear_positions);
  return CheckPlan(bank_.name(e.controller), work_->clear_positions, plausible, exact_->footprints,
                   steps, &work_->clear_why) == reach::Verdict::kSafe;
}

int RecoveryLoop::ClearPrefix(const Candidate& e, const std::vector<std::string>& plausible,
                              int known) {
  int lo = known, hi = ClearHorizon(e);  // clear for lo steps; at most hi
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (ClearFor(e, plausible, mid)) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

int RecoveryLoop::ClearHorizon(const Candidate& e) const {
  if (e.controller != bank_.stop()) return safety_steps_;
  const int steps = StopCheckSteps(e.plan, safety_steps_);
  return steps >= 0 ? steps : static_cast<int>(e.plan.inputs.size());
}

int RecoveryLoop::SelectLongestClear(PeriodCandidates& evaluate, DecisionRecord* rec,
                                     mpc::Plan* plan) {
  const std::vector<std::string>& plausible = rec->plausible;
  // The members: while a drift the tree detected stays plausible, the controllers and holds
  // that plan with its model, if one of them can be deployed; else the whole library.
  int first_resisting = -1;
  for (int c = 0; c < bank_.size() && detected_drift_ >= 0 && first_resisting < 0; ++c) {
    if (planning_label_[c] == detected_drift_ && evaluate(c).deployable) first_resisting = c;
  }
  auto member = [&](int c) { return first_resisting < 0 || planning_label_[c] == detected_drift_; };
  // The longest clear prefix over the members, and those that reach it. A member is only checked
  // at the current longest (a tie) and one step beyond it (longer: bisect upwards); the verdict
  // of a prefix is monotone in its length, so this finds the same members as bisecting each one,
  // with one or two exact checks for most.
  int longest = 0;
  std::vector<char>& tied = work_->tied;
  tied.assign(bank_.size(), 0);
  for (int c = 0; c < bank_.size(); ++c) {
    if (!member(c)) continue;
    const Candidate& e = evaluate(c);
    if (ClearFor(e, plausible, longest + 1)) {
      longest = ClearPrefix(e, plausible, longest + 1);
      std::fill(tied.begin(), tied.end(), 0);
      tied[c] = 1;
    } else if (longest > 0 && ClearFor(e, plausible, longest)) {
      tied[c] = 1;
    }
  }
  int chosen = first_resisting >= 0 ? first_resisting : bank_.stop();
  if (longest > 0) {
    std::vector<CandidateState>& states = work_->states;  // SelectFull is done with them
    states.clear();
    for (int c = 0; c < bank_.num_controllers(); ++c) {
      states.push_back(SelectionState(c, tied[c], plausible));
    }
    const Selection sel = SelectController(states, scenario_.recovery.gamma, eta_star_);
    if (sel.controller >= 0) {
      chosen = sel.controller;
    } else {
      for (int f = bank_.stop(); f >= bank_.num_controllers(); --f) {
        if (tied[f]) chosen = f;
      }
    }
  }
  // The chosen member is a tied one (longest 0: the first drift-modelling one, else the stop).
  rec->clear_steps = longest;
  *plan = evaluate(chosen).plan;
  return chosen;
}

int RecoveryLoop::SelectFull(const mpc::State& observed, DecisionRecord* rec, mpc::Plan* plan) {
  const std::vector<std::string>& plausible = rec->plausible;
  PeriodCandidates evaluate(*this, observed, rec);
  // Dwell: every choice is kept until one clean evidence window has followed it, while safe.
  if (deployed_ >= 0 && period_ - deployed_since_ < dwell_periods_) {
    const Candidate& current = evaluate(deployed_);
    if (current.safe()) {
      rec->rule = SelectionRule::kDwell;
      *plan = current.plan;
      return deployed_;
    }
  }
  std::vector<CandidateState>& states = work_->states;
  states.clear();
  const std::vector<int>& candidates = CandidateControllers();
  evaluate.Solve(candidates);  // every candidate is examined below: their MPCs at once
  for (int c : candidates) {
    states.push_back(SelectionState(c, evaluate(c).safe(), plausible));
  }
  const Selection sel = SelectController(states, scenario_.recovery.gamma, eta_star_);
  if (sel.controller >= 0) {
    rec->rule = sel.rule;
    rec->reset = sel.reset_confidences;
    if (sel.reset_confidences) confidence_.Reset();
    *plan = evaluate(sel.controller).plan;
    return sel.controller;
  }
  // The fail-safe: of the stop and the holds that are safe, the one with the smallest worst-case
  // tube under the plausible failures (under a drift a hold keeps closer to its plan than a
  // stop that drifts); else any library controller that is safe.
  const Candidate& stop = evaluate(bank_.stop());
  rec->stop_verdict.assign(stop.safe() ? std::string_view("safe") : std::string_view(stop.why));
  if (const int f = SelectFailSafe(evaluate, plausible); f >= 0) {
    rec->rule = SelectionRule::kFailSafe;
    *plan = evaluate(f).plan;
    return f;
  }
  int best = -1;
  for (int c = 0; c < bank_.num_controllers(); ++c) {
    if (evaluate(c).safe() && (best < 0 || WorstCase(c, plausible) < WorstCase(best, plausible))) {
      best = c;
    }
  }
  if (best >= 0) {
    rec->rule = SelectionRule::kFallback;
    *plan = evaluate(best).plan;
    return best;
  }
  // Nothing is safe: the plan proven clear the longest (under a detected drift, among that drift's
  // controllers). Not even rest is a fixed point: the process noise carries a stopped robot too,
  // and one left at rest where nothing is safe was carried into the ledge (docs/recovery.md).
  rec->rule = SelectionRule::kNoSafeAction;
  return SelectLongestClear(evaluate, rec, plan);
}

int RecoveryLoop::SelectDtOnly(const mpc::State& observed, DecisionRecord* rec, mpc::Plan* plan) {
  // The paper's dt-only follows the tree's label at the last clean window, whatever the
  // monitor's confirmation (recovery.detection_confirm) reports: the baseline is not changed by it.
  int c = nominal_;
  rec->rule = SelectionRule::kWarmup;
  if (last_tree_label_ >= 0) {
    rec->rule = SelectionRule::kDetection;
    if (controller_of_label_[last_tree_label_] >= 0) c = controller_of_label_[last_tree_label_];
    ClearTexts(&rec->plausible, &work_->spare_texts);
    AddText(&rec->plausible, &work_->spare_texts) = model_.tree().label_names()[last_tree_label_];
  } else {
    ClearTexts(&rec->plausible, &work_->spare_texts);
  }
  bank_.SolveInto(c, period_, observed, progress_.ReferenceTime(), plan);
  if (IsDeployable(plan->status) && !plan->inputs.empty()) return c;
  bank_.SolveInto(bank_.stop(), period_, observed, progress_.ReferenceTime(), plan);
  return bank_.stop();
}

sim::Action RecoveryLoop::Act(const mpc::State& observed, double t) {
  sim::Action action;
  ActInto(observed, t, &action);
  return action;
}

void RecoveryLoop::ActInto(const mpc::State& observed, double t, sim::Action* out) {
  const auto start = std::chrono::steady_clock::now();
  DecisionRecord& rec = record_;
  ClearRecord(&rec, &work_->spare_texts);
  rec.t = t;
  progress_.Update({observed[0], observed[1]});
  UpdateEvidence(observed, &rec);
  mpc::Plan& plan = work_->plan;
  const int chosen = options_.mode == Mode::kFull ? SelectFull(observed, &rec, &plan)
                                                  : SelectDtOnly(observed, &rec, &plan);
  if (chosen != deployed_) {
    if (deployed_ >= 0 && bank_.IsFailSafe(chosen) != bank_.IsFailSafe(deployed_)) ++toggles_;
    deployed_since_ = period_;
    deployed_ = chosen;
  }
  sim::Action& action = *out;
  action.controller = bank_.name(chosen);
  action.input = plan.inputs.front();
  action.fail_safe = bank_.IsFailSafe(chosen);
  // The period's log holds the plan's states while it is pushed (Push copies them into its ring).
  PeriodLog& log = work_->log;
  log.controller = chosen;
  log.plan.swap(plan.states);
  evidence_.Push(log);
  log.plan.swap(plan.states);
  rec.chosen = action.controller;
  rec.stopped = action.fail_safe;
  rec.status = plan.status;
  rec.confidences = confidence_.values();
  action.plan = plan;  // a copy into the action's storage: the loop keeps its own
  ++period_;
  rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options_.on_decision) options_.on_decision(rec);
  if (options_.keep_decisions) decisions_.push_back(rec);
}

void RecoveryLoop::NotifyApplied(const mpc::Input& applied) {
  bank_.NotifyApplied(period_ - 1, applied);
}

std::string DecisionsCsvHeader(const std::vector<std::string>& controller_names) {
  std::string h =
      "t,evidence,evidence_note,alpha_dx,alpha_dy,alpha_dtheta,alpha_controller,eta,detection,"
      "tree_detection,explanation,plausible,candidates,safe,unsafe_why,worst_case,latest_eta,rule,"
      "reset,chosen,"
      "stopped,stop_verdict,clear_steps,status,seconds";
  for (const auto& c : controller_names) h += ",conf_" + c;
  return h + "\n";
}

std::string DecisionsCsvRow(const DecisionRecord& d) {
  std::ostringstream os;
  std::string wc, le;
  for (std::size_t i = 0; i < d.worst_case.size(); ++i) {
    if (i > 0) {
      wc += ';';
      le += ';';
    }
    wc += FormatDouble(d.worst_case[i]);
    le += d.latest_eta[i] ? FormatDouble(*d.latest_eta[i]) : std::string("-");
  }
  const bool fresh = d.evidence == EvidenceSource::kFresh;
  auto number = [&](double v) { return fresh ? FormatDouble(v) : std::string(); };
  os << FormatDouble(d.t) << ',' << ToString(d.evidence) << ',' << Cell(d.evidence_note) << ','
     << number(d.alpha[0]) << ',' << number(d.alpha[1]) << ',' << number(d.alpha[2]) << ','
     << d.alpha_controller << ',' << number(d.eta) << ',' << d.detection << ',' << d.tree_detection
     << ',' << Cell(d.explanation) << ',' << JoinNames(d.plausible) << ','
     << JoinNames(d.candidates) << ',' << JoinNames(d.safe) << ',' << JoinNames(d.unsafe) << ','
     << wc << ',' << le << ',' << ToString(d.rule) << ',' << (d.reset ? 1 : 0) << ',' << d.chosen
     << ',' << (d.stopped ? 1 : 0) << ',' << Cell(d.stop_verdict) << ','
     << (d.clear_steps >= 0 ? std::to_string(d.clear_steps) : std::string()) << ','
     << mpc::ToString(d.status) << ',' << FormatDouble(d.seconds);
  for (double c : d.confidences) os << ',' << FormatDouble(c);
  os << "\n";
  return os.str();
}

std::string DecisionsCsv(const std::vector<DecisionRecord>& decisions,
                         const std::vector<std::string>& controller_names) {
  std::string out = DecisionsCsvHeader(controller_names);
  for (const auto& d : decisions) out += DecisionsCsvRow(d);
  return out;
}

}  // namespace dtmr::recovery
