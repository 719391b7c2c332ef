#pragma once
// Runs the dtmr program as a user does, for the command-line tests.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "common/atomic_file.hpp"

namespace dtmr::cli_test {

struct CommandResult {
  int code;  // exit code; -1 if killed by a signal
  std::string out, err;
};

// Runs a shell command line, with its output captured.
inline CommandResult RunShell(const std::string& command) {
  namespace fs = std::filesystem;
  // ctest runs the tests in parallel processes: one scratch directory per call.
  std::string tmpl = (fs::temp_directory_path() / "dtmr_cli_XXXXXX").string();
  const fs::path dir = ::mkdtemp(tmpl.data());
  const std::string cmd =
      command + " >" + (dir / "out").string() + " 2>" + (dir / "err").string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult result{WIFEXITED(status) ? WEXITSTATUS(status) : -1, ReadFileToString(dir / "out"),
                       ReadFileToString(dir / "err")};
  fs::remove_all(dir);
  return result;
}

inline CommandResult Dtmr(const std::string& args) {
  return RunShell(std::string(DTMR_EXE) + " " + args);
}

// A fresh directory under the temporary directory, removed by the destructor.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) {
    std::string tmpl =
        (std::filesystem::temp_directory_path() / ("dtmr_" + name + "_XXXXXX")).string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline const std::string kScenarios = std::string(DTMR_SOURCE_DIR) + "/scenarios/";
inline const std::string kTiny = std::string(DTMR_SOURCE_DIR) + "/tests/fuzz/data/tiny.yaml";

}  // namespace dtmr::cli_test
