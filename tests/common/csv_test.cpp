#include "common/csv.hpp"

#include <gtest/gtest.h>

#include "common/input_error.hpp"

namespace dtmr {
namespace {

std::string MessageOf(const std::string& text) {
  try {
    CsvTable::Parse(text, "s.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CsvTest, ParsesHeaderAndRowsWithLines) {
  const auto t = CsvTable::Parse("a,b\n1,2\n\n3.5,-4e-3\n", "s.csv");
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.Column("b"), 1u);
  EXPECT_DOUBLE_EQ(t.Number(1, 0), 3.5);
  EXPECT_DOUBLE_EQ(t.Number(1, 1), -4e-3);
  EXPECT_EQ(t.Line(1), 4);
}

TEST(CsvTest, EmptyFileIsAnError) {
  EXPECT_EQ(MessageOf(""), "s.csv: empty file (no header)");
}

TEST(CsvTest, RaggedRowNamesItsLine) {
  EXPECT_EQ(MessageOf("a,b\n1,2\n3\n"), "s.csv:3: expected 2 cells, found 1");
}

TEST(CsvTest, DuplicateColumn) {
  EXPECT_EQ(MessageOf("a,a\n"), "s.csv:1: key 'a': duplicate column in header");
}

TEST(CsvTest, NonNumericAndNonFiniteCells) {
  const auto t = CsvTable::Parse("a\nx\nnan\ninf\n", "s.csv");
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_THROW(t.Number(r, 0), InputError);
  }
  try {
    t.Number(1, 0);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "s.csv:3: key 'a': 'nan' is not a finite number");
    EXPECT_EQ(e.line(), 3);
  }
}

TEST(CsvTest, MissingColumn) {
  const auto t = CsvTable::Parse("a\n1\n", "s.csv");
  EXPECT_THROW(t.Column("b"), InputError);
}

}  // namespace
}  // namespace dtmr
