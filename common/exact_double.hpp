#pragma once
// Text forms of doubles that lose nothing.
#include <string>
#include <string_view>

namespace dtmr {

// Shortest decimal that parses back to exactly the same double (std::to_chars round trip).
std::string FormatDouble(double value);

// Strict parse of a whole string as a finite double. Returns false on trailing characters,
// an empty string, or a non-finite value ("nan", "inf", overflow).
bool ParseFiniteDouble(std::string_view text, double* value);

}  // namespace dtmr
