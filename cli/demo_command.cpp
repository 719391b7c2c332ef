// dtmr demo: the paper's studies end to end from fresh models (small episode counts), with a
// report.md and figures: trajectories of nominal, no correction, dt-only and full; decisions and
// confidences over time; the unknown failure between f2 and f5; the Jackal lab run and patrol;
// a small campaign with its rates figure.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/campaign_report.hpp"
#include "cli/commands.hpp"
#include "cli/embedded_scenarios.hpp"
#include "cli/options.hpp"
#include "cli/pipeline.hpp"
#include "cli/progress.hpp"
#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/json.hpp"
#include "recovery/loop_calibration.hpp"
#include "sim/episode_io.hpp"
#include "sim/random.hpp"

namespace dtmr::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "dtmr-demo";
  int episodes = 2;
  std::uint64_t seed = 1;
  int campaign_seeds = 10;  // per failure and policy; 0: no campaign
  // Loop episodes per scheme of one `dtmr calibrate` round after training; 0: the sets stay
  // calibrated on the training schedule's windows alone.
  int calibrate_episodes = 0;
};

struct NamedRun {
  std::string label, color, dir;
  RunSpec spec;
  sim::EpisodeResult result;
  bool has_decisions = false;
};

std::string Outcome(const sim::EpisodeResult& r) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(2);
  if (r.collided) {
    os << "collided at t = " << r.collision_time << " s";
  } else if (r.reached_goal) {
    os << "reached the goal at t = " << r.time_to_goal << " s";
  } else {
    os << "did not finish in " << r.end_time << " s";
  }
  return os.str();
}

// One `dtmr calibrate` round: the plausible sets calibrated on the loop's own windows as well.
void CalibrateOnTheLoop(const sim::Scenario& scenario, const fs::path& model_dir,
                        const DemoArgs& args) {
  if (!Progress::quiet()) std::cerr << "[demo] " << scenario.name << ": calibrating\n";
  const auto model = recovery::Model::Load(model_dir, &scenario);
  recovery::LoopCalibrationOptions o;
  o.episodes = args.calibrate_episodes;
  const auto summaries = recovery::RunLoopCalibration(scenario, *model, o);
  recovery::PlausibleSetCalibration calibration = model->plausible();
  for (const auto& s : summaries) calibration.AddLoopRound(s.scheme, s.scores);
  WriteFileAtomically(
      model_dir / "calibration.json",
      calibration.ToJson(model->tree().controller_names(), model->tree().label_names()));
}

// Trains a model for one scenario and runs the given policies; writes figures and returns the
// report section.
std::string Study(const std::string& name, const std::string& yaml, const fs::path& out,
                  const DemoArgs& args, std::vector<NamedRun> runs, const std::string& intro,
                  const std::string& reuse_model = "") {
  const fs::path dir = out / name;
  EnsureDirectory(dir);
  WriteFileAtomically(dir / (name + ".yaml"), yaml);
  const sim::Scenario scenario = sim::ParseScenario(yaml, (dir / (name + ".yaml")).string());
  recovery::TrainingOptions o;
  o.episodes = args.episodes;
  o.seed = args.seed;
  o.tree.max_depth = 12;
  o.tree.min_samples_leaf = 5;
  const fs::path model_dir = reuse_model.empty() ? dir / "model" : out / reuse_model / "model";
  if (reuse_model.empty()) {
    if (!Progress::quiet()) std::cerr << "[demo] " << name << ": training\n";
    TrainModel(scenario, o, model_dir.string());
    if (args.calibrate_episodes > 0) CalibrateOnTheLoop(scenario, model_dir, args);
  }
  const auto model = recovery::Model::Load(model_dir, &scenario);
  const auto manifest = ReadJsonFile(model_dir / "manifest.json");
  std::vector<sim::PlotPath> paths;
  for (auto& run : runs) {
    if (!Progress::quiet()) std::cerr << "[demo] " << name << ": " << run.label << "\n";
    const auto outcome = RunPolicy(scenario, model.get(), run.spec, nullptr);
    run.result = outcome.episode;
    run.has_decisions = outcome.loop != nullptr;
    WriteRun(dir / run.dir, scenario, model.get(), outcome, scenario.name + ": " + run.label);
    paths.push_back(sim::ToPlotPath(run.result, run.label, run.color));
  }
  WriteFileAtomically(dir / "trajectories.svg",
                      sim::PlotScenario(scenario, paths, scenario.name + ": trajectories"));
  std::ostringstream md;
  md << "## " << name << "\n\n"
     << intro << "\n\n"
     << "Model: " << manifest["episodes_run"] << " training episodes (" << args.episodes
     << " per controller-failure pair), " << manifest["samples"] << " samples, a tree of "
     << manifest["tree_leaves"] << " leaves (`" << fs::relative(model_dir, out).string()
     << "/`); plausible sets calibrated on "
     << (args.calibrate_episodes > 0
             ? "the recovery loop's own windows as well (" +
                   std::to_string(args.calibrate_episodes) +
                   " episodes per scheme, `dtmr calibrate`)"
             : std::string("the training schedule's windows alone (`--calibrate-episodes`)"))
     << ".\n\n"
     << "![trajectories](" << name << "/trajectories.svg)\n\n"
     << "| run | failure | outcome | min clearance [m] | mean tracking error [m] | fail-safe steps "
        "|\n"
     << "|---|---|---|---|---|---|\n";
  for (const auto& run : runs) {
    md << "| " << run.label << " | " << run.spec.failure << " | " << Outcome(run.result) << " | "
       << FormatDouble(std::round(run.result.min_clearance * 1000) / 1000) << " | "
       << FormatDouble(std::round(run.result.mean_tracking_error * 1000) / 1000) << " | "
       << run.result.fail_safe_steps << " |\n";
  }
  md << "\n";
  for (const auto& run : runs) {
    if (!run.has_decisions) continue;
    md << "**" << run.label << "** — decisions over time (blue: detection P(t); cyan: plausible "
       << "set; red: chosen controller, on the row of the failure it is tuned for) and controller "
       << "confidences (`" << name << "/" << run.dir << "/decisions.csv` has every period):\n\n"
       << "![decisions](" << name << "/" << run.dir << "/decisions.svg)\n"
       << "![confidence](" << name << "/" << run.dir << "/confidence.svg)\n\n";
  }
  return md.str();
}

// A small campaign on the paper_sim study's model: the designed failure and the untrained one,
// every policy on the same seeds as `dtmr campaign --seeds K` (base seed 1000), with the rates
// figure (cli/campaign_report.hpp).
std::string CampaignStudy(const fs::path& out, const DemoArgs& args) {
  const fs::path study = out / "paper_sim";
  const sim::Scenario scenario =
      sim::ParseScenario(kPaperSimYaml, (study / "paper_sim.yaml").string());
  const auto model = recovery::Model::Load(study / "model", &scenario);
  CampaignReportInput in;
  in.scenario_name = scenario.name;
  in.seeds = args.campaign_seeds;
  in.onset = scenario.failure_onset;
  in.safety_check = recovery::ToString(scenario.recovery.safety_check);
  for (const char* failure : {"f1", "unknown"}) {
    for (const auto policy : recovery::kAllPolicies) {
      if (!Progress::quiet()) {
        std::cerr << "[demo] campaign: " << failure << ", " << recovery::ToString(policy) << "\n";
      }
      CampaignCell cell{failure, recovery::ToString(policy), {}};
      for (int k = 0; k < args.campaign_seeds; ++k) {
        RunSpec spec;
        spec.failure = failure;
        spec.policy = policy;
        spec.seed = sim::DeriveSeed(1000, k);
        sim::EpisodeResult r = RunPolicy(scenario, model.get(), spec, nullptr).episode;
        r.steps.clear();  // the report needs the outcome only
        r.fine_path.clear();
        cell.episodes.push_back(std::move(r));
      }
      in.cells.push_back(std::move(cell));
    }
  }
  const CampaignReport report = MakeCampaignReport(in);
  const fs::path dir = out / "campaign";
  EnsureDirectory(dir);
  WriteCampaignReport(dir, report);
  // The report's table without its title.
  const std::string table = report.md.substr(report.md.find("\n\n") + 2);
  return "## campaign\n\nThe paper_sim study's model under the designed failure and the untrained "
         "one (`dtmr campaign` runs the same with more seeds; benchmarks/RESULTS.md has 200 with "
         "the shipped training). " +
         table + "\n![campaign](campaign/campaign.svg)\n\n";
}

NamedRun Run(const std::string& label, const std::string& color, const std::string& dir,
             const std::string& failure, recovery::PolicyKind policy) {
  NamedRun r;
  r.label = label;
  r.color = color;
  r.dir = "runs/" + dir;
  r.spec.failure = failure;
  r.spec.policy = policy;
  return r;
}

int RunDemo(const DemoArgs& args) {
  const fs::path out = args.out;
  CheckOutputDirectory(out);
  EnsureDirectory(out);
  using recovery::PolicyKind;
  const PolicyKind none = PolicyKind::kNone, dt_only = PolicyKind::kDtOnly,
                   full_knn = PolicyKind::kFullKnn, full_boundary = PolicyKind::kFullBoundary;
  std::ostringstream report;
  report << "# dtmr demo\n\n"
         << "The studies of Peddi & Bezzo reproduced in simulation from fresh models trained with "
         << args.episodes << " episodes per controller-failure pair (seed " << args.seed
         << "). Policies: **none** (the nominal controller throughout), **dt-only** (the "
         << "controller of the tree's single detection; no uncertainty, no reachability, no "
         << "validation), **full** (plausible set by the kNN perturbation scheme or by the exact "
         << "boundary distance; exact reachable sets; Bayesian confidence).\n\n";
  const std::string green = "#2ca02c", red = "#d62728", magenta = "#e377c2", blue = "#1f77b4",
                    cyan = "#17becf";
  report << Study("paper_sim", kPaperSimYaml, out, args,
                  {Run("nominal", green, "nominal", "nominal", none),
                   Run("no correction", red, "none_f1", "f1", none),
                   Run("dt-only", magenta, "dt_only_f1", "f1", dt_only),
                   Run("full (kNN)", blue, "full_knn_f1", "f1", full_knn),
                   Run("full (boundary)", cyan, "full_boundary_f1", "f1", full_boundary)},
                  "The simulation study: from (0, 0) to (25, 0) through right-angle bends, the "
                  "designed failure f1 (a speed-dependent steering loss) from t = 2 s. "
                  "Uncorrected, the robot cannot turn at speed and runs wide out of the descent "
                  "into the ledge; the controller of an early wrong detection (f5) runs wide "
                  "later; c1, which brakes before each bend, is safe for every steering failure "
                  "(scenarios/paper_sim.yaml says which obstacle does what).");
  report << Study("paper_sim_unknown", kPaperSimYaml, out, args,
                  {Run("no correction", red, "none_unknown", "unknown", none),
                   Run("full (kNN)", blue, "full_knn_unknown", "unknown", full_knn),
                   Run("full (boundary)", cyan, "full_boundary_unknown", "unknown", full_boundary)},
                  "The untrained failure: a 20% steering loss, between f2 (30%) and f5 (10%). "
                  "No controller is tuned for it; the loop selects among the safe ones by their "
                  "run-time deviations.",
                  "paper_sim");
  report << Study("jackal_lab", kJackalLabYaml, out, args,
                  {Run("nominal", green, "nominal", "nominal", none),
                   Run("no correction", red, "none_s30", "s30", none),
                   Run("full (kNN)", blue, "full_knn_s30", "s30", full_knn)},
                  "The first hardware experiment: a Jackal from (-2.5, 0) to (2.5, 0) in the "
                  "lab, 30% steering loss from t = 1 s.");
  report << Study("jackal_ellipse", kJackalEllipseYaml, out, args,
                  {Run("nominal", green, "nominal", "nominal", none),
                   Run("no correction", red, "none_s30", "s30", none),
                   Run("full (kNN)", blue, "full_knn_s30", "s30", full_knn)},
                  "The second hardware experiment: an ellipse patrol around the lab's centre, "
                  "30% steering loss from t = 1 s.");
  if (args.campaign_seeds > 0) report << CampaignStudy(out, args);
  WriteFileAtomically(out / "report.md", report.str());
  std::cout << "wrote " << (out / "report.md").string() << " with its figures and runs\n";
  return 0;
}

}  // namespace

void AddDemoCommand(CLI::App& app, Context& context) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* demo =
      app.add_subcommand("demo", "The paper's case studies end to end, with report.md");
  demo->add_option("--out", a->out, "Output directory")->capture_default_str();
  demo->add_option("--episodes", a->episodes, "Training episodes per controller-failure pair")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  demo->add_option("--seed", a->seed, "Base seed of the training episodes")
      ->capture_default_str()
      ->check(Seed());
  demo->add_option("--campaign-seeds", a->campaign_seeds,
                   "Seeds per failure and policy of the paper_sim campaign (0: none)")
      ->capture_default_str()
      ->check(IntegerIn(0, 10000));
  demo->add_option("--calibrate-episodes", a->calibrate_episodes,
                   "Loop episodes per scheme of one dtmr calibrate round after training (0: none)")
      ->capture_default_str()
      ->check(IntegerIn(0, 100000));
  demo->callback([a, &context] { context.exit_code = RunDemo(*a); });
}

}  // namespace dtmr::cli
