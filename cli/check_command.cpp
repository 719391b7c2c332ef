// dtmr check: the same checker code as dtmr-check (dtmr::proofs). With --scenario the trusted
// inputs are converted from the YAML scenario here (outside the checker's trusted base).
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "proofs/checker.hpp"
#include "sim/scenario.hpp"
#include "verify/certifier.hpp"

namespace dtmr::cli {

void AddCheckCommands(CLI::App& app, Context& context) {
  struct Options {
    std::vector<std::string> files;
    std::string scenario, trusted, bounds;
  };
  auto o = std::make_shared<Options>();
  auto* check = app.add_subcommand("check", "Check certificates (same checker as dtmr-check)");
  check->add_option("files", o->files, "certificate files")->required();
  check->add_option("--scenario", o->scenario, "trusted scenario YAML (map, robot, failures)");
  check->add_option("--trusted", o->trusted, "trusted_inputs.json (instead of --scenario)");
  check->add_option("--bounds", o->bounds, "trusted bounds.json");
  check->callback([o, &context] {
    std::vector<std::string> args;
    std::string trusted_text;
    if (!o->scenario.empty()) {
      trusted_text = verify::TrustedInputsJson(sim::LoadScenario(o->scenario));
    }
    if (!o->trusted.empty()) args.insert(args.end(), {"--trusted", o->trusted});
    if (!o->bounds.empty()) args.insert(args.end(), {"--bounds", o->bounds});
    args.insert(args.end(), o->files.begin(), o->files.end());
    context.exit_code = proofs::CheckMain(args, trusted_text, o->scenario);
  });
}

}  // namespace dtmr::cli
