// dtmr: the command-line program. Exit codes: 0 success, 1 negative verdict, 2 bad input/usage.
#include <iostream>

#include "cli/commands.hpp"
#include "common/input_error.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "dtmr — Decision-Tree Monitoring and Recovery for robots with uncertain failure "
      "detection"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "dtmr 0.1.0");
  dtmr::cli::Context context;
  dtmr::cli::AddSimulateCommands(app, context);
  dtmr::cli::AddDemoCommand(app, context);
  dtmr::cli::AddTreeCommands(app, context);
  dtmr::cli::AddRecoveryCommands(app, context);
  dtmr::cli::AddCertifyCommands(app, context);
  dtmr::cli::AddCheckCommands(app, context);
  dtmr::cli::AddAuditCommand(app, context);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "dtmr: " << e.what() << " (see dtmr --help)\n";
    return 2;
  } catch (const dtmr::InputError& e) {
    std::cerr << "dtmr: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dtmr: internal error: " << e.what() << "\n";
    return 3;
  }
  return context.exit_code;
}
