// Field decoding of Applanix groups 1, 2, 3, 5 and 6 (ICD Tables 3, 4, 6, 7, 14).
#include <bit>
#include <cmath>
#include <cstring>

#include "applanix_wire.hpp"
#include "georef/core/decode/fix_status.hpp"
#include "georef/core/units.hpp"

namespace georef::core::decode::applanix {
namespace {

// Little-endian readers (ICD Appendix A: "INTEL" byte order); fields are unaligned.
std::uint16_t u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
float f32(const std::uint8_t* p) {
  return std::bit_cast<float>(u32(p));
}
double f64(const std::uint8_t* p) {
  const std::uint64_t lo = u32(p);
  const std::uint64_t hi = u32(p + 4);
  return std::bit_cast<double>(lo | (hi << 32));
}

// A value is absent when NaN (ICD Table 85: invalid float/double = all bits 1), present when
// finite and in [lo, hi], impossible otherwise (infinite or out of the ICD range).
enum class Value : std::uint8_t { kAbsent, kPresent, kImpossible };
Value classify(double v, double lo, double hi) {
  if (std::isnan(v)) return Value::kAbsent;
  if (!std::isfinite(v) || v < lo || v > hi) return Value::kImpossible;
  return Value::kPresent;
}

// Ranges wide enough for any vehicle, narrow enough to refuse what only corruption produces.
constexpr double kMaxAbsAltitudeM = 1.0e6;
constexpr double kMaxAbsVelocityMps = 1.0e4;
constexpr double kMaxRmsM = 1.0e7;
constexpr double kMaxRmsMps = 1.0e4;
constexpr double kMaxRmsDeg = 360.0;

bool read_time_fields(const std::uint8_t* frame, TimeFields& out) {
  out.time1 = f64(frame + 8);
  out.time2 = f64(frame + 16);
  out.distance_m = f64(frame + 24);
  out.raw_types = frame[32];
  out.time1_type = static_cast<std::uint8_t>(frame[32] & 0x0F);
  out.time2_type = static_cast<std::uint8_t>(frame[32] >> 4);
  // Table 3 defines Time 1 types 0-2, Time 2 types 0-3, distance types 0-2.
  return out.time1_type <= kUtcTime && out.time2_type <= kUserTime && frame[33] <= 2;
}

bool pad_zero(const std::uint8_t* frame, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to; ++i) {
    if (frame[i] != 0) return false;
  }
  return true;
}

// Table 4. Offsets from the first byte of the frame.
bool decode_group1(const std::uint8_t* f, std::size_t size, NavRecord& r) {
  if (size != kGroup1Bytes || !pad_zero(f, 135, 136)) return false;
  const double lat = f64(f + 34), lon = f64(f + 42), alt = f64(f + 50);
  const double vn = f32(f + 58), ve = f32(f + 62), vd = f32(f + 66);
  const double roll = f64(f + 70), pitch = f64(f + 78), heading = f64(f + 86);
  const Value position[] = {classify(lat, -90.0, 90.0), classify(lon, -180.0, 180.0),
                            classify(alt, -kMaxAbsAltitudeM, kMaxAbsAltitudeM)};
  const Value velocity[] = {classify(vn, -kMaxAbsVelocityMps, kMaxAbsVelocityMps),
                            classify(ve, -kMaxAbsVelocityMps, kMaxAbsVelocityMps),
                            classify(vd, -kMaxAbsVelocityMps, kMaxAbsVelocityMps)};
  const Value attitude[] = {classify(roll, -180.0, 180.0), classify(pitch, -90.0, 90.0),
                            classify(heading, 0.0, 360.0)};
  bool position_ok = true, velocity_ok = true;
  for (int i = 0; i < 3; ++i) {
    if (position[i] == Value::kImpossible || velocity[i] == Value::kImpossible ||
        attitude[i] == Value::kImpossible) {
      return false;
    }
    position_ok = position_ok && position[i] == Value::kPresent;
    velocity_ok = velocity_ok && velocity[i] == Value::kPresent;
  }
  r.protocol = Protocol::kApplanix;
  r.message_id = 1;
  r.fields = nav_field::kStatus;
  if (position_ok) {
    r.fields |= nav_field::kPosition;
    r.position = Geodetic{deg_to_rad(lat), deg_to_rad(lon), alt};  // alt: ellipsoidal, see hpp
  }
  if (velocity_ok) {
    r.fields |= nav_field::kVelocity;
    r.v_n_mps = Eigen::Vector3d(vn, ve, vd);
  }
  if (attitude[0] == Value::kPresent) {
    r.fields |= nav_field::kRoll;
    r.attitude.roll_rad = deg_to_rad(roll);
  }
  if (attitude[1] == Value::kPresent) {
    r.fields |= nav_field::kPitch;
    r.attitude.pitch_rad = deg_to_rad(pitch);
  }
  if (attitude[2] == Value::kPresent) {
    r.fields |= nav_field::kHeading;
    r.attitude.heading_rad = heading >= 360.0 ? 0.0 : deg_to_rad(heading);
  }
  r.status = status_from_alignment(f[134]);
  r.receiver_status = f[134];
  return true;
}

// Reads three RMS floats at `p`; false if one is impossible; `present` if all three are finite.
bool read_rms_triple(const std::uint8_t* p, double max, float (&out)[3], bool& present) {
  present = true;
  for (int i = 0; i < 3; ++i) {
    out[i] = f32(p + 4 * i);
    const Value v = classify(out[i], 0.0, max);
    if (v == Value::kImpossible) return false;
    present = present && v == Value::kPresent;
  }
  return true;
}

// Table 6: N/E/D position RMS, N/E/D velocity RMS, roll/pitch/heading RMS, ellipse (unused).
bool decode_group2(const std::uint8_t* f, std::size_t size, NavRecord& r) {
  if (size != kGroup2Bytes || !pad_zero(f, 82, 84)) return false;
  float pos[3], vel[3], att[3];
  bool pos_ok = false, vel_ok = false, att_ok = false;
  if (!read_rms_triple(f + 34, kMaxRmsM, pos, pos_ok) ||
      !read_rms_triple(f + 46, kMaxRmsMps, vel, vel_ok) ||
      !read_rms_triple(f + 58, kMaxRmsDeg, att, att_ok)) {
    return false;
  }
  r.protocol = Protocol::kApplanix;
  r.message_id = 2;
  r.fields = 0;
  r.sigmas = NavSigmas{pos[0],
                       pos[1],
                       pos[2],
                       vel[0],
                       vel[1],
                       vel[2],
                       static_cast<float>(deg_to_rad(att[0])),
                       static_cast<float>(deg_to_rad(att[1])),
                       static_cast<float>(deg_to_rad(att[2]))};
  if (pos_ok) r.fields |= nav_field::kPositionSigma;
  if (vel_ok) r.fields |= nav_field::kVelocitySigma;
  if (att_ok) r.fields |= nav_field::kAttitudeSigma;
  return true;
}

// Table 7: 34 solution status, 35 #SV, 36 channel-status byte count, 38 channels (Table 8,
// 20 B each), then HDOP, VDOP, DGPS latency (f32), DGPS ref id (u16), week (u32, +14),
// GPS - UTC (f64, +18), GNSS latency, geoidal separation (f32), receiver type (u16),
// GNSS status (u32), pad 2 (+40).
bool decode_group3(const std::uint8_t* f, std::size_t size, Frame& out) {
  if (size < kGroup3FixedBytes) return false;
  const std::size_t channel_bytes = u16(f + 36);
  if (channel_bytes % kChannelBytes != 0 || channel_bytes > kMaxChannelBytes ||
      size != kGroup3FixedBytes + channel_bytes) {
    return false;
  }
  const std::uint8_t* tail = f + 38 + channel_bytes;
  if (!pad_zero(tail, 40, 42)) return false;
  out.week = u32(tail + 14);
  out.gps_minus_utc_s = f64(tail + 18);
  return true;
}

// Table 14: 34 event pulse number (u32), 38 pad 2.
bool decode_event(const std::uint8_t* f, std::size_t size, Frame& out) {
  if (size != kEventBytes || !pad_zero(f, 38, 40)) return false;
  out.event_input = static_cast<std::uint8_t>(out.id == 5 ? 1 : 2);
  out.pulse_number = u32(f + 34);
  return true;
}

}  // namespace

Sync match_sync(const std::uint8_t* p, std::size_t avail) {
  static constexpr std::uint8_t kGrp[4] = {'$', 'G', 'R', 'P'};
  static constexpr std::uint8_t kMsg[4] = {'$', 'M', 'S', 'G'};
  const std::size_t n = avail < 4 ? avail : 4;
  const bool grp = std::memcmp(p, kGrp, n) == 0;
  const bool msg = std::memcmp(p, kMsg, n) == 0;
  if (!grp && !msg) return Sync::kNone;
  if (n < 4) return Sync::kPartial;
  return grp ? Sync::kGroup : Sync::kMessage;
}

bool footer_ok(const std::uint8_t* frame, std::size_t size) {
  if (frame[size - 2] != '$' || frame[size - 1] != '#') return false;
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < size; i += 2) sum += u16(frame + i);
  return (sum & 0xFFFFu) == 0;
}

bool decode_frame(const std::uint8_t* frame, std::size_t size, bool is_group, Frame& out) {
  out = Frame{};
  out.id = u16(frame + 4);
  if (!is_group) return true;  // $MSG: control messages, not decoded
  switch (out.id) {
    case 1:
      out.kind = Frame::Kind::kGroup1;
      return read_time_fields(frame, out.time) && decode_group1(frame, size, out.nav);
    case 2:
      out.kind = Frame::Kind::kGroup2;
      return read_time_fields(frame, out.time) && decode_group2(frame, size, out.nav);
    case 3:
      out.kind = Frame::Kind::kGroup3;
      return read_time_fields(frame, out.time) && decode_group3(frame, size, out);
    case 5:
    case 6:
      out.kind = Frame::Kind::kEvent;
      return read_time_fields(frame, out.time) && decode_event(frame, size, out);
    default:
      return true;
  }
}

NavStatus status_from_alignment(std::uint8_t alignment) {
  return fix_status::applanix_alignment(alignment);
}

}  // namespace georef::core::decode::applanix
