#include "georef/firmware/text_row.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>

#include "georef/core/gps_week.hpp"

namespace georef::firmware {
namespace {

// The bytes a well-formed UTF-8 sequence may have after its lead byte `lead`: how many, and the
// range of the first of them (the others are always 0x80..0xBF). 0 for a byte that cannot start a
// sequence (a continuation byte, an overlong lead C0/C1, F5..FF).
struct Utf8Lead {
  int continuation_bytes;
  unsigned char first_min;
  unsigned char first_max;
};

Utf8Lead utf8_lead(unsigned char lead) {
  if (lead >= 0xC2 && lead <= 0xDF) return {1, 0x80, 0xBF};
  if (lead == 0xE0) return {2, 0xA0, 0xBF};  // not overlong
  if (lead == 0xED) return {2, 0x80, 0x9F};  // not a surrogate
  if (lead >= 0xE1 && lead <= 0xEF) return {2, 0x80, 0xBF};
  if (lead == 0xF0) return {3, 0x90, 0xBF};  // not overlong
  if (lead == 0xF4) return {3, 0x80, 0x8F};  // not above U+10FFFF
  if (lead >= 0xF1 && lead <= 0xF3) return {3, 0x80, 0xBF};
  return {0, 0, 0};
}

// The length of the well-formed UTF-8 sequence starting at text[0], or the negated length of
// the maximal ill-formed subsequence there (at least 1 byte) that one U+FFFD replaces.
int utf8_sequence(const unsigned char* text, std::size_t length) {
  const Utf8Lead lead = utf8_lead(text[0]);
  if (lead.continuation_bytes == 0) return -1;
  for (int k = 1; k <= lead.continuation_bytes; ++k) {
    if (static_cast<std::size_t>(k) >= length) return -k;  // cut off by the end
    const unsigned char min = k == 1 ? lead.first_min : 0x80;
    const unsigned char max = k == 1 ? lead.first_max : 0xBF;
    if (text[k] < min || text[k] > max) return -k;  // text[k] starts the next sequence
  }
  return lead.continuation_bytes + 1;
}

__extension__ typedef unsigned __int128 Uint128;  // GCC and Clang: the exact products below

// 10^0 .. 10^19.
constexpr auto kPow10 = [] {
  std::array<std::uint64_t, 20> table{};
  std::uint64_t p = 1;
  for (std::uint64_t& entry : table) {
    entry = p;
    p *= 10;
  }
  return table;
}();

// printf("%.Nf", value) into [first, last) by exact integer arithmetic, for finite values whose
// |value| * 10^N is below 10^19 and N <= 17: nullptr for the others (and when it does not fit),
// which std::to_chars formats. With |value| = f * 2^-s (f the significand, an integer below
// 2^53), |value| * 10^N = f 10^N / 2^s exactly (f 10^N < 2^110): its integer part, rounded half
// to even on the remainder, is what glibc prints (the exact binary value rounded in the default
// rounding mode). Several times faster than to_chars' general algorithm, which matters for the
// CSV: most of a row's cost is its dozen fixed-point numbers.
char* fixed_exact(double value, int decimals, char* first, char* last) {
  if (decimals < 0 || decimals > 17) return nullptr;
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  const int biased_exponent = static_cast<int>(bits >> 52 & 0x7FF);
  std::uint64_t f = bits & ((std::uint64_t{1} << 52) - 1);
  int s = 0;
  if (biased_exponent == 0x7FF) return nullptr;  // nan, inf: to_chars spells them as printf
  if (biased_exponent == 0) {
    if (f != 0) return nullptr;  // subnormal: to_chars
  } else {
    f |= std::uint64_t{1} << 52;
    s = 1075 - biased_exponent;
    if (s < 0 || s > 120) return nullptr;  // an integer above 2^53, or tiny: to_chars
  }
  const Uint128 scaled = static_cast<Uint128>(f) * kPow10[static_cast<std::size_t>(decimals)];
  Uint128 rounded = scaled >> s;
  if (s > 0) {
    const Uint128 remainder = scaled & ((static_cast<Uint128>(1) << s) - 1);
    const Uint128 half = static_cast<Uint128>(1) << (s - 1);
    if (remainder > half || (remainder == half && (rounded & 1) != 0)) ++rounded;
  }
  if (rounded >= kPow10[19]) return nullptr;
  std::uint64_t q = static_cast<std::uint64_t>(rounded);
  // Digits of q (0 for q = 0), from its bit width: log10(2) ~ 1233 / 4096.
  const int guess = static_cast<int>(std::bit_width(q)) * 1233 >> 12;
  const int digits = guess + (q >= kPow10[static_cast<std::size_t>(guess)] ? 1 : 0);
  const int shown = digits > decimals ? digits : decimals + 1;  // "0.xxx" has its 0
  const bool negative = (bits >> 63) != 0;  // -0.0 and what rounds to 0 keep the sign
  const int length = (negative ? 1 : 0) + shown + (decimals > 0 ? 1 : 0);
  if (length > last - first) return nullptr;
  // Backwards, two digits at a time, straight into place: the fraction, the point, the integer.
  static constexpr char kPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";
  char* out = first + length;
  int fraction = decimals;
  for (; fraction >= 2; fraction -= 2) {
    out -= 2;
    std::memcpy(out, kPairs + 2 * (q % 100), 2);
    q /= 100;
  }
  if (fraction == 1) {
    *--out = static_cast<char>('0' + q % 10);
    q /= 10;
  }
  if (decimals > 0) *--out = '.';
  while (q >= 100) {
    out -= 2;
    std::memcpy(out, kPairs + 2 * (q % 100), 2);
    q /= 100;
  }
  if (q >= 10) {
    out -= 2;
    std::memcpy(out, kPairs + 2 * q, 2);
  } else {
    *--out = static_cast<char>('0' + q);
  }
  if (negative) *--out = '-';
  return first + length;
}

}  // namespace

void TextRow::fixed(double value, int decimals) {
  if (overflow_) return;
  char* const end = fixed_exact(value, decimals, out_ + length_, out_ + capacity_);
  if (end != nullptr) {
    length_ = static_cast<std::size_t>(end - out_);
    return;
  }
  // libstdc++'s to_chars with a precision is exact (Ryu printf), as glibc's printf is, and spells
  // nan/inf as printf does; the test compares both paths with snprintf.
  const std::to_chars_result r =
      std::to_chars(out_ + length_, out_ + capacity_, value, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) {
    overflow_ = true;
    return;
  }
  length_ = static_cast<std::size_t>(r.ptr - out_);
}

void TextRow::shortest(double value) {
  if (overflow_) return;
  if (!std::isfinite(value)) {
    literal("null");
    return;
  }
  char* const first = out_ + length_;
  const std::to_chars_result r = std::to_chars(first, out_ + capacity_, value);
  if (r.ec != std::errc()) {
    overflow_ = true;
    return;
  }
  char* const end = r.ptr;
  length_ = static_cast<std::size_t>(end - out_);
  // Integral digits only ("333708", "-0", not "1e+22" or "0.5"): mark them as floating point.
  for (const char* c = first; c != end; ++c) {
    if (*c != '-' && (*c < '0' || *c > '9')) return;
  }
  literal(".0");
}

void TextRow::week_time(core::GpsTime t) {
  // to_week_time floors: ns_of_week is in [0, one week) whatever the sign of t, so the fraction
  // is never negative and always has exactly nine digits.
  const core::GpsWeekTime wt = core::to_week_time(t);
  signed_integer(wt.week);
  character(',');
  signed_integer(wt.ns_of_week / core::kNsPerSecond);
  character('.');
  if (overflow_) return;
  if (capacity_ - length_ < 9) {
    overflow_ = true;
    return;
  }
  std::int64_t fraction_ns = wt.ns_of_week % core::kNsPerSecond;
  for (int i = 8; i >= 0; --i) {
    out_[length_ + static_cast<std::size_t>(i)] = static_cast<char>('0' + fraction_ns % 10);
    fraction_ns /= 10;
  }
  length_ += 9;
}

void TextRow::json_string(const char* text, std::size_t length) {
  static constexpr char kHex[] = "0123456789abcdef";
  const auto* bytes = reinterpret_cast<const unsigned char*>(text);
  character('"');
  std::size_t i = 0;
  while (i < length && !overflow_) {
    // Runs of bytes that need nothing are copied at once.
    std::size_t run = i;
    while (run < length && bytes[run] >= 0x20 && bytes[run] < 0x80 && bytes[run] != '"' &&
           bytes[run] != '\\') {
      ++run;
    }
    this->text(text + i, run - i);
    i = run;
    if (i == length) break;
    const unsigned char b = bytes[i];
    if (b >= 0x80) {
      const int n = utf8_sequence(bytes + i, length - i);
      if (n > 0) {
        this->text(text + i, static_cast<std::size_t>(n));
        i += static_cast<std::size_t>(n);
      } else {
        literal("\xEF\xBF\xBD");  // U+FFFD REPLACEMENT CHARACTER
        i += static_cast<std::size_t>(-n);
      }
      continue;
    }
    ++i;
    switch (b) {
      case '"':
        literal("\\\"");
        break;
      case '\\':
        literal("\\\\");
        break;
      case '\b':
        literal("\\b");
        break;
      case '\f':
        literal("\\f");
        break;
      case '\n':
        literal("\\n");
        break;
      case '\r':
        literal("\\r");
        break;
      case '\t':
        literal("\\t");
        break;
      default: {
        const char escape[6] = {'\\', 'u', '0', '0', kHex[b >> 4], kHex[b & 0xF]};
        this->text(escape, sizeof escape);
      }
    }
  }
  character('"');
}

}  // namespace georef::firmware
