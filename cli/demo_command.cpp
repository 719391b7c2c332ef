// dtmr demo: the paper's studies end to end from fresh models (small episode counts), with a
// report.md and figures: trajectories of nominal, no correction, dt-only and full; decisions and
// confidences over time; the unknown failure between f2 and f5; the Jackal lab run and patrol.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/embedded_scenarios.hpp"
#include "cli/pipeline.hpp"
#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "sim/episode_io.hpp"

namespace dtmr::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "dtmr-demo";
  int episodes = 2;
  std::uint64_t seed = 1;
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
    std::cerr << "[demo] " << name << ": training\n";
    TrainModel(scenario, o, model_dir.string());
  }
  const auto model = recovery::Model::Load(model_dir, &scenario);
  const auto manifest = nlohmann::json::parse(ReadFileToString(model_dir / "manifest.json"));
  std::vector<sim::PlotPath> paths;
  for (auto& run : runs) {
    std::cerr << "[demo] " << name << ": " << run.label << "\n";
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
     << "/`).\n\n"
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

NamedRun Run(const std::string& label, const std::string& color, const std::string& dir,
             const std::string& failure, const std::string& policy,
             const std::string& uncertainty = "knn") {
  NamedRun r;
  r.label = label;
  r.color = color;
  r.dir = "runs/" + dir;
  r.spec.failure = failure;
  r.spec.policy = policy;
  r.spec.uncertainty = uncertainty;
  return r;
}

int RunDemo(const DemoArgs& args) {
  const fs::path out = args.out;
  EnsureDirectory(out);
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
                  {Run("nominal", green, "nominal", "nominal", "none"),
                   Run("no correction", red, "none_f4", "f4", "none"),
                   Run("dt-only", magenta, "dt_only_f4", "f4", "dt-only"),
                   Run("full (kNN)", blue, "full_knn_f4", "f4", "full", "knn"),
                   Run("full (boundary)", cyan, "full_boundary_f4", "f4", "full", "boundary")},
                  "The simulation study: from (0, 0) to (25, 0) through a chicane, failure f4 "
                  "(wind pushing the robot towards the pillar) from t = 2 s.");
  report << Study(
      "paper_sim_unknown", kPaperSimYaml, out, args,
      {Run("no correction", red, "none_unknown", "unknown", "none"),
       Run("full (kNN)", blue, "full_knn_unknown", "unknown", "full", "knn"),
       Run("full (boundary)", cyan, "full_boundary_unknown", "unknown", "full", "boundary")},
      "The untrained failure: a 20% steering loss, between f2 (30%) and f5 (10%). "
      "No controller is tuned for it; the loop selects among the safe ones by their "
      "run-time deviations.",
      "paper_sim");
  report << Study("jackal_lab", kJackalLabYaml, out, args,
                  {Run("nominal", green, "nominal", "nominal", "none"),
                   Run("no correction", red, "none_s30", "s30", "none"),
                   Run("full (kNN)", blue, "full_knn_s30", "s30", "full", "knn")},
                  "The first hardware experiment: a Jackal from (-2.5, 0) to (2.5, 0) in the "
                  "lab, 30% steering loss from t = 1 s.");
  report << Study("jackal_ellipse", kJackalEllipseYaml, out, args,
                  {Run("nominal", green, "nominal", "nominal", "none"),
                   Run("no correction", red, "none_s30", "s30", "none"),
                   Run("full (kNN)", blue, "full_knn_s30", "s30", "full", "knn")},
                  "The second hardware experiment: an ellipse patrol around the lab's centre, "
                  "30% steering loss from t = 1 s.");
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
      ->check(CLI::Range(1, 1000));
  demo->add_option("--seed", a->seed, "Base seed of the training episodes")->capture_default_str();
  demo->callback([a, &context] { context.exit_code = RunDemo(*a); });
}

}  // namespace dtmr::cli
