// dtmr trusted: the checker's trusted inputs (trusted.json) from a scenario and its bounds file,
// written once, apart from any certificate, for a person to review and pin by its SHA-256.
#include <iostream>

#include "cli/commands.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "proofs/sha256.hpp"
#include "reach/deviation_bounds.hpp"
#include "sim/scenario.hpp"
#include "verify/certifier.hpp"

namespace dtmr::cli {

void AddTrustedCommand(CLI::App& app, Context& context) {
  struct Options {
    std::string scenario, bounds, out;
  };
  auto o = std::make_shared<Options>();
  auto* trusted = app.add_subcommand(
      "trusted", "Write the checker's trusted inputs (map, robot, failures, bounds digest)");
  trusted->add_option("--scenario", o->scenario, "scenario YAML")->required();
  trusted->add_option("--bounds", o->bounds, "bounds.json the certificates are checked against")
      ->required();
  trusted->add_option("--out", o->out, "trusted.json to write")->required();
  trusted->callback([o, &context] {
    const sim::Scenario scenario = sim::LoadScenario(o->scenario);
    const std::string bounds_text = ReadFileToString(o->bounds);
    const auto bounds = reach::DeviationBounds::FromJson(bounds_text, o->bounds);
    if (bounds.horizon_steps() != scenario.HorizonSteps()) {
      throw InputError(o->bounds, 0, "horizon_steps",
                       "is " + std::to_string(bounds.horizon_steps()) + ", the scenario's is " +
                           std::to_string(scenario.HorizonSteps()));
    }
    const std::string text = verify::TrustedInputsJson(scenario, bounds_text);
    WriteFileAtomically(o->out, text);
    std::cout << "wrote " << o->out << " (sha256 " << proofs::Sha256Hex(text)
              << "): review it against " << o->scenario << " once, then pin that digest; it pins "
              << o->bounds << " (sha256 " << proofs::Sha256Hex(bounds_text) << ")\n";
    context.exit_code = 0;
  });
}

}  // namespace dtmr::cli
