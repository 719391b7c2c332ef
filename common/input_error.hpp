#pragma once
// InputError: bad user input (a scenario, a CSV, a model directory, a certificate, a command
// line). It carries the file, the 1-based line (0 if unknown) and the key or column, so that the
// command-line program can print one line that points at the problem and exit with code 2.
#include <stdexcept>
#include <string>

namespace dtmr {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, std::string key, std::string reason);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
  std::string reason_;
};

// Formats "FILE:LINE: key 'KEY': REASON" (parts that are empty or zero are left out).
std::string FormatInputError(const std::string& file, int line, const std::string& key,
                             const std::string& reason);

}  // namespace dtmr
