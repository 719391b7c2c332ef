#include "recovery/training.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/byte_stream.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/job_runner.hpp"
#include "common/throw.hpp"
#include "common/version.hpp"
#include "recovery/evidence.hpp"
#include "recovery/model.hpp"
#include "sim/controller_factory.hpp"
#include "sim/random.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::recovery {

namespace {

struct Job {
  bool calibration = false;
  int label = 0;    // index into the labels
  int episode = 0;  // index within its split
};

using ScoreMap = std::map<reach::DeviationRecorder::Key, reach::DeviationRecorder::Scores>;

struct JobOutput {
  TrainingEpisode episode;
  ScoreMap scores;                     // the recorder's scores()
  std::vector<ScoreMap> class_scores;  // and class_scores()
};

// Fit jobs first, then calibration jobs; within a split the labels take turns.
std::vector<Job> MakeJobs(int fit_per_label, int calibration_per_label, int labels) {
  std::vector<Job> jobs;
  for (int split = 0; split < 2; ++split) {
    const int per_label = split == 0 ? fit_per_label : calibration_per_label;
    for (int e = 0; e < per_label * labels; ++e) jobs.push_back({split == 1, e % labels, e});
  }
  return jobs;
}

// A job's output as bytes, every number bit for bit (common/byte_stream.hpp).
void WriteCells(const std::vector<std::array<double, 2>>& cells, ByteWriter* w) {
  w->U64(cells.size());
  for (const auto& c : cells) {
    w->F64(c[0]);
    w->F64(c[1]);
  }
}

std::vector<std::array<double, 2>> ReadCells(ByteReader* r) {
  std::vector<std::array<double, 2>> cells(r->Count(16));
  for (auto& c : cells) c = {r->F64(), r->F64()};
  return cells;
}

void WriteScores(const ScoreMap& scores, ByteWriter* w) {
  w->U64(scores.size());
  for (const auto& [key, s] : scores) {
    w->Str(key.first);
    w->Str(key.second);
    WriteCells(s.max, w);
    w->U64(s.samples.size());
    for (long n : s.samples) w->I64(n);
    for (const auto* per_episode : {&s.episode_max, &s.drawn_plan}) {
      w->U64(per_episode->size());
      for (const auto& cells : *per_episode) WriteCells(cells, w);
    }
    w->I64(s.episodes);
  }
}

ScoreMap ReadScores(ByteReader* r) {
  ScoreMap scores;
  const std::size_t pairs = r->Count(8 * 7);
  for (std::size_t p = 0; p < pairs; ++p) {
    std::string controller = r->Str(), failure = r->Str();
    reach::DeviationRecorder::Scores& s = scores[{std::move(controller), std::move(failure)}];
    s.max = ReadCells(r);
    s.samples.resize(r->Count(8));
    for (long& n : s.samples) n = r->I64();
    for (auto* per_episode : {&s.episode_max, &s.drawn_plan}) {
      per_episode->resize(r->Count(8));
      for (auto& cells : *per_episode) cells = ReadCells(r);
    }
    s.episodes = r->Int();
  }
  return scores;
}

std::string EncodeJobOutput(const TrainingEpisode& e, const reach::DeviationRecorder& recorder) {
  ByteWriter w;
  w.Str(e.failure);
  w.F64(e.onset);
  w.Bool(e.collided);
  w.I64(e.steps);
  w.U64(e.windows.size());
  for (const LabelledWindow& lw : e.windows) {
    const Evidence& v = lw.evidence;
    w.Bool(v.available);
    w.Bool(v.clean);
    w.I64(v.controller);
    for (double a : v.alpha) w.F64(a);
    for (double x : {v.planned_turn, v.planned_distance, v.along, v.across}) w.F64(x);
    w.I64(lw.label);
    w.I64(lw.episode);
    w.F64(lw.t);
  }
  WriteScores(recorder.scores(), &w);
  w.U64(recorder.class_scores().size());
  for (const ScoreMap& c : recorder.class_scores()) WriteScores(c, &w);
  return w.Take();
}

JobOutput DecodeJobOutput(const std::string& bytes, const std::string& source) {
  ByteReader r(bytes, source);
  JobOutput out;
  TrainingEpisode& e = out.episode;
  e.failure = r.Str();
  e.onset = r.F64();
  e.collided = r.Bool();
  e.steps = r.Int();
  e.windows.resize(r.Count(8 * 13));
  for (LabelledWindow& lw : e.windows) {
    Evidence& v = lw.evidence;
    v.available = r.Bool();
    v.clean = r.Bool();
    v.controller = r.Int();
    for (double& a : v.alpha) a = r.F64();
    for (double* x : {&v.planned_turn, &v.planned_distance, &v.along, &v.across}) *x = r.F64();
    lw.label = r.Int();
    lw.episode = r.Int();
    lw.t = r.F64();
  }
  out.scores = ReadScores(&r);
  out.class_scores.resize(r.Count(8));
  for (ScoreMap& c : out.class_scores) c = ReadScores(&r);
  r.End();
  return out;
}

// What the episodes depend on, for the record of a resumed run.
std::string TrainingRunId(const sim::Scenario& scenario, const TrainingOptions& options,
                          const reach::BoundsOptions& bounds, int fit, int calibration) {
  std::string id = "train scenario " + scenario.digest + " fit " + std::to_string(fit) +
                   " calibration " + std::to_string(calibration) + " seed " +
                   std::to_string(options.seed) + " frame " + reach::ToString(bounds.frame) +
                   " plan classes " + std::to_string(bounds.plan_classes.steps);
  for (double e : bounds.plan_classes.edges) {
    id += ' ';  // (" " + FormatDouble(e) trips GCC 12's -Wrestrict false positive)
    id += FormatDouble(e);
  }
  return id;
}

std::vector<JobOutput> RunJobs(const sim::Scenario& scenario, const std::vector<Job>& jobs,
                               const std::vector<std::string>& labels,
                               const TrainingOptions& options, const reach::BoundsOptions& bounds,
                               const std::string& run_id) {
  JobListOptions list;
  list.name = "train";
  list.threads = options.threads;
  list.record = options.record;
  list.record.run_id = run_id;
  list.describe = [&](std::size_t i) {
    return std::string(jobs[i].calibration ? "calibration" : "fit") + " episode " +
           std::to_string(jobs[i].episode) + ", failure " + labels[jobs[i].label];
  };
  if (options.progress) {
    list.progress = [&](std::size_t done, std::size_t total) {
      options.progress(static_cast<int>(done), static_cast<int>(total));
    };
  }
  const std::vector<std::string> encoded = RunJobList(
      jobs.size(),
      [&](std::size_t i) {
        const Job& j = jobs[i];
        ControllerBank bank(scenario);
        TrainingEpisodeOptions o;
        o.failure = labels[j.label];
        o.failure_label = j.label;
        o.episode = j.episode;
        o.label_episode = j.episode / static_cast<int>(labels.size());
        // Calibration seeds are disjoint from fit seeds: a different stream of the base seed.
        o.seed = sim::DeriveSeed(options.seed ^ (j.calibration ? 0xC0FFEEull : 0), j.episode);
        reach::DeviationRecorder recorder(scenario.HorizonSteps(), bounds.frame,
                                          bounds.plan_classes);
        const TrainingEpisode episode = RunTrainingEpisode(scenario, bank, o, &recorder);
        return EncodeJobOutput(episode, recorder);
      },
      list);
  std::vector<JobOutput> out;
  out.reserve(jobs.size());
  for (std::size_t i = 0; i < encoded.size(); ++i)
    out.push_back(DecodeJobOutput(encoded[i], "train job " + std::to_string(i)));
  return out;
}

void AddWindow(const LabelledWindow& w, trees::SampleSet* set) {
  set->Add(w.evidence.alpha, w.evidence.controller, w.label);
}

// The share of nominal samples of `test` that `tree` detects as a failure.
double FalseAlarmRate(const trees::DecisionTree& tree, const trees::SampleSet& test,
                      long* n = nullptr, long* alarms = nullptr) {
  long nominal = 0, wrong = 0;
  for (std::size_t i = 0; i < test.size(); ++i) {
    if (test.label[i] != 0) continue;
    ++nominal;
    wrong += tree.Predict(test.x[i].data(), test.controller[i]) != 0;
  }
  if (n) *n = nominal;
  if (alarms) *alarms = wrong;
  return nominal > 0 ? static_cast<double>(wrong) / nominal : 0.0;
}

// The nominal class weight: the smallest candidate whose false-alarm rate, cross-validated over
// two halves of the fit episodes (each half fitted on the other), meets `target`; the largest
// candidate if none does. `episode_of` gives each fit sample's episode.
// Controller c's fit windows weigh N / (C n_c): every controller present weighs N / C in all.
std::vector<double> BalancedControllerWeights(const trees::SampleSet& samples) {
  std::vector<long> count(samples.controller_names.size(), 0);
  for (const int c : samples.controller) ++count[c];
  long present = 0;
  for (const long n : count) present += n > 0;
  std::vector<double> weights(count.size(), 1.0);
  for (std::size_t c = 0; c < count.size(); ++c) {
    if (count[c] > 0) {
      weights[c] = static_cast<double>(samples.size()) / (static_cast<double>(present) * count[c]);
    }
  }
  return weights;
}

double ChooseNominalWeight(const trees::SampleSet& fit, const std::vector<int>& episode_of,
                           int labels, trees::TreeOptions tree, double target, double* cv_rate) {
  std::array<trees::SampleSet, 2> half;
  for (auto& h : half) {
    h.controller_names = fit.controller_names;
    h.label_names = fit.label_names;
  }
  for (std::size_t i = 0; i < fit.size(); ++i) {
    // Episodes take the labels in turn: halves by episode / labels keep every label in both.
    half[(episode_of[i] / labels) % 2].Add(fit.x[i], fit.controller[i], fit.label[i]);
  }
  double chosen = kNominalWeights[std::size(kNominalWeights) - 1];
  for (double w : kNominalWeights) {
    tree.class_weights.assign(labels, 1.0);
    tree.class_weights[0] = w;
    double rate = 0;
    for (int k = 0; k < 2; ++k) {
      if (half[k].size() == 0 || half[1 - k].size() == 0) continue;
      rate += 0.5 * FalseAlarmRate(trees::DecisionTree::Fit(half[k], tree), half[1 - k]);
    }
    *cv_rate = rate;
    if (rate <= target) {
      chosen = w;
      break;
    }
  }
  return chosen;
}

}  // namespace

std::optional<CalibrationShortfall> FindCalibrationShortfall(const sim::Scenario& scenario,
                                                             const TrainingOptions& options) {
  const int episodes = options.calibration_episodes > 0 ? options.calibration_episodes
                                                        : scenario.training.calibration_episodes;
  auto shortfall = [&](double alpha, const std::string& key,
                       const std::string& what) -> std::optional<CalibrationShortfall> {
    const long needed = reach::MinimumCalibrationSize(alpha);
    if (episodes >= needed) return std::nullopt;
    return CalibrationShortfall{
        false, key,
        what + " at level " + FormatDouble(alpha) + " need at least " + std::to_string(needed) +
            " calibration episodes per failure label, got " + std::to_string(episodes) +
            " (more calibration episodes, or a larger miscoverage)"};
  };
  if (auto s = shortfall(scenario.recovery.plausible_alpha, "calibration_episodes",
                         "plausible sets (recovery.plausible_alpha)")) {
    return s;
  }
  if (options.bounds.estimator != reach::Estimator::kMax) {
    if (auto s = shortfall(
            options.bounds.alpha, "bounds.alpha",
            std::string(reach::ToString(options.bounds.estimator)) + " deviation tubes")) {
      return s;
    }
  }
  if (options.bounds.estimator == reach::Estimator::kJointConformal) {
    // Only plans followed over the whole horizon calibrate the joint tubes.
    const auto& t = scenario.training;
    for (const auto& [key, range] :
         {std::pair{"training.dwell", t.dwell}, std::pair{"training.stop_dwell", t.stop_dwell}}) {
      if (range[1] > scenario.horizon) continue;
      return CalibrationShortfall{true, key,
                                  "joint-conformal tubes are calibrated on plans followed over "
                                  "the whole horizon (" +
                                      FormatDouble(scenario.horizon) + " s); segments of at most " +
                                      FormatDouble(range[1]) + " s never are"};
    }
  }
  return std::nullopt;
}

bool TrainingOptions::IsValid(std::string* why) const {
  std::string reason;
  if (episodes < 0) {
    reason = "episodes must be >= 0 (0: the scenario's), got " + std::to_string(episodes);
  } else if (calibration_episodes < 0) {
    reason = "calibration_episodes must be >= 0 (0: the scenario's), got " +
             std::to_string(calibration_episodes);
  } else if (threads < 0) {
    reason = "threads must be >= 0 (0: all cores), got " + std::to_string(threads);
  } else if (std::string b; !bounds.IsValid(&b)) {
    reason = "bounds: " + b;
  } else if (std::string t; !tree.IsValid(&t)) {
    reason = "tree: " + t;
  }
  if (why) *why = reason;
  return reason.empty();
}

TrainingResult Train(const sim::Scenario& scenario, const TrainingOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  TrainingResult result;
  result.controllers = sim::LibraryControllerNames(scenario);
  result.labels = scenario.FailureNames(/*training_only=*/true);
  // Validate everything the episodes do not depend on before any of them runs.
  for (const auto& c : result.controllers) sim::MakeController(scenario, c);
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid training options: " << why);
  DTMR_THROW_UNLESS(options.tree.class_weights.empty() ||
                        options.tree.class_weights.size() == result.labels.size(),
                    "class_weights has " << options.tree.class_weights.size() << " entries for "
                                         << result.labels.size() << " labels");
  const int fit = options.episodes > 0 ? options.episodes : scenario.training.episodes;
  const int cal = options.calibration_episodes > 0 ? options.calibration_episodes
                                                   : scenario.training.calibration_episodes;
  const int labels = static_cast<int>(result.labels.size());

  const std::vector<Job> jobs = MakeJobs(fit, cal, labels);
  reach::BoundsOptions bounds = options.bounds;
  if (bounds.plan_classes.empty() && !scenario.training.plan_class_edges.empty()) {
    bounds.plan_classes.edges = scenario.training.plan_class_edges;
    bounds.plan_classes.steps = scenario.SafetyHorizonSteps();
  }
  std::vector<JobOutput> outputs = RunJobs(scenario, jobs, result.labels, options, bounds,
                                           TrainingRunId(scenario, options, bounds, fit, cal));

  // Merge in job order.
  for (auto* set : {&result.samples, &result.calibration}) {
    set->controller_names = result.controllers;
    set->label_names = result.labels;
  }
  reach::DeviationRecorder fit_rec(scenario.HorizonSteps(), bounds.frame, bounds.plan_classes);
  reach::DeviationRecorder cal_rec(scenario.HorizonSteps(), bounds.frame, bounds.plan_classes);
  std::vector<int> fit_episode;  // per fit sample
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const bool is_cal = jobs[i].calibration;
    const TrainingEpisode& e = outputs[i].episode;
    for (const auto& w : e.windows) {
      result.windows.push_back(w);
      result.window_is_calibration.push_back(is_cal);
      if (w.label < 0) continue;
      AddWindow(w, is_cal ? &result.calibration : &result.samples);
      if (!is_cal) fit_episode.push_back(w.episode);
    }
    (is_cal ? cal_rec : fit_rec).MergeRecorded(outputs[i].scores, outputs[i].class_scores);
    result.episodes_collided += e.collided;
  }
  result.episodes_run = static_cast<int>(jobs.size());
  result.fit_episodes = fit * labels;
  result.calibration_episodes = cal * labels;
  if (result.samples.size() == 0) {
    throw InputError(scenario.file, 0, "recovery.deviation_steps",
                     "training produced no clean windows (episodes shorter than the deviation "
                     "lag, or segments shorter than it: see training.dwell)");
  }
  if (const int c = ControllerWithoutSamples(result.samples); c >= 0) {
    throw InputError(scenario.file, 0, "training.episodes",
                     "no clean fit window under controller '" + result.controllers[c] + "' in " +
                         std::to_string(fit) +
                         " fit episodes per label: train on more episodes (--episodes)");
  }

  trees::TreeOptions tree = options.tree;
  if (scenario.training.balance_controllers && tree.controller_weights.empty()) {
    tree.controller_weights = BalancedControllerWeights(result.samples);
  }
  if (tree.class_weights.empty()) {
    result.nominal_weight =
        ChooseNominalWeight(result.samples, fit_episode, labels, tree,
                            scenario.recovery.false_alarm, &result.false_alarm_cv);
    tree.class_weights.assign(labels, 1.0);
    tree.class_weights[0] = result.nominal_weight;
  } else {
    result.nominal_weight = tree.class_weights[0];
  }
  result.tree = trees::DecisionTree::Fit(result.samples, tree);
  result.matched_eta_star =
      MatchedEtaStar(scenario, result.calibration, scenario.recovery.p_meet_given_good);
  FalseAlarmRate(result.tree, result.calibration, &result.calibration_nominal_windows,
                 &result.calibration_false_alarms);
  trees::KnnOptions knn;
  knn.neighbors = scenario.recovery.neighbors;
  knn.metric.weights = result.tree.metric_weights();
  const trees::KnnPerturbation perturbation(result.samples, knn);
  result.deltas = perturbation.deltas();
  std::vector<double> sorted = result.deltas;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  result.median_delta = sorted[sorted.size() / 2];
  trees::Metric metric;
  metric.weights = result.tree.metric_weights();
  trees::LabelRegions regions;
  regions.support_share = scenario.training.boundary_support_share;
  const trees::BoundaryDistanceQuery boundary(result.tree, metric, regions);
  result.plausible = PlausibleSetCalibration::Fit(
      result.windows, result.window_is_calibration, static_cast<int>(result.controllers.size()),
      labels, perturbation, boundary, sim::DeriveSeed(options.seed, 0xCA11B));

  for (int e = 0; e < 3; ++e) {
    reach::BoundsOptions b = bounds;
    b.estimator = static_cast<reach::Estimator>(e);
    result.bounds_by_estimator[e] = reach::DeviationBounds::Estimate(fit_rec, cal_rec, b);
  }
  result.bounds = result.bounds_by_estimator[static_cast<int>(options.bounds.estimator)];
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

namespace {

std::string SamplesCsv(const trees::SampleSet& s, const std::vector<double>* deltas) {
  std::ostringstream os;
  os << "dx,dy,dtheta,controller,failure" << (deltas ? ",delta" : "") << "\n";
  for (std::size_t i = 0; i < s.size(); ++i) {
    os << FormatDouble(s.x[i][0]) << ',' << FormatDouble(s.x[i][1]) << ','
       << FormatDouble(s.x[i][2]) << ',' << s.controller_names[s.controller[i]] << ','
       << s.label_names[s.label[i]];
    if (deltas) os << ',' << FormatDouble((*deltas)[i]);
    os << '\n';
  }
  return os.str();
}

// Every clean window of both splits with its context (the label is empty across an onset).
std::string WindowsCsv(const TrainingResult& r) {
  std::ostringstream os;
  os << "split,episode,t,controller,failure,dx,dy,dtheta,along,across,planned_turn,"
        "planned_distance\n";
  for (std::size_t i = 0; i < r.windows.size(); ++i) {
    const LabelledWindow& w = r.windows[i];
    const Evidence& e = w.evidence;
    os << (r.window_is_calibration[i] ? "calibration" : "fit") << ',' << w.episode << ','
       << FormatDouble(w.t) << ',' << r.controllers[e.controller] << ','
       << (w.label >= 0 ? r.labels[w.label] : "") << ',' << FormatDouble(e.alpha[0]) << ','
       << FormatDouble(e.alpha[1]) << ',' << FormatDouble(e.alpha[2]) << ','
       << FormatDouble(e.along) << ',' << FormatDouble(e.across) << ','
       << FormatDouble(e.planned_turn) << ',' << FormatDouble(e.planned_distance) << '\n';
  }
  return os.str();
}

}  // namespace

double MatchedEtaStar(const sim::Scenario& scenario, const trees::SampleSet& calibration,
                      double p_meet) {
  DTMR_THROW_UNLESS(p_meet > 0 && p_meet < 1, "p_meet must be in (0, 1), got " << p_meet);
  auto code_of = [](const std::vector<std::string>& names, const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  };
  double eta_star = 0;
  std::vector<double> etas;
  for (const auto& c : scenario.controllers) {
    const int controller = code_of(calibration.controller_names, c.name);
    const int label = code_of(calibration.label_names, c.model);
    if (controller < 0 || label < 0) continue;
    etas.clear();
    for (std::size_t i = 0; i < calibration.size(); ++i) {
      if (calibration.controller[i] != controller || calibration.label[i] != label) continue;
      etas.push_back(Eta(calibration.x[i]));
    }
    if (etas.empty()) continue;
    const auto k = static_cast<std::size_t>(std::ceil(p_meet * etas.size())) - 1;
    std::nth_element(etas.begin(), etas.begin() + k, etas.end());
    eta_star = std::max(eta_star, etas[k]);
  }
  return eta_star;
}

std::string ManifestJson(const sim::Scenario& scenario, const TrainingOptions& options,
                         const TrainingResult& result) {
  nlohmann::json m;
  m["format"] = "dtmr-model";
  m["version"] = 2;
  m["dtmr_version"] = Version();
  m["scenario"] = scenario.name;
  m["scenario_file"] = scenario.file;
  m["scenario_digest"] = scenario.digest;
  m["seed"] = options.seed;
  m["fit_episodes"] = result.fit_episodes;
  m["calibration_episodes"] = result.calibration_episodes;
  m["episodes_run"] = result.episodes_run;
  m["episodes_collided"] = result.episodes_collided;
  m["samples"] = result.samples.size();
  m["calibration_samples"] = result.calibration.size();
  m["controllers"] = result.controllers;
  m["failures"] = result.labels;
  m["deviation_steps"] = scenario.recovery.deviation_steps;
  m["neighbors"] = scenario.recovery.neighbors;
  m["median_delta"] = result.median_delta;
  m["matched_eta_star"] = result.matched_eta_star;
  m["stop_tube_centre"] = kStopTubeCentre;
  m["nominal_weight"] = result.nominal_weight;
  m["false_alarm_target"] = scenario.recovery.false_alarm;
  m["false_alarm_cv"] = result.false_alarm_cv;
  m["calibration_nominal_windows"] = result.calibration_nominal_windows;
  m["calibration_false_alarms"] = result.calibration_false_alarms;
  m["calibration_windows_of_the_rarest_label"] = result.plausible.MinimumLabelCount();
  const long needed = reach::MinimumCalibrationSize(scenario.recovery.plausible_alpha);
  m["calibration_cells_below_level"] = result.plausible.CellsBelow(needed);
  m["tree_leaves"] = result.tree.num_leaves();
  m["tree_depth"] = result.tree.depth();
  m["bounds_estimator"] = reach::ToString(result.bounds.estimator());
  m["bounds_alpha"] = result.bounds.alpha();
  m["bounds_frame"] = reach::ToString(result.bounds.frame());
  m["training_seconds"] = result.seconds;
  return m.dump(2) + "\n";
}

void WriteModel(const std::filesystem::path& dir, const sim::Scenario& scenario,
                const TrainingOptions& options, const TrainingResult& result) {
  EnsureDirectory(dir);
  WriteFileAtomically(dir / "samples.csv", SamplesCsv(result.samples, &result.deltas));
  WriteFileAtomically(dir / "calibration.csv", SamplesCsv(result.calibration, nullptr));
  WriteFileAtomically(dir / "windows.csv", WindowsCsv(result));
  WriteFileAtomically(dir / "tree.json", result.tree.ToJson().dump(1) + "\n");
  WriteFileAtomically(dir / "bounds.json", result.bounds.ToJson());
  WriteFileAtomically(dir / "calibration.json",
                      result.plausible.ToJson(result.controllers, result.labels));
  for (const auto& b : result.bounds_by_estimator) {
    WriteFileAtomically(dir / (std::string("bounds-") + reach::ToString(b.estimator()) + ".json"),
                        b.ToJson());
  }
  WriteFileAtomically(dir / "manifest.json", ManifestJson(scenario, options, result));
}

}  // namespace dtmr::recovery
