#pragma once
// A strict CSV table reader for the toolkit's data files (samples, logs, bounds tables).
// Plain comma-separated cells, no quoting; the first line is the header. Every error is an
// InputError naming the file, the 1-based line and the column.
#include <cstddef>
#include <string>
#include <vector>

namespace dtmr {

// A number as a CSV cell: the round-trip decimal of a finite value, the empty cell for NaN or an
// infinity (no file dtmr writes holds "nan"; CsvTable::Number refuses both).
std::string FormatCell(double value);

class CsvTable {
 public:
  // Parses `text`; `file` is used only in messages. Throws InputError on an empty input, a header
  // with duplicate or empty names, or a row whose cell count differs from the header's.
  static CsvTable Parse(const std::string& text, const std::string& file);
  static CsvTable Read(const std::string& path);

  const std::vector<std::string>& header() const { return header_; }
  std::size_t rows() const { return cells_.size(); }
  const std::string& file() const { return file_; }

  // Index of a column; throws InputError ("missing column") if absent.
  std::size_t Column(const std::string& name) const;
  bool HasColumn(const std::string& name) const;

  const std::string& Cell(std::size_t row, std::size_t column) const;
  // The cell as a finite double; throws InputError with file, line and column otherwise.
  double Number(std::size_t row, std::size_t column) const;
  // The 1-based line in the file of data row `row`.
  int Line(std::size_t row) const { return lines_[row]; }

 private:
  std::string file_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> cells_;
  std::vector<int> lines_;
};

}  // namespace dtmr
