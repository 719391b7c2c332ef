#include "recovery/recovery_loop.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <sstream>

#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "reach/safe_set.hpp"
#include "recovery/training.hpp"
#include "sim/controller_factory.hpp"
#include "trees/samples.hpp"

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

}  // namespace

struct RecoveryLoop::ExactState {
  reach::FreeSpace free_space;
  std::map<std::string, reach::Footprint> footprints;  // per failure label: radius + chord margin
};

RecoveryLoop::RecoveryLoop(const sim::Scenario& scenario, const Model& model,
                           RecoveryOptions options)
    : scenario_(scenario),
      model_(model),
      options_(std::move(options)),
      confidence_(static_cast<int>(scenario.controllers.size()),
                  {scenario.recovery.p_meet_given_good, scenario.recovery.p_meet_given_bad}) {
  controller_of_label_.assign(model.tree().num_labels(), -1);
  for (const auto& spec : scenario.controllers) {
    const int id = static_cast<int>(controller_names_.size());
    controller_names_.push_back(spec.name);
    controller_code_.push_back(model.ControllerCode(spec.name));
    if (controller_code_.back() < 0) {
      throw InputError(scenario.file, spec.line, "controllers." + spec.name,
                       "controller is not in the model");
    }
    controllers_.push_back(sim::MakeController(scenario, spec));
    const int label = model.LabelCode(spec.model);
    if (label >= 0 && controller_of_label_[label] < 0) controller_of_label_[label] = id;
    if (spec.name == scenario.nominal_controller) nominal_ = id;
  }
  for (const auto& f : options_.add_failures) {
    if (model.LabelCode(f) < 0) {
      throw InputError("command line", 0, "--add-failure", "the model has no failure '" + f + "'");
    }
  }
  // Exact free space and, per failure the model knows, the chord margin of its motion bounds.
  exact_.reset(new ExactState{reach::FreeSpace(scenario.map), {}});
  for (const auto& label : model.tree().label_names()) {
    if (label != "nominal" && !scenario.FindFailure(label)) continue;
    const mpc::FailureModel m = scenario.ModelOf(label);
    exact_->footprints.emplace(
        label, reach::Footprint(scenario.robot.radius,
                                reach::ComputeMotionBounds(
                                    scenario.dt, scenario.robot.v_max, scenario.robot.omega_max,
                                    m.traction(), m.steering(), m.speed_loss(), m.yaw_drift())
                                    .chord_margin));
  }
  latest_eta_.resize(controllers_.size());
  last_solved_.assign(controllers_.size(), -2);
  safety_steps_ =
      scenario.recovery.safety_horizon > 0
          ? std::max(1,
                     static_cast<int>(std::lround(scenario.recovery.safety_horizon / scenario.dt)))
          : scenario.HorizonSteps();
  boundary_radius_ = options_.boundary_radius > 0            ? options_.boundary_radius
                     : scenario.recovery.boundary_radius > 0 ? scenario.recovery.boundary_radius
                                                             : model.median_delta();
}

RecoveryLoop::~RecoveryLoop() = default;

std::string RecoveryLoop::name() const {
  if (options_.mode == Mode::kDtOnly) return "dt-only";
  return options_.uncertainty == Uncertainty::kKnn ? "full-knn" : "full-boundary";
}

std::uint64_t RecoveryLoop::PlausibleMask(const double* alpha, int code, int detection) const {
  std::uint64_t mask = std::uint64_t{1} << detection;
  if (!options_.trust_detection) {
    if (options_.uncertainty == Uncertainty::kKnn) {
      trees::KnnResult r;
      model_.knn().Query(alpha, code, &r);
      mask |= r.plausible;
    } else {
      trees::BoundaryResult r;
      model_.boundary().Query(alpha, code, &r);
      mask |= model_.boundary().LabelsWithin(r, boundary_radius_);
    }
  }
  for (const auto& f : options_.add_failures) mask |= std::uint64_t{1} << model_.LabelCode(f);
  return mask;
}

std::string RecoveryLoop::FailSafeVerdict(const mpc::State& observed,
                                          std::uint64_t plausible) const {
  // The stop holds the observed position; under a plausible failure the robot can still drift
  // with the wind (|wind| k dt), plus the noise (3 standard deviations of the process noise
  // accumulated over k dt, and of the measurement).
  const int n = scenario_.HorizonSteps();
  double wind = 0;
  for (std::uint64_t m = plausible; m; m &= m - 1) {
    const int label = std::countr_zero(m);
    const auto model = scenario_.ModelOf(model_.tree().label_names()[label]);
    wind = std::max(wind, std::hypot(model.wind_x(), model.wind_y()));
  }
  std::vector<geometry::Point2> pts(n + 1, {observed[0], observed[1]});
  std::vector<double> sigma(n + 1);
  for (int k = 0; k <= n; ++k) {
    const double t = k * scenario_.dt;
    sigma[k] = wind * t + 3 * scenario_.noise.process_xy * std::sqrt(t) +
               3 * scenario_.noise.measurement_xy;
  }
  const reach::Footprint square(scenario_.robot.radius, 0, {reach::FootprintShape::kSquare});
  return reach::ToString(
      reach::DecidePlan(pts, sigma, sigma, reach::TubeFrame::kAxes, square, exact_->free_space)
          .verdict);
}

void RecoveryLoop::StopAction(const mpc::State& observed, sim::Action* action) const {
  action->fail_safe = true;
  action->controller = "fail-safe";
  action->input = mpc::Input::Zero();
  action->plan = mpc::Plan{};
  action->plan.status = mpc::SolveStatus::kConverged;
  action->plan.states.assign(scenario_.HorizonSteps() + 1, observed);
}

mpc::Plan RecoveryLoop::SolveController(int c, const mpc::State& observed, double t) {
  // A warm start shifted by one period is only meaningful if the controller solved in the
  // previous period; after a gap it would start from a stale trajectory.
  const int k = static_cast<int>(history_.size());
  if (last_solved_[c] != k - 1) controllers_[c]->Reset();
  last_solved_[c] = k;
  return controllers_[c]->Solve(observed, t);
}

void RecoveryLoop::NotifyApplied(const sim::Action& action) {
  const int k = static_cast<int>(history_.size()) - 1;  // the period just decided
  for (std::size_t c = 0; c < controllers_.size(); ++c) {
    if (last_solved_[c] == k) controllers_[c]->NotifyApplied(action.input);
  }
}

sim::Action RecoveryLoop::Act(const mpc::State& observed, double t) {
  const auto start = std::chrono::steady_clock::now();
  const double gamma = scenario_.recovery.gamma;
  const double eta_star = scenario_.recovery.eta_star;
  const int lag = model_.deviation_steps();
  const int k = static_cast<int>(history_.size());
  DecisionRecord rec;
  rec.t = t;
  sim::Action action;

  const Deployed* past = k >= lag ? &history_[k - lag] : nullptr;
  // A deviation is evidence only if the robot was driven (no fail-safe stop) since the
  // prediction was made: a stopped robot deviates from any moving plan.
  const bool have_alpha = past && past->controller >= 0 &&
                          past->predicted.size() > static_cast<std::size_t>(lag) &&
                          last_stop_period_ < k - lag;
  if (!have_alpha && last_detection_ < 0) {
    // Warm-up: no prediction deviation_steps old yet; the nominal controller runs.
    rec.warmup = true;
    action.plan = SolveController(nominal_, observed, t);
    if (mpc::IsUsable(action.plan.status) && !action.plan.inputs.empty()) {
      action.controller = controller_names_[nominal_];
      action.input = action.plan.inputs.front();
      history_.push_back({nominal_, action.plan.states});
    } else {
      StopAction(observed, &action);
      last_stop_period_ = k;
      history_.push_back({-1, action.plan.states});
    }
    rec.chosen = action.controller;
    rec.fail_safe = action.fail_safe;
    rec.confidences = confidence_.values();
    NotifyApplied(action);
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    decisions_.push_back(std::move(rec));
    return action;
  }

  int detection = last_detection_;
  if (have_alpha) {
    // 1. alpha(t), eta, confidence update of the controller that made the prediction.
    const mpc::State& predicted = past->predicted[lag];
    const std::array<double, 3> alpha{observed[0] - predicted[0], observed[1] - predicted[1],
                                      trees::WrapAngle(observed[2] - predicted[2])};
    const int made_by = past->controller;
    const int code = controller_code_[made_by];
    rec.alpha = alpha;
    rec.alpha_controller = controller_names_[made_by];
    rec.eta = std::sqrt(alpha[0] * alpha[0] + alpha[1] * alpha[1] + alpha[2] * alpha[2]);
    latest_eta_[made_by] = rec.eta;
    if (options_.mode == Mode::kFull) confidence_.Update(made_by, rec.eta < eta_star);
    // 2. Detection and explanation.
    detection = model_.tree().Predict(alpha.data(), code);
    rec.explanation = model_.tree().ExplanationText(model_.tree().Explain(alpha.data(), code));
    last_detection_ = detection;
    if (options_.mode == Mode::kFull)
      last_plausible_ = PlausibleMask(alpha.data(), code, detection);
  } else {
    // The prediction deviation_steps ago was the fail-safe stop: no new evidence, so the last
    // detection and plausible set stand while the candidates are re-examined from here.
    rec.explanation = "held: no controller prediction to compare with";
  }
  rec.detection = model_.tree().label_names()[detection];

  int chosen = -1;
  if (options_.mode == Mode::kDtOnly) {
    chosen = controller_of_label_[detection] >= 0 ? controller_of_label_[detection] : nominal_;
    rec.plausible = {rec.detection};
    rec.rule = SelectionRule::kDetection;
    action.plan = SolveController(chosen, observed, t);
  } else {
    // 3. Plausible set.
    const std::uint64_t plausible = last_plausible_;
    for (std::uint64_t m = plausible; m; m &= m - 1) {
      rec.plausible.push_back(model_.tree().label_names()[std::countr_zero(m)]);
    }
    // 4. Candidates, their plans and exact safety for every plausible failure.
    std::vector<int> candidates;
    for (std::uint64_t m = plausible; m; m &= m - 1) {
      const int c = controller_of_label_[std::countr_zero(m)];
      if (c >= 0) candidates.push_back(c);
    }
    for (int c = 0; c < static_cast<int>(controllers_.size()); ++c) {
      if (confidence_[c] >= gamma) candidates.push_back(c);
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    std::vector<CandidateState> states;
    std::vector<mpc::Plan> plans;
    std::vector<reach::CandidatePlan> reach_plans;
    for (int c : candidates) {
      CandidateState s;
      s.controller = c;
      s.confidence = confidence_[c];
      s.latest_eta = latest_eta_[c];
      mpc::Plan plan = SolveController(c, observed, t);
      reach::CandidatePlan rp;
      rp.controller = controller_names_[c];
      rp.usable = mpc::IsUsable(plan.status) && !plan.states.empty();
      for (const auto& x : plan.states) rp.prediction.push_back({x[0], x[1]});
      // Worst-case deviation over the plausible failures and the checked steps.
      for (const auto& f : rec.plausible) {
        const auto* b = model_.bounds().Find(controller_names_[c], f);
        if (!b) continue;
        for (std::size_t j = 0;
             j < b->sigma_x.size() && j <= static_cast<std::size_t>(safety_steps_); ++j) {
          s.worst_case_deviation =
              std::max(s.worst_case_deviation, std::hypot(b->sigma_x[j], b->sigma_y[j]));
        }
      }
      reach_plans.push_back(std::move(rp));
      states.push_back(s);
      plans.push_back(std::move(plan));
    }
    const reach::SafeSetResult safety =
        reach::SafeControllerSet(reach_plans, rec.plausible, model_.bounds(), exact_->footprints,
                                 exact_->free_space, safety_steps_);
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const auto& verdict = safety.controllers[i];
      states[i].safe = verdict.verdict == reach::Verdict::kSafe;
      rec.candidates.push_back(verdict.controller);
      if (states[i].safe) {
        rec.safe.push_back(verdict.controller);
      } else {
        rec.unsafe.push_back(verdict.controller + " " + verdict.summary);
      }
      rec.worst_case.push_back(states[i].worst_case_deviation);
      rec.latest_eta.push_back(states[i].latest_eta);
    }
    // 5. Selection.
    const Selection sel = SelectController(states, gamma, eta_star);
    rec.rule = sel.rule;
    rec.reset = sel.reset_confidences;
    if (sel.reset_confidences) confidence_.Reset();
    chosen = sel.controller;
    if (chosen >= 0) {
      const auto it = std::find(candidates.begin(), candidates.end(), chosen);
      action.plan = std::move(plans[it - candidates.begin()]);
    } else {
      rec.fail_safe_verdict = FailSafeVerdict(observed, plausible);
      if (rec.fail_safe_verdict != "safe") {
        // Stopping is not safe either (a plausible wind drifts a stopped robot into an obstacle):
        // the best effort is the usable candidate with the lowest worst-case deviation.
        int best = -1;
        for (std::size_t i = 0; i < candidates.size(); ++i) {
          if (!mpc::IsUsable(plans[i].status) || plans[i].inputs.empty()) continue;
          if (best < 0 || states[i].worst_case_deviation < states[best].worst_case_deviation) {
            best = static_cast<int>(i);
          }
        }
        if (best >= 0) {
          chosen = candidates[best];
          action.plan = std::move(plans[best]);
          rec.best_effort = true;
        }
      }
    }
  }

  // 6. Apply.
  if (chosen >= 0 && mpc::IsUsable(action.plan.status) && !action.plan.inputs.empty()) {
    action.controller = controller_names_[chosen];
    action.input = action.plan.inputs.front();
  } else {
    chosen = -1;
    StopAction(observed, &action);
  }
  rec.chosen = action.controller;
  rec.fail_safe = action.fail_safe;
  if (action.fail_safe) last_stop_period_ = k;
  rec.fail_safe = rec.fail_safe || rec.best_effort;
  history_.push_back({chosen, action.plan.states});
  rec.confidences = confidence_.values();
  NotifyApplied(action);
  rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  decisions_.push_back(std::move(rec));
  return action;
}

std::string DecisionsCsv(const std::vector<DecisionRecord>& decisions,
                         const std::vector<std::string>& controller_names) {
  std::ostringstream os;
  os << "t,warmup,alpha_dx,alpha_dy,alpha_dtheta,alpha_controller,eta,detection,explanation,"
        "plausible,candidates,safe,unsafe_why,worst_case,latest_eta,rule,reset,chosen,fail_safe,"
        "fail_safe_verdict,best_effort,seconds";
  for (const auto& c : controller_names) os << ",conf_" << c;
  os << "\n";
  for (const auto& d : decisions) {
    std::string wc, le;
    for (std::size_t i = 0; i < d.worst_case.size(); ++i) {
      if (i > 0) {
        wc += ';';
        le += ';';
      }
      wc += FormatDouble(d.worst_case[i]);
      le += d.latest_eta[i] ? FormatDouble(*d.latest_eta[i]) : std::string("-");
    }
    const std::string explanation = Cell(d.explanation);
    os << FormatDouble(d.t) << ',' << (d.warmup ? 1 : 0) << ',' << FormatDouble(d.alpha[0]) << ','
       << FormatDouble(d.alpha[1]) << ',' << FormatDouble(d.alpha[2]) << ',' << d.alpha_controller
       << ',' << FormatDouble(d.eta) << ',' << d.detection << ',' << explanation << ','
       << JoinNames(d.plausible) << ',' << JoinNames(d.candidates) << ',' << JoinNames(d.safe)
       << ',' << JoinNames(d.unsafe) << ',' << wc << ',' << le << ','
       << (d.warmup ? "warmup" : ToString(d.rule)) << ',' << (d.reset ? 1 : 0) << ',' << d.chosen
       << ',' << (d.fail_safe ? 1 : 0) << ',' << d.fail_safe_verdict << ','
       << (d.best_effort ? 1 : 0) << ',' << FormatDouble(d.seconds);
    for (double c : d.confidences) os << ',' << FormatDouble(c);
    os << "\n";
  }
  return os.str();
}

}  // namespace dtmr::recovery
