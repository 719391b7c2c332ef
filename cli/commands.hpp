#pragma once
// Command registration: each command group lives in its own file and adds its subcommands to
// the app. A command's callback stores its exit code in `exit_code` (0 success, 1 negative
// verdict); bad input throws dtmr::InputError, which main turns into exit code 2.
#include <CLI/CLI.hpp>

namespace dtmr::cli {

struct Context {
  int exit_code = 0;
};

void AddSimulateCommands(CLI::App& app, Context& context);  // simulate
void AddDemoCommand(CLI::App& app, Context& context);       // demo
void AddTreeCommands(CLI::App& app, Context& context);      // tree fit|predict|margin|knn
void AddRecoveryCommands(CLI::App& app, Context& context);  // train, run, explain, campaign
void AddCertifyCommands(CLI::App& app, Context& context);   // bounds, certify
void AddCheckCommands(CLI::App& app, Context& context);     // check
void AddTrustedCommand(CLI::App& app, Context& context);    // trusted
void AddAuditCommand(CLI::App& app, Context& context);      // audit
void AddCalibrateCommand(CLI::App& app, Context& context);  // calibrate

}  // namespace dtmr::cli
