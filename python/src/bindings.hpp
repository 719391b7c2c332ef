#pragma once
// Shared declarations of the pybind11 module dtmr._dtmr (python/README.md).
//
// The bindings are thin: each Python call converts its arguments, calls one public toolkit entry
// point and converts the result. Objects that the toolkit keeps by reference (a scenario for the
// plant and the loop, a model for the loop, a tree for its queries) are held here through
// std::shared_ptr, so that a Python object never outlives what it points into.
#include <pybind11/pybind11.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "recovery/calibration.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/training.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"
#include "trees/decision_tree.hpp"
#include "trees/metric.hpp"
#include "trees/samples.hpp"

namespace dtmr::python {

namespace py = pybind11;

// A scenario and the YAML text it was parsed from (the model manifest hashes the text).
struct ScenarioHandle {
  sim::Scenario scenario;
  std::string text;
};
using ScenarioPtr = std::shared_ptr<const ScenarioHandle>;

// A model (MODEL_DIR) and what save() needs: the training run that produced it, or (null
// `trained`) the directory it was loaded from, model->directory().
struct ModelHandle {
  std::unique_ptr<recovery::Model> model;
  struct Trained {
    ScenarioPtr scenario;
    recovery::TrainingOptions options;  // without its progress callback
    recovery::TrainingResult result;
  };
  std::unique_ptr<Trained> trained;  // null for a loaded model
};
using ModelPtr = std::shared_ptr<const ModelHandle>;

// A decision tree, possibly a part of a model (then `tree` aliases into the model and keeps it
// alive), with the samples it was fit on when known (the kNN scheme's default training set).
struct TreeHandle {
  std::shared_ptr<const trees::DecisionTree> tree;
  std::shared_ptr<const trees::SampleSet> samples;  // may be null
};

// The run-time loop with the scenario and model it refers to. `mutex` serialises calls from
// several Python threads (act releases the GIL; the loop itself is not thread-safe). The loop's
// on_decision writes `last` (so act() has its record with keep_decisions off): the loop refers to
// this handle, which is therefore neither copyable nor movable (held by LoopPtr).
struct LoopHandle {
  ScenarioPtr scenario;
  ModelPtr model;
  std::unique_ptr<recovery::RecoveryLoop> loop;
  std::string policy;
  std::mutex mutex;
  recovery::DecisionRecord last;  // the latest period's record
  bool ran_episode = false;  // run_episode() used it: act() would change that episode's records
  LoopHandle() = default;
  LoopHandle(const LoopHandle&) = delete;
  LoopHandle& operator=(const LoopHandle&) = delete;
  ~LoopHandle();
};
using LoopPtr = std::shared_ptr<LoopHandle>;

// One closed-loop episode; `loop` is set when the recovery loop drove it (for its decisions).
struct EpisodeHandle {
  ScenarioPtr scenario;
  sim::EpisodeResult result;
  LoopPtr loop;
};

// The Python dtmr.Episode of an episode (sim_bindings.cpp).
py::object MakeEpisode(std::shared_ptr<EpisodeHandle> handle);
// dtmr.simulate: one episode with a fixed controller (sim_bindings.cpp).
py::object Simulate(ScenarioPtr scenario, const std::string& failure,
                    std::optional<std::string> controller, std::uint64_t seed,
                    std::optional<double> onset, std::optional<double> duration);

// Defined in recovery_bindings.cpp: the decision records of an episode's loop (empty list for a
// fixed controller) and the decision files for its run directory.
py::list EpisodeDecisions(const EpisodeHandle& episode);
void WriteEpisodeDecisions(const EpisodeHandle& episode, const std::string& dir,
                           const std::string& title);

// Parses "l2" / "linf" (ValueError otherwise).
trees::MetricKind ParseNorm(const std::string& norm);
// Parses the loop's policy "full" / "dt-only" and the scheme "knn" / "boundary" (ValueError
// otherwise, naming the argument).
recovery::Mode ParseMode(const std::string& policy);
recovery::Uncertainty ParseUncertainty(const std::string& uncertainty);

// A Python progress(done, total) callback for a toolkit call that reports from its coordinating
// thread while the GIL is released (ParallelFor's progress, which must not throw). Each call takes
// the GIL; an exception raised by the callback is kept, later calls are skipped, and Rethrow()
// re-raises it once the toolkit call has returned. Lives on the caller's stack, with the GIL.
class ProgressRelay {
 public:
  explicit ProgressRelay(py::object callback) : callback_(std::move(callback)) {}
  ProgressRelay(const ProgressRelay&) = delete;
  ProgressRelay& operator=(const ProgressRelay&) = delete;
  // Empty when the callback is None.
  std::function<void(int, int)> Function();
  void Rethrow();

 private:
  py::object callback_;
  std::optional<py::error_already_set> error_;
};

void RegisterErrors(py::module_& m);
void BindSim(py::module_& m);
void BindTrees(py::module_& m);
void BindRecovery(py::module_& m);
void BindAudit(py::module_& m);
void BindReach(py::module_& m);
void BindCheck(py::module_& m);

}  // namespace dtmr::python
