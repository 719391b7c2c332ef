#include "common/input_error.hpp"

#include <sstream>

namespace dtmr {

std::string FormatInputError(const std::string& file, int line, const std::string& key,
                             const std::string& reason) {
  std::ostringstream os;
  os << (file.empty() ? "<input>" : file);
  if (line > 0) os << ":" << line;
  os << ": ";
  if (!key.empty()) os << "key '" << key << "': ";
  os << reason;
  return os.str();
}

InputError::InputError(std::string file, int line, std::string key, std::string reason)
    : std::runtime_error(FormatInputError(file, line, key, reason)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)),
      reason_(std::move(reason)) {}

}  // namespace dtmr
