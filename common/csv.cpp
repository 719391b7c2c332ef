#include "common/csv.hpp"

#include <cmath>
#include <set>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"

namespace dtmr {
namespace {

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  for (auto& c : cells) {
    while (!c.empty() && (c.back() == ' ' || c.back() == '\r')) c.pop_back();
    while (!c.empty() && c.front() == ' ') c.erase(c.begin());
  }
  return cells;
}

}  // namespace

std::string FormatCell(double value) {
  return std::isfinite(value) ? FormatDouble(value) : "";
}

CsvTable CsvTable::Parse(const std::string& text, const std::string& file) {
  CsvTable table;
  table.file_ = file;
  std::istringstream is(text);
  std::string line;
  int line_number = 0;
  bool have_header = false;
  while (std::getline(is, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    auto cells = SplitCells(line);
    if (!have_header) {
      std::set<std::string> seen;
      for (const auto& name : cells) {
        if (name.empty()) throw InputError(file, line_number, "", "empty column name in header");
        if (!seen.insert(name).second) {
          throw InputError(file, line_number, name, "duplicate column in header");
        }
      }
      table.header_ = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != table.header_.size()) {
      throw InputError(file, line_number, "",
                       "expected " + std::to_string(table.header_.size()) + " cells, found " +
                           std::to_string(cells.size()));
    }
    table.cells_.push_back(std::move(cells));
    table.lines_.push_back(line_number);
  }
  if (!have_header) throw InputError(file, 0, "", "empty file (no header)");
  return table;
}

CsvTable CsvTable::Read(const std::string& path) {
  return Parse(ReadFileToString(path), path);
}

bool CsvTable::HasColumn(const std::string& name) const {
  for (const auto& h : header_) {
    if (h == name) return true;
  }
  return false;
}

std::size_t CsvTable::Column(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return i;
  }
  throw InputError(file_, 1, name, "missing column");
}

const std::string& CsvTable::Cell(std::size_t row, std::size_t column) const {
  return cells_.at(row).at(column);
}

double CsvTable::Number(std::size_t row, std::size_t column) const {
  double value = 0.0;
  const std::string& cell = Cell(row, column);
  if (!ParseFiniteDouble(cell, &value)) {
    throw InputError(file_, lines_[row], header_[column], "'" + cell + "' is not a finite number");
  }
  return value;
}

}  // namespace dtmr
