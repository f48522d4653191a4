// TextRow against what it replaces: printf for fixed decimals, integers and the week time,
// std::to_chars for JSON numbers (and strtod reading them back), and an independent UTF-8 check
// for JSON strings. Exact comparisons over random and edge values.
#include <gtest/gtest.h>

#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "georef/core/gps_week.hpp"
#include "georef/firmware/text_row.hpp"

namespace georef::firmware {
namespace {

template <typename Append>
std::string row_text(Append&& append, std::size_t capacity = 4096) {
  std::vector<char> buffer(capacity);
  TextRow row(buffer.data(), buffer.size());
  append(row);
  EXPECT_FALSE(row.overflowed());
  return std::string(buffer.data(), row.length());
}

std::string printf_fixed(double value, int decimals) {
  std::vector<char> b(1024);
  const int n = std::snprintf(b.data(), b.size(), "%.*f", decimals, value);
  return std::string(b.data(), static_cast<std::size_t>(n));
}

double from_bits(std::uint64_t bits) {
  double d;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

std::uint64_t to_bits(double d) {
  std::uint64_t bits;
  std::memcpy(&bits, &d, sizeof bits);
  return bits;
}

// What georef's rows hold: angles, coordinates, sigmas, and values of every magnitude; also
// exact binary ties (k + 0.5) / 2^j, where round-half-even decides.
std::vector<double> sample_values(std::size_t count, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::vector<double> values = {0.0,
                                -0.0,
                                0.5,
                                1.5,
                                2.5,
                                -0.5,
                                0.125,
                                0.375,
                                -0.00001,
                                -0.00004999,
                                1e-300,
                                -1e-300,
                                5e-324,
                                1e15,
                                1e16,
                                1e22,
                                1e23,
                                9007199254740993.0,
                                123456789.123456789,
                                333708.04000000004,
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::lowest(),
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min()};
  std::uniform_real_distribution<double> angle(-360.0, 360.0);
  std::uniform_real_distribution<double> small(-1e-3, 1e-3);
  std::uniform_int_distribution<int> exponent(-30, 30);
  std::uniform_int_distribution<std::int64_t> mantissa(-(std::int64_t{1} << 40),
                                                       std::int64_t{1} << 40);
  std::uniform_int_distribution<int> shift(1, 40);
  while (values.size() < count) {
    switch (values.size() % 5) {
      case 0:
        values.push_back(angle(random));
        break;
      case 1:
        values.push_back(small(random));
        break;
      case 2:
        values.push_back(angle(random) * std::pow(10.0, exponent(random)));
        break;
      case 3:  // a tie at some number of decimals
        values.push_back(std::ldexp(static_cast<double>(2 * mantissa(random) + 1), -shift(random)));
        break;
      default: {  // any finite bit pattern
        const double d = from_bits(random());
        if (std::isfinite(d)) values.push_back(d);
      }
    }
  }
  return values;
}

TEST(TextRow, FixedIsPrintfByteForByte) {
  for (const double value : sample_values(200'000, 1)) {
    for (const int decimals : {0, 1, 3, 4, 6, 9, 10, 17}) {
      ASSERT_EQ(row_text([&](TextRow& r) { r.fixed(value, decimals); }),
                printf_fixed(value, decimals))
          << "value bits " << std::hex << to_bits(value) << " decimals " << std::dec << decimals;
    }
  }
}

TEST(TextRow, FixedSpellsNegativeZeroAndNonFiniteAsPrintf) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(row_text([](TextRow& r) { r.fixed(-0.0, 4); }), "-0.0000");
  EXPECT_EQ(row_text([](TextRow& r) { r.fixed(-0.00004, 4); }), "-0.0000");
  EXPECT_EQ(row_text([](TextRow& r) { r.fixed(0.00005, 4); }), "0.0001");
  EXPECT_EQ(row_text([](TextRow& r) { r.fixed(0.125, 2); }), "0.12");  // half to even
  EXPECT_EQ(row_text([](TextRow& r) { r.fixed(2.5, 0); }), "2");
  for (const double v : {nan, -nan, inf, -inf}) {
    for (const int decimals : {0, 4, 10}) {
      EXPECT_EQ(row_text([&](TextRow& r) { r.fixed(v, decimals); }), printf_fixed(v, decimals));
    }
  }
  EXPECT_EQ(row_text([&](TextRow& r) { r.fixed(nan, 4); }), "nan");
  EXPECT_EQ(row_text([&](TextRow& r) { r.fixed(-nan, 4); }), "-nan");
  EXPECT_EQ(row_text([&](TextRow& r) { r.fixed(-inf, 4); }), "-inf");
}

// to_chars' shortest form, with ".0" after integral digits: what shortest() promises.
std::string expected_shortest(double value) {
  if (!std::isfinite(value)) return "null";
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, value);
  std::string s(b, r.ptr);
  if (s.find_first_not_of("-0123456789") == std::string::npos) s += ".0";
  return s;
}

bool is_json_number(const std::string& s) {
  std::size_t i = 0;
  if (i < s.size() && s[i] == '-') ++i;
  if (i >= s.size()) return false;
  if (s[i] == '0') {
    ++i;
  } else if (s[i] >= '1' && s[i] <= '9') {
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
  } else {
    return false;
  }
  if (i < s.size() && s[i] == '.') {
    ++i;
    const std::size_t start = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    if (i == start) return false;
  }
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    const std::size_t start = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    if (i == start) return false;
  }
  return i == s.size();
}

void expect_shortest(double value) {
  const std::string s = row_text([&](TextRow& r) { r.shortest(value); });
  ASSERT_EQ(s, expected_shortest(value)) << "value bits " << std::hex << to_bits(value);
  ASSERT_TRUE(is_json_number(s)) << s;
  ASSERT_EQ(to_bits(std::strtod(s.c_str(), nullptr)), to_bits(value)) << s;
}

TEST(TextRow, ShortestIsToCharsAndReadsBackAsTheSameDouble) {
  for (const double value : sample_values(300'000, 2)) expect_shortest(value);
}

// Values read from decimal text (NMEA fields, configuration) have short forms, where fixed and
// scientific notation compete and an integral value gets its ".0".
TEST(TextRow, ShortestOfDecimalLookingValues) {
  std::mt19937_64 random(3);
  std::uniform_int_distribution<int> digits(1, 17);
  std::uniform_int_distribution<int> point(-12, 18);
  for (int i = 0; i < 300'000; ++i) {
    std::string text = (i % 2) ? "-" : "";
    const int n = digits(random);
    for (int d = 0; d < n; ++d) text += static_cast<char>('0' + random() % 10);
    text += 'e';
    text += std::to_string(point(random) - n);
    expect_shortest(std::strtod(text.c_str(), nullptr));
  }
  // Powers of two, where the ulp below is half the ulp above, and their neighbours.
  for (int p = -30; p <= 52; ++p) {
    double v = std::ldexp(1.0, p);
    for (int i = 0; i < 4; ++i) v = std::nextafter(v, 0.0);
    for (int i = 0; i < 9; ++i, v = std::nextafter(v, 1e300)) {
      expect_shortest(v);
      expect_shortest(-v);
    }
  }
  // Around powers of ten, where the notation and the number of digits change.
  for (int e = -9; e <= 16; ++e) {
    const double p = std::pow(10.0, e);
    for (const double v : {p, std::nextafter(p, 0.0), std::nextafter(p, 1e300), 5 * p, 9.5 * p,
                           0.999999999999999 * p, 999999999999999.0 * p / 1e15}) {
      expect_shortest(v);
      expect_shortest(-v);
    }
  }
}

TEST(TextRow, ShortestWritesNonFiniteAsNullAndIntegralValuesAsFloatingPoint) {
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(std::nan("")); }), "null");
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(-std::numeric_limits<double>::infinity()); }),
            "null");
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(333708.0); }), "333708.0");
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(-0.0); }), "-0.0");
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(0.0); }), "0.0");
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(10.51); }), "10.51");
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(1e22); }), "1e+22");
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(0.001); }), "0.001");   // as long: fixed
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(0.0001); }), "1e-04");  // shorter
  EXPECT_EQ(row_text([](TextRow& r) { r.shortest(120000.0); }), "120000.0");
}

TEST(TextRow, IntegersArePrintf) {
  std::mt19937_64 random(4);
  std::vector<std::uint64_t> values = {
      0, 1, 9, 10, 99, 100, std::numeric_limits<std::uint64_t>::max()};
  for (int i = 0; i < 100'000; ++i) values.push_back(random() >> (random() % 64));
  char b[64];
  for (const std::uint64_t u : values) {
    std::snprintf(b, sizeof b, "%" PRIu64, u);
    ASSERT_EQ(row_text([&](TextRow& r) { r.unsigned_integer(u); }), b);
    const auto s = static_cast<std::int64_t>(u);
    std::snprintf(b, sizeof b, "%" PRId64, s);
    ASSERT_EQ(row_text([&](TextRow& r) { r.signed_integer(s); }), b);
  }
  std::snprintf(b, sizeof b, "%" PRId64, std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(
      row_text([](TextRow& r) { r.signed_integer(std::numeric_limits<std::int64_t>::min()); }), b);
}

// The format the EO log and `georef decode` printed with snprintf.
std::string printf_week_time(core::GpsTime t) {
  const core::GpsWeekTime wt = core::to_week_time(t);
  char b[64];
  std::snprintf(b, sizeof b, "%" PRId32 ",%" PRId64 ".%09" PRId64, wt.week,
                wt.ns_of_week / core::kNsPerSecond, wt.ns_of_week % core::kNsPerSecond);
  return b;
}

TEST(TextRow, WeekTimeIsThePrintfFormatToTheNanosecond) {
  std::mt19937_64 random(5);
  std::vector<std::int64_t> ns = {0,
                                  1,
                                  999'999'999,
                                  1'000'000'000,
                                  core::kNsPerWeek - 1,
                                  core::kNsPerWeek,
                                  -1,
                                  -core::kNsPerWeek};
  std::uniform_int_distribution<std::int64_t> any(-core::kNsPerWeek * 3000,
                                                  core::kNsPerWeek * 3000);
  for (int i = 0; i < 100'000; ++i) ns.push_back(any(random));
  for (const std::int64_t n : ns) {
    core::GpsTime t;
    t.ns = n;
    ASSERT_EQ(row_text([&](TextRow& r) { r.week_time(t); }), printf_week_time(t)) << n;
  }
  core::GpsTime t = core::gps_time_from_week(2238, 93'784 * core::kNsPerSecond + 5);
  EXPECT_EQ(row_text([&](TextRow& r) { r.week_time(t); }), "2238,93784.000000005");
}

// An independent reading of UTF-8: a sequence is well formed when it decodes to a scalar value
// (not overlong, not a surrogate, at most U+10FFFF); an ill-formed part is replaced, one U+FFFD
// each, as far as it is the start of some well-formed sequence (found by trying every ending).
bool well_formed(const std::string& text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  if (n == 1) return s[0] < 0x80;
  const unsigned lead_bits[] = {0, 0, 0x1F, 0x0F, 0x07};
  if (n < 2 || n > 4) return false;
  const unsigned char lead_mask = static_cast<unsigned char>(0xFF << (7 - n));
  const unsigned char lead_value = static_cast<unsigned char>(0xFF << (8 - n));
  if ((s[0] & lead_mask) != lead_value) return false;
  std::uint32_t c = s[0] & lead_bits[n];
  for (std::size_t i = 1; i < n; ++i) {
    if ((s[i] & 0xC0) != 0x80) return false;
    c = (c << 6) | (s[i] & 0x3F);
  }
  const std::uint32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
  return c >= min[n] && c <= 0x10FFFF && !(c >= 0xD800 && c <= 0xDFFF);
}

bool starts_well_formed(std::string prefix) {
  if (well_formed(prefix)) return true;
  if (prefix.size() >= 4) return false;
  prefix.push_back('\0');
  // The ends of every range a continuation byte is checked against stand for all of them.
  static constexpr unsigned char kEnds[] = {0x80, 0x8F, 0x90, 0x9F, 0xA0, 0xBF};
  for (const unsigned char b : kEnds) {
    prefix.back() = static_cast<char>(b);
    if (starts_well_formed(prefix)) return true;
  }
  return false;
}

std::string reference_json_string(const std::string& in) {
  std::string text;  // well-formed UTF-8
  std::size_t i = 0;
  while (i < in.size()) {
    std::size_t taken = 0;
    for (std::size_t n = 1; n <= 4 && i + n <= in.size(); ++n) {
      if (well_formed(in.substr(i, n))) taken = n;
    }
    if (taken > 0) {
      text.append(in, i, taken);
      i += taken;
      continue;
    }
    std::size_t bad = 1;  // the longest prefix that could still have become well formed
    while (i + bad < in.size() && bad < 3 && starts_well_formed(in.substr(i, bad + 1))) ++bad;
    if (!starts_well_formed(in.substr(i, 1))) bad = 1;
    text += "\xEF\xBF\xBD";
    i += bad;
  }
  std::string out = "\"";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"') {
      out += "\\\"";
    } else if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\b') {
      out += "\\b";
    } else if (c == '\f') {
      out += "\\f";
    } else if (u < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", u);
      out += b;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_string(const std::string& in) {
  return row_text([&](TextRow& r) { r.json_string(in.data(), in.size()); });
}

TEST(TextRow, JsonStringEscapes) {
  EXPECT_EQ(json_string("mark event on input 1"), "\"mark event on input 1\"");
  const char controls[] = "a\"b\\c\n\r\t\b\f\x01\x1f\x7f/";
  EXPECT_EQ(json_string(std::string(controls, sizeof controls - 1)),
            "\"a\\\"b\\\\c\\n\\r\\t\\b\\f\\u0001\\u001f\x7f/\"");
  EXPECT_EQ(json_string(std::string("\0x", 2)), "\"\\u0000x\"");
  EXPECT_EQ(json_string("\xC3\xA9t\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x9B\xB0"),
            "\"\xC3\xA9t\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x9B\xB0\"");  // kept as they are
}

TEST(TextRow, JsonStringReplacesIllFormedUtf8) {
#define FFFD "\xEF\xBF\xBD"
  // Unicode 15, table 3-8: one U+FFFD per maximal subpart.
  EXPECT_EQ(json_string("\x61\xF1\x80\x80\xE1\x80\xC2\x62\x80\x63\x80\xBF\x64"),
            "\"a" FFFD FFFD FFFD "b" FFFD "c" FFFD FFFD "d\"");
  EXPECT_EQ(json_string("\xC0\xAF"), "\"" FFFD FFFD "\"");                    // overlong '/'
  EXPECT_EQ(json_string("\xED\xA0\x80"), "\"" FFFD FFFD FFFD "\"");           // a surrogate
  EXPECT_EQ(json_string("\xF4\x90\x80\x80"), "\"" FFFD FFFD FFFD FFFD "\"");  // > U+10FFFF
  EXPECT_EQ(json_string("ok\xE2\x82"), "\"ok" FFFD "\"");                     // cut off at the end
  EXPECT_EQ(json_string("\xFF"), "\"" FFFD "\"");
#undef FFFD
}

TEST(TextRow, JsonStringOfRandomBytesIsTheReference) {
  std::mt19937_64 random(6);
  for (int i = 0; i < 50'000; ++i) {
    std::string in(random() % 24, '\0');
    for (char& c : in) {
      const std::uint64_t r = random();
      // Mostly bytes that matter: controls, quotes, leads and continuations.
      switch (r % 6) {
        case 0:
          c = static_cast<char>(r >> 8 & 0x1F);
          break;
        case 1:
          c = "\"\\/az"[(r >> 8) % 5];
          break;
        case 2:
          c = static_cast<char>(0x80 | (r >> 8 & 0x3F));
          break;
        case 3:
          c = static_cast<char>(0xC0 | (r >> 8 & 0x3F));
          break;
        default:
          c = static_cast<char>(r >> 8);
      }
    }
    ASSERT_EQ(json_string(in), reference_json_string(in)) << "case " << i;
  }
}

TEST(TextRow, OverflowIsTrackedOnce) {
  char b[8];
  TextRow row(b, sizeof b);
  row.literal("1234567");
  row.character('8');  // fills it exactly
  EXPECT_FALSE(row.overflowed());
  EXPECT_EQ(row.length(), 8u);
  row.character('9');
  EXPECT_TRUE(row.overflowed());
  EXPECT_EQ(row.length(), 0u);
  TextRow small(b, 3);
  small.fixed(1.5, 4);  // "1.5000" does not fit
  small.literal("ab");  // would fit, but the row is already lost
  EXPECT_EQ(small.length(), 0u);
  for (int k = 0; k < 6; ++k) {
    TextRow r(b, static_cast<std::size_t>(k));
    switch (k % 3) {
      case 0:
        r.shortest(-12.25);  // 6 bytes
        break;
      case 1:
        r.json_string("\"x\"", 3);  // 8 bytes
        break;
      default:
        r.unsigned_integer(123456);  // 6 bytes
    }
    EXPECT_EQ(r.length(), 0u) << k;
  }
  TextRow week(b, sizeof b);
  week.week_time(core::GpsTime{});  // "0,0.000000000" is 13 bytes
  EXPECT_EQ(week.length(), 0u);
}

}  // namespace
}  // namespace georef::firmware
