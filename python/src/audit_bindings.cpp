// dtmr.audit and dtmr.AuditReport: recovery/audit.hpp (`dtmr audit`). The report's fields become
// dicts of rates ({k, n, rate, lo, hi}, the Wilson 95% interval) in AuditDict, the one place to
// edit when recovery::AuditReport gains fields.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>

#include "bindings.hpp"
#include "common/atomic_file.hpp"
#include "recovery/audit.hpp"

namespace dtmr::python {

namespace {

namespace fs = std::filesystem;

// A report with what its markdown names (the scenario and the options it was run with).
struct AuditHandle {
  ScenarioPtr scenario;
  recovery::AuditOptions options;  // without its progress callback
  recovery::AuditReport report;
};

constexpr const char* kSchemeNames[] = {"knn", "boundary"};

py::dict RateDict(const recovery::Rate& r) {
  py::dict d;
  d["k"] = r.k;
  d["n"] = r.n;
  if (r.n > 0) {
    const Interval i = r.Wilson();
    d["rate"] = static_cast<double>(r.k) / static_cast<double>(r.n);
    d["lo"] = i.lo;
    d["hi"] = i.hi;
  } else {
    for (const char* key : {"rate", "lo", "hi"}) d[key] = py::none();
  }
  return d;
}

py::dict RatesByName(const std::map<std::string, recovery::Rate>& rates) {
  py::dict d;
  for (const auto& [name, rate] : rates) d[py::str(name)] = RateDict(rate);
  return d;
}

py::dict AuditDict(const recovery::AuditReport& r) {
  py::dict d;
  d["episodes"] = r.episodes;
  d["collided"] = r.collided;
  d["reached_goal"] = r.reached_goal;
  d["stuck"] = r.stuck;
  d["plausible_alpha"] = r.plausible_alpha;
  d["false_alarm_target"] = r.false_alarm_target;
  py::dict tubes;
  for (const auto& [estimator, pairs] : r.tube_violations) {
    py::dict by_pair;
    for (const auto& [pair, rate] : pairs) {
      by_pair[py::make_tuple(pair.first, pair.second)] = RateDict(rate);
    }
    tubes[py::str(estimator)] = by_pair;
  }
  d["tube_violations"] = tubes;
  d["tube_alpha"] = r.tube_alpha;
  py::dict misses, size, coverage, level_size;
  for (int s = 0; s < 2; ++s) {
    misses[kSchemeNames[s]] = RatesByName(r.set_misses[s]);
    size[kSchemeNames[s]] = r.mean_set_size[s];
    coverage[kSchemeNames[s]] = r.level_coverage[s];
    level_size[kSchemeNames[s]] = r.level_size[s];
  }
  d["set_misses"] = misses;
  d["mean_set_size"] = size;
  d["held_misses"] = RateDict(r.held_misses);
  d["fresh_misses"] = RateDict(r.fresh_misses);
  d["levels"] = r.levels;
  d["level_coverage"] = coverage;
  d["level_size"] = level_size;
  d["false_alarms"] = RateDict(r.false_alarms);
  d["tree_false_alarms"] = RateDict(r.tree_false_alarms);
  d["set_delays"] = r.set_delays;
  d["detection_delays"] = r.detection_delays;
  d["exceeded"] = r.exceeded;
  return d;
}

// The tubes `dtmr audit` audits: every bounds-<estimator>.json of the model directory (for a
// trained model, the three estimators of the run), else the model's bounds.
std::map<std::string, reach::DeviationBounds> ModelTubes(const ModelHandle& m) {
  std::map<std::string, reach::DeviationBounds> tubes;
  if (m.trained) {
    for (const auto& b : m.trained->result.bounds_by_estimator) {
      tubes.emplace(reach::ToString(b.estimator()), b);
    }
    return tubes;
  }
  for (const char* name : {"max", "conformal", "joint-conformal"}) {
    const fs::path p = fs::path(m.model->directory()) / (std::string("bounds-") + name + ".json");
    if (fs::exists(p)) tubes.emplace(name, reach::DeviationBounds::Load(p.string()));
  }
  if (tubes.empty()) tubes.emplace("bounds.json", m.model->bounds());
  return tubes;
}

std::shared_ptr<AuditHandle> RunAudit(ScenarioPtr s, ModelPtr model, int episodes,
                                      std::uint64_t seed, int threads, const std::string& policy,
                                      const std::string& uncertainty, double plausible_alpha,
                                      const py::object& progress) {
  auto h = std::make_shared<AuditHandle>();
  h->scenario = s;
  auto& o = h->options;
  o.episodes = episodes;
  o.seed = seed;
  o.threads = threads;
  o.mode = ParseMode(policy);
  o.uncertainty = ParseUncertainty(uncertainty);
  o.plausible_alpha = plausible_alpha;
  std::string why;
  if (!o.IsValid(&why)) throw py::value_error(why);
  o.tubes = ModelTubes(*model);
  ProgressRelay relay(progress);
  recovery::AuditOptions run = o;
  run.progress = relay.Function();
  {
    py::gil_scoped_release release;
    h->report = recovery::RunAudit(s->scenario, *model->model, run);
  }
  relay.Rethrow();
  return h;
}

}  // namespace

void BindAudit(py::module_& m) {
  using A = AuditHandle;
  py::class_<A, std::shared_ptr<A>> c(m, "AuditReport", R"doc(
What `dtmr audit` measures (recovery/audit.hpp), from dtmr.audit(): the tubes' violation rates
per estimator and controller-failure pair, the plausible sets' miss rates per failure and scheme,
held against fresh evidence, coverage against set size over a grid of levels, the monitor's false
alarms and detection delays. Rates are dicts {k, n, rate, lo, hi} (Wilson 95%; None without
data). exceeded lists the stated levels exceeded beyond their interval (`dtmr audit` exits 1 when
it is not empty).)doc");
  c.def(
      "to_dict", [](const A& a) { return AuditDict(a.report); },
      "Every field as a dict: episodes, collided, reached_goal, stuck, plausible_alpha, "
      "false_alarm_target, tube_violations {estimator: {(controller, failure): rate}} ('*' for "
      "all pairs), tube_alpha, set_misses {scheme: {failure: rate}}, mean_set_size, "
      "held_misses, fresh_misses, levels, level_coverage, level_size, false_alarms, "
      "tree_false_alarms, set_delays, "
      "detection_delays ({failure: [s]}), exceeded.");
  c.def_property_readonly("exceeded", [](const A& a) { return a.report.exceeded; });
  c.def_property_readonly(
      "episodes", [](const A& a) { return a.report.episodes; }, "Fresh episodes audited.");
  c.def(
      "markdown",
      [](const A& a) { return recovery::AuditMarkdown(a.scenario->scenario, a.report, a.options); },
      "audit.md as text.");
  c.def(
      "csv", [](const A& a) { return recovery::AuditCsv(a.report); },
      "audit.csv as text (metric,scope,k,n,rate,lo,hi,level,exceeded).");
  c.def(
      "sets_csv", [](const A& a) { return recovery::AuditSetsCsv(a.report); },
      "audit-sets.csv as text (coverage against mean set size per scheme and level).");
  c.def(
      "write",
      [](const A& a, const fs::path& dir) {
        EnsureDirectory(dir);
        WriteFileAtomically(dir / "audit.md",
                            recovery::AuditMarkdown(a.scenario->scenario, a.report, a.options));
        WriteFileAtomically(dir / "audit.csv", recovery::AuditCsv(a.report));
        WriteFileAtomically(dir / "audit-sets.csv", recovery::AuditSetsCsv(a.report));
        WriteFileAtomically(
            dir / "audit-sets.svg",
            recovery::AuditSetsSvg(a.report, a.scenario->scenario.name + ": plausible sets"));
        return dir.string();
      },
      py::arg("dir"),
      "Writes what `dtmr audit --out` writes: audit.md, audit.csv, audit-sets.csv, "
      "audit-sets.svg (each atomically). Returns the directory.");
  c.def("__repr__", [](const A& a) {
    return "<dtmr.AuditReport: " + std::to_string(a.report.episodes) + " episodes, " +
           std::to_string(a.report.exceeded.size()) + " levels exceeded>";
  });

  m.def("audit", &RunAudit, py::arg("scenario").none(false), py::arg("model").none(false),
        py::kw_only(), py::arg("episodes") = 200, py::arg("seed") = 777, py::arg("threads") = 0,
        py::arg("policy") = "full", py::arg("uncertainty") = "knn",
        py::arg("plausible_alpha") = 0.0, py::arg("progress") = py::none(),
        R"doc(Audits a model on fresh episodes (`dtmr audit`): `episodes` run-time episodes
(the failure labels in turn, seeds from `seed`, disjoint from training's) under the loop with
`policy` ('full' or 'dt-only') and `uncertainty` ('knn' or 'boundary'), plausible_alpha as for
RecoveryLoop (0: the scenario's). The tubes audited are the model's bounds-<estimator>.json
(for a model trained in memory, its three estimators). progress(done, total) as for
dtmr.train. Releases the GIL; returns a dtmr.AuditReport.)doc");
}

}  // namespace dtmr::python
