// Text rows (CSV, JSON lines) appended to a caller's fixed buffer: no allocation, no locale, no
// printf. The daemon's EO log and `georef decode` format with it, so that a record costs what its
// digits cost (std::to_chars), with the bytes printf gave (tests/firmware/test_text_row.cpp
// checks them against snprintf and std::to_chars).
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "georef/core/gps_time.hpp"

namespace georef::firmware {

/// Appends text to `out[0, capacity)`. Overflow is tracked once: the first append that does not
/// fit marks the row overflowed, later appends do nothing, and length() is 0, so a call site
/// checks one result instead of every append. Nothing is NUL-terminated.
class TextRow {
 public:
  TextRow(char* out, std::size_t capacity) : out_(out), capacity_(capacity) {}

  // The small appends are inline: a row is dozens of them, and a literal's memcpy of known
  // length becomes a few moves.
  void text(const char* text, std::size_t length) {
    if (overflow_) return;
    if (length > capacity_ - length_) {
      overflow_ = true;
      return;
    }
    std::memcpy(out_ + length_, text, length);
    length_ += length;
  }
  void text(const char* text) { this->text(text, std::strlen(text)); }  ///< NUL-terminated
  /// A string literal, its length known at compile time (keys, separators).
  template <std::size_t N>
  void literal(const char (&text)[N]) {
    this->text(text, N - 1);
  }
  void character(char c) {
    if (!overflow_ && length_ < capacity_) {
      out_[length_++] = c;
    } else {
      overflow_ = true;
    }
  }

  /// printf("%.Nf", value) byte for byte, N = `decimals` (0..17): round half to even on the exact
  /// binary value, "-0.0000" for negative zero and for negatives that round to zero, and
  /// non-finite values spelled as glibc's printf spells them ("nan", "-nan", "inf", "-inf"), so a
  /// CSV row keeps the bytes it had when it was printed with printf.
  void fixed(double value, int decimals);

  /// A JSON number that reads back as the same double: the shortest round-trip digits
  /// (std::to_chars), with ".0" after an integral value ("333708.0", "-0.0", as nlohmann::json
  /// wrote them, so that readers keep them as floating point). JSON has no nan or infinity: they
  /// are written as null (also as nlohmann::json did).
  void shortest(double value);

  void unsigned_integer(std::uint64_t value) { integer(value); }
  void signed_integer(std::int64_t value) { integer(value); }

  /// GPS week and seconds of week with every nanosecond, "2238,93784.000000005": exact integer
  /// arithmetic on the nanoseconds (a double would round the last digits).
  void week_time(core::GpsTime t);

  /// A quoted JSON string: '"' and '\\' escaped, \b \f \n \r \t as such, other control characters
  /// as \u00XX; bytes that are not well-formed UTF-8 become U+FFFD (one per maximal ill-formed
  /// subsequence, as Unicode recommends and Python's errors="replace" does), so the output is
  /// always valid JSON whatever bytes a receiver sent.
  void json_string(const char* text, std::size_t length);

  /// The length written, or 0 if the row overflowed.
  [[nodiscard]] std::size_t length() const { return overflow_ ? 0 : length_; }
  [[nodiscard]] bool overflowed() const { return overflow_; }

 private:
  template <typename Integer>
  void integer(Integer value) {
    if (overflow_) return;
    const std::to_chars_result r = std::to_chars(out_ + length_, out_ + capacity_, value);
    if (r.ec != std::errc()) {
      overflow_ = true;
      return;
    }
    length_ = static_cast<std::size_t>(r.ptr - out_);
  }

  char* out_;
  std::size_t capacity_;
  std::size_t length_ = 0;
  bool overflow_ = false;
};

}  // namespace georef::firmware
