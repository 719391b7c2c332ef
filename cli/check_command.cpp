// dtmr check: the same checker code as dtmr-check (dtmr::proofs). With --scenario the trusted
// inputs are converted from the YAML scenario here, outside the checker's trusted base; with
// --trusted they are the reviewed JSON that `dtmr trusted` wrote.
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "proofs/checker.hpp"
#include "sim/scenario.hpp"
#include "verify/certifier.hpp"

namespace dtmr::cli {

void AddCheckCommands(CLI::App& app, Context& context) {
  struct Options {
    std::vector<std::string> files;
    std::string scenario, trusted, bounds, run;
  };
  auto o = std::make_shared<Options>();
  auto* check = app.add_subcommand("check", "Check certificates (same checker as dtmr-check)");
  check->add_option("files", o->files, "certificate files");
  check->add_option("--scenario", o->scenario, "trusted scenario YAML (instead of --trusted)");
  check->add_option("--trusted", o->trusted, "trusted.json written by dtmr trusted");
  check->add_option("--bounds", o->bounds, "trusted bounds.json (required with trusted inputs)");
  check->add_option("--run", o->run, "a certify run's CERT_DIR: every pair and step present");
  check->callback([o, &context] {
    std::vector<std::string> args;
    std::string trusted_text;
    if (!o->scenario.empty()) {
      if (!o->trusted.empty())
        throw InputError("command line", 0, "--scenario", "give --scenario or --trusted, not both");
      if (o->bounds.empty())
        throw InputError("command line", 0, "--bounds", "is required with --scenario");
      trusted_text =
          verify::TrustedInputsJson(sim::LoadScenario(o->scenario), ReadFileToString(o->bounds));
    }
    for (const auto& [flag, value] :
         {std::pair<std::string, const std::string*>{"--trusted", &o->trusted},
          {"--bounds", &o->bounds},
          {"--run", &o->run}}) {
      if (!value->empty()) args.insert(args.end(), {flag, *value});
    }
    args.push_back("--");
    args.insert(args.end(), o->files.begin(), o->files.end());
    context.exit_code = proofs::CheckMain(args, trusted_text, o->scenario);
  });
}

}  // namespace dtmr::cli
