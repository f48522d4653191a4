#include "georef/host/project/csv_table.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>

namespace georef::host::project {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  for (char c : line) {
    if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else if (c != '\r') {
      field.push_back(c);
    }
  }
  fields.push_back(field);
  for (std::string& f : fields) {  // trim surrounding blanks
    const auto first = f.find_first_not_of(" \t");
    const auto last = f.find_last_not_of(" \t");
    f = first == std::string::npos ? std::string() : f.substr(first, last - first + 1);
  }
  return fields;
}

}  // namespace

CsvTable CsvTable::read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CsvError(path + ": cannot open for reading");
  CsvTable table;
  table.path_ = path;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> fields = split(line);
    if (table.header_.empty()) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        for (std::size_t k = 0; k < i; ++k) {
          if (!fields[i].empty() && fields[i] == fields[k]) {
            throw CsvError(path + ":" + std::to_string(line_number) + ": column '" + fields[i] +
                           "' appears twice in the header");
          }
        }
      }
      table.header_ = std::move(fields);
      table.header_line_ = line_number;
      continue;
    }
    if (fields.size() != table.header_.size()) {
      throw CsvError(path + ":" + std::to_string(line_number) + ": " +
                     std::to_string(fields.size()) + " fields, the header has " +
                     std::to_string(table.header_.size()));
    }
    table.rows_.push_back(std::move(fields));
    table.line_numbers_.push_back(line_number);
  }
  if (table.header_.empty()) throw CsvError(path + ": no header row");
  return table;
}

bool CsvTable::has_column(const std::string& name) const {
  for (const std::string& h : header_) {
    if (h == name) return true;
  }
  return false;
}

std::size_t CsvTable::find_column(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return i;
  }
  return npos;
}

std::size_t CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return i;
  }
  throw CsvError(path_ + ":" + std::to_string(header_line_) + ": missing required column '" + name +
                 "'");
}

const std::string& CsvTable::text(std::size_t row, std::size_t col) const {
  return rows_.at(row).at(col);
}

std::string CsvTable::where(std::size_t row) const {
  return path_ + ":" + std::to_string(line_numbers_.at(row));
}

double CsvTable::number(std::size_t row, std::size_t col) const {
  const std::string& s = text(row, col);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(value)) {
    throw CsvError(where(row) + ": column '" + header_[col] + "': '" + s + "' is not a number");
  }
  return value;
}

long long CsvTable::integer(std::size_t row, std::size_t col) const {
  const std::string& s = text(row, col);
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    throw CsvError(where(row) + ": column '" + header_[col] + "': '" + s + "' is not an integer");
  }
  return value;
}

}  // namespace georef::host::project
