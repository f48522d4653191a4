#include "georef/firmware/eo_log.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace georef::firmware {

EoLog::~EoLog() {
  close();
}

bool EoLog::open(const std::string& path, const std::string& header, std::string& error) {
  close();
  path_ = path;
  header_ = header;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    counters_.last_errno = errno;
    error = path + ": cannot open the EO log: " + std::strerror(errno);
    return false;
  }
  struct stat st {};
  if (::fstat(fd_, &st) == 0 && st.st_size == 0 && !header_.empty()) {
    const std::string line = header_ + "\n";
    if (::write(fd_, line.data(), line.size()) != static_cast<ssize_t>(line.size())) {
      counters_.last_errno = errno;
      error = path + ": cannot write the EO log header: " + std::strerror(errno);
      close();
      return false;
    }
  }
  return true;
}

bool EoLog::reopen(std::string& error) {
  ++counters_.reopens;
  const std::string path = path_, header = header_;
  return open(path, header, error);
}

void EoLog::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool EoLog::write_line(const char* line, std::size_t length) {
  if (fd_ < 0) {
    ++counters_.write_errors;
    return false;
  }
  char newline = '\n';
  iovec parts[2] = {{const_cast<char*>(line), length}, {&newline, 1}};
  ssize_t n;
  do {
    n = ::writev(fd_, parts, 2);
  } while (n < 0 && errno == EINTR);
  if (n != static_cast<ssize_t>(length + 1)) {
    counters_.last_errno = n < 0 ? errno : EIO;
    ++counters_.write_errors;
    return false;
  }
  ++counters_.lines;
  counters_.bytes += length + 1;
  return true;
}

std::string expand_time_pattern(const std::string& pattern, std::int64_t unix_s) {
  if (pattern.find('%') == std::string::npos) return pattern;
  const std::time_t t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char out[4096];
  const std::size_t n = std::strftime(out, sizeof out, pattern.c_str(), &tm);
  return n == 0 ? pattern : std::string(out, n);
}

}  // namespace georef::firmware
