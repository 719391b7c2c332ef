#pragma once
// UTF-8 well-formedness (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF).
// Text files that dtmr reads and whose strings it writes into JSON (a scenario's names) must be
// UTF-8; the JSON library throws on anything else when it writes, so the check belongs where the
// text is read, with the file and line in the error.
#include <cstddef>
#include <string_view>

namespace dtmr {

// The byte offset of the first byte that is not part of a well-formed UTF-8 sequence, or
// std::string_view::npos if `text` is well-formed.
std::size_t FirstInvalidUtf8(std::string_view text);

}  // namespace dtmr
