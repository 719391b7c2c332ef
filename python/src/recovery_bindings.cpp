// dtmr.Model, dtmr.train, dtmr.RecoveryLoop and dtmr.run: recovery/ (model.hpp, training.hpp,
// recovery_loop.hpp, run_io.hpp). The decision record is converted in one function
// (DecisionDict) and the action in another (ActionDict): when those C++ structs gain fields, those
// two functions are the edits.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "common/atomic_file.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/run_io.hpp"
#include "sim/controller_factory.hpp"

namespace dtmr::python {

LoopHandle::~LoopHandle() = default;

namespace {

namespace fs = std::filesystem;

constexpr const char* kModelFiles[] = {"samples.csv", "tree.json", "bounds.json", "manifest.json"};

// One decision record (decisions.csv's row) as a dict; lists of names stay lists, per-controller
// and per-candidate values become dicts keyed by controller name.
py::dict DecisionDict(const recovery::DecisionRecord& d,
                      const std::vector<std::string>& controller_names) {
  py::dict r;
  r["t"] = d.t;
  r["warmup"] = d.warmup;
  r["alpha"] = Adopt(std::vector<double>(d.alpha.begin(), d.alpha.end()), {3});
  r["alpha_controller"] = d.alpha_controller;
  r["eta"] = d.eta;
  r["detection"] = d.detection;
  r["explanation"] = d.explanation;
  r["plausible"] = d.plausible;
  r["candidates"] = d.candidates;
  r["safe"] = d.safe;
  r["unsafe"] = d.unsafe;
  r["chosen"] = d.chosen;
  r["rule"] = d.warmup ? std::string("warmup") : std::string(recovery::ToString(d.rule));
  r["reset"] = d.reset;
  r["fail_safe"] = d.fail_safe;
  r["fail_safe_verdict"] = d.fail_safe_verdict;
  r["best_effort"] = d.best_effort;
  py::dict confidences, worst_case, latest_eta;
  for (std::size_t i = 0; i < d.confidences.size() && i < controller_names.size(); ++i) {
    confidences[py::str(controller_names[i])] = d.confidences[i];
  }
  for (std::size_t i = 0; i < d.candidates.size(); ++i) {
    const py::str name(d.candidates[i]);
    if (i < d.worst_case.size()) worst_case[name] = d.worst_case[i];
    if (i < d.latest_eta.size()) {
      latest_eta[name] = d.latest_eta[i] ? py::cast(*d.latest_eta[i]) : py::none();
    }
  }
  r["confidences"] = confidences;
  r["worst_case"] = worst_case;
  r["latest_eta"] = latest_eta;
  r["seconds"] = d.seconds;
  return r;
}

py::dict ActionDict(const sim::Action& a) {
  py::dict r;
  r["input"] = InputArray(a.input);
  r["controller"] = a.controller;
  r["fail_safe"] = a.fail_safe;
  r["status"] = mpc::ToString(a.plan.status);
  r["plan"] = StatesArray(a.plan.states);
  r["plan_inputs"] = InputsArray(a.plan.inputs);
  return r;
}

py::list DecisionList(const recovery::RecoveryLoop& loop) {
  py::list l;
  for (const auto& d : loop.decisions()) l.append(DecisionDict(d, loop.controller_names()));
  return l;
}

std::string WriteTrainedModel(const ModelHandle& m, const fs::path& dir) {
  if (m.trained) {
    const auto& t = *m.trained;
    recovery::WriteModel(dir, t.scenario->scenario, t.scenario->text, t.options, t.result);
    return dir.string();
  }
  // A loaded model is saved as the files it was loaded from, byte for byte.
  const fs::path source(m.source_dir);
  std::error_code ec;
  if (fs::exists(dir) && fs::equivalent(source, dir, ec)) return dir.string();
  EnsureDirectory(dir);
  for (const char* f : kModelFiles) WriteFileAtomically(dir / f, ReadFileToString(source / f));
  return dir.string();
}

reach::Estimator ParseEstimator(const std::string& name) {
  if (name == "max") return reach::Estimator::kMax;
  if (name == "conformal") return reach::Estimator::kConformal;
  throw py::value_error("bounds must be 'max' or 'conformal', got '" + name + "'");
}

std::shared_ptr<ModelHandle> TrainModel(ScenarioPtr s, int episodes, std::uint64_t seed,
                                        int threads, const std::string& bounds, double alpha,
                                        int max_depth, int min_samples_leaf,
                                        const py::object& progress) {
  auto trained = std::make_unique<ModelHandle::Trained>();
  trained->scenario = s;
  auto& o = trained->options;
  if (episodes < 0) throw py::value_error("episodes must be >= 0, got " + std::to_string(episodes));
  o.episodes = episodes;
  o.seed = seed;
  o.threads = threads;
  o.bounds.estimator = ParseEstimator(bounds);
  o.bounds.alpha = alpha;
  std::string why;
  if (!o.bounds.IsValid(&why)) throw py::value_error(why);
  o.tree.max_depth = max_depth;
  o.tree.min_samples_leaf = min_samples_leaf;
  // A Python progress callback is called with the GIL; an exception in it is kept and re-raised
  // after training (ParallelFor's progress must not throw), and later calls are skipped.
  std::optional<py::error_already_set> callback_error;
  recovery::TrainingOptions run = o;
  if (!progress.is_none()) {
    run.progress = [&](int done, int total) {
      py::gil_scoped_acquire acquire;
      if (callback_error) return;
      try {
        progress(done, total);
      } catch (py::error_already_set& e) {
        callback_error.emplace(std::move(e));
      }
    };
  }
  {
    py::gil_scoped_release release;
    trained->result = recovery::Train(s->scenario, run);
  }
  if (callback_error) throw std::move(*callback_error);
  const auto& r = trained->result;
  auto h = std::make_shared<ModelHandle>();
  h->model =
      std::make_unique<recovery::Model>(r.tree, r.samples, r.bounds, s->scenario.recovery.neighbors,
                                        s->scenario.recovery.deviation_steps, r.median_delta);
  h->trained = std::move(trained);
  return h;
}

void BindModel(py::module_& m) {
  using M = ModelHandle;
  py::class_<M, std::shared_ptr<M>> c(m, "Model", R"doc(
A trained monitor (MODEL_DIR of `dtmr train`): the tree, the samples with their perturbation
distances, the deviation bounds sigma per controller-failure pair and step, and the manifest's
settings. dtmr.train() returns one; Model.load(dir) reads one.)doc");
  c.def_static(
      "load",
      [](const fs::path& dir, std::optional<ScenarioPtr> scenario) {
        auto h = std::make_shared<M>();
        h->model = recovery::Model::Load(dir, scenario ? &(*scenario)->scenario : nullptr);
        h->source_dir = dir.string();
        return h;
      },
      py::arg("dir"), py::arg("scenario") = py::none(),
      "Reads MODEL_DIR (strict; dtmr.InputError names the file and key). With a scenario, also "
      "checks that the model fits its controllers and horizon.");
  c.def("save", &WriteTrainedModel, py::arg("dir"),
        "Writes MODEL_DIR as `dtmr train --out` does (samples.csv, tree.json, bounds.json, "
        "manifest.json, each atomically); a loaded model is written as the files it was loaded "
        "from. Returns the directory.");
  c.def_property_readonly(
      "tree_core",
      [](const std::shared_ptr<M>& h) {
        return TreeHandle{std::shared_ptr<const trees::DecisionTree>(h, &h->model->tree()),
                          std::shared_ptr<const trees::SampleSet>(h, &h->model->samples())};
      },
      "The tree as a dtmr._dtmr.trees.Tree (Model.tree wraps it in a dtmr.trees.DecisionTree).");
  c.def_property_readonly(
      "samples",
      [](const std::shared_ptr<M>& h) {
        return std::shared_ptr<const trees::SampleSet>(h, &h->model->samples());
      },
      "The training samples (dtmr._dtmr.trees.Samples).");
  c.def_property_readonly(
      "deltas",
      [](const M& h) {
        const auto& d = h.model->knn().deltas();
        return Adopt(std::vector<double>(d.begin(), d.end()), {static_cast<py::ssize_t>(d.size())});
      },
      "The kNN perturbation distance delta of every sample.");
  c.def_property_readonly("median_delta", [](const M& h) { return h.model->median_delta(); });
  c.def_property_readonly("deviation_steps", [](const M& h) { return h.model->deviation_steps(); });
  c.def_property_readonly("controllers",
                          [](const M& h) { return h.model->tree().controller_names(); });
  c.def_property_readonly("failures", [](const M& h) { return h.model->tree().label_names(); });
  c.def_property_readonly(
      "horizon_steps", [](const M& h) { return h.model->bounds().horizon_steps(); },
      "N of the deviation bounds.");
  c.def_property_readonly("bounds_estimator", [](const M& h) {
    return reach::ToString(h.model->bounds().estimator());
  });
  c.def(
      "sigma",
      [](const M& h, const std::string& controller, const std::string& failure) {
        const reach::PairBounds* p = h.model->bounds().Find(controller, failure);
        if (!p) {
          throw py::key_error("the model has no deviation bounds for controller '" + controller +
                              "' under failure '" + failure + "'");
        }
        const py::ssize_t n = static_cast<py::ssize_t>(p->sigma_x.size());
        return py::make_tuple(Adopt(std::vector<double>(p->sigma_x), {n}),
                              Adopt(std::vector<double>(p->sigma_y), {n}));
      },
      py::arg("controller"), py::arg("failure"),
      "(sigma_x, sigma_y): the deviation bound per horizon step j = 0..N [m] (inf: unbounded).");
  c.def(
      "bounds_json", [](const M& h) { return h.model->bounds().ToJson(); },
      "bounds.json as text (exact p/q strings).");
  c.def("__repr__", [](const M& h) {
    const auto& t = h.model->tree();
    return "<dtmr.Model: " + std::to_string(h.model->samples().size()) + " samples, tree of " +
           std::to_string(t.num_leaves()) + " leaves, " + std::to_string(t.num_controllers()) +
           " controllers x " + std::to_string(t.num_labels()) + " failures>";
  });

  m.def("train", &TrainModel, py::arg("scenario"), py::kw_only(), py::arg("episodes") = 0,
        py::arg("seed") = 1, py::arg("threads") = 0, py::arg("bounds") = "max",
        py::arg("alpha") = 0.1, py::arg("max_depth") = 12, py::arg("min_samples_leaf") = 5,
        py::arg("progress") = py::none(),
        R"doc(Trains the monitor (`dtmr train`): every controller on every trained failure,
`episodes` randomised episodes each (0: the scenario's training.episodes), in `threads` threads
(0: all cores); the samples, the tree, the perturbation distances and the deviation bounds.
bounds: 'max' or 'conformal' (level 1 - alpha); max_depth, min_samples_leaf: the tree's
(the command line's defaults). progress(done, total) is called from this thread about every
0.1 s. The model does not depend on `threads`. Releases the GIL; returns a dtmr.Model, equal to
what `dtmr train` writes for the same arguments.)doc");
}

recovery::RecoveryOptions LoopOptions(const std::string& policy, const std::string& uncertainty,
                                      bool trust_detection, std::vector<std::string> add_failures,
                                      double boundary_radius) {
  recovery::RecoveryOptions o;
  if (policy == "full") {
    o.mode = recovery::Mode::kFull;
  } else if (policy == "dt-only") {
    o.mode = recovery::Mode::kDtOnly;
  } else {
    throw py::value_error("policy must be 'full' or 'dt-only' for the recovery loop, got '" +
                          policy + "' (policy 'none' is dtmr.simulate / dtmr.run)");
  }
  if (uncertainty == "knn") {
    o.uncertainty = recovery::Uncertainty::kKnn;
  } else if (uncertainty == "boundary") {
    o.uncertainty = recovery::Uncertainty::kBoundary;
  } else {
    throw py::value_error("uncertainty must be 'knn' or 'boundary', got '" + uncertainty + "'");
  }
  o.trust_detection = trust_detection;
  o.add_failures = std::move(add_failures);
  o.boundary_radius = boundary_radius;
  return o;
}

LoopPtr MakeLoop(ScenarioPtr s, ModelPtr model, const std::string& policy,
                 const std::string& uncertainty, bool trust_detection,
                 std::vector<std::string> add_failures, double boundary_radius) {
  auto h = std::make_shared<LoopHandle>();
  h->scenario = s;
  h->model = model;
  h->policy = policy;
  h->loop = std::make_unique<recovery::RecoveryLoop>(
      s->scenario, *model->model,
      LoopOptions(policy, uncertainty, trust_detection, std::move(add_failures), boundary_radius));
  return h;
}

py::object RunLoopEpisode(const LoopPtr& h, const std::string& failure, std::uint64_t seed,
                          std::optional<double> onset, std::optional<double> duration) {
  const auto& scenario = h->scenario->scenario;
  scenario.ModelOf(failure);
  sim::EpisodeOptions o;
  o.failure = failure;
  o.seed = seed;
  o.onset = onset.value_or(scenario.failure_onset);
  o.duration = duration.value_or(0.0);
  auto e = std::make_shared<EpisodeHandle>();
  e->scenario = h->scenario;
  e->loop = h;
  {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(h->mutex);
    if (!h->loop->decisions().empty()) {
      throw py::value_error(
          "this RecoveryLoop has already acted; run each episode with a new loop");
    }
    h->ran_episode = true;
    e->result = sim::RunEpisode(scenario, *h->loop, o);
  }
  return MakeEpisode(e);
}

void BindLoop(py::module_& m) {
  py::class_<LoopHandle, LoopPtr> c(m, "RecoveryLoop", R"doc(
The run-time monitor-and-recover loop (recovery::RecoveryLoop), one call per control period:
deviations alpha(t), detection and explanation, the plausible failures (kNN or exact boundary
distance), the candidates' MPCs, their exact reachable sets against the map, the selection rule,
the Bayesian confidence update, and the fail-safe stop.

For a robot's own loop (a ROS 2 node, say), call act() once per period with the observed state
and the time; apply action["input"]. The loop keeps its state between calls (confidences,
predictions, warm starts): use one loop per episode.)doc");
  c.def(py::init(&MakeLoop), py::arg("scenario"), py::arg("model"), py::kw_only(),
        py::arg("policy") = "full", py::arg("uncertainty") = "knn",
        py::arg("trust_detection") = false, py::arg("add_failures") = std::vector<std::string>{},
        py::arg("boundary_radius") = 0.0,
        "policy: 'full' or 'dt-only'; uncertainty: 'knn' or 'boundary'; trust_detection, "
        "add_failures: the operator's overrides; boundary_radius: 0 for the scenario's (else the "
        "model's median delta). As `dtmr run --policy ... --uncertainty ...`.");
  c.def(
      "act",
      [](LoopHandle& h, py::handle observed, double t) {
        const mpc::State x = ToState(observed, "observed_state");
        sim::Action action;
        recovery::DecisionRecord decision;
        {
          py::gil_scoped_release release;
          const std::lock_guard<std::mutex> lock(h.mutex);
          if (h.ran_episode) {
            throw py::value_error("this RecoveryLoop ran an episode (run_episode); use a new loop");
          }
          action = h.loop->Act(x, t);
          decision = h.loop->decisions().back();
        }
        return py::make_tuple(ActionDict(action),
                              DecisionDict(decision, h.loop->controller_names()));
      },
      py::arg("observed_state"), py::arg("t"),
      R"doc(One control period from the observed state [x, y, theta] at time t [s].

Returns (action, decision). action: input (array [v, omega] to apply until the next call),
controller (str), fail_safe (bool), status (solver status), plan ((N+1, 3) predicted states),
plan_inputs ((N, 2)). decision (decisions.csv's row): t, warmup, alpha (array [dx, dy, dtheta]),
alpha_controller, eta, detection, explanation, plausible, candidates, safe, unsafe (lists of
names; unsafe as 'controller why'), chosen, rule, reset, fail_safe, fail_safe_verdict,
best_effort, confidences ({controller: value} after this period's update), worst_case and
latest_eta ({candidate: value}), seconds. Releases the GIL while it decides.)doc");
  c.def_property_readonly(
      "decisions", [](const LoopHandle& h) { return DecisionList(*h.loop); },
      "Every decision record so far (dicts, as act() returns them).");
  c.def(
      "decisions_csv",
      [](const LoopHandle& h) {
        return recovery::DecisionsCsv(h.loop->decisions(), h.loop->controller_names());
      },
      "decisions.csv as text (the command line's format).");
  c.def_property_readonly("controllers",
                          [](const LoopHandle& h) { return h.loop->controller_names(); });
  c.def_property_readonly("policy", [](const LoopHandle& h) { return h.policy; });
  c.def("run_episode", &RunLoopEpisode, py::kw_only(), py::arg("failure") = "nominal",
        py::arg("seed") = 1, py::arg("onset") = py::none(), py::arg("duration") = py::none(),
        "Runs one closed-loop episode with this (fresh) loop as the policy; returns a "
        "dtmr.Episode with its decisions. Releases the GIL.");

  m.def(
      "run",
      [](ScenarioPtr s, py::object model, const std::string& failure, const std::string& policy,
         const std::string& uncertainty, std::uint64_t seed, std::optional<double> onset,
         bool trust_detection, std::vector<std::string> add_failures,
         std::optional<double> duration) -> py::object {
        if (policy == "none") {
          return Simulate(s, failure, std::nullopt, seed, onset, duration);
        }
        if (model.is_none()) throw py::value_error("policy '" + policy + "' needs a model");
        const LoopPtr loop = MakeLoop(s, model.cast<ModelPtr>(), policy, uncertainty,
                                      trust_detection, std::move(add_failures), 0.0);
        return RunLoopEpisode(loop, failure, seed, onset, duration);
      },
      py::arg("scenario"), py::arg("model"), py::kw_only(), py::arg("failure") = "nominal",
      py::arg("policy") = "full", py::arg("uncertainty") = "knn", py::arg("seed") = 1,
      py::arg("onset") = py::none(), py::arg("trust_detection") = false,
      py::arg("add_failures") = std::vector<std::string>{}, py::arg("duration") = py::none(),
      R"doc(One episode under a recovery policy (`dtmr run`): policy 'none' (the nominal
controller; model may be None), 'dt-only' or 'full'; uncertainty 'knn' or 'boundary'. Returns a
dtmr.Episode with .decisions; episode.write(dir) writes the run directory `dtmr run` writes.)doc");
}

}  // namespace

py::list EpisodeDecisions(const EpisodeHandle& episode) {
  return episode.loop ? DecisionList(*episode.loop->loop) : py::list();
}

void WriteEpisodeDecisions(const EpisodeHandle& episode, const std::string& dir,
                           const std::string& title) {
  if (!episode.loop) return;
  recovery::WriteDecisions(dir, episode.scenario->scenario, *episode.loop->loop,
                           episode.loop->model->model->tree().label_names(), title);
}

void BindRecovery(py::module_& m) {
  BindModel(m);
  BindLoop(m);
}

}  // namespace dtmr::python
