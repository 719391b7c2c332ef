// dtmr train, run, explain, campaign: the monitor-and-recover pipeline.
#include <bit>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/campaign_report.hpp"
#include "cli/commands.hpp"
#include "cli/job_options.hpp"
#include "cli/options.hpp"
#include "cli/pipeline.hpp"
#include "cli/progress.hpp"
#include "common/angle.hpp"
#include "common/atomic_file.hpp"
#include "common/byte_stream.hpp"
#include "common/csv.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/job_runner.hpp"
#include "common/statistics.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/run_io.hpp"
#include "recovery/training.hpp"
#include "sim/controller_factory.hpp"
#include "sim/episode_io.hpp"
#include "sim/random.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::cli {

namespace fs = std::filesystem;

recovery::TrainingResult TrainModel(const sim::Scenario& scenario,
                                    recovery::TrainingOptions options, const std::string& out) {
  JobProgress progress("train", "episodes");
  options.progress = [&](int done, int total) { progress.Update(done, total); };
  auto result = recovery::Train(scenario, options);
  progress.Done();
  recovery::WriteModel(out, scenario, options, result);
  RemoveJobRecord(options.record);
  return result;
}

void CheckRunSpec(const sim::Scenario& scenario, const recovery::Model* model,
                  const RunSpec& spec) {
  scenario.ModelOf(spec.failure);  // names the known failures if it is not one
  CheckOnset(scenario, spec.onset);
  if (spec.policy == recovery::PolicyKind::kNone) return;
  if (!model) {
    throw InputError("command line", 0, "--model",
                     std::string("required for --policy ") + recovery::ToString(spec.policy));
  }
  for (const auto& f : spec.add_failures) {
    if (model->LabelCode(f) < 0) {
      std::string known;
      for (const auto& l : model->tree().label_names()) known += (known.empty() ? "" : ", ") + l;
      throw InputError("command line", 0, "--add-failure",
                       "the model has no failure '" + f + "' (known: " + known + ")");
    }
  }
}

RunOutcome RunPolicy(const sim::Scenario& scenario, const recovery::Model* model,
                     const RunSpec& spec, const std::function<void(double)>& on_step) {
  CheckRunSpec(scenario, model, spec);
  sim::EpisodeOptions o;
  o.failure = spec.failure;
  o.seed = spec.seed;
  o.onset = spec.onset >= 0 ? spec.onset : scenario.failure_onset;
  o.on_step = on_step;
  RunOutcome out;
  if (spec.policy == recovery::PolicyKind::kNone) {
    auto c = sim::MakeController(scenario, scenario.nominal_controller);
    sim::FixedControllerPolicy policy(*c, scenario.reference, "none");
    out.episode = sim::RunEpisode(scenario, policy, o);
    return out;
  }
  recovery::RecoveryOptions ro;
  ro.mode = recovery::ModeOf(spec.policy);
  ro.uncertainty = recovery::UncertaintyOf(spec.policy);
  ro.trust_detection = spec.trust_detection;
  ro.add_failures = spec.add_failures;
  ro.plausible_alpha = spec.plausible_alpha;
  ro.safety_check = spec.safety_check;
  ro.solve_threads = spec.solve_threads;
  out.loop = std::make_unique<recovery::RecoveryLoop>(scenario, *model, ro);
  out.episode = sim::RunEpisode(scenario, *out.loop, o);
  return out;
}

void WriteRun(const fs::path& dir, const sim::Scenario& scenario, const recovery::Model* model,
              const RunOutcome& run, const std::string& title, bool plans) {
  sim::WriteEpisode(dir, scenario, run.episode, title, {plans});
  if (run.loop)
    recovery::WriteDecisions(dir, scenario, *run.loop, model->tree().label_names(), title);
}

namespace {

struct TrainArgs {
  std::string scenario, out, bounds = "joint-conformal", frame = "axes";
  int episodes = 0, calibration_episodes = 0, threads = 0, max_depth = 12, min_leaf = 5;
  double alpha = 0.05;
  std::uint64_t seed = 1;
  bool resume = false;
};

int RunTrain(const TrainArgs& a) {
  // Everything is checked before the first episode runs.
  CheckOutputDirectory(a.out);
  const std::string text = ReadFileToString(a.scenario);
  const sim::Scenario scenario = sim::ParseScenario(text, a.scenario);
  recovery::TrainingOptions o;
  o.episodes = a.episodes;
  o.calibration_episodes = a.calibration_episodes;
  o.seed = a.seed;
  o.threads = a.threads;
  o.record.dir = a.out;
  o.record.resume = a.resume;
  o.bounds.estimator = ParseEstimator(a.bounds, "--bounds");
  o.bounds.frame = ParseFrame(a.frame, "--frame");
  o.bounds.alpha = a.alpha;
  std::string why;
  if (!o.bounds.IsValid(&why)) throw InputError("command line", 0, "--alpha", why);
  o.tree.max_depth = a.max_depth;
  o.tree.min_samples_leaf = a.min_leaf;
  if (!o.tree.IsValid(&why)) throw InputError("command line", 0, "tree options", why);
  if (const auto s = recovery::FindCalibrationShortfall(scenario, o)) {
    if (s->in_scenario) throw InputError(scenario.file, 0, s->key, s->why);
    throw InputError("command line", 0,
                     s->key == "bounds.alpha" ? "--alpha" : "--calibration-episodes", s->why);
  }
  const auto r = TrainModel(scenario, o, a.out);
  std::cout << "trained on " << r.episodes_run << " episodes (" << r.episodes_collided
            << " collided), " << r.samples.size() << " samples; tree: " << r.tree.num_leaves()
            << " leaves, depth " << r.tree.depth() << "; nominal weight " << r.nominal_weight
            << ", false alarms on the calibration windows "
            << FormatDouble(static_cast<double>(r.calibration_false_alarms) /
                            std::max<long>(1, r.calibration_nominal_windows))
            << "; matched eta* " << FormatDouble(r.matched_eta_star) << "; " << r.seconds
            << " s; wrote " << a.out << "\n";
  return 0;
}

struct RunArgs {
  std::string scenario, model, out;
  std::string policy, uncertainty = "knn";  // as given; spec.policy is parsed from them
  std::string safety_check;  // as given (empty: the scenario's); spec.safety_check from it
  RunSpec spec;
};

int RunRun(const RunArgs& a) {
  CheckOutputDirectory(a.out);
  const sim::Scenario scenario = sim::LoadScenario(a.scenario);
  std::unique_ptr<recovery::Model> model;
  // A model given is checked even when the policy does not use it.
  if (!a.model.empty()) model = recovery::Model::Load(a.model, &scenario);
  CheckRunSpec(scenario, model.get(), a.spec);
  Progress progress("run");
  const auto run = RunPolicy(scenario, model.get(), a.spec, [&](double t) {
    progress.Update(t, scenario.duration, "t = " + FormatDouble(t) + " s");
  });
  progress.Done();
  const std::string policy = recovery::ToString(a.spec.policy);
  WriteRun(a.out, scenario, model.get(), run,
           scenario.name + ": " + policy + " under " + a.spec.failure, a.spec.plans);
  const auto& r = run.episode;
  std::cout << policy << " under " << a.spec.failure << ": "
            << (r.collided       ? "collided"
                : r.reached_goal ? "reached the goal"
                                 : "did not reach the goal")
            << (r.reached_goal ? " at t = " + FormatDouble(r.time_to_goal) + " s" : "")
            << ", min clearance " << r.min_clearance << " m, fail-safe steps " << r.fail_safe_steps
            << "; wrote " << a.out << "\n";
  return 0;
}

struct ExplainArgs {
  std::string model, controller, obs;
  bool json = false;
};

int RunExplain(const ExplainArgs& a) {
  std::array<double, 3> x{};
  std::istringstream is(a.obs);
  std::string cell;
  int n = 0;
  while (std::getline(is, cell, ',')) {
    if (n >= 3 || !ParseFiniteDouble(cell, &x[n])) {
      throw InputError("command line", 0, "--obs",
                       "expected DX,DY,DTHETA (three finite numbers), got '" + a.obs + "'");
    }
    ++n;
  }
  if (n != 3)
    throw InputError("command line", 0, "--obs", "expected DX,DY,DTHETA, got '" + a.obs + "'");
  x[2] = WrapAngle(x[2]);
  const auto model = recovery::Model::Load(a.model, nullptr);
  const int code = model->ControllerCode(a.controller);
  if (code < 0) {
    std::string known;
    for (const auto& c : model->tree().controller_names()) known += (known.empty() ? "" : ", ") + c;
    throw InputError("command line", 0, "--controller",
                     "the model has no controller '" + a.controller + "' (known: " + known + ")");
  }
  const auto& tree = model->tree();
  const auto& labels = tree.label_names();
  const int label = tree.Predict(x.data(), code);
  const std::string explanation = tree.ExplanationText(tree.Explain(x.data(), code));
  trees::KnnResult knn;
  model->knn().Query(x.data(), code, &knn);
  trees::BoundaryResult margin;
  model->boundary().Query(x.data(), code, &margin);
  const std::uint64_t within = model->boundary().LabelsWithin(margin, model->median_delta());
  auto names = [&](std::uint64_t mask) {
    std::vector<std::string> out;
    for (; mask; mask &= mask - 1) out.push_back(labels[std::countr_zero(mask)]);
    return out;
  };
  nlohmann::json j;
  j["controller"] = a.controller;
  j["obs"] = {x[0], x[1], x[2]};
  j["detection"] = labels[label];
  j["explanation"] = explanation;
  j["knn"] = {{"delta", knn.delta},
              {"radius", knn.radius},
              {"plausible", names(knn.plausible | (std::uint64_t{1} << label))}};
  j["boundary"] = {{"radius", model->median_delta()}, {"plausible", names(within)}};
  nlohmann::json margins = nlohmann::json::object();
  for (std::size_t l = 0; l < labels.size(); ++l) {
    if (static_cast<int>(l) == label) continue;
    margins[labels[l]] = std::isfinite(margin.label_distance[l])
                             ? nlohmann::json(margin.label_distance[l])
                             : nlohmann::json(nullptr);
  }
  j["margins"] = margins;
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "detection: " << labels[label] << "\nexplanation: " << explanation
            << "\nplausible (knn, delta* = " << knn.delta << "): ";
  for (const auto& s : j["knn"]["plausible"]) std::cout << s.get<std::string>() << " ";
  std::cout << "\nplausible (boundary, r = " << model->median_delta() << "): ";
  for (const auto& s : j["boundary"]["plausible"]) std::cout << s.get<std::string>() << " ";
  std::cout << "\nmargin to each other failure (tree metric):\n";
  for (auto it = margins.begin(); it != margins.end(); ++it) {
    std::cout << "  " << it.key() << ": "
              << (it->is_null() ? std::string("none (no region)") : FormatDouble(it->get<double>()))
              << "\n";
  }
  return 0;
}

struct CampaignArgs {
  std::string scenario, model, out;
  int seeds = 10, threads = 0;
  bool resume = false;
  std::uint64_t seed = 1000;
  std::vector<std::string> failures, policies{"none", "dt-only", "full-knn", "full-boundary"};
  std::string safety_check;  // as given (empty: the scenario's)
};

// What runs.csv and the tables take of an episode, as a campaign job's result (bit for bit).
std::string EncodeCampaignEpisode(const sim::EpisodeResult& r) {
  ByteWriter w;
  w.U64(r.seed);
  w.Bool(r.collided);
  w.Bool(r.reached_goal);
  w.F64(r.time_to_goal);
  w.F64(r.min_clearance);
  w.F64(r.mean_tracking_error);
  w.I64(r.fail_safe_steps);
  w.Bool(r.ended_stuck);
  w.F64(r.mean_path_error);
  w.F64s(r.lap_path_errors);
  return w.Take();
}

sim::EpisodeResult DecodeCampaignEpisode(const std::string& bytes, const std::string& source) {
  ByteReader in(bytes, source);
  sim::EpisodeResult r;
  r.seed = in.U64();
  r.collided = in.Bool();
  r.reached_goal = in.Bool();
  r.time_to_goal = in.F64();
  r.min_clearance = in.F64();
  r.mean_tracking_error = in.F64();
  r.fail_safe_steps = in.Int();
  r.ended_stuck = in.Bool();
  r.mean_path_error = in.F64();
  r.lap_path_errors = in.F64s();
  in.End();
  return r;
}

// What the campaign's episodes depend on: a record made with anything else is refused.
std::string CampaignRunId(const sim::Scenario& scenario, const CampaignArgs& a,
                          const std::vector<std::string>& failures,
                          const std::vector<recovery::PolicyKind>& policies) {
  // "episode record 2": the layout of EncodeCampaignEpisode (stuck and path errors added).
  std::string id = "campaign episode record 2 scenario " + scenario.digest + " model " +
                   ModelDigest(a.model) + " seed " + std::to_string(a.seed) + " seeds " +
                   std::to_string(a.seeds) + " failures";
  for (const auto& f : failures) id += " " + f;
  id += " policies";
  for (const auto p : policies) id += std::string(" ") + recovery::ToString(p);
  return id + " safety check " + (a.safety_check.empty() ? "scenario" : a.safety_check);
}

}  // namespace

int RunCampaign(const CampaignArgs& a) {
  if (a.seeds < 1) {
    throw InputError("command line", 0, "--seeds", "must be >= 1, got " + std::to_string(a.seeds));
  }
  CheckOutputDirectory(a.out);
  const std::optional<recovery::SafetyCheck> safety_check = ParseSafetyCheckFlag(a.safety_check);
  std::vector<recovery::PolicyKind> policies;
  for (const auto& p : a.policies) {
    const auto parsed = recovery::ParsePolicy(p);
    if (!parsed) {
      throw InputError("command line", 0, "--policies",
                       "unknown policy '" + p + "' (" + recovery::PolicyNames() + ")");
    }
    policies.push_back(*parsed);
  }
  const sim::Scenario scenario = sim::LoadScenario(a.scenario);
  const auto model = recovery::Model::Load(a.model, &scenario);
  std::vector<std::string> failures = a.failures;
  if (failures.empty()) {
    for (const auto& f : scenario.failures) failures.push_back(f.name);
  }
  for (const auto& f : failures) scenario.ModelOf(f);
  struct Cell {
    std::string failure;
    recovery::PolicyKind policy;
    int seed_index;
  };
  std::vector<Cell> cells;
  for (const auto& f : failures) {
    for (const auto p : policies) {
      for (int s = 0; s < a.seeds; ++s) cells.push_back({f, p, s});
    }
  }
  JobListOptions jobs = MakeJobListOptions("campaign", a.out, a.threads, a.resume,
                                           CampaignRunId(scenario, a, failures, policies));
  jobs.describe = [&](std::size_t i) {
    return "failure " + cells[i].failure + ", policy " + recovery::ToString(cells[i].policy) +
           ", seed index " + std::to_string(cells[i].seed_index);
  };
  JobProgress progress("campaign", "episodes");
  jobs.progress = [&](std::size_t done, std::size_t total) { progress.Update(done, total); };
  const std::vector<std::string> encoded = RunJobList(
      cells.size(),
      [&](std::size_t i) {
        RunSpec spec;
        spec.failure = cells[i].failure;
        spec.policy = cells[i].policy;
        spec.seed = sim::DeriveSeed(a.seed, cells[i].seed_index);  // same seeds for every policy
        spec.safety_check = safety_check;
        return EncodeCampaignEpisode(RunPolicy(scenario, model.get(), spec, nullptr).episode);
      },
      jobs);
  progress.Done();
  CampaignReportInput report_input;
  report_input.scenario_name = scenario.name;
  report_input.patrol = !scenario.goal;
  report_input.seeds = a.seeds;
  report_input.onset = scenario.failure_onset;
  report_input.safety_check =
      recovery::ToString(safety_check.value_or(scenario.recovery.safety_check));
  for (std::size_t i = 0; i < encoded.size(); ++i) {
    // Cells are failure-major, policy, then seed: a new cell starts at seed index 0.
    if (cells[i].seed_index == 0) {
      report_input.cells.push_back({cells[i].failure, recovery::ToString(cells[i].policy), {}});
    }
    report_input.cells.back().episodes.push_back(
        DecodeCampaignEpisode(encoded[i], "campaign job " + std::to_string(i)));
  }
  const CampaignReport report = MakeCampaignReport(report_input);
  EnsureDirectory(a.out);
  WriteCampaignReport(a.out, report);
  RemoveJobRecord(jobs.record);
  std::cout << report.md << "\nwrote " << a.out
            << "/{campaign.csv,campaign.md,runs.csv,campaign.svg}\n";
  return 0;
}

void AddRecoveryCommands(CLI::App& app, Context& context) {
  auto t = std::make_shared<TrainArgs>();
  CLI::App* train = app.add_subcommand("train",
                                       "Train the monitor: episodes of every controller on every "
                                       "failure, the tree, delta and sigma");
  train->add_option("--scenario", t->scenario, "Scenario YAML")->required();
  train->add_option("--out", t->out, "Model directory")->required();
  train
      ->add_option("--episodes", t->episodes,
                   "Fit episodes per failure label (default: the scenario's training.episodes)")
      ->check(IntegerIn(1, 1000000));
  train
      ->add_option("--calibration-episodes", t->calibration_episodes,
                   "Calibration episodes per failure label (default: the scenario's "
                   "training.calibration_episodes)")
      ->check(IntegerIn(1, 1000000));
  train->add_option("--seed", t->seed, "Base seed")->check(Seed());
  train->add_option("--threads", t->threads, "Worker threads (default: all cores)")
      ->check(IntegerIn(0, kMaxThreads));
  train
      ->add_option("--bounds", t->bounds,
                   "Deviation-tube estimator written to bounds.json: max, conformal (per step) "
                   "or joint-conformal (whole plans); all three are written as bounds-*.json")
      ->capture_default_str()
      ->check(EstimatorName());
  train->add_option("--alpha", t->alpha, "Tube miscoverage of the conformal estimators")
      ->capture_default_str()
      ->check(NumberIn(0, 1, true, true));
  train->add_option("--frame", t->frame, "Tube frame: axes or plan-chord")
      ->capture_default_str()
      ->check(FrameName());
  train->add_option("--max-depth", t->max_depth, "Tree depth limit (-1: none)")
      ->capture_default_str()
      ->check(IntegerIn(-1, 10000));
  train->add_option("--min-samples-leaf", t->min_leaf, "Tree leaf size")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000000));
  AddResumeFlag(train, &t->resume);
  train->callback([t, &context] { context.exit_code = RunTrain(*t); });

  auto r = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "One episode under a failure with a recovery policy");
  run->add_option("--scenario", r->scenario, "Scenario YAML")->required();
  run->add_option("--model", r->model,
                  "Model directory (from dtmr train); not needed for --policy none");
  run->add_option("--failure", r->spec.failure, "Failure to inject")->required();
  run->add_option("--policy", r->policy, "none | dt-only | full (also full-knn, full-boundary)")
      ->required()
      ->check(PolicyName(true));
  run->add_option("--uncertainty", r->uncertainty, "knn | boundary (for --policy full)")
      ->capture_default_str()
      ->check(UncertaintyName());
  run->add_option("--seed", r->spec.seed, "Episode seed")->check(Seed());
  run->add_option("--onset", r->spec.onset, "Failure onset [s] (default: the scenario's)")
      ->check(NumberIn(0, 1e9));
  run->add_flag("--trust-detection", r->spec.trust_detection,
                "Operator: the plausible set is the tree's label alone");
  run->add_option("--add-failure", r->spec.add_failures,
                  "Operator: a failure that is always plausible (repeatable)");
  run->add_option("--plausible-alpha", r->spec.plausible_alpha,
                  "Miscoverage of the plausible sets, in (0, 1) (default: the scenario's "
                  "recovery.plausible_alpha)")
      ->check(NumberIn(0, 1, true, true));
  AddSafetyCheckOption(run, &r->safety_check);
  run->add_flag("--plans", r->spec.plans, "Also write plans.csv: every period's plan x_p(0..N)");
  run->add_option("--solve-threads", r->spec.solve_threads,
                  "Threads that solve a period's candidate MPCs at once (0: one per hardware "
                  "thread); the plans are the same for every count")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  run->add_option("--out", r->out, "Run directory")->required();
  run->callback([r, &context] {
    r->spec.policy = RunPolicyOf(r->policy, r->uncertainty);
    r->spec.safety_check = ParseSafetyCheckFlag(r->safety_check);
    if (r->spec.policy != recovery::PolicyKind::kNone && r->model.empty()) {
      throw InputError("command line", 0, "--model",
                       "required for --policy " + r->policy + " (see `dtmr run --help`)");
    }
    context.exit_code = RunRun(*r);
  });

  auto e = std::make_shared<ExplainArgs>();
  CLI::App* explain = app.add_subcommand(
      "explain", "Detection, explanation, plausible sets and margins for one observation");
  explain->add_option("--model", e->model, "Model directory")->required();
  explain->add_option("--controller", e->controller, "Controller deployed")->required();
  explain->add_option("--obs", e->obs, "DX,DY,DTHETA")->required()->allow_extra_args(false);
  explain->add_flag("--json", e->json, "JSON output");
  explain->callback([e, &context] { context.exit_code = RunExplain(*e); });

  auto c = std::make_shared<CampaignArgs>();
  CLI::App* campaign =
      app.add_subcommand("campaign", "Monte Carlo over seeds x failures x policies");
  campaign->add_option("--scenario", c->scenario, "Scenario YAML")->required();
  campaign->add_option("--model", c->model, "Model directory")->required();
  campaign->add_option("--seeds", c->seeds, "Seeds per failure and policy")
      ->capture_default_str()
      ->check(IntegerIn(1, 100000));
  campaign->add_option("--seed", c->seed, "Base seed")->check(Seed());
  campaign->add_option("--failures", c->failures, "Failures (default: all listed)");
  campaign->add_option("--policies", c->policies, "none dt-only full-knn full-boundary")
      ->capture_default_str()
      ->check(PolicyName(false));
  campaign->add_option("--threads", c->threads, "Worker threads (default: all cores)")
      ->check(IntegerIn(0, kMaxThreads));
  AddSafetyCheckOption(campaign, &c->safety_check);
  campaign->add_option("--out", c->out, "Output directory")->required();
  AddResumeFlag(campaign, &c->resume);
  campaign->callback([c, &context] { context.exit_code = RunCampaign(*c); });
}

}  // namespace dtmr::cli
