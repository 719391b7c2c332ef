// dtmr.Model, dtmr.train, dtmr.RecoveryLoop and dtmr.run: recovery/ (model.hpp, training.hpp,
// calibration.hpp, recovery_loop.hpp, run_io.hpp). The decision record is converted in one
// function (DecisionDict) and the action in another (ActionDict): when those C++ structs gain
// fields, those two functions are the edits.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/run_io.hpp"
#include "sim/controller_factory.hpp"

namespace dtmr::python {

LoopHandle::~LoopHandle() = default;

std::function<void(int, int)> ProgressRelay::Function() {
  if (callback_.is_none()) return {};
  return [this](int done, int total) {
    py::gil_scoped_acquire acquire;
    if (error_) return;
    try {
      callback_(done, total);
    } catch (py::error_already_set& e) {
      error_.emplace(std::move(e));
    }
  };
}

void ProgressRelay::Rethrow() {
  if (error_) {
    py::error_already_set e = std::move(*error_);
    error_.reset();
    throw e;
  }
}

recovery::Mode ParseMode(const std::string& policy) {
  if (policy == "full") return recovery::Mode::kFull;
  if (policy == "dt-only") return recovery::Mode::kDtOnly;
  throw py::value_error("policy must be 'full' or 'dt-only' for the recovery loop, got '" + policy +
                        "' (policy 'none' is dtmr.simulate / dtmr.run)");
}

recovery::Uncertainty ParseUncertainty(const std::string& uncertainty) {
  if (uncertainty == "knn") return recovery::Uncertainty::kKnn;
  if (uncertainty == "boundary") return recovery::Uncertainty::kBoundary;
  throw py::value_error("uncertainty must be 'knn' or 'boundary', got '" + uncertainty + "'");
}

namespace {

namespace fs = std::filesystem;

// MODEL_DIR as `dtmr train` writes it (recovery::WriteModel): the files Model::Load needs, and
// those it does not read (for `dtmr audit` and for people).
constexpr const char* kModelFiles[] = {"samples.csv", "tree.json", "bounds.json",
                                       "calibration.json", "manifest.json"};
constexpr const char* kOptionalModelFiles[] = {"calibration.csv", "windows.csv", "bounds-max.json",
                                               "bounds-conformal.json",
                                               "bounds-joint-conformal.json"};

py::object OptionalNumber(bool present, double value) {
  return present ? py::object(py::float_(value)) : py::object(py::none());
}

// One decision record (decisions.csv's row) as a dict; lists of names stay lists, per-controller
// and per-candidate values become dicts keyed by controller name. alpha and eta are None unless
// the period had fresh evidence (decisions.csv leaves those cells empty).
py::dict DecisionDict(const recovery::DecisionRecord& d,
                      const std::vector<std::string>& confidence_names) {
  const bool fresh = d.evidence == recovery::EvidenceSource::kFresh;
  py::dict r;
  r["t"] = d.t;
  r["evidence"] = std::string(recovery::ToString(d.evidence));
  r["evidence_note"] = d.evidence_note;
  r["alpha"] = fresh ? py::object(Adopt(std::vector<double>(d.alpha.begin(), d.alpha.end()), {3}))
                     : py::object(py::none());
  r["alpha_controller"] = d.alpha_controller;
  r["eta"] = OptionalNumber(fresh, d.eta);
  r["detection"] = d.detection;
  r["tree_detection"] = d.tree_detection;
  r["explanation"] = d.explanation;
  r["plausible"] = d.plausible;
  r["candidates"] = d.candidates;
  r["safe"] = d.safe;
  r["unsafe"] = d.unsafe;
  r["rule"] = std::string(recovery::ToString(d.rule));
  r["reset"] = d.reset;
  r["chosen"] = d.chosen;
  r["stopped"] = d.stopped;
  r["stop_verdict"] = d.stop_verdict;
  r["clear_steps"] =
      d.clear_steps >= 0 ? py::object(py::int_(d.clear_steps)) : py::object(py::none());
  r["status"] = std::string(mpc::ToString(d.status));
  py::dict confidences, worst_case, latest_eta;
  for (std::size_t i = 0; i < d.confidences.size() && i < confidence_names.size(); ++i) {
    confidences[py::str(confidence_names[i])] = d.confidences[i];
  }
  for (std::size_t i = 0; i < d.candidates.size(); ++i) {
    const py::str name(d.candidates[i]);
    if (i < d.worst_case.size()) worst_case[name] = d.worst_case[i];
    if (i < d.latest_eta.size()) {
      latest_eta[name] = OptionalNumber(d.latest_eta[i].has_value(), d.latest_eta[i].value_or(0));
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
  const std::vector<std::string> names = loop.confidence_names();
  py::list l;
  for (const auto& d : loop.decisions()) l.append(DecisionDict(d, names));
  return l;
}

std::string WriteTrainedModel(const ModelHandle& m, const fs::path& dir) {
  if (m.trained) {
    const auto& t = *m.trained;
    recovery::WriteModel(dir, t.scenario->scenario, t.options, t.result);
    return dir.string();
  }
  // A loaded model is saved as the files it was loaded from, byte for byte.
  const fs::path source(m.model->directory());
  std::error_code ec;
  if (fs::exists(dir) && fs::equivalent(source, dir, ec)) return dir.string();
  EnsureDirectory(dir);
  for (const char* f : kModelFiles) WriteFileAtomically(dir / f, ReadFileToString(source / f));
  for (const char* f : kOptionalModelFiles) {
    if (fs::exists(source / f)) WriteFileAtomically(dir / f, ReadFileToString(source / f));
  }
  return dir.string();
}

reach::Estimator ParseBoundsEstimator(const std::string& name) {
  reach::Estimator e;
  if (!reach::ParseEstimator(name, &e)) {
    throw py::value_error("bounds must be 'max', 'conformal' or 'joint-conformal', got '" + name +
                          "'");
  }
  return e;
}

reach::TubeFrame ParseFrame(const std::string& name) {
  if (name == "axes") return reach::TubeFrame::kAxes;
  if (name == "plan-chord") return reach::TubeFrame::kPlanChord;
  throw py::value_error("frame must be 'axes' or 'plan-chord', got '" + name + "'");
}

void RequireCount(int value, const char* name) {
  if (value < 0)
    throw py::value_error(std::string(name) + " must be >= 0, got " + std::to_string(value));
}

std::shared_ptr<ModelHandle> TrainModel(ScenarioPtr s, int episodes, int calibration_episodes,
                                        std::uint64_t seed, int threads, const std::string& bounds,
                                        double alpha, const std::string& frame, int max_depth,
                                        int min_samples_leaf, const py::object& progress) {
  auto trained = std::make_unique<ModelHandle::Trained>();
  trained->scenario = s;
  auto& o = trained->options;
  RequireCount(episodes, "episodes");
  RequireCount(calibration_episodes, "calibration_episodes");
  o.episodes = episodes;
  o.calibration_episodes = calibration_episodes;
  o.seed = seed;
  o.threads = threads;
  o.bounds.estimator = ParseBoundsEstimator(bounds);
  o.bounds.alpha = alpha;
  o.bounds.frame = ParseFrame(frame);
  std::string why;
  if (!o.bounds.IsValid(&why)) throw py::value_error(why);
  o.tree.max_depth = max_depth;
  o.tree.min_samples_leaf = min_samples_leaf;
  // As `dtmr train`: a calibration split that can never reach the stated levels is refused.
  if (const auto c = recovery::FindCalibrationShortfall(s->scenario, o)) {
    if (c->in_scenario) throw dtmr::InputError(s->scenario.file, 0, c->key, c->why);
    throw py::value_error((c->key == "bounds.alpha" ? "alpha: " : "calibration_episodes: ") +
                          c->why);
  }
  ProgressRelay relay(progress);
  recovery::TrainingOptions run = o;
  run.progress = relay.Function();
  {
    py::gil_scoped_release release;
    trained->result = recovery::Train(s->scenario, run);
  }
  relay.Rethrow();
  const auto& r = trained->result;
  auto h = std::make_shared<ModelHandle>();
  h->model = std::make_unique<recovery::Model>(
      r.tree, r.samples, r.bounds, r.plausible, s->scenario.recovery.neighbors,
      s->scenario.recovery.deviation_steps, r.median_delta);
  h->trained = std::move(trained);
  return h;
}

int ControllerIndex(const recovery::Model& model, const std::string& name) {
  const int c = model.ControllerCode(name);
  if (c < 0) throw py::key_error("the model has no controller '" + name + "'");
  return c;
}

int LabelIndex(const recovery::Model& model, const std::string& name) {
  const int y = model.LabelCode(name);
  if (y < 0) throw py::key_error("the model has no failure '" + name + "'");
  return y;
}

void BindModel(py::module_& m) {
  using M = ModelHandle;
  py::class_<M, std::shared_ptr<M>> c(m, "Model", R"doc(
A trained monitor (MODEL_DIR of `dtmr train`): the tree, the samples with their perturbation
distances, the deviation tubes sigma per controller-failure pair and step, the plausible-set
calibration (calibration.json: scores per controller and failure) and the manifest's settings.
The controllers are the library: the scenario's, then the built-in 'stop'. dtmr.train() returns
one; Model.load(dir) reads one.)doc");
  c.def_static(
      "load",
      [](const fs::path& dir, std::optional<ScenarioPtr> scenario) {
        auto h = std::make_shared<M>();
        h->model = recovery::Model::Load(dir, scenario ? &(*scenario)->scenario : nullptr);
        return h;
      },
      py::arg("dir"), py::arg("scenario") = py::none(),
      "Reads MODEL_DIR (strict; dtmr.InputError names the file and key; a directory without "
      "calibration.json, from an older dtmr, is refused). With a scenario, also checks that the "
      "model fits its controllers, evidence window and horizon.");
  c.def("save", &WriteTrainedModel, py::arg("dir"),
        "Writes MODEL_DIR as `dtmr train --out` does (samples.csv, calibration.csv, windows.csv, "
        "tree.json, bounds.json, bounds-<estimator>.json, calibration.json, manifest.json, each "
        "atomically); a loaded model is written as the files it was loaded from. Returns the "
        "directory.");
  c.def_property_readonly(
      "directory", [](const M& h) { return h.model->directory(); },
      "The directory it was loaded from ('' for a model trained in memory).");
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
      "The training samples (dtmr._dtmr.trees.Samples): clean windows of the fit episodes.");
  c.def_property_readonly(
      "deltas",
      [](const M& h) {
        const auto& d = h.model->knn().deltas();
        return Adopt(std::vector<double>(d.begin(), d.end()), {static_cast<py::ssize_t>(d.size())});
      },
      "The kNN perturbation distance delta of every sample.");
  c.def_property_readonly(
      "median_delta", [](const M& h) { return h.model->median_delta(); },
      "Median of the kNN scheme's delta over the training samples.");
  c.def_property_readonly(
      "deviation_steps", [](const M& h) { return h.model->deviation_steps(); },
      "L: the evidence window compares an observation with the prediction made L periods ago.");
  c.def_property_readonly(
      "controllers", [](const M& h) { return h.model->tree().controller_names(); },
      "The library the model was trained with: the scenario's controllers, then 'stop'.");
  c.def_property_readonly(
      "failures", [](const M& h) { return h.model->tree().label_names(); },
      "The failure labels the model was trained on (the tree's classes).");
  c.def_property_readonly(
      "horizon_steps", [](const M& h) { return h.model->bounds().horizon_steps(); },
      "N of the deviation bounds.");
  c.def_property_readonly(
      "bounds_estimator",
      [](const M& h) { return std::string(reach::ToString(h.model->bounds().estimator())); },
      "'max', 'conformal' or 'joint-conformal' (bounds.json's).");
  c.def_property_readonly(
      "bounds_alpha", [](const M& h) { return h.model->bounds().alpha(); },
      "The tubes' stated miscoverage (conformal estimators).");
  c.def_property_readonly(
      "bounds_frame",
      [](const M& h) { return std::string(reach::ToString(h.model->bounds().frame())); },
      "'axes' (sigma_x, sigma_y are x and y half-widths) or 'plan-chord' (along and across).");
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
      "(sigma_x, sigma_y): the tube half-widths per horizon step j = 0..N [m] in the model's "
      "bounds_frame (inf: unbounded).");
  c.def(
      "bounds_json", [](const M& h) { return h.model->bounds().ToJson(); },
      "bounds.json as text (exact p/q strings).");
  c.def(
      "calibration_scores",
      [](const M& h, const std::string& uncertainty, const std::string& controller,
         const std::string& failure) {
        const auto& v = h.model->plausible().scores(ParseUncertainty(uncertainty),
                                                    ControllerIndex(*h.model, controller),
                                                    LabelIndex(*h.model, failure));
        return Adopt(std::vector<double>(v), {static_cast<py::ssize_t>(v.size())});
      },
      py::arg("uncertainty"), py::arg("controller"), py::arg("failure"),
      "The sorted calibration scores of `failure` at calibration windows of `controller` whose "
      "true failure it was (one per calibration episode), for the scheme 'knn' or 'boundary'.");
  c.def(
      "plausible_thresholds",
      [](const M& h, const std::string& uncertainty, double alpha) {
        if (!(alpha > 0 && alpha < 1)) {
          throw py::value_error("alpha must be in (0, 1), got " + std::to_string(alpha));
        }
        const auto q = h.model->plausible().Thresholds(ParseUncertainty(uncertainty), alpha);
        const auto& controllers = h.model->tree().controller_names();
        const auto& labels = h.model->tree().label_names();
        py::dict d;
        for (std::size_t c = 0; c < q.size() && c < controllers.size(); ++c) {
          py::dict row;
          for (std::size_t y = 0; y < q[c].size() && y < labels.size(); ++y) {
            row[py::str(labels[y])] = q[c][y];
          }
          d[py::str(controllers[c])] = row;
        }
        return d;
      },
      py::arg("uncertainty"), py::arg("alpha"),
      "The plausible-set thresholds q_cy at miscoverage alpha: {controller: {failure: q}} (inf "
      "where a cell has too few calibration windows for the level). The set at a window of "
      "controller c is every failure y whose score is <= q_cy, plus the detection.");
  c.def_property_readonly(
      "calibration_windows_of_the_rarest_label",
      [](const M& h) { return h.model->plausible().MinimumLabelCount(); },
      "The calibration windows of the rarest failure; the loop refuses a miscoverage a that "
      "needs more (at least (1 - a) / a).");
  c.def(
      "calibration_json",
      [](const M& h) {
        return h.model->plausible().ToJson(h.model->tree().controller_names(),
                                           h.model->tree().label_names());
      },
      "calibration.json as text.");
  c.def_property_readonly(
      "manifest",
      [](const M& h) -> py::object {
        if (h.trained) return py::none();
        return py::module_::import("json").attr("loads")(
            ReadFileToString(fs::path(h.model->directory()) / "manifest.json"));
      },
      "manifest.json as a dict for a loaded model (None for one trained in memory: see "
      "training).");
  c.def_property_readonly(
      "training",
      [](const M& h) -> py::object {
        if (!h.trained) return py::none();
        return py::module_::import("json").attr("loads")(recovery::ManifestJson(
            h.trained->scenario->scenario, h.trained->options, h.trained->result));
      },
      "For a model trained in memory, what its manifest.json would hold (the same dict as "
      "manifest after save; None for a loaded model: see manifest).");
  c.def("__repr__", [](const M& h) {
    const auto& t = h.model->tree();
    return "<dtmr.Model: " + std::to_string(h.model->samples().size()) + " samples, tree of " +
           std::to_string(t.num_leaves()) + " leaves, " + std::to_string(t.num_controllers()) +
           " controllers x " + std::to_string(t.num_labels()) + " failures>";
  });

  m.def("train", &TrainModel, py::arg("scenario").none(false), py::kw_only(),
        py::arg("episodes") = 0, py::arg("calibration_episodes") = 0, py::arg("seed") = 1,
        py::arg("threads") = 0, py::arg("bounds") = "joint-conformal", py::arg("alpha") = 0.05,
        py::arg("frame") = "axes", py::arg("max_depth") = 12, py::arg("min_samples_leaf") = 5,
        py::arg("progress") = py::none(),
        R"doc(Trains the monitor (`dtmr train`) on run-time-like episodes (a random failure onset,
a random schedule of the library's controllers and stops), the failure labels in turn:
`episodes` fit episodes per label (the samples, the tree, the perturbation distances, the tubes'
scale; 0: the scenario's training.episodes) and `calibration_episodes` calibration episodes per
label, never fitted on (the plausible-set calibration and the tubes' calibration; 0: the
scenario's training.calibration_episodes), in `threads` threads (0: all cores).
bounds: the tube estimator of bounds.json, 'max', 'conformal' or 'joint-conformal' (all three
are kept for the audit), alpha its miscoverage, frame 'axes' or 'plan-chord'; max_depth,
min_samples_leaf: the tree's (the command line's defaults throughout). As `dtmr train`, raises
dtmr.InputError before any episode runs when the calibration episodes per label cannot reach the
plausible sets' level (recovery.plausible_alpha) or the conformal tubes' alpha (at least
(1 - a) / a; its key names the command line's flag), or when joint-conformal tubes meet training
segments that never outlast the horizon. progress(done, total) is called from this thread as
jobs finish. The model does not depend on `threads`. Releases the
GIL; returns a dtmr.Model equal to what `dtmr train` writes for the same arguments.)doc");
}

recovery::RecoveryOptions LoopOptions(const std::string& policy, const std::string& uncertainty,
                                      bool trust_detection, std::vector<std::string> add_failures,
                                      double plausible_alpha, bool keep_decisions) {
  recovery::RecoveryOptions o;
  o.mode = ParseMode(policy);
  o.uncertainty = ParseUncertainty(uncertainty);
  o.trust_detection = trust_detection;
  o.add_failures = std::move(add_failures);
  if (plausible_alpha != 0 && !(plausible_alpha > 0 && plausible_alpha < 1)) {
    throw py::value_error("plausible_alpha must be in (0, 1) (0: the scenario's), got " +
                          std::to_string(plausible_alpha));
  }
  o.plausible_alpha = plausible_alpha;
  o.keep_decisions = keep_decisions;
  return o;
}

LoopPtr MakeLoop(ScenarioPtr s, ModelPtr model, const std::string& policy,
                 const std::string& uncertainty, bool trust_detection,
                 std::vector<std::string> add_failures, double plausible_alpha,
                 bool keep_decisions) {
  auto h = std::make_shared<LoopHandle>();
  h->scenario = s;
  h->model = model;
  h->policy = policy;
  recovery::RecoveryOptions o =
      LoopOptions(policy, uncertainty, trust_detection, std::move(add_failures), plausible_alpha,
                  keep_decisions);
  // act() returns the period's record whether or not the loop keeps it.
  LoopHandle* raw = h.get();
  o.on_decision = [raw](const recovery::DecisionRecord& d) { raw->last = d; };
  h->loop = std::make_unique<recovery::RecoveryLoop>(s->scenario, *model->model, std::move(o));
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
    if (h->loop->periods() > 0) {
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
the evidence window (fresh when one controller was deployed over the last L periods, else the
last clean evidence is held), the detection and its explanation, the calibrated plausible set
(kNN or exact boundary distance), dwell, the candidates' MPCs, their exact reachable sets against
the map, the selection rule, the Bayesian confidence update, and the stop as the fail-safe (with
a certified fallback).

For a robot's own loop (a ROS 2 node, say), once per period: action, decision =
loop.act(observed_state, t); apply action["input"]; then loop.notify_applied(u) with the input
the robot actually applied (after its own limits), which the next plans start from. The loop
keeps its state between calls (confidences, evidence, warm starts): use one loop per episode.)doc");
  c.def(py::init(&MakeLoop), py::arg("scenario").none(false), py::arg("model").none(false),
        py::kw_only(), py::arg("policy") = "full", py::arg("uncertainty") = "knn",
        py::arg("trust_detection") = false, py::arg("add_failures") = std::vector<std::string>{},
        py::arg("plausible_alpha") = 0.0, py::arg("keep_decisions") = true,
        "policy: 'full' or 'dt-only'; uncertainty: 'knn' or 'boundary'; trust_detection, "
        "add_failures: the operator's overrides; plausible_alpha: the plausible sets' "
        "miscoverage in (0, 1) (0: the scenario's recovery.plausible_alpha; dtmr.InputError if "
        "the model has too few calibration windows for it); keep_decisions=False keeps no "
        "records (constant memory; act() still returns each). As `dtmr run --policy ... "
        "--uncertainty ... --plausible-alpha ...`.");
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
          decision = std::move(h.last);
        }
        return py::make_tuple(ActionDict(action),
                              DecisionDict(decision, h.loop->confidence_names()));
      },
      py::arg("observed_state"), py::arg("t"),
      R"doc(One control period from the observed state [x, y, theta] at time t [s].

Returns (action, decision). action: input (array [v, omega] to apply until the next call),
controller (str), fail_safe (bool: the stop), status (solver status), plan ((N+1, 3) predicted
states), plan_inputs ((N, 2)). decision (decisions.csv's row): t; evidence ('fresh', 'held' or
'none'), evidence_note (why it was held); alpha (array [dx, dy, dtheta]) and eta (float), None
unless fresh; alpha_controller; detection (the monitor's), tree_detection and explanation (the
tree's at a clean window); plausible, candidates, safe, unsafe (lists of names; unsafe as 'controller why'); rule ('confident', 'reset_lowest_eta',
'lowest_worst_case', 'dwell', 'fail_safe', 'fallback', 'no_safe_action', 'detection',
'warmup'); reset; chosen; stopped (the stop was applied); stop_verdict (the stop's own verdict
when it was examined); clear_steps (no_safe_action: the steps the applied plan's own reachable
set is proven clear; else None); status; confidences ({controller: value} after this period, the library
without the stop); worst_case and latest_eta ({candidate: value}); seconds. Releases the GIL
while it decides.)doc");
  c.def(
      "notify_applied",
      [](LoopHandle& h, py::handle u) {
        const mpc::Input input = ToInput(u, "u");
        const std::lock_guard<std::mutex> lock(h.mutex);
        if (h.ran_episode) {
          throw py::value_error("this RecoveryLoop ran an episode (run_episode); use a new loop");
        }
        if (h.loop->periods() == 0) throw py::value_error("notify_applied before the first act()");
        h.loop->NotifyApplied(input);
      },
      py::arg("u"),
      "Tells the loop the input [v, omega] the robot applied over the period just decided (after "
      "its limits; dtmr.Plant.applied): with acceleration limits and rate costs the next plans "
      "start from it, as in `dtmr run`.");
  c.def_property_readonly(
      "decisions", [](const LoopHandle& h) { return DecisionList(*h.loop); },
      "Every decision record kept so far (dicts, as act() returns them).");
  c.def(
      "decisions_csv",
      [](const LoopHandle& h) {
        return recovery::DecisionsCsv(h.loop->decisions(), h.loop->confidence_names());
      },
      "decisions.csv as text (the command line's format).");
  c.def_property_readonly(
      "controllers", [](const LoopHandle& h) { return h.loop->controller_names(); },
      "The library: the scenario's controllers, then 'stop'.");
  c.def_property_readonly(
      "confidence_names", [](const LoopHandle& h) { return h.loop->confidence_names(); },
      "The controllers that carry a confidence (the library without the stop).");
  c.def_property_readonly(
      "confidences",
      [](const LoopHandle& h) {
        const auto names = h.loop->confidence_names();
        const auto values = h.loop->confidence().values();
        py::dict d;
        for (std::size_t i = 0; i < names.size() && i < values.size(); ++i) {
          d[py::str(names[i])] = values[i];
        }
        return d;
      },
      "The current confidences, {controller: value}.");
  c.def_property_readonly(
      "periods", [](const LoopHandle& h) { return h.loop->periods(); }, "Periods decided.");
  c.def_property_readonly(
      "toggles", [](const LoopHandle& h) { return h.loop->toggles(); },
      "Stop/drive changes so far.");
  c.def_property_readonly(
      "policy", [](const LoopHandle& h) { return h.policy; }, "'full' or 'dt-only'.");
  c.def("run_episode", &RunLoopEpisode, py::kw_only(), py::arg("failure") = "nominal",
        py::arg("seed") = 1, py::arg("onset") = py::none(), py::arg("duration") = py::none(),
        "Runs one closed-loop episode with this (fresh) loop as the policy; returns a "
        "dtmr.Episode with its decisions. Releases the GIL.");

  m.def(
      "run",
      [](ScenarioPtr s, py::object model, const std::string& failure, const std::string& policy,
         const std::string& uncertainty, std::uint64_t seed, std::optional<double> onset,
         bool trust_detection, std::vector<std::string> add_failures,
         std::optional<double> duration, double plausible_alpha) -> py::object {
        if (policy == "none") {
          return Simulate(s, failure, std::nullopt, seed, onset, duration);
        }
        if (model.is_none()) throw py::value_error("policy '" + policy + "' needs a model");
        const LoopPtr loop =
            MakeLoop(s, model.cast<ModelPtr>(), policy, uncertainty, trust_detection,
                     std::move(add_failures), plausible_alpha, /*keep_decisions=*/true);
        return RunLoopEpisode(loop, failure, seed, onset, duration);
      },
      py::arg("scenario").none(false), py::arg("model"), py::kw_only(),
      py::arg("failure") = "nominal", py::arg("policy") = "full", py::arg("uncertainty") = "knn",
      py::arg("seed") = 1, py::arg("onset") = py::none(), py::arg("trust_detection") = false,
      py::arg("add_failures") = std::vector<std::string>{}, py::arg("duration") = py::none(),
      py::arg("plausible_alpha") = 0.0,
      R"doc(One episode under a recovery policy (`dtmr run`): policy 'none' (the nominal
controller; model may be None), 'dt-only' or 'full'; uncertainty 'knn' or 'boundary';
plausible_alpha as for RecoveryLoop. Returns a dtmr.Episode with .decisions; episode.write(dir)
writes the run directory `dtmr run` writes.)doc");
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
  BindAudit(m);
}

}  // namespace dtmr::python
