// UBX message payloads -> records, and the GPS week of iTOW-tagged messages. Offsets are payload
// offsets; the tables they come from are named in ubx_decoder.hpp. Every handler checks the
// whole payload before it emits anything, so a malformed frame leaves no trace but its count.
#include <limits>

#include "georef/core/decode/fix_status.hpp"
#include "georef/core/decode/ubx_decoder.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/core/utc.hpp"
#include "ubx_wire.hpp"

namespace georef::core::decode {

using ubx::i16;
using ubx::i32;
using ubx::i8;
using ubx::u16;
using ubx::u32;

namespace {

constexpr std::uint32_t kMsPerWeek = 604'800'000;
constexpr std::int32_t kMaxLat = 900'000'000;    // 90 deg in 1e-7 deg
constexpr std::int32_t kMaxLon = 1'800'000'000;  // 180 deg in 1e-7 deg
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

double rad_from(std::int32_t raw, double deg_per_unit) {
  return deg_to_rad(static_cast<double>(raw) * deg_per_unit);
}
float sigma_from(std::uint32_t raw, double unit) {
  return static_cast<float>(static_cast<double>(raw) * unit);
}
float sigma_rad_from(std::uint32_t raw, double deg_per_unit) {
  return static_cast<float>(deg_to_rad(static_cast<double>(raw) * deg_per_unit));
}

// A record with every sigma "not said" (NaN); the handlers fill what the message gives.
NavRecord make_record(std::uint32_t message_id) {
  NavRecord r;
  r.protocol = Protocol::kUbx;
  r.message_id = message_id;
  r.sigmas = NavSigmas{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  return r;
}

bool has_position(std::uint8_t fix_type) {
  return fix_type >= 1 && fix_type <= 4;
}

bool lat_lon_possible(std::int32_t lat, std::int32_t lon) {
  return lat >= -kMaxLat && lat <= kMaxLat && lon >= -kMaxLon && lon <= kMaxLon;
}

void set_position(NavRecord& r, std::int32_t lat, std::int32_t lon, std::int32_t height_mm,
                  std::uint32_t h_acc_mm, std::uint32_t v_acc_mm) {
  r.position.lat_rad = rad_from(lat, 1e-7);
  r.position.lon_rad = rad_from(lon, 1e-7);
  r.position.h_ell_m = static_cast<double>(height_mm) * 1e-3;
  r.sigmas.north_m = r.sigmas.east_m = sigma_from(h_acc_mm, 1e-3);
  r.sigmas.down_m = sigma_from(v_acc_mm, 1e-3);
  r.fields |= nav_field::kPosition | nav_field::kPositionSigma;
}

void set_velocity(NavRecord& r, const std::uint8_t* p, std::size_t at, std::uint32_t s_acc_mmps) {
  r.v_n_mps = Eigen::Vector3d(static_cast<double>(i32(p, at)) * 1e-3,
                              static_cast<double>(i32(p, at + 4)) * 1e-3,
                              static_cast<double>(i32(p, at + 8)) * 1e-3);
  r.sigmas.vn_mps = r.sigmas.ve_mps = r.sigmas.vd_mps = sigma_from(s_acc_mmps, 1e-3);
  r.fields |= nav_field::kVelocity | nav_field::kVelocitySigma;
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

}  // namespace

UbxDecoder::UtcFields UbxDecoder::utc_fields(const std::uint8_t* p, std::size_t at,
                                             std::uint8_t valid) {
  UtcFields u{u16(p, at), p[at + 2], p[at + 3], p[at + 4], p[at + 5], p[at + 6], false};
  const bool possible = u.year >= 1980 && u.year <= 2200 && u.month >= 1 && u.month <= 12 &&
                        u.day >= 1 && u.day <= 31 && u.hour <= 23 && u.minute <= 59 &&
                        u.second <= 60;
  u.valid = possible && (valid & 0x03u) == 0x03u;  // validDate && validTime
  return u;
}

UbxDecoder::TowTime UbxDecoder::resolve_tow(std::uint32_t itow_ms, const UtcFields* utc) {
  TowTime out;
  std::int64_t approx_ns = 0;
  if (utc != nullptr && utc->valid) {
    // GPS time of the UTC label, to within the error of leap_s_ (only the week is used).
    const std::int64_t days =
        days_from_civil(utc->year, utc->month, utc->day) - days_from_civil(1980, 1, 6);
    const std::int64_t seconds =
        days * kSecondsPerDay + utc->hour * 3600 + utc->minute * 60 + utc->second + leap_s_;
    approx_ns = seconds * kNsPerSecond;
  } else if (have_reference_) {
    approx_ns = reference_.ns;
  } else {
    return out;
  }
  const std::int64_t tow_ns = static_cast<std::int64_t>(itow_ms) * kNsPerMillisecond;
  // The week that puts iTOW nearest to the approximate time.
  const std::int64_t week = floor_div(approx_ns - tow_ns + kNsPerWeek / 2, kNsPerWeek);
  if (week < 0 || week > kMaxGpsWeek) return out;
  out.resolved = true;
  out.t = gps_time_from_week(static_cast<std::int32_t>(week), tow_ns);
  reference_ = out.t;
  have_reference_ = true;
  return out;
}

void UbxDecoder::remember_carrier(std::uint8_t flags, GpsTime t) {
  have_carrier_ = true;
  carrier_ = fix_status::ubx_carrier_solution(flags);
  carrier_t_ = t;
}

std::uint8_t UbxDecoder::carrier_at(GpsTime t) const {
  // 2 s: the next NAV-PVT at the slowest usual rate (1 Hz) and a missed one; older than that, the
  // carrier solution may have changed unseen.
  constexpr std::int64_t kMaxAgeNs = 2 * kNsPerSecond;
  if (!have_carrier_) return fix_status::kUbxCarrierNone;
  const std::int64_t age_ns = t.ns - carrier_t_.ns;
  return age_ns >= -kMaxAgeNs && age_ns <= kMaxAgeNs ? carrier_ : fix_status::kUbxCarrierNone;
}

void UbxDecoder::emit_nav(const NavRecord& record, Stream stream, RecordSink& sink) {
  if (have_last_[stream] && record.t_gps <= last_[stream]) ++counters_.out_of_order_times;
  have_last_[stream] = true;
  last_[stream] = record.t_gps;
  ++counters_.records;
  sink.on_nav(record);
}

// NAV-PVT 0x01 0x07, 92 B (84 B before protVer 15).
UbxDecoder::Outcome UbxDecoder::on_nav_pvt(const std::uint8_t* p, RecordSink& sink) {
  const std::uint32_t itow = u32(p, 0);
  const std::uint8_t fix_type = p[20], flags = p[21];
  const std::int32_t lon = i32(p, 24), lat = i32(p, 28);
  if (itow >= kMsPerWeek || !lat_lon_possible(lat, lon)) return Outcome::kMalformed;
  ++counts_.nav_pvt;
  const UtcFields utc = utc_fields(p, 4, p[11]);
  const TowTime tow = resolve_tow(itow, &utc);
  if (!tow.resolved) {
    ++counts_.without_week;
    return Outcome::kDecoded;
  }
  NavRecord r = make_record(0x0107);
  r.t_gps = tow.t;
  r.time_valid = (p[11] & 0x02u) != 0;  // validTime
  r.status =
      fix_status::ubx_fix(fix_type, (flags & 0x01u) != 0, fix_status::ubx_carrier_solution(flags));
  remember_carrier(flags, r.t_gps);
  r.receiver_status = static_cast<std::uint16_t>(fix_type | (flags << 8));
  r.fields = nav_field::kStatus;
  if (has_position(fix_type)) {
    set_position(r, lat, lon, i32(p, 32), u32(p, 40), u32(p, 44));
    set_velocity(r, p, 48, u32(p, 68));
  }
  emit_nav(r, kNavPvtStream, sink);
  return Outcome::kDecoded;
}

// NAV-PVAT 0x01 0x17, 116 B (F9R): position, velocity and vehicle attitude of one epoch.
UbxDecoder::Outcome UbxDecoder::on_nav_pvat(const std::uint8_t* p, RecordSink& sink) {
  const std::uint32_t itow = u32(p, 0);
  const std::uint8_t valid = p[5], fix_type = p[24], flags = p[25];
  const std::int32_t lon = i32(p, 28), lat = i32(p, 32);
  if (itow >= kMsPerWeek || !lat_lon_possible(lat, lon)) return Outcome::kMalformed;
  ++counts_.nav_pvat;
  const UtcFields utc = utc_fields(p, 6, valid);
  const TowTime tow = resolve_tow(itow, &utc);
  if (!tow.resolved) {
    ++counts_.without_week;
    return Outcome::kDecoded;
  }
  NavRecord r = make_record(0x0117);
  r.t_gps = tow.t;
  r.time_valid = (valid & 0x02u) != 0;
  r.status =
      fix_status::ubx_fix(fix_type, (flags & 0x01u) != 0, fix_status::ubx_carrier_solution(flags));
  remember_carrier(flags, r.t_gps);
  r.receiver_status = static_cast<std::uint16_t>(fix_type | (flags << 8));
  r.fields = nav_field::kStatus;
  if (has_position(fix_type)) {
    set_position(r, lat, lon, i32(p, 36), u32(p, 44), u32(p, 48));
    set_velocity(r, p, 52, u32(p, 68));
  }
  // flags bit 3 vehRollValid, bit 4 vehPitchValid, bit 5 vehHeadingValid; angles 1e-5 deg,
  // accuracies u16 1e-2 deg.
  if ((flags & 0x08u) != 0) {
    r.attitude.roll_rad = rad_from(i32(p, 72), 1e-5);
    r.sigmas.roll_rad = sigma_rad_from(u16(p, 88), 1e-2);
    r.fields |= nav_field::kRoll | nav_field::kAttitudeSigma;
  }
  if ((flags & 0x10u) != 0) {
    r.attitude.pitch_rad = rad_from(i32(p, 76), 1e-5);
    r.sigmas.pitch_rad = sigma_rad_from(u16(p, 90), 1e-2);
    r.fields |= nav_field::kPitch | nav_field::kAttitudeSigma;
  }
  if ((flags & 0x20u) != 0) {
    r.attitude.heading_rad = rad_from(i32(p, 80), 1e-5);
    r.sigmas.heading_rad = sigma_rad_from(u16(p, 92), 1e-2);
    r.fields |= nav_field::kHeading | nav_field::kAttitudeSigma;
  }
  emit_nav(r, kNavPvatStream, sink);
  return Outcome::kDecoded;
}

// NAV-ATT 0x01 0x05 and HNR-ATT 0x28 0x01, both 32 B: iTOW, version, roll, pitch, heading
// (1e-5 deg) and their accuracies (1e-5 deg; 0 = angle not available).
UbxDecoder::Outcome UbxDecoder::on_attitude(const std::uint8_t* p, std::uint32_t message_id,
                                            Stream stream, RecordSink& sink) {
  const std::uint32_t itow = u32(p, 0);
  if (itow >= kMsPerWeek) return Outcome::kMalformed;
  ++(message_id == 0x0105 ? counts_.nav_att : counts_.hnr_att);
  const TowTime tow = resolve_tow(itow, nullptr);
  if (!tow.resolved) {
    ++counts_.without_week;
    return Outcome::kDecoded;
  }
  NavRecord r = make_record(message_id);
  r.t_gps = tow.t;
  r.time_valid = true;
  constexpr std::uint32_t kBits[3] = {nav_field::kRoll, nav_field::kPitch, nav_field::kHeading};
  double* angles[3] = {&r.attitude.roll_rad, &r.attitude.pitch_rad, &r.attitude.heading_rad};
  float* sigmas[3] = {&r.sigmas.roll_rad, &r.sigmas.pitch_rad, &r.sigmas.heading_rad};
  for (std::size_t k = 0; k < 3; ++k) {
    const std::uint32_t acc = u32(p, 20 + 4 * k);
    if (acc == 0) continue;
    *angles[k] = rad_from(i32(p, 8 + 4 * k), 1e-5);
    *sigmas[k] = sigma_rad_from(acc, 1e-5);
    r.fields |= kBits[k] | nav_field::kAttitudeSigma;
  }
  if (r.fields == 0) return Outcome::kDecoded;  // nothing available
  emit_nav(r, stream, sink);
  return Outcome::kDecoded;
}

// NAV-TIMEGPS 0x01 0x20, 16 B: iTOW ms, fTOW ns, week, leapS, valid bits 0-2, tAcc.
UbxDecoder::Outcome UbxDecoder::on_nav_timegps(const std::uint8_t* p, RecordSink& sink) {
  const std::uint32_t itow = u32(p, 0);
  const std::int32_t ftow = i32(p, 4);
  const std::int16_t week = i16(p, 8);
  const std::int8_t leap = i8(p, 10);
  const std::uint8_t valid = p[11];
  if (itow >= kMsPerWeek || ftow < -500'000 || ftow > 500'000) return Outcome::kMalformed;
  ++counts_.nav_timegps;
  std::int64_t tow_ns = static_cast<std::int64_t>(itow) * kNsPerMillisecond + ftow;
  std::int32_t w = week;
  if (tow_ns < 0) {
    tow_ns += kNsPerWeek;
    --w;
  } else if (tow_ns >= kNsPerWeek) {
    tow_ns -= kNsPerWeek;
    ++w;
  }
  TimeFix fix;
  fix.protocol = Protocol::kUbx;
  fix.message_id = 0x0120;
  const bool week_ok = w >= 0 && w <= kMaxGpsWeek;
  if (week_ok) fix.t_gps = gps_time_from_week(w, tow_ns);
  fix.time_valid = week_ok && (valid & 0x03u) == 0x03u;  // towValid && weekValid
  fix.utc_offset_valid = (valid & 0x04u) != 0;           // leapSValid
  fix.gps_minus_utc_s = leap;
  if (fix.time_valid) {
    reference_ = fix.t_gps;
    have_reference_ = true;
  }
  if (fix.utc_offset_valid) {
    leap_valid_ = true;
    leap_s_ = leap;
  }
  ++counters_.records;
  sink.on_time(fix);
  return Outcome::kDecoded;
}

// HNR-PVT 0x28 0x00, 72 B: iTOW, UTC date/time, valid, nano, gpsFix, flags (bit0 gnssFixOK,
// bit2 WKNSET, bit3 TOWSET), lon, lat, height, hMSL, gSpeed, speed, headMot, headVeh, hAcc,
// vAcc, sAcc, headAcc.
UbxDecoder::Outcome UbxDecoder::on_hnr_pvt(const std::uint8_t* p, RecordSink& sink) {
  const std::uint32_t itow = u32(p, 0);
  const std::uint8_t fix_type = p[16], flags = p[17];
  const std::int32_t lon = i32(p, 20), lat = i32(p, 24);
  if (itow >= kMsPerWeek || !lat_lon_possible(lat, lon)) return Outcome::kMalformed;
  ++counts_.hnr_pvt;
  const UtcFields utc = utc_fields(p, 4, p[11]);
  const TowTime tow = resolve_tow(itow, &utc);
  if (!tow.resolved) {
    ++counts_.without_week;
    return Outcome::kDecoded;
  }
  NavRecord r = make_record(0x2800);
  r.t_gps = tow.t;
  r.time_valid = (flags & 0x0Cu) == 0x0Cu;  // WKNSET && TOWSET
  r.status = fix_status::ubx_fix(fix_type, (flags & 0x01u) != 0, carrier_at(r.t_gps));
  r.receiver_status = static_cast<std::uint16_t>(fix_type | (flags << 8));
  r.fields = nav_field::kStatus;
  if (has_position(fix_type)) set_position(r, lat, lon, i32(p, 28), u32(p, 52), u32(p, 56));
  emit_nav(r, kHnrPvtStream, sink);
  return Outcome::kDecoded;
}

// TIM-TM2 0x0D 0x03, 28 B: ch, flags, count, wnR, wnF, towMsR, towSubMsR (ns), towMsF,
// towSubMsF (ns), accEst. flags: bit2 newFallingEdge, bits 3-4 timeBase (0 receiver, 1 GNSS,
// 2 UTC), bit6 time valid, bit7 newRisingEdge.
UbxDecoder::Outcome UbxDecoder::on_tim_tm2(const std::uint8_t* p, RecordSink& sink) {
  const std::uint8_t channel = p[0], flags = p[1];
  const std::uint16_t count = u16(p, 2);
  const bool rising = (flags & 0x80u) != 0, falling = (flags & 0x04u) != 0;
  const bool time_valid = (flags & 0x40u) != 0;
  const unsigned time_base = (flags >> 3) & 0x03u;
  struct Edge {
    bool wanted;
    std::uint16_t wn;
    std::uint32_t ms, sub_ns;
  };
  const bool want_rise = config_.mark_edge != UbxDecoderConfig::MarkEdge::kFalling;
  const bool want_fall = config_.mark_edge != UbxDecoderConfig::MarkEdge::kRising;
  const Edge edges[2] = {{rising && want_rise, u16(p, 4), u32(p, 8), u32(p, 12)},
                         {falling && want_fall, u16(p, 6), u32(p, 16), u32(p, 20)}};
  if (channel > 3) return Outcome::kMalformed;
  if (time_valid) {
    for (const Edge& e : edges) {
      if (e.wanted && (e.wn > kMaxGpsWeek || e.ms >= kMsPerWeek || e.sub_ns >= 1'000'000)) {
        return Outcome::kMalformed;
      }
    }
  }
  ++counts_.tim_tm2;
  if (rising) {
    if (have_mark_count_) {
      const auto gap = static_cast<std::uint16_t>(count - mark_count_ - 1u);
      if (gap != 0 && gap < 0x8000u) counts_.marks_missed += gap;
    }
    have_mark_count_ = true;
    mark_count_ = count;
  }
  for (const Edge& e : edges) {
    if (!e.wanted) continue;
    // Receiver time (0) is not GPS time; UTC (2) needs GPS - UTC; 3 is reserved.
    const bool usable = time_valid && (time_base == 1 || (time_base == 2 && leap_valid_));
    if (!usable) {
      ++counts_.marks_without_time;
      continue;
    }
    EventMark mark;
    mark.protocol = Protocol::kUbx;
    mark.message_id = 0x0D03;
    mark.input = static_cast<std::uint8_t>(channel + 1);
    mark.count = count;
    mark.t_gps =
        gps_time_from_week(e.wn, static_cast<std::int64_t>(e.ms) * kNsPerMillisecond + e.sub_ns);
    if (time_base == 2) mark.t_gps += static_cast<std::int64_t>(leap_s_) * kNsPerSecond;
    ++counters_.records;
    sink.on_event(mark);
  }
  return Outcome::kDecoded;
}

}  // namespace georef::core::decode
