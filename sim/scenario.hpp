#pragma once
// Scenarios: the YAML files in scenarios/. Loading is strict: an unknown key, a wrong type, a
// non-finite number, an invalid polygon, an obstacle outside the workspace or a start that
// collides is an InputError naming the file, the line and the key. See docs/scenarios.md.
#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/map.hpp"
#include "mpc/mpc_backend.hpp"
#include "mpc/reference.hpp"
#include "mpc/unicycle.hpp"
#include "sim/safety_check.hpp"

namespace dtmr::sim {

struct FailureSpec {
  std::string name;
  std::vector<mpc::FailureTransform> transforms;
  mpc::FailureModel model;
  bool train = true;  // false: held out of training (the `unknown` failure)
  int line = 0;
};

enum class ControllerType { kPurePursuit, kMpc };
const char* ToString(ControllerType type);  // "pure_pursuit", "mpc": the names in scenario files
std::optional<ControllerType> ParseControllerType(std::string_view name);

// A controller as written in the scenario. `params` are the numeric options of its type (MPC
// weights, pursuit gains); the factory that builds it validates them and rejects unknown names.
struct ControllerSpec {
  std::string name;
  ControllerType type = ControllerType::kMpc;
  std::string model;  // failure it is tuned for: "nominal" or a key of `failures`
  mpc::MpcBackend backend = mpc::MpcBackend::kSqp;  // MPC back end (unused for pure_pursuit)
  std::map<std::string, double> params;
  std::map<std::string, int> param_lines;
  int line = 0;
};

struct NoiseSpec {
  double process_xy = 0.0;         // std of position noise per sqrt(s) [m/sqrt(s)]
  double process_theta = 0.0;      // [rad/sqrt(s)]
  double measurement_xy = 0.0;     // std of observed position [m]
  double measurement_theta = 0.0;  // [rad]
};

// Parameters of the run-time loop (the paper's gamma, eta*, Bayesian likelihoods and N_s).
struct RecoverySpec {
  double gamma = 0.75;     // confidence threshold
  double eta_star = 0.25;  // performance threshold on ||(dx, dy, dtheta)||
  // `eta_star: auto`: the model's matched eta* instead (recovery/training.hpp, MatchedEtaStar):
  // the smallest threshold that every controller meets, under the failure it is tuned for, with
  // probability p_meet_given_good on the calibration windows, as the Bayesian update assumes.
  bool eta_star_auto = false;
  double p_meet_given_good = 0.8;  // Pr(eta < eta* | controller is right)
  double p_meet_given_bad = 0.3;   // Pr(eta < eta* | controller is wrong)
  int neighbors = 10;              // N_s of the perturbation scheme
  // alpha(t) compares the observation at t with the prediction made deviation_steps periods
  // earlier: one-period deviations are at the noise level, a second's worth shows the failure.
  int deviation_steps = 10;
  // Radius of the boundary-distance scheme in the tree's metric (0: the model's median delta).
  double boundary_radius = 0.0;
  // Reachable sets are checked over [t, t + safety_horizon] (0: the whole MPC horizon, as in the
  // paper). Deviation bounds grow with the horizon step; a shorter check keeps the loop from
  // rejecting every controller because of where a plan ends seconds later (docs/recovery.md).
  double safety_horizon = 0.0;
  // The monitor's target false-alarm rate (detections of a failure in nominal windows); the
  // tree's nominal class weight is chosen on held-out fit episodes to meet it.
  double false_alarm = 0.03;
  // Miscoverage a of the plausible sets: P(true failure not in the set) <= a per failure.
  double plausible_alpha = 0.05;
  // A deployed controller is kept at least this long [s] unless it becomes unsafe (0: one
  // evidence window, deviation_steps periods).
  double dwell = 0.0;
  // The monitor's detection changes to a failure label only once the tree has given that label
  // in this many consecutive clean windows (1: every clean window's label at once, the paper's
  // monitor). One stray window then neither raises an alarm nor, held over the windows that
  // span the switch it caused, keeps it raised for a whole window (docs/recovery.md).
  int detection_confirm = 1;
  // While the evidence is held (windows that span a switch), the plausible set is the union of
  // the sets of the last h clean windows (1: the last one's, as before), h per uncertainty
  // scheme (`held_sets: h` for both, or `{knn: h, boundary: h}`). A set that misses the true
  // failure tends to be the one that makes the loop switch, and is then held for a whole window;
  // the union keeps such an isolated miss from being held, at the cost of larger sets while
  // switching, which differs by scheme (docs/recovery.md).
  struct HeldSets {
    int knn = 1;
    int boundary = 1;
  };
  HeldSets held_sets;
  // MPC controllers whose hold manoeuvre (HoldControllerName: the controller tracking a waiting
  // reference point, mpc::MpcOptions::hold) joins the library as a fail-safe where the stop is
  // none: a wind controller holds against the wind while a stopped robot drifts.
  std::vector<std::string> holds;
  // What makes a driving plan safe (SafetyCheck); `dtmr run|campaign|audit --safety-check`
  // overrides it.
  SafetyCheck safety_check = SafetyCheck::kHorizon;
};

// The library name of controller `controller`'s hold manoeuvre: "hold-" + controller.
std::string HoldControllerName(const std::string& controller);

// How the training and calibration episodes are generated (recovery/training.hpp): run-time-like
// episodes in which the failure starts at a random onset and the robot is driven by a random
// schedule of the library's controllers and stops, so that the windows and plans seen in
// training are like those of the run-time loop (switches, stops, onsets).
struct TrainingSpec {
  int episodes = 40;              // fit episodes per failure label ("nominal" included)
  int calibration_episodes = 40;  // calibration episodes per failure label (separate seeds)
  double start_jitter_xy = 0.1;   // uniform half-width [m]
  double start_jitter_theta = 0.05;
  double duration = 0.0;  // 0: the scenario's duration
  // A controller segment lasts U[dwell] seconds, a stop U[stop_dwell] (defaults: [2, horizon + 2]
  // and [1, horizon + 1]). Only plans whose controller stays deployed over the whole horizon
  // calibrate the joint-conformal tubes, so both ranges must reach beyond the horizon.
  std::array<double, 2> dwell{2.0, 6.0};
  // A segment is the stop with this probability, and each hold (recovery.holds) with it too.
  double stop_probability = 0.15;
  // Each episode has a focus controller (the library's controllers and the stop in turn, by the
  // episode's index in its split); a segment is the focus with this probability, else drawn as
  // above. It spreads the plans realised over the whole horizon (one per episode and pair
  // calibrates the joint tubes) over every controller, also under failures where most
  // controllers collide early.
  double focus = 0.0;
  std::array<double, 2> stop_dwell{1.0, 3.0};
  std::array<double, 2> onset{0.0, 20.0};  // the failure's onset is U[onset] seconds
  // Plan classes of the deviation tubes (reach::PlanClasses): edges [m] on a plan's reach over
  // the recovery's safety horizon; empty: one tube per pair over all plans.
  std::vector<double> plan_class_edges;
  // The tree weighs each controller's fit windows alike (controller c's weigh N / (C n_c)), so
  // that a controller with few windows (a hold) is not outvoted by the others' labels where its
  // alpha means something else; false: every window weighs its class weight only.
  bool balance_controllers = false;
  // The boundary scheme's regions (trees::LabelRegions): none, the tree's decision regions; a
  // share s in (0, 1], also every leaf where a failure makes up at least s of the training
  // samples (its support). Recorded in the model's calibration.json.
  std::optional<double> boundary_support_share;
};

struct Scenario {
  // Stated maxima (docs/scenarios.md), so that no scenario asks for unbounded work or memory:
  // MPC horizon steps (horizon / dt), control periods of an episode (duration / dt, also for
  // training.duration), RK4 sub-steps per period, and sub-steps of an episode (the fine path kept
  // for the collision check and the figures).
  static constexpr int kMaxHorizonSteps = 1000;
  static constexpr int kMaxEpisodeSteps = 100000;
  static constexpr int kMaxSubsteps = 1000;
  static constexpr long kMaxEpisodeSubsteps = 1000000;

  std::string file;
  std::string digest;  // SHA-256 (hex) of the scenario file's bytes: what outputs name it by
  std::string name;
  std::string description;
  double dt = 0.1;
  double horizon = 5.0;  // seconds; steps = round(horizon / dt)
  double duration = 40.0;
  int substeps = 10;  // RK4 sub-steps per control period in the plant
  mpc::RobotLimits robot;
  mpc::State start = mpc::State::Zero();
  std::optional<geometry::Point2> goal;  // open task; absent for a patrol
  double goal_tolerance = 0.3;
  double laps = 0.0;  // patrol: laps to complete; 0: no goal, the patrol lasts `duration`
  mpc::Reference reference = mpc::Reference::Path({{0, 0}, {1, 0}}, 1.0);
  geometry::Map map = geometry::Map::Create({{0, 0}, {1, 0}, {0, 1}}, {});
  std::vector<std::string> obstacle_names;
  std::vector<FailureSpec> failures;  // in file order; "nominal" is implicit, never listed
  double failure_onset = 0.0;
  std::vector<ControllerSpec> controllers;  // in file order
  std::string nominal_controller;           // the controller for `nominal`
  NoiseSpec noise;
  RecoverySpec recovery;
  TrainingSpec training;

  int HorizonSteps() const;
  // The steps the recovery loop checks a plan over: recovery.safety_horizon / dt (at least 1), or
  // the whole horizon when it is 0.
  int SafetyHorizonSteps() const;
  // nullptr if absent. "nominal" yields the nominal model.
  const FailureSpec* FindFailure(const std::string& name) const;
  const ControllerSpec* FindController(const std::string& name) const;
  // The controller whose hold (recovery.holds) is named `library_name`; nullptr if none is.
  const ControllerSpec* FindHeldController(const std::string& library_name) const;
  // The model for a failure name ("nominal" or a listed failure); throws InputError if unknown.
  mpc::FailureModel ModelOf(const std::string& failure) const;
  // Names: "nominal" first, then the listed failures.
  std::vector<std::string> FailureNames(bool training_only) const;
};

Scenario LoadScenario(const std::string& path);
Scenario ParseScenario(const std::string& yaml_text, const std::string& file);

}  // namespace dtmr::sim
