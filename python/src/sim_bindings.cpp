// dtmr.Scenario, dtmr.Plant, dtmr.Episode and dtmr.simulate: sim/ (scenario.hpp, plant.hpp,
// runner.hpp, episode_io.hpp, controller_factory.hpp).
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "common/atomic_file.hpp"
#include "mpc/controller.hpp"
#include "sim/controller_factory.hpp"
#include "sim/episode_io.hpp"
#include "sim/plant.hpp"

namespace dtmr::python {

namespace {

namespace fs = std::filesystem;

py::array_t<double> PolygonArray(const geometry::Polygon2& polygon) {
  std::vector<double> v;
  for (const auto& p : polygon) v.insert(v.end(), {p.x, p.y});
  return Adopt(std::move(v), {static_cast<py::ssize_t>(polygon.size()), 2});
}

py::object JsonToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

std::shared_ptr<ScenarioHandle> LoadScenarioFile(const fs::path& path) {
  auto h = std::make_shared<ScenarioHandle>();
  h->text = ReadFileToString(path);
  h->scenario = sim::ParseScenario(h->text, path.string());
  return h;
}

std::shared_ptr<ScenarioHandle> ParseScenarioText(const std::string& text,
                                                  const std::string& file) {
  auto h = std::make_shared<ScenarioHandle>();
  h->text = text;
  h->scenario = sim::ParseScenario(text, file);
  return h;
}

void BindScenario(py::module_& m) {
  using S = ScenarioHandle;
  py::class_<S, std::shared_ptr<S>> c(m, "Scenario", R"doc(
A scenario (YAML, docs/scenarios.md): map, robot, reference task, failures, controllers, noise,
and the recovery and training settings. Read-only; load it with Scenario.load(path).

Loading is the command line's strict loader: an unknown key, a wrong type, a non-finite number,
an invalid polygon, an obstacle outside the workspace or a start that collides raises
dtmr.InputError with .file, .line and .key.)doc");
  c.def_static("load", &LoadScenarioFile, py::arg("path"),
               "Loads and validates a scenario file. Raises dtmr.InputError on bad input.");
  c.def_static("parse", &ParseScenarioText, py::arg("text"), py::arg("file") = "<string>",
               "Parses scenario YAML text; `file` names it in error messages.");
  c.def_property_readonly(
      "file", [](const S& s) { return s.scenario.file; }, "The path it was loaded from.");
  c.def_property_readonly(
      "digest", [](const S& s) { return s.scenario.digest; },
      "SHA-256 (hex) of the scenario file's bytes.");
  c.def_property_readonly(
      "text", [](const S& s) { return s.text; }, "The YAML text.");
  c.def_property_readonly(
      "name", [](const S& s) { return s.scenario.name; }, "The scenario's name.");
  c.def_property_readonly(
      "description", [](const S& s) { return s.scenario.description; }, "Its description.");
  c.def_property_readonly(
      "dt", [](const S& s) { return s.scenario.dt; }, "Control period [s].");
  c.def_property_readonly(
      "horizon", [](const S& s) { return s.scenario.horizon; }, "MPC horizon [s].");
  c.def_property_readonly(
      "horizon_steps", [](const S& s) { return s.scenario.HorizonSteps(); },
      "N = round(horizon / dt): plans have N inputs and N + 1 states.");
  c.def_property_readonly(
      "duration", [](const S& s) { return s.scenario.duration; }, "Episode length [s].");
  c.def_property_readonly(
      "substeps", [](const S& s) { return s.scenario.substeps; },
      "RK4 sub-steps per control period.");
  c.def_property_readonly(
      "failure_onset", [](const S& s) { return s.scenario.failure_onset; },
      "Default failure onset time [s].");
  c.def_property_readonly(
      "robot",
      [](const S& s) {
        const auto& r = s.scenario.robot;
        py::dict d;
        d["radius"] = r.radius;
        d["v_max"] = r.v_max;
        d["omega_max"] = r.omega_max;
        d["a_max"] = r.a_max;
        d["alpha_max"] = r.alpha_max;
        return d;
      },
      "Robot limits: radius, v_max, omega_max, a_max, alpha_max (inf: no limit).");
  c.def_property_readonly(
      "start", [](const S& s) { return StateArray(s.scenario.start); }, "[x, y, theta].");
  c.def_property_readonly(
      "goal",
      [](const S& s) -> py::object {
        if (!s.scenario.goal) return py::none();
        return py::make_tuple(s.scenario.goal->x, s.scenario.goal->y);
      },
      "(x, y), or None for a patrol.");
  c.def_property_readonly(
      "goal_tolerance", [](const S& s) { return s.scenario.goal_tolerance; },
      "Distance to the goal that counts as reached [m].");
  c.def_property_readonly(
      "workspace", [](const S& s) { return PolygonArray(s.scenario.map.workspace()); },
      "Workspace polygon, (k, 2), counter-clockwise.");
  c.def_property_readonly(
      "obstacles",
      [](const S& s) {
        py::list l;
        for (const auto& o : s.scenario.map.obstacles()) l.append(PolygonArray(o));
        return l;
      },
      "Obstacle polygons, a list of (k, 2) arrays.");
  c.def_property_readonly(
      "obstacle_names", [](const S& s) { return s.scenario.obstacle_names; },
      "The obstacles' names, in the order of obstacles.");
  c.def_property_readonly(
      "reference",
      [](const S& s) {
        geometry::Polygon2 points = s.scenario.reference.points();
        return PolygonArray(points);
      },
      "The reference path's points, (m, 2) (a patrol repeats its first point at the end).");
  c.def(
      "failure_names",
      [](const S& s, bool training_only) { return s.scenario.FailureNames(training_only); },
      py::arg("training_only") = false,
      "'nominal' first, then the failures in file order (training_only: without those with "
      "train: false).");
  c.def_property_readonly(
      "controllers",
      [](const S& s) {
        std::vector<std::string> names;
        for (const auto& c : s.scenario.controllers) names.push_back(c.name);
        return names;
      },
      "Controller names, in file order (without the built-in 'stop': see library).");
  c.def_property_readonly(
      "library", [](const S& s) { return sim::LibraryControllerNames(s.scenario); },
      "The run-time controller library: the scenario's controllers, then 'stop' (a reserved "
      "name: the brake at the acceleration limits, the loop's fail-safe).");
  c.def_property_readonly(
      "controller_models",
      [](const S& s) {
        py::dict d;
        for (const auto& c : s.scenario.controllers) d[py::str(c.name)] = c.model;
        return d;
      },
      "Controller name -> the failure it is tuned for ('nominal' or a failure name).");
  c.def_property_readonly(
      "nominal_controller", [](const S& s) { return s.scenario.nominal_controller; },
      "The controller deployed at the start.");
  c.def_property_readonly(
      "recovery",
      [](const S& s) {
        const auto& r = s.scenario.recovery;
        py::dict d;
        d["gamma"] = r.gamma;
        d["eta_star"] = r.eta_star;
        d["eta_star_auto"] = r.eta_star_auto;
        d["p_meet_given_good"] = r.p_meet_given_good;
        d["p_meet_given_bad"] = r.p_meet_given_bad;
        d["neighbors"] = r.neighbors;
        d["deviation_steps"] = r.deviation_steps;
        d["safety_horizon"] = r.safety_horizon;
        d["false_alarm"] = r.false_alarm;
        d["plausible_alpha"] = r.plausible_alpha;
        d["dwell"] = r.dwell;
        return d;
      },
      "The run-time loop's settings (the scenario's recovery: block, defaults filled in).");
  c.def_property_readonly(
      "training",
      [](const S& s) {
        const auto& t = s.scenario.training;
        py::dict d;
        d["episodes"] = t.episodes;
        d["calibration_episodes"] = t.calibration_episodes;
        d["start_jitter_xy"] = t.start_jitter_xy;
        d["start_jitter_theta"] = t.start_jitter_theta;
        d["duration"] = t.duration;
        d["dwell"] = py::make_tuple(t.dwell[0], t.dwell[1]);
        d["stop_probability"] = t.stop_probability;
        d["stop_dwell"] = py::make_tuple(t.stop_dwell[0], t.stop_dwell[1]);
        d["onset"] = py::make_tuple(t.onset[0], t.onset[1]);
        return d;
      },
      "The training pipeline's settings (the scenario's training: block, defaults filled in): "
      "episodes and calibration_episodes per failure label, the start jitter, the episode "
      "duration (0: the scenario's), and the run-time-like schedule: controller segments of "
      "U[dwell] s, a stop with stop_probability for U[stop_dwell] s, the onset U[onset] s.");
  c.def("__repr__", [](const S& s) {
    return "<dtmr.Scenario '" + s.scenario.name + "' from " + s.scenario.file + ">";
  });
}

struct PlantHandle {
  ScenarioPtr scenario;
  std::unique_ptr<sim::Plant> plant;
};

void BindPlant(py::module_& m) {
  py::class_<PlantHandle, std::shared_ptr<PlantHandle>> c(m, "Plant", R"doc(
The simulated robot (sim::Plant): the true state, a failure injected at its onset, process noise
and measurement noise, seeded. For driving dtmr.RecoveryLoop from a Python loop:

    plant = dtmr.Plant(scenario, failure="f4", seed=1)
    for k in range(steps):
        t = plant.time
        action, decision = loop.act(plant.observe(), t)
        plant.step(action["input"])
        loop.notify_applied(plant.applied)

which is the loop dtmr.run() (and `dtmr run`) runs, without its collision and goal checks.)doc");
  c.def(py::init([](ScenarioPtr s, const std::string& failure, std::optional<double> onset,
                    std::uint64_t seed, py::object start) {
          auto h = std::make_shared<PlantHandle>();
          h->scenario = s;
          const mpc::State x0 = start.is_none() ? s->scenario.start : ToState(start, "start");
          h->plant =
              std::make_unique<sim::Plant>(s->scenario, s->scenario.ModelOf(failure),
                                           onset.value_or(s->scenario.failure_onset), x0, seed);
          return h;
        }),
        py::arg("scenario").none(false), py::arg("failure") = "nominal",
        py::arg("onset") = py::none(), py::arg("seed") = 1, py::arg("start") = py::none(),
        "failure: 'nominal' or a failure of the scenario; onset: seconds (default: the "
        "scenario's failure_onset); start: [x, y, theta] (default: the scenario's).");
  c.def(
      "observe", [](PlantHandle& h) { return StateArray(h.plant->Observe()); },
      "The state as sensed now (true state plus measurement noise); draws noise, so call it "
      "once per period.");
  c.def(
      "step",
      [](PlantHandle& h, py::handle u) {
        const mpc::Input input = ToInput(u, "u");
        return StatesArray(h.plant->Step(input));
      },
      py::arg("u"),
      "Applies [v, omega] (clamped to the robot's limits) for one period; returns the fine RK4 "
      "path, (substeps + 1, 3).");
  c.def_property_readonly(
      "state", [](const PlantHandle& h) { return StateArray(h.plant->state()); },
      "True state [x, y, theta].");
  c.def_property_readonly(
      "time", [](const PlantHandle& h) { return h.plant->time(); }, "Time [s].");
  c.def_property_readonly(
      "failure_active", [](const PlantHandle& h) { return h.plant->FailureActive(); },
      "Whether the failure acts now (after its onset).");
  c.def_property_readonly(
      "applied", [](const PlantHandle& h) { return InputArray(h.plant->applied()); },
      "The input applied over the last period (after clamping).");
}

// Plans padded with NaN to N + 1 states: (n, N + 1, 3), and their lengths.
py::tuple PlansArray(const sim::EpisodeResult& r, int horizon_steps) {
  const py::ssize_t n = static_cast<py::ssize_t>(r.steps.size());
  std::size_t width = static_cast<std::size_t>(horizon_steps) + 1;
  for (const auto& s : r.steps) width = std::max(width, s.predicted.size());
  std::vector<double> v(r.steps.size() * width * 3, std::numeric_limits<double>::quiet_NaN());
  std::vector<std::int32_t> lengths;
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const auto& p = r.steps[i].predicted;
    for (std::size_t k = 0; k < p.size(); ++k) {
      for (int a = 0; a < 3; ++a) v[(i * width + k) * 3 + a] = p[k][a];
    }
    lengths.push_back(static_cast<std::int32_t>(p.size()));
  }
  return py::make_tuple(Adopt(std::move(v), {n, static_cast<py::ssize_t>(width), 3}),
                        Adopt(std::move(lengths), {n}));
}

// The per-step columns of an episode (trajectory.csv's, as arrays), built once per access.
py::dict StepArrays(const EpisodeHandle& e) {
  const auto& steps = e.result.steps;
  const py::ssize_t n = static_cast<py::ssize_t>(steps.size());
  std::vector<double> t, clearance, seconds, predicted(steps.size() * 3);
  std::vector<mpc::State> states, observed;
  std::vector<mpc::Input> inputs;
  std::vector<std::uint8_t> fail_safe;
  py::list controller, status;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const auto& s = steps[i];
    t.push_back(s.t);
    states.push_back(s.state);
    observed.push_back(s.observed);
    inputs.push_back(s.input);
    clearance.push_back(s.clearance);
    seconds.push_back(s.solve_seconds);
    fail_safe.push_back(s.fail_safe ? 1 : 0);
    controller.append(s.controller);
    status.append(mpc::ToString(s.status));
    for (int a = 0; a < 3; ++a) {
      predicted[i * 3 + a] =
          s.predicted.size() > 1 ? s.predicted[1][a] : std::numeric_limits<double>::quiet_NaN();
    }
  }
  const py::object np_array = py::module_::import("numpy").attr("array");
  py::dict d;
  d["t"] = Adopt(std::move(t), {n});
  d["trajectory"] = StatesArray(states);
  d["observed"] = StatesArray(observed);
  d["inputs"] = InputsArray(inputs);
  d["predicted"] = Adopt(std::move(predicted), {n, 3});
  d["clearance"] = Adopt(std::move(clearance), {n});
  d["solve_seconds"] = Adopt(std::move(seconds), {n});
  d["fail_safe"] = AdoptBool(std::move(fail_safe), {n});
  d["controller"] = np_array(controller, py::arg("dtype") = "str");
  d["status"] = np_array(status, py::arg("dtype") = "str");
  const py::tuple plans = PlansArray(e.result, e.scenario->scenario.HorizonSteps());
  d["plans"] = plans[0];
  d["plan_lengths"] = plans[1];
  return d;
}

// The episode's arrays are built on first access and kept (one conversion per episode).
struct Episode {
  std::shared_ptr<EpisodeHandle> handle;
  py::dict arrays;
  py::object Column(const char* key) {
    if (arrays.empty()) arrays = StepArrays(*handle);
    return arrays[key];
  }
};

void BindEpisode(py::module_& m) {
  py::class_<Episode> c(m, "Episode", R"doc(
One closed-loop episode (dtmr.simulate, dtmr.run, RecoveryLoop.run_episode). Per control period
k = 0..n-1, arrays equal to the columns of the command line's RUN_DIR/trajectory.csv for the
same scenario, seed and options:

  t (n,)              time [s]
  trajectory (n, 3)   true state x, y, theta at t
  inputs (n, 2)       input v, omega applied over [t, t + dt)
  observed (n, 3)     the state the policy saw
  predicted (n, 3)    the plan's one-step prediction (NaN without a plan)
  clearance (n,)      clearance of the footprint centre over the period [m]
  controller (n,)     controller deployed (str)
  status (n,)         solver status (str)
  fail_safe (n,)      fail-safe stop (bool)
  plans (n, N+1, 3)   the deployed plan's predicted states, NaN-padded; plan_lengths (n,)
  fine_path (m, 3)    every RK4 sub-step state

and the outcome: collided, collision_time, reached_goal, time_to_goal, min_clearance,
mean_tracking_error, mean_path_error, fail_safe_steps, unusable_plans, end_time, ended_stuck,
lap_path_errors (patrols); summary() is
summary.json; decisions are the recovery loop's records (dicts), empty for a fixed controller.)doc");
  for (const char* key :
       {"t", "trajectory", "inputs", "observed", "predicted", "clearance", "solve_seconds",
        "controller", "status", "fail_safe", "plans", "plan_lengths"}) {
    const std::string doc = std::string(key) == "solve_seconds"
                                ? "(n,) wall time of each period's solve [s] (not reproducible)."
                                : "See the class documentation (an array per control period).";
    c.def_property_readonly(
        key, [key](Episode& e) { return e.Column(key); }, doc.c_str());
  }
  c.def_property_readonly("fine_path",
                          [](const Episode& e) { return StatesArray(e.handle->result.fine_path); });
  c.def_property_readonly("policy", [](const Episode& e) { return e.handle->result.policy; });
  c.def_property_readonly(
      "failure", [](const Episode& e) { return e.handle->result.failure; },
      "The injected failure's name.");
  c.def_property_readonly("seed", [](const Episode& e) { return e.handle->result.seed; });
  c.def_property_readonly("collided", [](const Episode& e) { return e.handle->result.collided; });
  c.def_property_readonly("collision_time", [](const Episode& e) -> py::object {
    const auto& r = e.handle->result;
    return r.collided ? py::cast(r.collision_time) : py::none();
  });
  c.def_property_readonly(
      "collision_point",
      [](const Episode& e) -> py::object {
        const auto& r = e.handle->result;
        return r.collided ? py::object(py::make_tuple(r.collision_point.x, r.collision_point.y))
                          : py::none();
      },
      "(x, y) of the first collision, or None.");
  c.def_property_readonly("reached_goal",
                          [](const Episode& e) { return e.handle->result.reached_goal; });
  c.def_property_readonly("time_to_goal", [](const Episode& e) -> py::object {
    const auto& r = e.handle->result;
    return r.reached_goal ? py::cast(r.time_to_goal) : py::none();
  });
  c.def_property_readonly("min_clearance",
                          [](const Episode& e) { return e.handle->result.min_clearance; });
  c.def_property_readonly("mean_tracking_error",
                          [](const Episode& e) { return e.handle->result.mean_tracking_error; });
  c.def_property_readonly("mean_path_error",
                          [](const Episode& e) { return e.handle->result.mean_path_error; });
  c.def_property_readonly("fail_safe_steps",
                          [](const Episode& e) { return e.handle->result.fail_safe_steps; });
  c.def_property_readonly("unusable_plans",
                          [](const Episode& e) { return e.handle->result.unusable_plans; });
  c.def_property_readonly("end_time", [](const Episode& e) { return e.handle->result.end_time; });
  c.def_property_readonly(
      "ended_stuck", [](const Episode& e) { return e.handle->result.ended_stuck; },
      "Neither at the goal nor collided, and under a fail-safe for the last 5 s.");
  c.def_property_readonly(
      "lap_path_errors", [](const Episode& e) { return e.handle->result.lap_path_errors; },
      "A patrol's mean cross-track error of each completed lap [m] (empty with a goal).");
  c.def(
      "__len__", [](const Episode& e) { return e.handle->result.steps.size(); },
      "Number of control periods.");
  c.def(
      "summary",
      [](const Episode& e) {
        return JsonToPython(sim::SummaryJson(e.handle->scenario->scenario, e.handle->result));
      },
      "summary.json as a dict.");
  c.def(
      "trajectory_csv", [](const Episode& e) { return sim::TrajectoryCsv(e.handle->result); },
      "trajectory.csv as text (the command line's bytes).");
  c.def_property_readonly(
      "decisions", [](const Episode& e) { return EpisodeDecisions(*e.handle); },
      "The recovery loop's decision records (see RecoveryLoop.act); [] for a fixed controller.");
  c.def(
      "plans_csv", [](const Episode& e) { return sim::PlansCsv(e.handle->result); },
      "plans.csv as text (`--plans`): t,controller,k,x,y,theta, every period's deployed plan "
      "x_p(0..N).");
  c.def(
      "write",
      [](const Episode& e, const fs::path& dir, std::optional<std::string> title, bool plans) {
        const auto& s = e.handle->scenario->scenario;
        const std::string t = title.value_or(s.name + ": " + e.handle->result.policy + " under " +
                                             e.handle->result.failure);
        sim::WriteEpisode(dir, s, e.handle->result, t, {plans});
        WriteEpisodeDecisions(*e.handle, dir.string(), t);
      },
      py::arg("dir"), py::arg("title") = py::none(), py::arg("plans") = false,
      "Writes the run directory the command line writes: trajectory.csv, summary.json, "
      "trajectory.svg (plans.csv with plans=True, as --plans), and for the recovery loop "
      "decisions.csv and its figures. Each file atomically.");
  c.def("__repr__", [](const Episode& e) {
    const auto& r = e.handle->result;
    return "<dtmr.Episode " + r.policy + " under " + r.failure + ": " +
           std::to_string(r.steps.size()) + " steps, " +
           (r.collided       ? std::string("collided")
            : r.reached_goal ? std::string("reached the goal")
                             : std::string("did not reach the goal")) +
           ">";
  });
}

}  // namespace

py::object MakeEpisode(std::shared_ptr<EpisodeHandle> handle) {
  return py::cast(Episode{std::move(handle), py::dict()});
}

py::object Simulate(ScenarioPtr s, const std::string& failure,
                    std::optional<std::string> controller, std::uint64_t seed,
                    std::optional<double> onset, std::optional<double> duration) {
  const auto& scenario = s->scenario;
  scenario.ModelOf(failure);  // validates the name before any work
  auto handle = std::make_shared<EpisodeHandle>();
  handle->scenario = s;
  {
    py::gil_scoped_release release;
    auto c = sim::MakeController(scenario, controller.value_or(scenario.nominal_controller));
    sim::FixedControllerPolicy policy(*c, scenario.reference, "none");
    sim::EpisodeOptions o;
    o.failure = failure;
    o.seed = seed;
    o.onset = onset.value_or(scenario.failure_onset);
    o.duration = duration.value_or(0.0);
    handle->result = sim::RunEpisode(scenario, policy, o);
  }
  return MakeEpisode(handle);
}

void BindSim(py::module_& m) {
  BindScenario(m);
  BindPlant(m);
  BindEpisode(m);
  m.def("simulate", &Simulate, py::arg("scenario").none(false), py::kw_only(),
        py::arg("failure") = "nominal", py::arg("controller") = py::none(), py::arg("seed") = 1,
        py::arg("onset") = py::none(), py::arg("duration") = py::none(),
        R"doc(One closed-loop episode with a fixed controller and no monitor (`dtmr simulate`).

failure: 'nominal' or a failure of the scenario; controller: a library controller ('stop'
included), default the nominal controller;
seed: the noise seed; onset: failure onset [s] (default: the scenario's failure_onset);
duration: episode length [s] (default: the scenario's). Returns a dtmr.Episode whose arrays equal
`dtmr simulate`'s trajectory.csv for the same arguments. Releases the GIL.)doc");
}

}  // namespace dtmr::python
