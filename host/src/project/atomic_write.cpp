#include "georef/host/project/atomic_write.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdarg>
#include <cstring>
#include <system_error>

namespace georef::host::project {
namespace fs = std::filesystem;
namespace {

std::string unique_suffix() {
  static std::atomic<unsigned> counter{0};
  return std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
}

std::string errno_text() {
  return std::strerror(errno);
}

fs::path parent_or_dot(const fs::path& p) {
  const fs::path parent = p.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

}  // namespace

void fsync_path(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw WriteError(path.string() + ": cannot open to sync: " + errno_text());
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  // Some file systems do not sync folders (EINVAL); the data itself was synced already.
  if (rc != 0 && saved != EINVAL) {
    errno = saved;
    throw WriteError(path.string() + ": fsync failed: " + errno_text());
  }
}

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)) {
  tmp_ = parent_or_dot(path_) / (path_.filename().string() + ".tmp-" + unique_suffix());
  file_ = std::fopen(tmp_.c_str(), "wbx");
  if (file_ == nullptr) {
    throw WriteError(path_.string() + ": cannot create '" + tmp_.string() + "': " + errno_text());
  }
  static_cast<void>(std::setvbuf(file_, nullptr, _IOFBF, 1 << 16));
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (file_ != nullptr) std::fclose(file_);
  std::error_code ec;
  fs::remove(tmp_, ec);
}

void AtomicFile::write(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), file_);
}

void AtomicFile::printf(const char* format, ...) {
  va_list args;
  va_start(args, format);
  std::vfprintf(file_, format, args);
  va_end(args);
}

void AtomicFile::commit() {
  bool ok = std::fflush(file_) == 0 && std::ferror(file_) == 0;
  const int saved = errno;
  ok = ok && ::fsync(::fileno(file_)) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) {
    errno = saved != 0 ? saved : errno;
    throw WriteError(path_.string() + ": write failed: " + errno_text());
  }
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) throw WriteError(path_.string() + ": cannot rename the temporary file: " + ec.message());
  committed_ = true;
  fsync_path(parent_or_dot(path_));
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

void write_folder_atomically(const fs::path& out, bool force,
                             const std::function<void(const fs::path& tmp)>& fill) {
  std::error_code ec;
  const fs::file_status status = fs::status(out, ec);
  const bool exists = fs::exists(status);
  if (exists && !fs::is_directory(status)) {
    throw WriteError(out.string() + ": exists and is not a folder");
  }
  const bool non_empty = exists && !fs::is_empty(out, ec);
  if (non_empty && !force) {
    throw WriteError(out.string() + ": folder exists and is not empty (use --force to replace it)");
  }
  const fs::path parent = parent_or_dot(out);
  if (!fs::is_directory(parent, ec)) {
    throw WriteError(out.string() + ": parent folder '" + parent.string() + "' does not exist");
  }
  const std::string name =
      out.filename().empty() ? out.parent_path().filename().string() : out.filename().string();
  const fs::path tmp = parent / ("." + name + ".tmp-" + unique_suffix());
  if (!fs::create_directory(tmp, ec) || ec) {
    throw WriteError(tmp.string() + ": cannot create the temporary folder: " + ec.message());
  }
  try {
    fill(tmp);
    for (const fs::directory_entry& e : fs::directory_iterator(tmp)) {
      if (e.is_regular_file()) fsync_path(e.path());
    }
    fsync_path(tmp);
    if (exists) {
      // An existing folder (empty, or non-empty with force) is moved aside, then removed.
      const fs::path old = parent / ("." + name + ".old-" + unique_suffix());
      fs::rename(out, old, ec);
      if (ec)
        throw WriteError(out.string() + ": cannot move the old folder aside: " + ec.message());
      fs::rename(tmp, out, ec);
      if (ec) {
        std::error_code back;
        fs::rename(old, out, back);
        throw WriteError(out.string() +
                         ": cannot rename the new folder into place: " + ec.message());
      }
      fs::remove_all(old, ec);
    } else {
      fs::rename(tmp, out, ec);
      if (ec)
        throw WriteError(out.string() +
                         ": cannot rename the new folder into place: " + ec.message());
    }
    fsync_path(parent);
  } catch (...) {
    std::error_code ignore;
    fs::remove_all(tmp, ignore);
    throw;
  }
}

}  // namespace georef::host::project
