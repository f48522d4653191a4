// The EO log file: one line per exposure, written with one write(2) each, so that a record is on
// its way to the disk when the exposure's EO is known (no stdio buffer to lose on a crash).
// Appends to an existing file (a restarted daemon continues its log; the header is written only
// into an empty file), and reopen() follows log rotation (SIGHUP after the file was moved).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace georef::firmware {

struct EoLogCounters {
  std::uint64_t lines = 0;
  std::uint64_t bytes = 0;
  std::uint64_t write_errors = 0;  ///< failed or short writes (the line is lost; counted)
  std::uint64_t reopens = 0;
  int last_errno = 0;
};

class EoLog {
 public:
  EoLog() = default;
  ~EoLog();
  EoLog(const EoLog&) = delete;
  EoLog& operator=(const EoLog&) = delete;

  /// Opens (creating it 0644 if needed) for appending; `header` (may be empty) goes into an empty
  /// file. False with a one-line reason.
  bool open(const std::string& path, const std::string& header, std::string& error);
  /// Closes and opens the same path again (log rotation). False with a reason; the log is then
  /// closed and lines are counted as write errors until a later reopen succeeds.
  bool reopen(std::string& error);
  void close();

  /// Writes `length` bytes of `line` plus a newline. Never blocks on anything but the disk.
  bool write_line(const char* line, std::size_t length);

  const std::string& path() const { return path_; }
  const EoLogCounters& counters() const { return counters_; }

 private:
  std::string path_;
  std::string header_;
  int fd_ = -1;
  EoLogCounters counters_;
};

/// Expands strftime patterns (%Y, %m, %d, %H, %M, %S, ...) in `pattern` for the UTC time
/// `unix_s`. A pattern without '%' is returned unchanged.
std::string expand_time_pattern(const std::string& pattern, std::int64_t unix_s);

}  // namespace georef::firmware
