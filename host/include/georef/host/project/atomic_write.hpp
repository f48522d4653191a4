// Atomic output: a file appears under its final name complete or not at all; an output folder
// appears complete or not at all (nothing is left under --out when writing fails).
//
// A file is written into a temporary file in the same folder ("<name>.tmp-<pid>-<n>"), flushed,
// fsync'ed and renamed over the final name; the folder is fsync'ed after the rename. A folder is
// filled inside a temporary sibling folder (".<name>.tmp-<pid>-<n>") whose files are fsync'ed, then
// renamed to the final name.
#pragma once

#include <cstdio>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

namespace georef::host::project {

/// Every writer of this library throws WriteError with a one-line message naming the path.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file being written; commit() puts it in place, destruction without commit() removes it.
class AtomicFile {
 public:
  /// Opens the temporary file beside `path`; throws WriteError if it cannot be created.
  explicit AtomicFile(std::filesystem::path path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  /// The stream to write to (binary mode).
  [[nodiscard]] std::FILE* file() const { return file_; }
  void write(const std::string& text);
  /// printf-style append.
  void printf(const char* format, ...) __attribute__((format(printf, 2, 3)));
  /// Flush, fsync, close, rename to the final name, fsync the folder. Throws WriteError on any
  /// failure (the temporary file is then removed and the final name untouched).
  void commit();

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

/// Writes `text` to `path` atomically.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

/// Fills a new output folder atomically: `fill` writes its files into the temporary folder it
/// is given (files written there need no renaming; they are fsync'ed here before the folder is
/// renamed). If `out` exists and is a non-empty folder, WriteError unless `force` (then the old
/// folder is replaced: renamed aside, the new one renamed in, the old one removed). If `out` is
/// an existing file, WriteError. If `fill` throws, the temporary folder is removed and the
/// exception propagates; `out` is untouched.
void write_folder_atomically(const std::filesystem::path& out, bool force,
                             const std::function<void(const std::filesystem::path& tmp)>& fill);

/// fsync()s a file or folder; throws WriteError naming it on failure.
void fsync_path(const std::filesystem::path& path);

}  // namespace georef::host::project
