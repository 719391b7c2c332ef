// dtmr audit: the assumptions of the safe verdicts, measured on fresh episodes
// (recovery/audit.hpp). Exit 0 when every stated level holds within its interval, 1 when one is
// exceeded beyond it, 2 for bad input.
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "recovery/audit.hpp"
#include "recovery/model.hpp"

namespace dtmr::cli {
namespace {

namespace fs = std::filesystem;

struct AuditArgs {
  std::string scenario, model, out, policy = "full", uncertainty = "knn";
  recovery::AuditOptions options;
};

int RunAuditCommand(AuditArgs a) {
  std::string why;
  if (a.options.episodes < 1) {
    throw InputError("command line", 0, "--episodes",
                     "must be >= 1, got " + std::to_string(a.options.episodes));
  }
  if (a.options.plausible_alpha != 0 &&
      !(a.options.plausible_alpha > 0 && a.options.plausible_alpha < 1)) {
    throw InputError("command line", 0, "--plausible-alpha",
                     "must be in (0, 1), got " + FormatDouble(a.options.plausible_alpha));
  }
  if (a.policy == "full") {
    a.options.mode = recovery::Mode::kFull;
  } else if (a.policy == "dt-only") {
    a.options.mode = recovery::Mode::kDtOnly;
  } else {
    throw InputError("command line", 0, "--policy",
                     "expected full or dt-only, got '" + a.policy + "'");
  }
  if (a.uncertainty == "knn") {
    a.options.uncertainty = recovery::Uncertainty::kKnn;
  } else if (a.uncertainty == "boundary") {
    a.options.uncertainty = recovery::Uncertainty::kBoundary;
  } else {
    throw InputError("command line", 0, "--uncertainty",
                     "expected knn or boundary, got '" + a.uncertainty + "'");
  }
  const sim::Scenario scenario = sim::LoadScenario(a.scenario);
  const auto model = recovery::Model::Load(a.model, &scenario);
  for (const char* name : {"max", "conformal", "joint-conformal"}) {
    const fs::path p = fs::path(a.model) / (std::string("bounds-") + name + ".json");
    if (fs::exists(p)) a.options.tubes.emplace(name, reach::DeviationBounds::Load(p.string()));
  }
  if (a.options.tubes.empty()) {
    a.options.tubes.emplace("bounds.json", model->bounds());
  }
  EnsureDirectory(a.out);
  Progress progress("audit");
  a.options.progress = [&](int done, int total) {
    progress.Update(done, total, std::to_string(done) + "/" + std::to_string(total) + " episodes");
  };
  const recovery::AuditReport report = recovery::RunAudit(scenario, *model, a.options);
  progress.Done();
  const fs::path out(a.out);
  const std::string md = recovery::AuditMarkdown(scenario, report, a.options);
  WriteFileAtomically(out / "audit.md", md);
  WriteFileAtomically(out / "audit.csv", recovery::AuditCsv(report));
  WriteFileAtomically(out / "audit-sets.csv", recovery::AuditSetsCsv(report));
  WriteFileAtomically(out / "audit-sets.svg",
                      recovery::AuditSetsSvg(report, scenario.name + ": plausible sets"));
  std::cout << md << "\nwrote " << a.out << "/{audit.md,audit.csv,audit-sets.csv,audit-sets.svg}\n";
  return report.exceeded.empty() ? 0 : 1;
}

}  // namespace

void AddAuditCommand(CLI::App& app, Context& context) {
  auto a = std::make_shared<AuditArgs>();
  CLI::App* audit = app.add_subcommand(
      "audit", "Measure the tubes, the plausible sets and the monitor on fresh episodes");
  audit->add_option("--scenario", a->scenario, "Scenario YAML")->required();
  audit->add_option("--model", a->model, "Model directory (from dtmr train)")->required();
  audit->add_option("--episodes", a->options.episodes, "Fresh episodes")->capture_default_str();
  audit->add_option("--seed", a->options.seed, "Base seed (a stream disjoint from training's)")
      ->capture_default_str();
  audit->add_option("--threads", a->options.threads, "Worker threads (default: all cores)");
  audit->add_option("--policy", a->policy, "full | dt-only")->capture_default_str();
  audit->add_option("--uncertainty", a->uncertainty, "knn | boundary")->capture_default_str();
  audit->add_option("--plausible-alpha", a->options.plausible_alpha,
                    "Miscoverage of the plausible sets (default: the scenario's)");
  audit->add_option("--out", a->out, "Output directory")->required();
  audit->callback([a, &context] { context.exit_code = RunAuditCommand(*a); });
}

}  // namespace dtmr::cli
