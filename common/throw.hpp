#pragma once
// Preconditions that throw with the offending values (after Drake's DRAKE_THROW_UNLESS).
//
//   DTMR_THROW_UNLESS(dt > 0, "dt must be positive, got " << dt);
//
// A failed check throws std::invalid_argument whose message names the condition, the source
// location and the streamed details. Use it for API preconditions; bad *user input* (files, command
// lines) throws dtmr::InputError instead, which carries the file, line and key.
#include <sstream>
#include <stdexcept>
#include <string>

namespace dtmr::internal {
[[noreturn]] inline void ThrowPrecondition(const char* condition, const char* file, int line,
                                           const std::string& details) {
  std::ostringstream os;
  os << "precondition failed: (" << condition << ") at " << file << ":" << line;
  if (!details.empty()) os << ": " << details;
  throw std::invalid_argument(os.str());
}
}  // namespace dtmr::internal

#define DTMR_THROW_UNLESS(condition, details)                             \
  do {                                                                    \
    if (!(condition)) {                                                   \
      std::ostringstream dtmr_throw_details_;                             \
      dtmr_throw_details_ << details;                                     \
      ::dtmr::internal::ThrowPrecondition(#condition, __FILE__, __LINE__, \
                                          dtmr_throw_details_.str());     \
    }                                                                     \
  } while (false)
