#include "georef/firmware/edge_fifo.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace georef::firmware {
namespace {

// Next space-separated token of [p, end); advances p.
bool token(const char*& p, const char* end, const char*& begin, std::size_t& length) {
  while (p < end && *p == ' ') ++p;
  begin = p;
  while (p < end && *p != ' ') ++p;
  length = static_cast<std::size_t>(p - begin);
  return length > 0;
}

bool parse_integer(const char* begin, std::size_t length, std::int64_t& out) {
  if (length == 0 || length > 20) return false;
  char digits[24];
  std::memcpy(digits, begin, length);
  digits[length] = '\0';
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(digits, &end, 10);
  if (errno != 0 || end != digits + length) return false;
  out = v;
  return true;
}

}  // namespace

bool parse_edge_line(const char* text, std::size_t length, FifoEdge& out) {
  const char* p = text;
  const char* end = text + length;
  if (length > 0 && end[-1] == '\r') --end;
  const char* t = nullptr;
  std::size_t n = 0;
  if (!token(p, end, t, n) || n != 4 || std::memcmp(t, "edge", 4) != 0) return false;
  std::int64_t line = 0;
  if (!token(p, end, t, n) || !parse_integer(t, n, line) || line < 0 || line > 65535) return false;
  if (!token(p, end, t, n)) return false;
  bool rising = false;
  if (n == 4 && std::memcmp(t, "rise", 4) == 0) {
    rising = true;
  } else if (!(n == 4 && std::memcmp(t, "fall", 4) == 0)) {
    return false;
  }
  std::int64_t stamp = 0;
  if (!token(p, end, t, n) || !parse_integer(t, n, stamp) || stamp < 0) return false;
  if (token(p, end, t, n)) return false;  // trailing garbage
  out.line = static_cast<unsigned int>(line);
  out.rising = rising;
  out.t_mono_ns = stamp;
  return true;
}

bool EdgeFifo::open(const std::string& path) {
  return stream_.open_path(path);
}

bool EdgeFifo::take(char c, FifoEdge& out) {
  if (c != '\n') {
    if (length_ < kLineBytes) {
      line_[length_++] = c;
    } else {
      overflow_ = true;
    }
    return false;
  }
  const bool overflow = overflow_;
  const std::size_t length = length_;
  length_ = 0;
  overflow_ = false;
  if (overflow) {
    ++counters_.too_long;
    return false;
  }
  if (length == 0) return false;
  if (!parse_edge_line(line_, length, out)) {
    ++counters_.malformed;
    return false;
  }
  ++counters_.lines;
  return true;
}

}  // namespace georef::firmware
