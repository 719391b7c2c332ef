#include "common/utf8.hpp"

#include <gtest/gtest.h>

#include <string>

namespace dtmr {
namespace {

constexpr std::size_t kValid = std::string_view::npos;

TEST(Utf8, AcceptsWellFormedTextOfEveryLength) {
  EXPECT_EQ(FirstInvalidUtf8(""), kValid);
  EXPECT_EQ(FirstInvalidUtf8("name: paper_sim\n"), kValid);
  EXPECT_EQ(FirstInvalidUtf8("\xC3\xA9t\xC3\xA9"), kValid);     // U+00E9, 2 bytes
  EXPECT_EQ(FirstInvalidUtf8("\xE2\x82\xAC 5"), kValid);        // U+20AC, 3 bytes
  EXPECT_EQ(FirstInvalidUtf8("\xED\x9F\xBF"), kValid);          // U+D7FF, below the surrogates
  EXPECT_EQ(FirstInvalidUtf8("\xF0\x9F\xA4\x96"), kValid);      // U+1F916, 4 bytes
  EXPECT_EQ(FirstInvalidUtf8("\xF4\x8F\xBF\xBF"), kValid);      // U+10FFFF, the last
  EXPECT_EQ(FirstInvalidUtf8(std::string("a\0b", 3)), kValid);  // NUL is a character
}

TEST(Utf8, NamesTheFirstByteThatIsNotPartOfAWellFormedSequence) {
  EXPECT_EQ(FirstInvalidUtf8("ab\353ackal"), 2u);   // a lead byte (0xEB) without its continuation
  EXPECT_EQ(FirstInvalidUtf8("\xFCp: {}"), 0u);     // a byte UTF-8 never uses
  EXPECT_EQ(FirstInvalidUtf8("x\x80"), 1u);         // a continuation without a lead
  EXPECT_EQ(FirstInvalidUtf8("\xC0\xAF"), 0u);      // overlong '/'
  EXPECT_EQ(FirstInvalidUtf8("\xE0\x80\xAF"), 0u);  // overlong, 3 bytes
  EXPECT_EQ(FirstInvalidUtf8("\xF0\x8F\xBF\xBF"), 0u);      // overlong, 4 bytes
  EXPECT_EQ(FirstInvalidUtf8("\xED\xA0\x80"), 0u);          // a surrogate, U+D800
  EXPECT_EQ(FirstInvalidUtf8("\xF4\x90\x80\x80"), 0u);      // above U+10FFFF
  EXPECT_EQ(FirstInvalidUtf8("ok \xE2\x82"), 3u);           // cut short at the end
  EXPECT_EQ(FirstInvalidUtf8("\xC3\xA9\xE2\x28\xA1"), 2u);  // a bad second byte after a good one
}

}  // namespace
}  // namespace dtmr
