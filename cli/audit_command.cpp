// dtmr audit: the assumptions of the safe verdicts, measured on fresh episodes
// (recovery/audit.hpp). Exit 0 when every stated level holds within its interval, 1 when one is
// exceeded beyond it, 2 for bad input.
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/job_options.hpp"
#include "cli/options.hpp"
#include "cli/progress.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "recovery/audit.hpp"
#include "recovery/model.hpp"

namespace dtmr::cli {
namespace {

namespace fs = std::filesystem;

struct AuditArgs {
  std::string scenario, model, out, policy = "full", uncertainty = "knn";
  std::string safety_check;  // as given (empty: the scenario's)
  bool replay = false, resume = false;
  recovery::AuditOptions options;
};

int RunAuditCommand(AuditArgs a) {
  // The flags were range-checked while parsing; the output before any episode runs.
  CheckOutputDirectory(a.out);
  const recovery::PolicyKind policy = RunPolicyOf(a.policy, a.uncertainty);
  a.options.mode = recovery::ModeOf(policy);
  a.options.uncertainty = recovery::UncertaintyOf(policy);
  a.options.safety_check = ParseSafetyCheckFlag(a.safety_check);
  std::string why;
  if (!a.options.IsValid(&why)) throw InputError("command line", 0, "audit options", why);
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
  if (a.replay) a.options.replay_dir = (fs::path(a.out) / "replays").string();
  a.options.record.dir = a.out;
  a.options.record.resume = a.resume;
  a.options.record.run_id = "model " + ModelDigest(a.model);
  JobProgress progress("audit", "episodes");
  a.options.progress = [&](int done, int total) { progress.Update(done, total); };
  const recovery::AuditReport report = recovery::RunAudit(scenario, *model, a.options);
  progress.Done();
  const fs::path out(a.out);
  const std::string md = recovery::AuditMarkdown(scenario, report, a.options);
  WriteFileAtomically(out / "audit.md", md);
  WriteFileAtomically(out / "audit.csv", recovery::AuditCsv(report));
  WriteFileAtomically(out / "audit-sets.csv", recovery::AuditSetsCsv(report));
  WriteFileAtomically(out / "audit-episodes.csv", recovery::AuditEpisodesCsv(report));
  WriteFileAtomically(out / "audit-sets.svg",
                      recovery::AuditSetsSvg(report, scenario.name + ": plausible sets"));
  RemoveJobRecord(a.options.record);
  std::cout << md << "\nwrote " << a.out
            << "/{audit.md,audit.csv,audit-sets.csv,audit-sets.svg,audit-episodes.csv}"
            << (a.options.replay_dir.empty() ? ""
                                             : " and the replays of the episodes that did not "
                                               "reach the goal under " +
                                                   a.options.replay_dir)
            << "\n";
  return report.exceeded.empty() ? 0 : 1;
}

}  // namespace

void AddAuditCommand(CLI::App& app, Context& context) {
  auto a = std::make_shared<AuditArgs>();
  CLI::App* audit = app.add_subcommand(
      "audit", "Measure the tubes, the plausible sets and the monitor on fresh episodes");
  audit->add_option("--scenario", a->scenario, "Scenario YAML")->required();
  audit->add_option("--model", a->model, "Model directory (from dtmr train)")->required();
  audit->add_option("--episodes", a->options.episodes, "Fresh episodes")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000000));
  audit->add_option("--seed", a->options.seed, "Base seed (a stream disjoint from training's)")
      ->capture_default_str()
      ->check(Seed());
  audit->add_option("--threads", a->options.threads, "Worker threads (default: all cores)")
      ->check(IntegerIn(0, kMaxThreads));
  audit->add_option("--policy", a->policy, "dt-only | full (also full-knn, full-boundary)")
      ->capture_default_str()
      ->check(PolicyName(/*allow_full=*/true, /*allow_none=*/false));
  audit->add_option("--uncertainty", a->uncertainty, "knn | boundary (for --policy full)")
      ->capture_default_str()
      ->check(UncertaintyName());
  audit
      ->add_option("--plausible-alpha", a->options.plausible_alpha,
                   "Miscoverage of the plausible sets, in (0, 1) (default: the scenario's)")
      ->check(NumberIn(0, 1, true, true));
  audit->add_option("--out", a->out, "Output directory")->required();
  AddSafetyCheckOption(audit, &a->safety_check);
  audit->add_flag("--replay", a->replay,
                  "Also write every episode that did not reach the goal (trajectory, plans, "
                  "decisions) under OUT/replays/");
  AddResumeFlag(audit, &a->resume);
  audit->callback([a, &context] { context.exit_code = RunAuditCommand(*a); });
}

}  // namespace dtmr::cli
