// A CSV table as FORMATS.md defines it: header row, comma separated, '#' starts a comment line,
// columns in any order, extra columns ignored. Errors name the file, line and column.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace georef::host::project {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CsvTable {
 public:
  /// Reads the whole file; throws CsvError ("file:line: ...") on unreadable files, a header with
  /// a repeated column name and rows whose field count differs from the header's.
  static CsvTable read(const std::string& path);

  /// Index of a required column; throws CsvError "file:line: missing required column 'x'" (the
  /// header's line).
  [[nodiscard]] std::size_t column(const std::string& name) const;
  [[nodiscard]] bool has_column(const std::string& name) const;
  /// Index of an optional column, or npos when the header does not have it.
  [[nodiscard]] std::size_t find_column(const std::string& name) const;
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  [[nodiscard]] const std::vector<std::string>& header() const { return header_; }
  [[nodiscard]] const std::string& path() const { return path_; }

  [[nodiscard]] std::size_t rows() const { return rows_.size(); }
  [[nodiscard]] const std::string& text(std::size_t row, std::size_t column) const;
  /// The field as a finite double; throws CsvError "file:line: column 'x': 'abc' is not a number".
  [[nodiscard]] double number(std::size_t row, std::size_t column) const;
  /// The field as an integer (int64); throws CsvError like number().
  [[nodiscard]] long long integer(std::size_t row, std::size_t column) const;
  /// "file:line" of a row, for messages.
  [[nodiscard]] std::string where(std::size_t row) const;
  /// The line number (1-based) of a row in the file.
  [[nodiscard]] std::size_t line(std::size_t row) const { return line_numbers_.at(row); }

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<std::size_t> line_numbers_;
  std::size_t header_line_ = 0;
};

}  // namespace georef::host::project
