#include "sim/controller_factory.hpp"

#include <algorithm>

#include "common/class_semantics.hpp"
#include "common/input_error.hpp"
#include "common/throw.hpp"
#include "mpc/brake_controller.hpp"
#include "mpc/mpc_controller.hpp"
#include "mpc/pure_pursuit.hpp"

namespace dtmr::sim {
namespace {

// Takes the named parameters out of the spec; whatever is left is unknown.
class ParamReader {
 public:
  ParamReader(const Scenario& scenario, const ControllerSpec& spec)
      : scenario_(scenario), spec_(spec), left_(spec.params) {}
  DTMR_NO_COPY_NO_MOVE(ParamReader);  // holds references for the duration of one build

  void Take(const std::string& name, double* value) {
    auto it = left_.find(name);
    if (it == left_.end()) return;
    *value = it->second;
    left_.erase(it);
  }
  void Take(const std::string& name, int* value) {
    double v = *value;
    Take(name, &v);
    if (v != static_cast<int>(v)) Fail(name, "must be an integer");
    *value = static_cast<int>(v);
  }
  [[noreturn]] void Fail(const std::string& name, const std::string& reason) const {
    auto line = spec_.param_lines.find(name);
    throw InputError(scenario_.file, line == spec_.param_lines.end() ? spec_.line : line->second,
                     "controllers." + spec_.name + ".params." + name, reason);
  }
  void Finish() const {
    if (!left_.empty())
      Fail(left_.begin()->first,
           std::string("unknown parameter for a ") + ToString(spec_.type) + " controller");
  }

 private:
  const Scenario& scenario_;
  const ControllerSpec& spec_;
  std::map<std::string, double> left_;
};

}  // namespace

namespace {

// The controller of `spec`; with `hold`, its hold manoeuvre named `name` (an MPC).
std::unique_ptr<mpc::Controller> Make(const Scenario& scenario, const ControllerSpec& spec,
                                      bool hold, const std::string& name) {
  const mpc::FailureModel model = scenario.ModelOf(spec.model);
  ParamReader params(scenario, spec);
  if (spec.type == ControllerType::kPurePursuit) {
    mpc::PurePursuitOptions o;
    o.speed = scenario.reference.speed();
    o.horizon_steps = scenario.HorizonSteps();
    o.dt = scenario.dt;
    params.Take("lookahead", &o.lookahead);
    params.Take("speed", &o.speed);
    params.Take("min_speed", &o.min_speed);
    params.Take("curvature_slowdown", &o.curvature_slowdown);
    params.Finish();
    std::string why;
    if (!o.IsValid(&why)) {
      throw InputError(scenario.file, spec.line, "controllers." + spec.name, why);
    }
    DTMR_THROW_UNLESS(!hold, "controller '" << spec.name << "' is no MPC: it has no hold");
    return std::make_unique<mpc::PurePursuit>(spec.name, scenario.reference, scenario.robot, model,
                                              o);
  }
  if (spec.type == ControllerType::kMpc) {
    // Parameter names map 1:1 to the option fields (docs/mpc.md).
    mpc::MpcOptions o;
    o.backend = spec.backend;
    o.horizon_steps = scenario.HorizonSteps();
    o.dt = scenario.dt;
    mpc::TrackingOptions& t = o.tracking;
    params.Take("q_pos", &t.q_pos);
    params.Take("q_theta", &t.q_theta);
    params.Take("q_terminal", &t.q_terminal);
    params.Take("q_terminal_theta", &t.q_terminal_theta);
    params.Take("q_theta_at_goal", &t.q_theta_at_goal);
    params.Take("r_v", &t.r_v);
    params.Take("r_omega", &t.r_omega);
    params.Take("rd_v", &t.rd_v);
    params.Take("rd_omega", &t.rd_omega);
    params.Take("slack_l1", &t.slack_l1);
    params.Take("slack_l2", &t.slack_l2);
    params.Take("safety_margin", &t.safety_margin);
    params.Take("max_obstacles", &t.max_obstacles);
    params.Take("slack_tolerance", &o.slack_tolerance);
    if (o.backend == mpc::MpcBackend::kSqp) {
      int rti = o.sqp.rti ? 1 : 0;
      params.Take("rti", &rti);
      if (rti != 0 && rti != 1) params.Fail("rti", "must be 0 or 1");
      o.sqp.rti = rti == 1;
      params.Take("max_iterations", &o.sqp.max_iterations);
      params.Take("tolerance", &o.sqp.tolerance);
      params.Take("qp_max_iterations", &o.sqp.qp_max_iterations);
    } else {
      params.Take("max_iterations", &o.ipopt.max_iterations);
      params.Take("tolerance", &o.ipopt.tolerance);
    }
    params.Finish();
    if (hold) {
      // A hold is about where the robot is, not where it points: its heading is all but free (a
      // wind hold faces into the wind; the weights must stay > 0), and it is given more
      // iterations than the tracking (a cold start far from the waiting point turns the robot).
      o.hold = true;
      t.q_theta = t.q_terminal_theta = 1e-4;
      o.sqp.max_iterations = std::max(o.sqp.max_iterations, 30);
      o.ipopt.max_iterations = std::max(o.ipopt.max_iterations, 600);
    }
    std::string why;
    if (!o.IsValid(&why)) {
      throw InputError(scenario.file, spec.line, "controllers." + spec.name, why);
    }
    return std::make_unique<mpc::MpcController>(name, scenario.reference, scenario.map,
                                                scenario.robot, model, o);
  }
  throw InputError(
      scenario.file, spec.line, "controllers." + spec.name + ".type",
      std::string("controller type '") + ToString(spec.type) + "' is not available in this build");
}

}  // namespace

std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario,
                                                const ControllerSpec& spec) {
  return Make(scenario, spec, false, spec.name);
}

std::vector<std::string> LibraryControllerNames(const Scenario& scenario) {
  std::vector<std::string> names;
  for (const auto& c : scenario.controllers) names.push_back(c.name);
  for (const auto& h : scenario.recovery.holds) names.push_back(HoldControllerName(h));
  names.push_back(kStopController);
  return names;
}

std::string PlanningModelName(const Scenario& scenario, const std::string& library_name) {
  if (library_name == kStopController) return "nominal";
  if (const ControllerSpec* held = scenario.FindHeldController(library_name)) return held->model;
  const ControllerSpec* spec = scenario.FindController(library_name);
  return spec ? spec->model : std::string();
}

void StopPlanUnder(const Scenario& scenario, const EpisodeResult& episode, std::size_t k,
                   const mpc::FailureModel& model, std::vector<mpc::State>* states) {
  DTMR_THROW_UNLESS(k < episode.steps.size() && !episode.steps[k].predicted.empty(),
                    "no plan at step " << k << " of an episode of " << episode.steps.size());
  const mpc::Input previous = k > 0 ? episode.steps[k - 1].input : mpc::Input::Zero();
  const std::vector<mpc::Input> inputs = mpc::BrakeController::BrakingInputs(
      scenario.robot, previous, scenario.HorizonSteps(), scenario.dt);
  mpc::BrakeController::Rollout(model, episode.steps[k].predicted[0], inputs, scenario.dt, states);
}

std::unique_ptr<mpc::Controller> MakeController(const Scenario& scenario, const std::string& name) {
  if (name == kStopController) {
    return std::make_unique<mpc::BrakeController>(
        kStopController, scenario.robot, mpc::FailureModel(), scenario.HorizonSteps(), scenario.dt);
  }
  if (const ControllerSpec* held = scenario.FindHeldController(name))
    return Make(scenario, *held, true, name);
  const ControllerSpec* spec = scenario.FindController(name);
  if (!spec) {
    std::string known;
    for (const auto& c : scenario.controllers) known += (known.empty() ? "" : ", ") + c.name;
    throw InputError(
        scenario.file, 0, "controllers",
        "unknown controller '" + name + "' (known: " + known + ", " + kStopController + ")");
  }
  return MakeController(scenario, *spec);
}

}  // namespace dtmr::sim
