// NovAtel binary logs: framing and body layouts (offsets from the end of the header, "H+n", as in
// the OEM7 log tables). Little-endian, fields unaligned.
#include <bit>

#include "georef/core/decode/novatel_crc.hpp"
#include "georef/core/decode/novatel_decoder.hpp"
#include "georef/core/gps_week.hpp"

namespace georef::core::decode {
namespace {

constexpr std::uint8_t kSync1 = 0xAA, kSync2 = 0x44, kSyncLong = 0x12, kSyncShort = 0x13;
constexpr std::size_t kLongHeaderMin = 28;  // fields used end at byte 24
constexpr std::size_t kShortHeader = 12;
constexpr std::size_t kCrcBytes = 4;

// Documented body sizes.
constexpr std::size_t kInspvaxBody = 126, kInspvaBody = 88, kInsstdevBody = 52, kTimeBody = 44,
                      kMarkTimeBody = 40, kMarkPosBody = 72;

std::uint16_t u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::int32_t i32(const std::uint8_t* p) {
  return std::bit_cast<std::int32_t>(u32(p));
}
float f32(const std::uint8_t* p) {
  return std::bit_cast<float>(u32(p));
}
double f64(const std::uint8_t* p) {
  const std::uint64_t v =
      static_cast<std::uint64_t>(u32(p)) | (static_cast<std::uint64_t>(u32(p + 4)) << 32);
  return std::bit_cast<double>(v);
}

// The header's GPS week and ms of week (GPSec, signed on the wire).
void set_header_time(novatel::LogHeader& h, std::uint32_t week, std::int32_t ms) {
  h.time_ok = week <= static_cast<std::uint32_t>(kMaxGpsWeek) && ms >= 0 &&
              static_cast<std::int64_t>(ms) < kSecondsPerWeek * 1000;
  if (h.time_ok) {
    h.t = gps_time_from_week(static_cast<std::int32_t>(week),
                             static_cast<std::int64_t>(ms) * kNsPerMillisecond);
  }
  h.time_valid =
      h.time_ok && (h.short_header ? week != 0 : novatel::time_status_valid(h.time_status));
}

// INSPVA / INSPVAS / MARKxPVA: week H, seconds H+4, lat H+12, lon H+20, height H+28, N/E/Up
// velocity H+36/44/52, roll H+60, pitch H+68, azimuth H+76, INS status H+84.
novatel::InsPva read_pva(const std::uint8_t* b) {
  novatel::InsPva v;
  v.week = u32(b);
  v.seconds = f64(b + 4);
  v.lat_deg = f64(b + 12);
  v.lon_deg = f64(b + 20);
  v.height_m = f64(b + 28);
  v.vn = f64(b + 36);
  v.ve = f64(b + 44);
  v.vu = f64(b + 52);
  v.roll_deg = f64(b + 60);
  v.pitch_deg = f64(b + 68);
  v.azimuth_deg = f64(b + 76);
  v.ins_status = u32(b + 84);
  return v;
}

// Nine floats: lat, lon, height (m), N/E/Up velocity (m/s), roll, pitch, azimuth (deg).
novatel::Sigmas read_sigmas(const std::uint8_t* b) {
  novatel::Sigmas s;
  s.lat_m = f32(b);
  s.lon_m = f32(b + 4);
  s.height_m = f32(b + 8);
  s.vn = f32(b + 12);
  s.ve = f32(b + 16);
  s.vu = f32(b + 20);
  s.roll_deg = f32(b + 24);
  s.pitch_deg = f32(b + 28);
  s.azimuth_deg = f32(b + 32);
  return s;
}

// INSPVAX: INS status H, position type H+4, lat H+8, lon H+16, height MSL H+24, undulation
// (float) H+32, N/E/Up velocity H+36/44/52, roll H+60, pitch H+68, azimuth H+76, sigmas H+84.
novatel::InsPvax read_pvax(const std::uint8_t* b) {
  novatel::InsPvax v;
  v.ins_status = u32(b);
  v.lat_deg = f64(b + 8);
  v.lon_deg = f64(b + 16);
  v.msl_height_m = f64(b + 24);
  v.undulation_m = f32(b + 32);
  v.vn = f64(b + 36);
  v.ve = f64(b + 44);
  v.vu = f64(b + 52);
  v.roll_deg = f64(b + 60);
  v.pitch_deg = f64(b + 68);
  v.azimuth_deg = f64(b + 76);
  v.sigmas = read_sigmas(b + 84);
  return v;
}

}  // namespace

NovatelDecoderBase::ScanResult NovatelBinaryDecoder::scan(const std::uint8_t* p, std::size_t n) {
  if (p[0] != kSync1) {
    std::size_t run = 1;  // up to the next possible sync byte
    while (run < n && p[run] != kSync1) ++run;
    return {Scan::kNotStart, run};
  }
  if (n < 2) return {};
  if (p[1] != kSync2) return {Scan::kNotStart, 0};
  if (n < 3) return {};
  std::size_t total = 0;
  if (p[2] == kSyncLong) {
    if (n < 10) return {};
    const std::size_t header = p[3];
    if (header < kLongHeaderMin) return {Scan::kBroken, 0};
    total = header + u16(p + 8) + kCrcBytes;
  } else if (p[2] == kSyncShort) {
    if (n < 4) return {};
    total = kShortHeader + p[3] + kCrcBytes;
  } else {
    return {Scan::kNotStart, 0};
  }
  if (total > capacity::kDecoderFrameBytes) return {Scan::kOversize, 0};
  if (n < total) return {};
  const std::uint32_t crc = novatel_crc32(p, total - kCrcBytes);
  if (crc != u32(p + total - kCrcBytes)) return {Scan::kChecksumFail, 0};
  return {Scan::kFrame, total};
}

NovatelDecoderBase::Parse NovatelBinaryDecoder::parse(const std::uint8_t* frame, std::size_t n,
                                                      ParsedLog& out) {
  novatel::LogHeader& h = out.header;
  h.protocol = Protocol::kNovatelBinary;
  h.message_id = u16(frame + 4);
  std::size_t header = 0;
  if (frame[2] == kSyncLong) {
    if ((frame[6] & 0x80u) != 0) return Parse::kUnknown;  // a command response, not a log
    header = frame[3];
    h.time_status = frame[13];
    set_header_time(h, u16(frame + 14), i32(frame + 16));
  } else {
    header = kShortHeader;
    h.short_header = true;
    set_header_time(h, u16(frame + 6), i32(frame + 8));
  }
  const std::uint8_t* b = frame + header;
  const std::size_t body = n - header - kCrcBytes;
  out.kind = novatel::log_kind(h.message_id);
  switch (out.kind) {
    case novatel::LogKind::kUnknown:
      return Parse::kUnknown;
    case novatel::LogKind::kInspvax:
      if (body != kInspvaxBody) return Parse::kMalformed;
      out.pvax = read_pvax(b);
      return Parse::kOk;
    case novatel::LogKind::kInspva:
    case novatel::LogKind::kMarkPva:
      if (body != kInspvaBody) return Parse::kMalformed;
      out.pva = read_pva(b);
      return Parse::kOk;
    case novatel::LogKind::kInsstdev:
      if (body != kInsstdevBody) return Parse::kMalformed;
      out.sigmas = read_sigmas(b);
      return Parse::kOk;
    case novatel::LogKind::kTime:
      // clock status H, offset H+4, offset std H+12, utc offset H+20, utc year H+28, month,
      // day, hour, minute H+32..35, utc ms H+36, utc status H+40.
      if (body != kTimeBody) return Parse::kMalformed;
      out.time.utc_offset_s = f64(b + 20);
      out.time.utc_status = u32(b + 40);
      return Parse::kOk;
    case novatel::LogKind::kMarkTime:
      // week H (Long), seconds H+4, clock offset H+12, offset std H+20, utc offset H+28,
      // clock status H+36.
      if (body != kMarkTimeBody) return Parse::kMalformed;
      out.mark_time.week = i32(b);
      out.mark_time.seconds = f64(b + 4);
      return Parse::kOk;
    case novatel::LogKind::kMarkPos:
      // BESTPOS: sol status H, pos type H+4, lat H+8, lon H+16, height MSL H+24, undulation
      // (float) H+32, datum H+36, lat/lon/height sigma (float) H+40/44/48, ...
      if (body != kMarkPosBody) return Parse::kMalformed;
      out.mark_pos.sol_status = u32(b);
      out.mark_pos.pos_type = u32(b + 4);
      out.mark_pos.lat_deg = f64(b + 8);
      out.mark_pos.lon_deg = f64(b + 16);
      out.mark_pos.msl_height_m = f64(b + 24);
      out.mark_pos.undulation_m = f32(b + 32);
      out.mark_pos.sigma_lat_m = f32(b + 40);
      out.mark_pos.sigma_lon_m = f32(b + 44);
      out.mark_pos.sigma_height_m = f32(b + 48);
      return Parse::kOk;
  }
  return Parse::kUnknown;
}

}  // namespace georef::core::decode
