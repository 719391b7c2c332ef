// The run-time loop end to end on a small scenario (tests/recovery/data/corridor.yaml) with a
// model trained once by the ctest fixture `recovery_train_corridor` (`dtmr train`): what the
// decisions log promises (dwell, converged plans only, the Bayes update, the rule), the dt-only
// policy, the operator's overrides, stopping as evidence, bounded memory, and the model's files.
#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "common/atomic_file.hpp"
#include "common/csv.hpp"
#include "common/input_error.hpp"
#include "mpc/brake_controller.hpp"
#include "recovery/evidence.hpp"
#include "recovery/loop_calibration.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/training.hpp"
#include "recovery/training_episode.hpp"
#include "sim/controller_factory.hpp"
#include "sim/scenario.hpp"
#include "tests/recovery/corridor_fixture.hpp"
#include "trees/samples.hpp"

namespace dtmr::recovery {
namespace {

namespace fs = std::filesystem;

const std::string kScenario = kCorridorScenario;
const fs::path kModel = kCorridorModel;

class RecoveryLoopTest : public CorridorModelTest {};

// The log replayed against what the loop promises, on several failures and seeds of both schemes:
//  - only converged plans are applied (an unconverged plan is undecided, never safe);
//  - a change of controller happens only after the dwell time, unless the kept one was unsafe;
//  - the Bayes update: a fresh window of controller c updates c's confidence by the rule's
//    likelihoods, nothing else changes it but a reset.
TEST_F(RecoveryLoopTest, DecisionsKeepTheDwellTheRuleAndOnlyConvergedPlans) {
  const int dwell = model_->deviation_steps();
  const auto& rec = scenario_->recovery;
  int runs = 0;
  for (const std::string failure : {"nominal", "wind", "s30"}) {
    for (const Uncertainty u : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
      for (std::uint64_t seed : {1u, 2u}) {
        RecoveryOptions o;
        o.uncertainty = u;
        std::vector<DecisionRecord> d;
        const auto r = Run(seed, failure, o, &d);
        ASSERT_EQ(d.size(), r.steps.size());
        ++runs;
        int since = 0;
        BayesianConfidence replay(static_cast<int>(scenario_->controllers.size()),
                                  {rec.p_meet_given_good, rec.p_meet_given_bad});
        for (std::size_t k = 0; k < d.size(); ++k) {
          SCOPED_TRACE(failure + " seed " + std::to_string(seed) + " t " + std::to_string(d[k].t));
          EXPECT_TRUE(IsDeployable(d[k].status)) << mpc::ToString(d[k].status);
          EXPECT_EQ(d[k].chosen, r.steps[k].controller);
          if (k > 0 && d[k].chosen != d[k - 1].chosen) {
            if (since < dwell) {
              bool previous_unsafe = false;
              for (const auto& u : d[k].unsafe) {
                previous_unsafe |= u.rfind(d[k - 1].chosen + " ", 0) == 0;
              }
              EXPECT_TRUE(previous_unsafe) << d[k - 1].chosen << " left after " << since;
            }
            since = 0;
          }
          ++since;
          // The Bayes update, replayed from the logged evidence: only a fresh window of a
          // corrective controller updates its confidence; only a reset restores uniform.
          if (d[k].evidence == EvidenceSource::kFresh && d[k].alpha_controller != "stop") {
            const int c = static_cast<int>(scenario_->FindController(d[k].alpha_controller) -
                                           scenario_->controllers.data());
            replay.Update(c, d[k].eta < rec.eta_star);
          }
          if (d[k].reset) replay.Reset();
          ASSERT_EQ(d[k].confidences.size(), replay.values().size());
          for (std::size_t i = 0; i < replay.values().size(); ++i) {
            EXPECT_EQ(d[k].confidences[i], replay[static_cast<int>(i)]);
          }
          // The rule's own invariants.
          if (d[k].rule == SelectionRule::kConfident) {
            const int c = static_cast<int>(scenario_->FindController(d[k].chosen) -
                                           scenario_->controllers.data());
            EXPECT_GE(d[k].confidences[c], rec.gamma);
          }
          if (d[k].rule != SelectionRule::kNoSafeAction && d[k].rule != SelectionRule::kDwell) {
            EXPECT_NE(std::find(d[k].safe.begin(), d[k].safe.end(), d[k].chosen), d[k].safe.end());
          }
        }
      }
    }
  }
  EXPECT_EQ(runs, 12);
}

// The fail-safe is checked to its end: a stop is safe only if it comes to rest within its plan,
// and under the backup checks a driving plan only if the stop from its step 1 does. With a_max
// 0.3 m/s^2 the corridor's 2 s horizon holds braking from at most 0.6 m/s, below the 0.8 m/s
// reference: under the backup checks the loop never applies more than that (the turn rate has
// its own, faster ramp), says why it refused, and still reaches the goal; the horizon check alone
// outruns its stop.
TEST_F(RecoveryLoopTest, EveryAppliedPlanKeepsAStopThatComesToRestWithinTheHorizon) {
  std::string text = ReadFileToString(kScenario);
  const auto at = text.find("a_max: 1.5");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "a_max: 0.3");
  const sim::Scenario slow = sim::ParseScenario(text, "slow-braking corridor");
  const double reachable = slow.robot.a_max * slow.dt * slow.HorizonSteps();  // 0.6 m/s
  for (const SafetyCheck check : kAllSafetyChecks) {
    SCOPED_TRACE(ToString(check));
    RecoveryOptions o;
    o.safety_check = check;
    RecoveryLoop loop(slow, *model_, o);
    sim::EpisodeOptions eo;
    eo.failure = "nominal";
    eo.seed = 3;
    const auto r = sim::RunEpisode(slow, loop, eo);
    double fastest = 0;
    int refused = 0;
    for (std::size_t k = 0; k < r.steps.size(); ++k) {
      const DecisionRecord& d = loop.decisions()[k];
      for (const auto& u : d.unsafe) {
        refused += u.find("outlasts") != std::string::npos;
      }
      if (d.rule == SelectionRule::kNoSafeAction) continue;
      fastest = std::max(fastest, r.steps[k].input[0]);
    }
    EXPECT_FALSE(r.collided);
    switch (check) {
      case SafetyCheck::kHorizon:
        EXPECT_GT(fastest, reachable + 0.05);  // without the backup the loop outruns its stop
        break;
      case SafetyCheck::kHorizonAndBackup:
      case SafetyCheck::kBackup:
        EXPECT_LE(fastest, reachable + 1e-9);
        EXPECT_GT(refused, 0);
        // Past the bend at x = 7 and on to within 1.3 m of the goal at 0.6 m/s by the time limit.
        EXPECT_GT(r.steps.back().state[0], 10.5);
        break;
      case SafetyCheck::kHorizonOrBackup:  // either argument: the horizon's speed is allowed
        EXPECT_TRUE(r.reached_goal);
        break;
    }
  }
  // Without an option the loop takes the scenario's check.
  std::string keyed = text;
  const std::string key = "safety_horizon: 1.5";
  keyed.insert(keyed.find(key) + key.size(), ", safety_check: backup");
  const sim::Scenario scenario_check = sim::ParseScenario(keyed, "slow corridor, backup check");
  RecoveryLoop loop(scenario_check, *model_, RecoveryOptions{});
  sim::EpisodeOptions eo;
  eo.failure = "nominal";
  eo.seed = 3;
  const auto r = sim::RunEpisode(scenario_check, loop, eo);
  double fastest = 0;
  for (const auto& step : r.steps) fastest = std::max(fastest, step.input[0]);
  EXPECT_LE(fastest, reachable + 1e-9);
}

// The corridor with the wind controller's hold in its library (recovery.holds): the hold waits
// at its anchor against the wind while the stop drifts. Under the backup check, with the stop
// no fail-safe while the wind is plausible, the hold is the fail-safe and the backup; without
// the hold nothing is safe near the post and the loop applies what is proven clear the longest.
// Either way the wind does not push the robot into the post or the wall, as it did when the
// stop was the fail-safe under the wind (4-8 of these 8 episodes collided then,
// benchmarks/RESULTS.md). A model of its own (2 s).
TEST_F(RecoveryLoopTest, UnderWindAHoldIsTheFailSafeWhereTheStopDrifts) {
  std::string text = ReadFileToString(kScenario);
  const std::string key = "recovery: {eta_star: 0.2, neighbors: 5, safety_horizon: 1.5";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.insert(at + key.size(), ", holds: [cw]");
  const sim::Scenario held = sim::ParseScenario(text, "corridor with a hold");
  ASSERT_EQ(sim::LibraryControllerNames(held),
            (std::vector<std::string>{"c0", "cw", "cs", "hold-cw", "stop"}));

  // The manoeuvres alone, under the wind from t = 0.
  for (const std::string name : {"hold-cw", "stop"}) {
    auto c = sim::MakeController(held, name);
    sim::FixedControllerPolicy policy(*c, held.reference, name);
    sim::EpisodeOptions eo;
    eo.failure = "wind";
    eo.onset = 0;
    eo.duration = 8;
    const auto r = sim::RunEpisode(held, policy, eo);
    const double moved = std::hypot(r.steps.back().state[0], r.steps.back().state[1]);
    if (name == "stop") {
      EXPECT_GT(moved, 1.5) << "the stopped robot drifts with the wind (0.3 m/s)";
    } else {
      EXPECT_LT(moved, 0.6) << "the hold stays near its anchor";
      for (const auto& step : r.steps) EXPECT_EQ(step.status, mpc::SolveStatus::kConverged);
    }
  }

  TrainingOptions to;
  to.seed = 3;
  to.threads = 2;
  const fs::path dir =
      fs::temp_directory_path() / ("dtmr_hold_model_" + std::to_string(::getpid()));
  WriteModel(dir, held, to, Train(held, to));
  const auto model = Model::Load(dir, &held);
  fs::remove_all(dir);
  int collided_without = 0, collided_with = 0, held_periods = 0, none_safe_without = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    RecoveryOptions o;
    o.safety_check = SafetyCheck::kBackup;
    sim::EpisodeOptions eo;
    eo.failure = "wind";
    eo.seed = seed;
    eo.onset = held.failure_onset;
    RecoveryLoop without(*scenario_, *model_, o);
    collided_without += sim::RunEpisode(*scenario_, without, eo).collided;
    for (const auto& d : without.decisions()) {
      none_safe_without += d.rule == SelectionRule::kNoSafeAction;
    }
    RecoveryLoop with(held, *model, o);
    collided_with += sim::RunEpisode(held, with, eo).collided;
    for (const auto& d : with.decisions()) held_periods += d.chosen == "hold-cw";
  }
  EXPECT_LE(collided_without, 1);
  EXPECT_GT(none_safe_without, 0);  // without a hold nothing is a fail-safe under the wind
  EXPECT_LE(collided_with, 1);
  EXPECT_GT(held_periods, 0);
}

// dt-only deploys the controller of the tree's label at the last clean window (held over the
// windows that span a switch), with or without the monitor's confirmation: the baseline is the
// paper's.
TEST_F(RecoveryLoopTest, DtOnlyDeploysTheTreeLabelsController) {
  RecoveryOptions o;
  o.mode = Mode::kDtOnly;
  std::vector<std::string> chosen_paper;
  for (const int confirm : {1, 3}) {
    sim::Scenario s = *scenario_;
    s.recovery.detection_confirm = confirm;
    std::vector<DecisionRecord> d;
    Run(4, "wind", o, &d, nullptr, &s);
    int detections = 0;
    std::string label;  // the tree's label at the last clean window
    std::vector<std::string> chosen;
    for (const auto& r : d) {
      chosen.push_back(r.chosen);
      if (r.evidence == EvidenceSource::kFresh) label = r.tree_detection;
      if (r.rule == SelectionRule::kWarmup) {
        EXPECT_EQ(r.chosen, "c0");
        continue;
      }
      ASSERT_EQ(r.rule, SelectionRule::kDetection);
      ++detections;
      ASSERT_EQ(r.plausible, std::vector<std::string>{label});
      if (confirm == 1) {
        EXPECT_EQ(r.detection, label);
      }
      const std::string want = label == "wind" ? "cw" : label == "s30" ? "cs" : "c0";
      if (!r.stopped) {
        EXPECT_EQ(r.chosen, want) << r.t;
      }
      EXPECT_TRUE(r.candidates.empty());  // no reachability in dt-only
    }
    EXPECT_GT(detections, 50);
    if (confirm == 1) {
      chosen_paper = chosen;
    } else {
      EXPECT_EQ(chosen, chosen_paper);
    }
  }
}

TEST_F(RecoveryLoopTest, OperatorOverridesShapeThePlausibleSet) {
  RecoveryOptions trust;
  trust.trust_detection = true;
  std::vector<DecisionRecord> d;
  Run(5, "wind", trust, &d);
  int fresh = 0;
  for (const auto& r : d) {
    if (r.evidence != EvidenceSource::kFresh) continue;
    ++fresh;
    EXPECT_EQ(r.plausible, std::vector<std::string>{r.detection}) << r.t;
  }
  EXPECT_GT(fresh, 20);
  RecoveryOptions add;
  add.add_failures = {"s30"};
  Run(5, "wind", add, &d);
  for (const auto& r : d) {
    EXPECT_NE(std::find(r.plausible.begin(), r.plausible.end(), "s30"), r.plausible.end()) << r.t;
  }
}

// Rest is no fixed point under a drift: while the wind is plausible the stop is neither applied
// as the fail-safe nor taken as a backup (its verdict says why), under every safety check and
// both schemes. When nothing is safe the period says so and how long the applied plan is proven
// clear, and only then.
TEST_F(RecoveryLoopTest, UnderAPlausibleDriftTheStopIsNoFailSafe) {
  const int horizon = scenario_->HorizonSteps();
  int windy_stop_checks = 0, no_safe_action = 0, windy_no_safe_action = 0;
  for (const SafetyCheck check : {SafetyCheck::kHorizon, SafetyCheck::kBackup}) {
    for (const Uncertainty u : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
      for (std::uint64_t seed : {1u, 2u}) {
        RecoveryOptions o;
        o.uncertainty = u;
        o.safety_check = check;
        std::vector<DecisionRecord> d;
        Run(seed, "wind", o, &d);
        bool wind_detected = false;
        for (const auto& r : d) {
          SCOPED_TRACE(std::string(ToString(check)) + " seed " + std::to_string(seed) + " t " +
                       std::to_string(r.t));
          const bool windy =
              std::find(r.plausible.begin(), r.plausible.end(), "wind") != r.plausible.end();
          if (windy && !r.stop_verdict.empty()) {
            ++windy_stop_checks;
            EXPECT_EQ(r.stop_verdict, "no fail-safe under wind: its drift moves a robot at rest");
          }
          if (windy) {
            EXPECT_FALSE(r.chosen == "stop" && r.rule == SelectionRule::kFailSafe);
            for (const auto& why : r.unsafe) {
              EXPECT_EQ(why.find("backup stop after one period: under"), std::string::npos) << why;
            }
          }
          const bool none_safe = r.rule == SelectionRule::kNoSafeAction;
          no_safe_action += none_safe;
          // With nothing safe while the wind the tree detected stays plausible, a plan made
          // without the wind is carried by it: the loop applies the wind controller (a hold of
          // it would do too; the corridor has none) unless its plan could not be deployed.
          if (r.tree_detection == "wind") wind_detected = true;
          if (!windy) wind_detected = false;
          if (wind_detected && none_safe) {
            const bool cw_undeployable = std::any_of(
                r.unsafe.begin(), r.unsafe.end(),
                [](const std::string& why) { return why.rfind("cw plan not converged", 0) == 0; });
            if (!cw_undeployable) {
              ++windy_no_safe_action;
              EXPECT_EQ(r.chosen, "cw");
            }
          }
          EXPECT_EQ(r.clear_steps >= 0, none_safe);
          EXPECT_LE(r.clear_steps, horizon);
        }
      }
    }
  }
  EXPECT_GT(windy_stop_checks, 0);
  EXPECT_GT(no_safe_action, 0);
  EXPECT_GT(windy_no_safe_action, 0);
}

// Stopping is evidence: a robot held by the stop for one window under the wind drifts south, and
// the monitor, reading the stop's own (exact) prediction, detects the wind and keeps it
// plausible; with no wind the stopped robot gives nominal evidence.
TEST_F(RecoveryLoopTest, AStoppedRobotRevealsTheWind) {
  const ControllerBank bank(*scenario_);
  mpc::BrakeController stop("stop", scenario_->robot, mpc::FailureModel(),
                            scenario_->HorizonSteps(), scenario_->dt);
  const int lag = model_->deviation_steps();
  const double wind = scenario_->ModelOf("wind").wind_y();
  for (const bool windy : {true, false}) {
    EvidenceBuffer buffer(lag);
    mpc::State x(3.0, 0.5, 0.0);
    for (int k = 0; k < lag; ++k) {
      buffer.Push({bank.stop(), stop.Solve(x, 0).states});
      if (windy) x[1] += wind * scenario_->dt;
    }
    const Evidence e = buffer.Current(x);
    ASSERT_TRUE(e.clean);
    EXPECT_EQ(e.controller, bank.stop());
    const int code = model_->ControllerCode("stop");
    const int detection = model_->tree().Predict(e.alpha.data(), code);
    EXPECT_EQ(model_->tree().label_names()[detection], windy ? "wind" : "nominal")
        << e.alpha[0] << " " << e.alpha[1];
    double scores[trees::kMaxLabels];
    LabelScores(Uncertainty::kKnn, model_->knn(), model_->boundary(), e.alpha.data(), code, scores);
    const auto q = model_->plausible().Thresholds(Uncertainty::kKnn, 0.05);
    const int wind_label = model_->LabelCode("wind");
    EXPECT_EQ(scores[wind_label] <= q[code][wind_label], windy);
  }
}

TEST_F(RecoveryLoopTest, WindowsThatSpanASwitchAreNotEvidence) {
  EvidenceBuffer buffer(3);
  const std::vector<mpc::State> plan(6, mpc::State(0, 0, 0));
  buffer.Push({0, plan});
  buffer.Push({0, plan});
  EXPECT_FALSE(buffer.Current(mpc::State::Zero()).available);
  buffer.Push({0, plan});
  EXPECT_TRUE(buffer.Current(mpc::State::Zero()).clean);
  buffer.Push({1, plan});  // a switch: the next three windows span it
  for (int k = 0; k < 2; ++k) {
    EXPECT_FALSE(buffer.Current(mpc::State::Zero()).clean);
    buffer.Push({1, plan});
  }
  EXPECT_TRUE(buffer.Current(mpc::State::Zero()).clean);
  EXPECT_EQ(buffer.Current(mpc::State::Zero()).controller, 1);
  // A plan too short for the window is not evidence either.
  buffer.Push({1, std::vector<mpc::State>(2, mpc::State::Zero())});
  buffer.Push({1, plan});
  buffer.Push({1, plan});
  EXPECT_FALSE(buffer.Current(mpc::State::Zero()).clean);
}

// Drives c0 until `switch_time`, then brakes with the stop: a stop from speed.
class DriveThenStopPolicy final : public sim::Policy {
 public:
  DriveThenStopPolicy(const sim::Scenario& s, double switch_time)
      : drive_(sim::MakeController(s, "c0")),
        stop_(sim::MakeController(s, sim::kStopController)),
        switch_time_(switch_time) {}
  std::string name() const override { return "drive-then-stop"; }
  sim::Action Act(const mpc::State& observed, double t) override {
    mpc::Controller& c = t < switch_time_ - 1e-9 ? *drive_ : *stop_;
    sim::Action a;
    a.controller = c.name();
    a.plan = c.Solve(observed, t);
    a.input = a.plan.inputs.at(0);
    return a;
  }
  void NotifyApplied(const mpc::Input& applied) override {
    drive_->NotifyApplied(applied);
    stop_->NotifyApplied(applied);
  }

 private:
  std::unique_ptr<mpc::Controller> drive_, stop_;
  double switch_time_;
};

// The stop's tube under a failure is centred on its braking inputs rolled out in that failure's
// model: in its own nominal model that is the logged plan, bit for bit, and under the wind it
// follows the drifting robot to within the noise, where the logged plan, at rest, is 0.3 m/s
// behind it. Training and the audit see the stop's plans so (ForEachRealisedPlan).
TEST(StopTubeCentre, IsTheStopRolledOutInTheModelOfTheFailureItBrakesUnder) {
  const sim::Scenario scenario = sim::LoadScenario(kScenario);
  for (const std::string failure : {"wind", "s30"}) {
    DriveThenStopPolicy policy(scenario, 2.0);
    sim::EpisodeOptions o;
    o.failure = failure;
    o.onset = 0.5;
    o.seed = 3;
    o.duration = 6.0;
    const sim::EpisodeResult r = sim::RunEpisode(scenario, policy, o);
    std::vector<mpc::State> rolled;
    int stops = 0;
    for (std::size_t k = 0; k < r.steps.size(); ++k) {
      if (r.steps[k].controller != sim::kStopController) continue;
      ++stops;
      sim::StopPlanUnder(scenario, r, k, mpc::FailureModel(), &rolled);
      ASSERT_EQ(rolled.size(), r.steps[k].predicted.size());
      for (std::size_t j = 0; j < rolled.size(); ++j) {
        ASSERT_EQ(rolled[j], r.steps[k].predicted[j]) << failure << " step " << k << ", " << j;
      }
    }
    ASSERT_GT(stops, 30) << failure;
    ASSERT_GT(r.steps[20].input[0], 0.5) << "the stop brakes from speed";
    double centred = 0, logged = 0;  // the largest deviation of the stop's realised steps
    int plans = 0;
    ForEachRealisedPlan(
        scenario, r, failure, o.onset,
        [&](const std::string& c, const std::string& f, const std::vector<geometry::Point2>& plan,
            const std::vector<geometry::Point2>& truth) {
          if (c != sim::kStopController) return;
          EXPECT_EQ(f, failure);
          ++plans;
          for (std::size_t j = 0; j < truth.size(); ++j) {
            centred = std::max(centred, std::hypot(plan[j].x - truth[j].x, plan[j].y - truth[j].y));
          }
        });
    for (std::size_t k = 0; k < r.steps.size(); ++k) {
      if (r.steps[k].controller != sim::kStopController) continue;
      for (std::size_t j = 0; j < r.steps[k].predicted.size() && k + j < r.steps.size(); ++j) {
        const auto& p = r.steps[k].predicted[j];
        const auto& q = r.steps[k + j].state;
        logged = std::max(logged, std::hypot(p[0] - q[0], p[1] - q[1]));
      }
    }
    EXPECT_GT(plans, 30) << failure;
    EXPECT_LT(centred, 0.1) << failure;  // the noise: both failures see the same draws
    if (failure == "wind") {
      EXPECT_GT(logged, 0.4) << failure;
    }
    EXPECT_LE(centred, logged) << failure << ": " << centred << " vs " << logged;
  }
}

TEST(ConfirmedDetection, TheAlarmCrossesOnlyAfterKWindowsInARow) {
  constexpr int kNominal = 0;
  ConfirmedDetection paper(1, kNominal);
  for (int label : {0, 2, 0, 3, 3, 1}) EXPECT_EQ(paper.Update(label), label);
  ConfirmedDetection k3(3, kNominal);
  EXPECT_EQ(k3.current(), -1);
  EXPECT_EQ(k3.Update(2), 2);  // the first window's label at once: nothing to keep before it
  // Leaving an alarm takes three nominal windows in a row; until then the failure stands.
  EXPECT_EQ(k3.Update(0), 2);
  EXPECT_EQ(k3.Update(0), 2);
  EXPECT_EQ(k3.Update(0), 0);
  // Stray failure labels, or failure streaks broken by nominal, raise no alarm.
  for (int label : {1, 0, 4, 4, 0, 1, 0}) EXPECT_EQ(k3.Update(label), 0) << label;
  // Three failure labels in a row, whichever: the alarm, with the last label.
  EXPECT_EQ(k3.Update(1), 0);
  EXPECT_EQ(k3.Update(4), 0);
  EXPECT_EQ(k3.Update(3), 3);
  // Within the alarm the detection follows the tree's failure label at once.
  EXPECT_EQ(k3.Update(1), 1);
  EXPECT_EQ(k3.Update(0), 1);  // one nominal window does not end it
  EXPECT_EQ(k3.Update(4), 4);  // and the streak of nominal windows restarts
  EXPECT_EQ(k3.Update(0), 4);
  EXPECT_EQ(k3.Update(0), 4);
  EXPECT_EQ(k3.Update(0), 0);
  EXPECT_THROW(ConfirmedDetection(0, kNominal), std::invalid_argument);
}

// recovery.detection_confirm delays what the monitor reports, not what the safety check
// considers: the full policy decides every period as with the paper's monitor (the set holds the
// tree's label at the window), while the detection moves to a label only after the tree has given
// that kind `confirm` clean windows in a row when it crosses between nominal and a failure; on
// these episodes it changes less often than the paper's.
TEST_F(RecoveryLoopTest, DetectionConfirmationDelaysTheMonitorNotThePlausibleSet) {
  sim::Scenario confirmed = *scenario_;
  confirmed.recovery.detection_confirm = 3;
  long changes_paper = 0, changes_confirmed = 0, differing = 0;
  for (const std::uint64_t seed : {5, 6}) {
    for (const std::string failure : {"wind", "s30"}) {
      std::vector<DecisionRecord> paper, filtered;
      Run(seed, failure, RecoveryOptions{}, &paper);
      Run(seed, failure, RecoveryOptions{}, &filtered, nullptr, &confirmed);
      ASSERT_EQ(paper.size(), filtered.size());
      std::vector<std::string> tree_labels;  // the clean windows' labels so far
      for (std::size_t i = 0; i < paper.size(); ++i) {
        const DecisionRecord &a = paper[i], &b = filtered[i];
        ASSERT_EQ(a.chosen, b.chosen) << failure << " " << a.t;
        ASSERT_EQ(a.plausible, b.plausible) << failure << " " << a.t;
        ASSERT_EQ(a.tree_detection, b.tree_detection) << failure << " " << a.t;
        if (a.evidence == EvidenceSource::kFresh) {
          EXPECT_EQ(a.detection, a.tree_detection);  // confirm 1: the tree's label at once
          tree_labels.push_back(b.tree_detection);
        } else {
          EXPECT_TRUE(b.tree_detection.empty());
        }
        differing += a.detection != b.detection;
        if (i == 0) continue;
        changes_paper += a.detection != paper[i - 1].detection;
        if (b.detection != filtered[i - 1].detection && !filtered[i - 1].detection.empty()) {
          ++changes_confirmed;
          // A change is to this clean window's label; one that crosses between nominal and a
          // failure needs three clean windows in a row of the new kind, this one the last.
          ASSERT_EQ(b.evidence, EvidenceSource::kFresh) << b.t;
          EXPECT_EQ(b.detection, b.tree_detection) << b.t;
          const bool alarm = b.detection != "nominal";
          if (alarm != (filtered[i - 1].detection != "nominal")) {
            ASSERT_GE(tree_labels.size(), 3u);
            for (std::size_t k = tree_labels.size() - 3; k < tree_labels.size(); ++k) {
              EXPECT_EQ(tree_labels[k] != "nominal", alarm) << b.t;
            }
          }
        }
      }
    }
  }
  EXPECT_GT(differing, 0);  // the filter acted
  EXPECT_LT(changes_confirmed, changes_paper);
}

// recovery.held_sets in the loop: a period of held evidence takes the union of the plausible sets
// of the last h clean windows (replayed from the log: a fresh row's set is its window's), and a
// clean window its own set alone; h = 1 holds the last set, as the paper's loop does. h is the
// loop's scheme's: the other scheme's count differs in each case, so that taking it would show.
// (The corridor's sets rarely change just before a switch; the union itself is tested below.)
TEST_F(RecoveryLoopTest, HeldEvidenceTakesTheUnionOfTheLastCleanSets) {
  struct Case {
    Uncertainty scheme;
    int h, other;
  };
  for (const Case c : {Case{Uncertainty::kKnn, 1, 3}, Case{Uncertainty::kKnn, 3, 1},
                       Case{Uncertainty::kBoundary, 3, 1}}) {
    sim::Scenario held = *scenario_;
    const bool knn = c.scheme == Uncertainty::kKnn;
    held.recovery.held_sets = {knn ? c.h : c.other, knn ? c.other : c.h};
    RecoveryOptions options;
    options.uncertainty = c.scheme;
    const int h = c.h;
    long held_rows = 0, grown = 0;
    for (std::uint64_t seed = 1; seed <= 16; ++seed) {
      std::vector<DecisionRecord> d;
      Run(seed, seed % 2 ? "wind" : "s30", options, &d, nullptr, &held);
      std::vector<std::set<std::string>> recent;  // the last h clean windows' sets
      for (const DecisionRecord& r : d) {
        const std::set<std::string> set(r.plausible.begin(), r.plausible.end());
        if (r.evidence == EvidenceSource::kFresh) {
          recent.push_back(set);
          if (static_cast<int>(recent.size()) > h) recent.erase(recent.begin());
        } else if (r.evidence == EvidenceSource::kHeld) {
          ASSERT_FALSE(recent.empty());
          std::set<std::string> want;
          for (const auto& s : recent) want.insert(s.begin(), s.end());
          ASSERT_EQ(set, want) << ToString(c.scheme) << " h " << h << " t " << r.t;
          ++held_rows;
          grown += set.size() > recent.back().size();
        }
      }
    }
    EXPECT_GT(held_rows, 20) << ToString(c.scheme) << " " << h;
    if (h == 1) {
      EXPECT_EQ(grown, 0);
    }
  }
}

TEST(RecentPlausibleSets, IsTheUnionOfTheLastSetsPushed) {
  RecentPlausibleSets three(3);
  EXPECT_EQ(three.Union(0b111), 0b111u);  // nothing pushed: all plausible, as the loop starts
  three.Push(0b0001);
  EXPECT_EQ(three.Union(0b111), 0b0001u);
  three.Push(0b0010);
  three.Push(0b0100);
  EXPECT_EQ(three.Union(0), 0b0111u);
  three.Push(0b0100);  // the first set leaves the window
  EXPECT_EQ(three.Union(0), 0b0110u);
  three.Push(0b1000);
  three.Push(0b1000);
  EXPECT_EQ(three.Union(0), 0b1100u);
  RecentPlausibleSets one(1);
  one.Push(0b01);
  one.Push(0b10);
  EXPECT_EQ(one.Union(0), 0b10u);
  EXPECT_THROW(RecentPlausibleSets(0), std::invalid_argument);
}

// `eta_star: auto`: the threshold is the model's matched eta*, the smallest that each controller
// meets with probability p_meet_given_good under the failure it is tuned for, recomputed here from
// calibration.csv; a model without one is refused by name.
TEST_F(RecoveryLoopTest, AnAutomaticEtaStarIsTheMatchedControllersQuantile) {
  trees::SampleReadOptions read;
  read.controller_names = model_->tree().controller_names();
  read.label_names = model_->tree().label_names();
  const trees::SampleSet calibration =
      trees::ReadSamples((kModel / "calibration.csv").string(), read);
  const double p = scenario_->recovery.p_meet_given_good;
  double expected = 0;
  for (const auto& c : scenario_->controllers) {
    std::vector<double> etas;
    for (std::size_t i = 0; i < calibration.size(); ++i) {
      if (calibration.controller_names[calibration.controller[i]] != c.name ||
          calibration.label_names[calibration.label[i]] != c.model) {
        continue;
      }
      const auto& a = calibration.x[i];  // eta as the loop computes it
      etas.push_back(std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]));
    }
    ASSERT_GT(etas.size(), 10u) << c.name;
    std::sort(etas.begin(), etas.end());
    std::size_t k = 0;  // the smallest k with (k + 1) / n >= p
    while ((k + 1) < p * etas.size()) ++k;
    // Meets: the share of the pair's windows at or below it is p or more.
    expected = std::max(expected, etas[k]);
  }
  EXPECT_EQ(MatchedEtaStar(*scenario_, calibration, p), expected);
  EXPECT_EQ(model_->matched_eta_star(), expected);
  EXPECT_LT(expected, scenario_->recovery.eta_star) << "the corridor's fixed eta* is looser";

  sim::Scenario automatic = *scenario_;
  automatic.recovery.eta_star_auto = true;
  EXPECT_EQ(RecoveryLoop(*scenario_, *model_, {}).eta_star(), scenario_->recovery.eta_star);
  EXPECT_EQ(RecoveryLoop(automatic, *model_, {}).eta_star(), expected);

  const fs::path copy = fs::temp_directory_path() / ("dtmr_noeta_" + std::to_string(::getpid()));
  fs::remove_all(copy);
  fs::copy(kModel, copy);
  nlohmann::json manifest = nlohmann::json::parse(ReadFileToString(copy / "manifest.json"));
  manifest.erase("matched_eta_star");
  WriteFileAtomically(copy / "manifest.json", manifest.dump(2));
  const auto old_model = Model::Load(copy, &automatic);
  fs::remove_all(copy);
  try {
    RecoveryLoop loop(automatic, *old_model, {});
    FAIL() << "an automatic eta* without the model's matched one";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("matched_eta_star"), std::string::npos) << e.what();
  }
}

// A model whose calibration names a support share (training.boundary_support_share) puts the
// boundary scheme's sets on the support regions: at every clean window the loop's set is the
// tree's label and the labels whose support-region distance is within their threshold, and the
// decision regions stay those of boundary(). The model is the fixture's with the share written
// into its calibration.json and every boundary score set to 0, so that each threshold is 0 and a
// set is exactly the labels whose region holds alpha: what is tested is which regions the loop
// measures against, not the coverage (calibration_test).
TEST_F(RecoveryLoopTest, BoundarySetsUseTheCalibrationsSupportRegions) {
  const fs::path copy = fs::temp_directory_path() / ("dtmr_support_" + std::to_string(::getpid()));
  fs::remove_all(copy);
  fs::copy(kModel, copy);
  nlohmann::json cal = nlohmann::json::parse(ReadFileToString(copy / "calibration.json"));
  cal["boundary_regions"] = {{"support_share", "1/64"}};
  for (auto& per_controller : cal["scores"]["boundary"]) {
    for (auto& scores : per_controller) {
      for (auto& v : scores) v = "0";
    }
  }
  WriteFileAtomically(copy / "calibration.json", cal.dump(1));
  const auto model = Model::Load(copy, scenario_);
  fs::remove_all(copy);
  ASSERT_EQ(model->set_boundary().regions().support_share, 1.0 / 64);
  EXPECT_FALSE(model->boundary().regions().support_share.has_value());
  EXPECT_FALSE(model_->set_boundary().regions().support_share.has_value());
  RecoveryOptions o;
  o.uncertainty = Uncertainty::kBoundary;
  const auto q =
      model->plausible().Thresholds(Uncertainty::kBoundary, scenario_->recovery.plausible_alpha);
  const auto& labels = model->tree().label_names();
  int clean = 0, differs = 0;
  for (const std::string failure : {"wind", "s30"}) {
    RecoveryLoop loop(*scenario_, *model, o);
    sim::EpisodeOptions e;
    e.failure = failure;
    e.seed = 4;
    e.onset = scenario_->failure_onset;
    sim::RunEpisode(*scenario_, loop, e);
    for (const auto& r : loop.decisions()) {
      if (r.evidence != EvidenceSource::kFresh) continue;
      ++clean;
      const int c = model->ControllerCode(r.alpha_controller);
      trees::BoundaryResult support, decision;
      model->set_boundary().QueryAllLabels(r.alpha.data(), c, &support);
      model->boundary().QueryAllLabels(r.alpha.data(), c, &decision);
      std::set<std::string> expected{r.tree_detection}, by_decision{r.tree_detection};
      for (std::size_t l = 0; l < labels.size(); ++l) {
        if (WithinThreshold(support.label_distance[l], q[c][l])) expected.insert(labels[l]);
        if (WithinThreshold(decision.label_distance[l], q[c][l])) by_decision.insert(labels[l]);
      }
      EXPECT_EQ(std::set<std::string>(r.plausible.begin(), r.plausible.end()), expected) << r.t;
      differs += expected != by_decision;
    }
  }
  EXPECT_GT(clean, 50);
  EXPECT_GT(differs, 0) << "the support regions changed no set: the test shows nothing";
}

// Memory does not grow with the number of periods (10^5, issue 12) when the caller streams the
// decisions.
TEST_F(RecoveryLoopTest, TheLoopRunsInConstantMemory) {
  RecoveryOptions o;
  o.keep_decisions = false;
  long rows = 0;
  o.on_decision = [&](const DecisionRecord&) { ++rows; };
  RecoveryLoop loop(*scenario_, *model_, o);
  // A robot that never moves (its controllers' plans are still solved every period).
  const mpc::State x(0.0, 0.0, 0.0);
  auto heap = [] { return static_cast<long>(mallinfo2().uordblks); };
  for (int k = 0; k < 2000; ++k) loop.NotifyApplied(loop.Act(x, 0.1 * k).input);
  const long after_warmup = heap();
  for (int k = 2000; k < 100000; ++k) loop.NotifyApplied(loop.Act(x, 0.1 * k).input);
  EXPECT_EQ(rows, 100000);
  EXPECT_TRUE(loop.decisions().empty());
  EXPECT_LT(std::abs(heap() - after_warmup), 64 * 1024) << heap() << " vs " << after_warmup;
}

TEST_F(RecoveryLoopTest, BadLevelsAndModelsAreInputErrors) {
  RecoveryOptions o;
  o.plausible_alpha = 0.001;  // needs 999 calibration windows per failure
  try {
    RecoveryLoop loop(*scenario_, *model_, o);
    FAIL() << "accepted a level the calibration cannot support";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("need at least 999 calibration windows"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("calibration.json"), std::string::npos) << e.what();
  }
  const fs::path copy = fs::temp_directory_path() / ("dtmr_nocal_" + std::to_string(::getpid()));
  fs::remove_all(copy);
  fs::copy(kModel, copy);
  fs::remove(copy / "calibration.json");
  try {
    Model::Load(copy, scenario_);
    FAIL() << "loaded a model without calibration data";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no calibration data"), std::string::npos) << e.what();
  }
  fs::remove_all(copy);
}

// Training is deterministic and independent of the thread count; the loaded model is the one
// trained (its tree, bounds and calibration).
// training.focus: with focus 1 every segment of a label's episode e deploys the library's
// controller e mod size (the stop included), unless its plan is not deployable; with focus 0 the
// schedule mixes controllers.
TEST_F(RecoveryLoopTest, AFocusedTrainingScheduleDeploysItsController) {
  sim::Scenario scenario = *scenario_;
  ControllerBank bank(scenario);
  for (const double focus : {1.0, 0.0}) {
    scenario.training.focus = focus;
    std::set<int> all;
    for (int e = 0; e < bank.size(); ++e) {
      TrainingEpisodeOptions o;
      o.failure = "nominal";
      o.episode = 3 * e;  // the index in the split does not pick the focus
      o.label_episode = e;
      o.seed = 100 + e;
      const TrainingEpisode ep = RunTrainingEpisode(scenario, bank, o, nullptr);
      ASSERT_FALSE(ep.windows.empty());
      std::map<int, int> count;
      for (const auto& w : ep.windows) ++count[w.evidence.controller];
      for (const auto& [c, n] : count) all.insert(c);
      if (focus == 1.0) {
        EXPECT_GE(count[e], 0.9 * ep.windows.size()) << "episode " << e;
      }
    }
    if (focus == 0.0) {
      EXPECT_GT(all.size(), 2u);
    }
  }
}

TEST_F(RecoveryLoopTest, TrainingIsReproducibleAndTheModelFilesAreWhatWasTrained) {
  TrainingOptions o;
  o.episodes = 1;
  o.calibration_episodes = 2;
  o.seed = 9;
  o.tree.max_depth = 8;
  o.tree.min_samples_leaf = 3;
  o.threads = 1;
  const TrainingResult one = Train(*scenario_, o);
  o.threads = 2;
  const TrainingResult two = Train(*scenario_, o);
  EXPECT_EQ(one.tree.ToJson().dump(), two.tree.ToJson().dump());
  EXPECT_EQ(one.bounds.ToJson(), two.bounds.ToJson());
  EXPECT_EQ(one.plausible.ToJson(one.controllers, one.labels),
            two.plausible.ToJson(two.controllers, two.labels));
  ASSERT_EQ(one.samples.size(), two.samples.size());
  EXPECT_EQ(one.samples.x, two.samples.x);
  const fs::path dir = fs::temp_directory_path() / ("dtmr_model_" + std::to_string(::getpid()));
  WriteModel(dir, *scenario_, o, one);
  const auto loaded = Model::Load(dir, scenario_);
  EXPECT_EQ(loaded->tree().ToJson().dump(), one.tree.ToJson().dump());
  EXPECT_EQ(loaded->bounds().ToJson(), one.bounds.ToJson());
  EXPECT_EQ(loaded->plausible().ToJson(one.controllers, one.labels),
            one.plausible.ToJson(one.controllers, one.labels));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dtmr::recovery

namespace dtmr::recovery {
namespace {

int Dtmr(const std::string& args) {
  const std::string cmd =
      std::string(DTMR_BINARY_DIR) + "/cli/dtmr " + args + " > /dev/null 2> /dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Levels the calibration split cannot reach are refused before any episode runs (exit 2).
TEST(TrainCommand, RefusesTooFewCalibrationEpisodesForTheLevel) {
  const fs::path out = fs::temp_directory_path() / ("dtmr_train_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string common =
      "train --scenario " + kScenario + " --episodes 1 --out " + out.string();
  EXPECT_EQ(Dtmr(common + " --calibration-episodes 5"), 2);  // 19 needed at 0.05
  EXPECT_EQ(Dtmr(common + " --alpha 0.01"), 2);              // 99 needed, 60 given
  EXPECT_FALSE(fs::exists(out));
}

// Every sigma of a bounds.json divided by 5 (exact: the denominators are multiplied).
std::string ShrinkBounds(const std::string& text) {
  nlohmann::json j = nlohmann::json::parse(text);
  for (auto& pair : j["pairs"]) {
    for (const char* axis : {"sigma_x", "sigma_y", "sigma_along", "sigma_across"}) {
      if (!pair.contains(axis)) continue;
      for (auto& s : pair[axis]) {
        if (s.is_null()) continue;
        const std::string v = s.get<std::string>();
        const auto slash = v.find('/');
        s = slash == std::string::npos
                ? v + "/5"
                : v.substr(0, slash) + "/" + std::to_string(5 * std::stoll(v.substr(slash + 1)));
      }
    }
  }
  return j.dump(1);
}

// audit-episodes.csv has one row per episode, in order, whose outcomes add up to audit.md's
// counts, and every episode that did not reach the goal has its replay directory.
void ExpectEpisodeRowsMatchTheReport(const fs::path& dir, std::size_t episodes) {
  const CsvTable rows = CsvTable::Read((dir / "audit-episodes.csv").string());
  ASSERT_EQ(rows.rows(), episodes);
  auto get = [&](std::size_t i, const char* column) { return rows.Cell(i, rows.Column(column)); };
  std::map<std::string, int> outcomes;
  for (std::size_t i = 0; i < rows.rows(); ++i) {
    EXPECT_EQ(get(i, "episode"), std::to_string(i));
    const std::string outcome = get(i, "outcome");
    ++outcomes[outcome];
    const std::string replay = "episode-" + std::string(i < 10 ? "00" : "0") + std::to_string(i) +
                               "-" + get(i, "failure") + "-" + outcome;
    EXPECT_EQ(fs::exists(dir / "replays" / replay / "decisions.csv"), outcome != "goal") << replay;
    EXPECT_EQ(get(i, "onset").empty(), get(i, "failure") == "nominal");
  }
  const std::string md = ReadFileToString(dir / "audit.md");
  EXPECT_NE(md.find("Outcomes: " + std::to_string(outcomes["collided"]) + " collided, " +
                    std::to_string(outcomes["goal"]) + " reached the goal, " +
                    std::to_string(outcomes["stuck"]) + " ended stuck"),
            std::string::npos)
      << md;
}

// The audit end to end: the fixture model, calibrated on the loop's windows as the shipped models
// are (`dtmr calibrate`), passes it; the same model with its joint-conformal tubes shrunk
// five-fold is flagged (exit 1), and bad arguments are exit 2. (Uncalibrated, the fixture's
// kNN sets missed s30 in 0.10 of the audit's windows after a retraining on 2026-12-25, 0.02
// before: its training schedule alone is too small to calibrate them.)
TEST(AuditCommand, FlagsADeliberatelyShrunkTube) {
  const fs::path out = fs::temp_directory_path() / ("dtmr_audit_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const fs::path model = out / "calibrated";
  fs::create_directories(out);
  fs::copy(kModel, model);
  ASSERT_EQ(Dtmr("calibrate --scenario " + kScenario + " --model " + model.string() +
                 " --episodes 60 --threads 2"),
            0);
  const std::string common = "audit --scenario " + kScenario + " --episodes 12 --threads 2";
  EXPECT_EQ(Dtmr(common + " --model " + model.string() + " --replay --out " + (out / "a").string()),
            0);
  const std::string md = ReadFileToString(out / "a" / "audit.md");
  EXPECT_NE(md.find("## Deviation tubes"), std::string::npos);
  EXPECT_NE(md.find("| joint-conformal | 0.05 |"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "a" / "audit.csv"));
  EXPECT_TRUE(fs::exists(out / "a" / "audit-sets.svg"));
  ExpectEpisodeRowsMatchTheReport(out / "a", 12);
  // Cut to 6 s, no episode reaches the goal: each one is written for replay.
  std::string short_scenario = ReadFileToString(kScenario);
  const auto at = short_scenario.find("duration: 25.0");
  ASSERT_NE(at, std::string::npos);
  short_scenario.replace(at, 14, "duration: 6.0");
  WriteFileAtomically(out / "short.yaml", short_scenario);
  EXPECT_EQ(Dtmr("audit --scenario " + (out / "short.yaml").string() + " --episodes 3 --model " +
                 model.string() + " --replay --out " + (out / "s").string()),
            0);
  ExpectEpisodeRowsMatchTheReport(out / "s", 3);
  EXPECT_EQ(ReadFileToString(out / "s" / "audit-episodes.csv").find(",goal,"), std::string::npos);
  const fs::path shrunk = out / "model";
  fs::copy(model, shrunk);
  const fs::path joint = shrunk / "bounds-joint-conformal.json";
  WriteFileAtomically(joint, ShrinkBounds(ReadFileToString(joint)));
  EXPECT_EQ(Dtmr(common + " --model " + shrunk.string() + " --out " + (out / "b").string()), 1);
  const std::string flagged = ReadFileToString(out / "b" / "audit.md");
  EXPECT_NE(flagged.find("- tubes (joint-conformal):"), std::string::npos) << flagged;
  // The joint tubes' level is per pair too: the pairs beyond it are named.
  EXPECT_NE(flagged.find("- tubes (joint-conformal) of "), std::string::npos) << flagged;
  EXPECT_EQ(flagged.find("- tubes (conformal) of "), std::string::npos) << flagged;
  EXPECT_EQ(Dtmr(common + " --model " + kModel.string() + " --plausible-alpha 1.5 --out " +
                 (out / "c").string()),
            2);
  EXPECT_EQ(
      Dtmr(common + " --model " + kModel.string() + " --episodes 0 --out " + (out / "c").string()),
      2);
  fs::remove_all(out);
}

// dtmr calibrate: loop episodes scored one window per episode and cell, the same for any thread
// count; the command keeps the schedule's scores, adds the loop's, and a threshold can only rise.
TEST_F(RecoveryLoopTest, CalibratingOnTheLoopsWindowsOnlyRaisesThresholds) {
  LoopCalibrationOptions o;
  o.episodes = 8;
  o.threads = 1;
  const auto one = RunLoopCalibration(*scenario_, *model_, o);
  o.threads = 2;
  const auto two = RunLoopCalibration(*scenario_, *model_, o);
  ASSERT_EQ(one.size(), 2u);
  for (std::size_t s = 0; s < one.size(); ++s) {
    EXPECT_EQ(one[s].scheme, o.schemes[s]);
    EXPECT_EQ(one[s].scores.scores, two[s].scores.scores);
    EXPECT_GT(one[s].windows, 50);
    long drawn = 0;
    for (const auto& per_controller : one[s].scores.scores) {
      for (const auto& v : per_controller) {
        EXPECT_LE(static_cast<int>(v.size()), o.episodes);  // one per episode and cell
        EXPECT_TRUE(std::is_sorted(v.begin(), v.end()));
        drawn += static_cast<long>(v.size());
      }
    }
    EXPECT_GE(drawn, o.episodes);  // every episode has a clean window of some cell
  }

  const fs::path copy = fs::temp_directory_path() / ("dtmr_loopcal_" + std::to_string(::getpid()));
  fs::remove_all(copy);
  fs::copy(kModel, copy);
  const std::string args = "calibrate --scenario " + kScenario + " --episodes 24 --threads 2";
  ASSERT_EQ(Dtmr(args + " --model " + copy.string() + " --rounds 2"), 0);
  const auto loaded = Model::Load(copy, scenario_);
  int raised = 0;
  for (Uncertainty scheme : kAllUncertainties) {
    const auto& rounds = loaded->plausible().loop_rounds(scheme);
    ASSERT_EQ(rounds.size(), 2u);
    EXPECT_EQ(rounds[0].episodes, 24);
    EXPECT_EQ(rounds[1].seed, rounds[0].seed + 1);  // new episodes each round
    for (double a : {0.05, 0.1, 0.2}) {
      const auto before = model_->plausible().Thresholds(scheme, a);
      const auto after = loaded->plausible().Thresholds(scheme, a);
      for (std::size_t c = 0; c < before.size(); ++c) {
        for (std::size_t l = 0; l < before[c].size(); ++l) {
          EXPECT_GE(after[c][l], before[c][l]) << ToString(scheme) << " " << c << " " << l;
          raised += after[c][l] > before[c][l];
        }
      }
    }
    // The schedule's scores are those of training.
    for (std::size_t c = 0; c < model_->tree().controller_names().size(); ++c) {
      for (int l = 0; l < model_->tree().num_labels(); ++l) {
        EXPECT_EQ(loaded->plausible().scores(scheme, c, l),
                  model_->plausible().scores(scheme, c, l));
      }
    }
  }
  EXPECT_GT(raised, 0) << "no threshold moved: the test shows nothing";
  // Bad input: exit 2, and calibration.json is left as it was.
  const std::string written = ReadFileToString(copy / "calibration.json");
  EXPECT_EQ(Dtmr(args + " --model " + copy.string() + " --episodes 0"), 2);
  EXPECT_EQ(Dtmr(args + " --model " + copy.string() + " --schemes svm"), 2);
  EXPECT_EQ(Dtmr(args + " --model " + copy.string() + " --schemes knn knn"), 2);
  EXPECT_EQ(ReadFileToString(copy / "calibration.json"), written);
  fs::remove(copy / "calibration.json");
  EXPECT_EQ(Dtmr(args + " --model " + copy.string()), 2);
  fs::remove_all(copy);
}

}  // namespace
}  // namespace dtmr::recovery
