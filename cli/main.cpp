// dtmr: the command-line program. Exit codes: 0 success, 1 negative verdict, 2 bad input or
// usage, 3 an internal error (a bug: no known input reaches it; tests/fuzz checks that).
// Under MPI the exit code is rank 0's (docs/scale-out.md).
#include <algorithm>
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "common/input_error.hpp"
#include "common/job_runner.hpp"
#include "common/mpi_session.hpp"
#include "common/version.hpp"

namespace {

// Levenshtein distance, for "did you mean".
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The candidate nearest to `word`, if it is near enough to be a typo ("" otherwise).
std::string Nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    const std::size_t d = EditDistance(word, c);
    if (d < best_distance) {
      best = c;
      best_distance = d;
    }
  }
  return best;
}

std::vector<std::string> SubcommandNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    names.push_back(sub->get_name());
  }
  return names;
}

std::vector<std::string> OptionNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    for (const auto& n : o->get_lnames()) names.push_back("--" + n);
    for (const auto& n : o->get_snames()) names.push_back("-" + n);
  }
  return names;
}

// The command the user was running ("dtmr tree knn"), and its app.
const CLI::App* Selected(const CLI::App& app, std::string* path) {
  const CLI::App* current = &app;
  *path = "dtmr";
  for (;;) {
    const auto parsed = current->get_subcommands();
    if (parsed.empty()) return current;
    current = parsed.front();
    *path += " " + current->get_name();
  }
}

// One line for a command-line error, with the help of the command concerned and, for an unknown
// command or option, the nearest known one.
std::string ExplainParseError(const CLI::App& app, const CLI::ParseError& e) {
  std::string path;
  const CLI::App* selected = Selected(app, &path);
  const std::string hint = " (see `" + path + " --help`)";
  const std::vector<std::string> left = app.remaining(true);
  // A command that needs a subcommand got a word it does not know.
  if (!SubcommandNames(*selected).empty() && selected->get_subcommands().empty() && !left.empty() &&
      !left.front().empty() && left.front()[0] != '-') {
    const std::string near = Nearest(left.front(), SubcommandNames(*selected));
    std::string known;
    for (const auto& n : SubcommandNames(*selected)) known += (known.empty() ? "" : ", ") + n;
    return "unknown command '" + left.front() + "'" +
           (near.empty() ? "" : " (did you mean '" + near + "'?)") + "; commands: " + known + hint;
  }
  if (!SubcommandNames(*selected).empty() && selected->get_subcommands().empty() && left.empty()) {
    std::string known;
    for (const auto& n : SubcommandNames(*selected)) known += (known.empty() ? "" : ", ") + n;
    return "a command is required: " + known + hint;
  }
  // An unknown option explains a "required" error better than the error itself.
  for (const auto& arg : left) {
    if (arg.size() < 2 || arg[0] != '-') continue;
    const std::string name = arg.substr(0, arg.find('='));
    const std::string near = Nearest(name, OptionNames(*selected));
    return "unknown option " + name + (near.empty() ? "" : " (did you mean " + near + "?)") + hint;
  }
  if (!left.empty()) return "unexpected argument '" + left.front() + "'" + hint;
  return std::string(e.what()) + hint;
}

// The command line's command, and its exit code.
int RunCommand(int argc, char** argv) {
  CLI::App app{
      "dtmr — Decision-Tree Monitoring and Recovery for robots with uncertain failure "
      "detection"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("dtmr ") + dtmr::Version());
  dtmr::cli::Context context;
  dtmr::cli::AddSimulateCommands(app, context);
  dtmr::cli::AddDemoCommand(app, context);
  dtmr::cli::AddTreeCommands(app, context);
  dtmr::cli::AddRecoveryCommands(app, context);
  dtmr::cli::AddCertifyCommands(app, context);
  dtmr::cli::AddCheckCommands(app, context);
  dtmr::cli::AddTrustedCommand(app, context);
  dtmr::cli::AddAuditCommand(app, context);
  dtmr::cli::AddCalibrateCommand(app, context);
  // Every command takes --quiet (no progress display); option callbacks run before the command's.
  std::vector<CLI::App*> leaves;
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    const auto children = sub->get_subcommands([](CLI::App*) { return true; });
    if (children.empty()) leaves.push_back(sub);
    leaves.insert(leaves.end(), children.begin(), children.end());
  }
  for (CLI::App* leaf : leaves) {
    leaf->add_flag_callback(
        "-q,--quiet",
        [] {
          dtmr::cli::Progress::SetQuiet(true);
          dtmr::SetJobReports(false);
        },
        "No progress display");
  }
  // `dtmr UNKNOWN --help` would print the main help and exit 0: an unknown first word is an error.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string word = argv[1];
    const auto names = SubcommandNames(app);
    if (std::find(names.begin(), names.end(), word) == names.end()) {
      const std::string near = Nearest(word, names);
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      std::cerr << "dtmr: unknown command '" << word << "'"
                << (near.empty() ? "" : " (did you mean '" + near + "'?)")
                << "; commands: " << known << " (see `dtmr --help`)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "dtmr: " << ExplainParseError(app, e) << "\n";
    return 2;
  } catch (const dtmr::InputError& e) {
    std::cerr << "dtmr: error: " << e.what() << "\n";
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {  // e.g. a directory that vanished
    std::cerr << "dtmr: error: " << e.path1().string() << ": " << e.code().message() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "dtmr: error: out of memory\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dtmr: internal error (a bug, please report it): " << e.what() << "\n";
    return 3;
  }
  return context.exit_code;
}

}  // namespace

// Under `mpirun -n K` every rank runs main; the ranks other than 0 of a job-running command end
// inside the job runner (common/job_runner.hpp). An error on a rank ends the whole run: the
// other ranks may be waiting for it.
int main(int argc, char** argv) {
  try {
    dtmr::mpi::Init(&argc, &argv);
  } catch (const dtmr::InputError& e) {
    std::cerr << "dtmr: error: " << e.what() << "\n";
    return 2;
  }
  const int code = RunCommand(argc, argv);
  if (code >= 2) dtmr::mpi::Abort(code);
  dtmr::mpi::Finalize();
  return code;
}
