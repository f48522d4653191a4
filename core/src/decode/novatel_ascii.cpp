// NovAtel ASCII logs: "#NAMEA,<9 header fields>;<body>*xxxxxxxx" and "%NAMEA,week,seconds;<body>*
// xxxxxxxx". Fields are comma-separated, enumerations printed as names, numbers in C locale.
#include <charconv>
#include <cstring>
#include <initializer_list>
#include <string_view>

#include "georef/core/decode/fix_status.hpp"
#include "georef/core/decode/novatel_crc.hpp"
#include "georef/core/decode/novatel_decoder.hpp"
#include "georef/core/gps_week.hpp"

namespace georef::core::decode {
namespace {

constexpr std::size_t kCrcDigits = 8;
constexpr std::size_t kMaxFields = 32;  // the longest log read (INSPVAX) has 23 body fields
constexpr std::size_t kLongHeaderFields = 10, kShortHeaderFields = 3;

struct NameCode {
  std::string_view name;
  std::uint32_t code;
};

// Log names (without the trailing 'A' of the ASCII form) and their ids.
constexpr NameCode kLogs[] = {
    {"INSPVAX", novatel::id::kInspvax},     {"INSPVA", novatel::id::kInspva},
    {"INSPVAS", novatel::id::kInspvas},     {"INSSTDEV", novatel::id::kInsstdev},
    {"INSSTDEVS", novatel::id::kInsstdevs}, {"TIME", novatel::id::kTime},
    {"MARKTIME", novatel::id::kMarkTime},   {"MARK1TIME", novatel::id::kMark1Time},
    {"MARK2TIME", novatel::id::kMark2Time}, {"MARK3TIME", novatel::id::kMark3Time},
    {"MARK4TIME", novatel::id::kMark4Time}, {"MARKPOS", novatel::id::kMarkPos},
    {"MARK2POS", novatel::id::kMark2Pos},   {"MARK3POS", novatel::id::kMark3Pos},
    {"MARK4POS", novatel::id::kMark4Pos},   {"MARK1PVA", novatel::id::kMark1Pva},
    {"MARK2PVA", novatel::id::kMark2Pva},   {"MARK3PVA", novatel::id::kMark3Pva},
    {"MARK4PVA", novatel::id::kMark4Pva},
};

constexpr NameCode kTimeStatus[] = {
    {"UNKNOWN", 20},        {"APPROXIMATE", 60},     {"COARSEADJUSTING", 80},
    {"COARSE", 100},        {"COARSESTEERING", 120}, {"FREEWHEELING", 130},
    {"FINEADJUSTING", 140}, {"FINE", 160},           {"FINEBACKUPSTEERING", 170},
    {"FINESTEERING", 180},  {"SATTIME", 200},        {"EXACT", novatel::time_status::kExact},
};

constexpr NameCode kInsStatus[] = {
    {"INS_INACTIVE", 0},
    {"INS_ALIGNING", 1},
    {"INS_HIGH_VARIANCE", 2},
    {"INS_SOLUTION_GOOD", 3},
    {"INS_SOLUTION_FREE", 6},
    {"INS_ALIGNMENT_COMPLETE", 7},
    {"DETERMINING_ORIENTATION", 8},
    {"WAITING_INITIALPOS", 9},
    {"WAITING_AZIMUTH", 10},
    {"INITIALIZING_BIASES", 11},
    {"MOTION_DETECT", 12},
};

constexpr NameCode kUtcStatus[] = {{"INVALID", 0}, {"VALID", 1}, {"WARNING", 2}};

constexpr NameCode kSolStatus[] = {
    {"SOL_COMPUTED", 0}, {"INSUFFICIENT_OBS", 1}, {"NO_CONVERGENCE", 2}, {"SINGULARITY", 3},
    {"COV_TRACE", 4},    {"TEST_DIST", 5},        {"COLD_START", 6},     {"V_H_LIMIT", 7},
    {"VARIANCE", 8},     {"RESIDUALS", 9},
};

bool is_hex(std::uint8_t c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}

// Splits `text` at `separator` into at most kMaxFields fields; returns kMaxFields + 1 if more.
std::size_t split(std::string_view text, char separator, std::string_view* fields) {
  std::size_t count = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(separator, start);
    if (count == kMaxFields) return kMaxFields + 1;
    fields[count++] = text.substr(start, end == std::string_view::npos ? end : end - start);
    if (end == std::string_view::npos) return count;
    start = end + 1;
  }
}

bool to_double(std::string_view f, double& out) {
  if (f.empty()) return false;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), out);
  return ec == std::errc() && end == f.data() + f.size();
}

bool to_int(std::string_view f, std::int64_t& out) {
  if (f.empty()) return false;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), out);
  return ec == std::errc() && end == f.data() + f.size();
}

// An enumeration printed as a name (or, by abbreviated settings, a number).
template <std::size_t N>
std::uint32_t enum_code(std::string_view f, const NameCode (&table)[N]) {
  for (const NameCode& e : table) {
    if (e.name == f) return e.code;
  }
  std::int64_t v = 0;
  if (to_int(f, v) && v >= 0 && v < 0xFFFF) return static_cast<std::uint32_t>(v);
  return novatel::kUnknownCode;
}

// Header time from week and seconds fields: false if they are not numbers.
bool set_header_time(novatel::LogHeader& h, std::string_view week_f, std::string_view sec_f) {
  std::int64_t week = 0;
  double seconds = 0.0;
  if (!to_int(week_f, week) || !to_double(sec_f, seconds)) return false;
  if (week >= 0 && week <= kMaxGpsWeek) {
    if (const auto t = gps_time_from_week_seconds(static_cast<std::int32_t>(week), seconds)) {
      h.t = *t;
      h.time_ok = true;
    }
  }
  h.time_valid =
      h.time_ok && (h.short_header ? week != 0 : novatel::time_status_valid(h.time_status));
  return true;
}

// Reads `count` doubles from fields[first...] into the pointed-to variables.
bool doubles(const std::string_view* fields, std::size_t first,
             std::initializer_list<double*> out) {
  std::size_t i = first;
  for (double* d : out) {
    if (!to_double(fields[i++], *d)) return false;
  }
  return true;
}

bool read_sigmas(const std::string_view* f, std::size_t first, novatel::Sigmas& s) {
  return doubles(f, first,
                 {&s.lat_m, &s.lon_m, &s.height_m, &s.vn, &s.ve, &s.vu, &s.roll_deg, &s.pitch_deg,
                  &s.azimuth_deg});
}

// INSPVA / INSPVAS / MARKxPVA: week, seconds, lat, lon, height, vN, vE, vU, roll, pitch,
// azimuth, status.
bool read_pva(const std::string_view* f, novatel::InsPva& v) {
  v.ins_status = enum_code(f[11], kInsStatus);
  return to_int(f[0], v.week) && doubles(f, 1,
                                         {&v.seconds, &v.lat_deg, &v.lon_deg, &v.height_m, &v.vn,
                                          &v.ve, &v.vu, &v.roll_deg, &v.pitch_deg, &v.azimuth_deg});
}

// INSPVAX: INS status, pos type, lat, lon, height MSL, undulation, vN, vE, vU, roll, pitch,
// azimuth, nine sigmas, extended status (hex), time since update.
bool read_pvax(const std::string_view* f, novatel::InsPvax& v) {
  v.ins_status = enum_code(f[0], kInsStatus);
  return doubles(f, 2,
                 {&v.lat_deg, &v.lon_deg, &v.msl_height_m, &v.undulation_m, &v.vn, &v.ve, &v.vu,
                  &v.roll_deg, &v.pitch_deg, &v.azimuth_deg}) &&
         read_sigmas(f, 12, v.sigmas);
}

// MARKxPOS (BESTPOS): sol status, pos type, lat, lon, height MSL, undulation, datum, lat/lon/
// height sigma, station id, ... (21 fields).
bool read_mark_pos(const std::string_view* f, novatel::MarkPos& v) {
  v.sol_status = enum_code(f[0], kSolStatus);
  // The name, or its number where a receiver prints one ("0"); neither: not a known type.
  std::uint32_t code = 0;
  if (fix_status::novatel_position_type_from_name(f[1], code)) {
    v.pos_type = code;
  } else {
    v.pos_type = f[1] == "0" ? 0u : novatel::kUnknownCode;
  }
  return doubles(f, 2, {&v.lat_deg, &v.lon_deg, &v.msl_height_m, &v.undulation_m}) &&
         doubles(f, 7, {&v.sigma_lat_m, &v.sigma_lon_m, &v.sigma_height_m});
}

}  // namespace

NovatelDecoderBase::ScanResult NovatelAsciiDecoder::scan(const std::uint8_t* p, std::size_t n) {
  if (trailer_ > 0) {
    // The CR LF after an accepted log is part of it, so that it is not counted as garbage.
    const int allowed = trailer_;
    trailer_ = 0;
    if (p[0] == '\r' && allowed == 2) {
      trailer_ = 1;
      return {Scan::kTrailer, 1};
    }
    if (p[0] == '\n') return {Scan::kTrailer, 1};
  }
  if (p[0] != '#' && p[0] != '%') {
    // Up to the next possible start, by memchr (vectorised by the C library): on a mixed port
    // the binary logs are foreign bytes here, 32 kB a second at 200 Hz INSPVAX, and a loop over
    // them was a sixth of georefd's instructions (docs/performance.md).
    const void* hash = std::memchr(p + 1, '#', n - 1);
    const std::size_t to_hash =
        hash != nullptr ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(hash) - p) : n;
    const void* percent = std::memchr(p + 1, '%', to_hash - 1);
    const std::size_t run =
        percent != nullptr ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(percent) - p)
                           : to_hash;
    return {Scan::kNotStart, run};
  }
  // Find the '*': every character before it must be printable.
  std::size_t star = 0;
  for (std::size_t i = checked_ > 0 ? checked_ : 1; i < n; ++i) {
    if (p[i] == '*') {
      star = i;
      break;
    }
    if (p[i] < 0x20 || p[i] > 0x7E) return {Scan::kBroken, 0};
    checked_ = i + 1;
  }
  if (star == 0) {
    // No room left for the '*' and the CRC digits.
    if (n + 1 + kCrcDigits > capacity::kDecoderFrameBytes) return {Scan::kOversize, 0};
    return {};
  }
  const std::size_t total = star + 1 + kCrcDigits;
  if (total > capacity::kDecoderFrameBytes) return {Scan::kOversize, 0};
  if (n < total) {
    for (std::size_t i = star + 1; i < n; ++i) {
      if (!is_hex(p[i])) return {Scan::kBroken, 0};
    }
    return {};
  }
  std::uint32_t printed = 0;
  for (std::size_t i = star + 1; i < total; ++i) {
    if (!is_hex(p[i])) return {Scan::kBroken, 0};
    const std::uint8_t c = p[i];
    const std::uint32_t digit = c <= '9' ? c - '0' : (c | 0x20u) - 'a' + 10u;
    printed = (printed << 4) | digit;
  }
  if (novatel_crc32(p + 1, star - 1) != printed) return {Scan::kChecksumFail, 0};
  return {Scan::kFrame, total};
}

NovatelDecoderBase::Parse NovatelAsciiDecoder::parse(const std::uint8_t* frame, std::size_t n,
                                                     ParsedLog& out) {
  // The text between the sync character and '*'.
  const std::string_view text(reinterpret_cast<const char*>(frame) + 1, n - 2 - kCrcDigits);
  const std::size_t semicolon = text.find(';');
  if (semicolon == std::string_view::npos) return Parse::kMalformed;
  novatel::LogHeader& h = out.header;
  h.protocol = Protocol::kNovatelAscii;
  h.short_header = frame[0] == '%';

  std::string_view header_fields[kMaxFields];
  const std::size_t header_count = split(text.substr(0, semicolon), ',', header_fields);
  const std::string_view name = header_fields[0];
  // Only the ASCII form ("...A") is a log this decoder reads.
  if (name.size() < 2 || name.back() != 'A') return Parse::kUnknown;
  const std::string_view log_name = name.substr(0, name.size() - 1);
  std::uint32_t id = 0;
  bool known = false;
  for (const NameCode& e : kLogs) {
    if (e.name == log_name) {
      id = e.code;
      known = true;
    }
  }
  if (!known) return Parse::kUnknown;
  h.message_id = static_cast<std::uint16_t>(id);
  if (h.short_header) {
    if (header_count != kShortHeaderFields) return Parse::kMalformed;
    if (!set_header_time(h, header_fields[1], header_fields[2])) return Parse::kMalformed;
  } else {
    if (header_count != kLongHeaderFields) return Parse::kMalformed;
    h.time_status = enum_code(header_fields[4], kTimeStatus);
    if (!set_header_time(h, header_fields[5], header_fields[6])) return Parse::kMalformed;
  }

  std::string_view f[kMaxFields];
  const std::size_t count = split(text.substr(semicolon + 1), ',', f);
  out.kind = novatel::log_kind(h.message_id);
  bool ok = false;
  switch (out.kind) {
    case novatel::LogKind::kUnknown:
      return Parse::kUnknown;
    case novatel::LogKind::kInspvax:
      ok = count == 23 && read_pvax(f, out.pvax);
      break;
    case novatel::LogKind::kInspva:
    case novatel::LogKind::kMarkPva:
      ok = count == 12 && read_pva(f, out.pva);
      break;
    case novatel::LogKind::kInsstdev:
      ok = count == 14 && read_sigmas(f, 0, out.sigmas);
      break;
    case novatel::LogKind::kTime:
      // clock status, offset, offset std, utc offset, year, month, day, hour, min, ms, status
      ok = count == 11 && to_double(f[3], out.time.utc_offset_s);
      out.time.utc_status = ok ? enum_code(f[10], kUtcStatus) : 0;
      break;
    case novatel::LogKind::kMarkTime:
      // week, seconds, clock offset, offset std, utc offset, clock status
      ok = count == 6 && to_int(f[0], out.mark_time.week) && to_double(f[1], out.mark_time.seconds);
      break;
    case novatel::LogKind::kMarkPos:
      ok = count == 21 && read_mark_pos(f, out.mark_pos);
      break;
  }
  return ok ? Parse::kOk : Parse::kMalformed;
}

}  // namespace georef::core::decode
