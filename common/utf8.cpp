#include "common/utf8.hpp"

namespace dtmr {

std::size_t FirstInvalidUtf8(std::string_view text) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const auto in = [](unsigned char b, unsigned char lo, unsigned char hi) {
    return b >= lo && b <= hi;
  };
  std::size_t i = 0;
  while (i < text.size()) {
    const unsigned char b = byte(i);
    if (b < 0x80) {
      ++i;
      continue;
    }
    // The sequence's length and the range of its second byte (RFC 3629, section 4); the
    // remaining bytes are 0x80-0xBF.
    int length = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (in(b, 0xC2, 0xDF)) {
      length = 2;
    } else if (in(b, 0xE0, 0xEF)) {
      length = 3;
      if (b == 0xE0) lo = 0xA0;  // no overlong forms
      if (b == 0xED) hi = 0x9F;  // no surrogates
    } else if (in(b, 0xF0, 0xF4)) {
      length = 4;
      if (b == 0xF0) lo = 0x90;  // no overlong forms
      if (b == 0xF4) hi = 0x8F;  // nothing above U+10FFFF
    } else {
      return i;  // a continuation byte without a lead, or a lead byte never used
    }
    if (i + length > text.size() || !in(byte(i + 1), lo, hi)) return i;
    for (int k = 2; k < length; ++k) {
      if (!in(byte(i + k), 0x80, 0xBF)) return i;
    }
    i += length;
  }
  return std::string_view::npos;
}

}  // namespace dtmr
