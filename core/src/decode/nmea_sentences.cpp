// NMEA 0183 sentence handlers: fields to records (see nmea_decoder.hpp for the mappings). Each
// handler validates every field before it changes any state or emits anything, so a malformed
// sentence leaves no trace but the counter.
#include <cmath>
#include <limits>

#include "georef/core/decode/fix_status.hpp"
#include "georef/core/decode/nmea_decoder.hpp"
#include "georef/core/units.hpp"
#include "nmea_fields.hpp"

namespace georef::core::decode {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr double kKnotToMps = 1852.0 / 3600.0;  // international knot, exact

// The status mappings are fix_status.hpp's (one table for every protocol).
NavStatus pashr_status(PashrDialect dialect, std::uint32_t gnss, std::uint32_t ins) {
  return dialect == PashrDialect::kTrimble ? fix_status::nmea_pashr_trimble(ins)
                                           : fix_status::nmea_pashr_two_level(gnss, ins);
}

bool one_of(const NmeaField& f, const char* chars) {
  if (f.n != 1) return false;
  for (const char* c = chars; *c != '\0'; ++c) {
    if (f.p[0] == *c) return true;
  }
  return false;
}

// A unit field ("M") that may be left empty.
bool unit_ok(const NmeaField& f, char unit) {
  return f.empty() || f.is(unit);
}

bool in_range(double v, double lo, double hi) {
  return v >= lo && v <= hi;
}

}  // namespace

// $--GGA,hhmmss.ss,llll.ll,a,yyyyy.yy,a,q,nn,h.h,a.a,M,g.g,M,age,sta
NmeaDecoder::Outcome NmeaDecoder::decode_gga(const NmeaFields& f, RecordSink& sink) {
  if (f.count < 10) return Outcome::kMalformed;
  TimeOfDay tod;
  const NmeaValue time = nmea_time(f[1], tod);
  double lat = 0.0, lon = 0.0, alt = 0.0, geoid = 0.0, hdop = 0.0, age = 0.0;
  std::uint32_t quality = 0, sats = 0, station = 0;
  const NmeaValue vlat = nmea_angle(f[2], f[3], true, lat);
  const NmeaValue vlon = nmea_angle(f[4], f[5], false, lon);
  const NmeaValue valt = nmea_decimal(f[9], alt);
  const NmeaValue vgeoid = nmea_decimal(f[11], geoid);
  if (time == NmeaValue::kBad || vlat == NmeaValue::kBad || vlon == NmeaValue::kBad ||
      vlat != vlon || nmea_uint(f[6], 9, quality) != NmeaValue::kOk ||
      nmea_uint(f[7], 99, sats) == NmeaValue::kBad || nmea_decimal(f[8], hdop) == NmeaValue::kBad ||
      valt == NmeaValue::kBad || !unit_ok(f[10], 'M') || vgeoid == NmeaValue::kBad ||
      !unit_ok(f[12], 'M') || nmea_decimal(f[13], age) == NmeaValue::kBad ||
      nmea_uint(f[14], 9999, station) == NmeaValue::kBad || hdop < 0.0 || age < 0.0) {
    return Outcome::kMalformed;
  }
  Timing timing;
  if (time == NmeaValue::kOk && !time_of(tod, timing)) return Outcome::kMalformed;

  NavRecord r = new_record("GGA");
  if (time == NmeaValue::kOk) {
    commit(timing);
    stamp(r, timing.stamp);
  }
  r.fields = nav_field::kStatus;
  r.status = fix_status::nmea_gga_quality(quality);
  r.receiver_status = static_cast<std::uint16_t>(quality);
  if (vlat == NmeaValue::kOk) {
    const double separation =
        vgeoid == NmeaValue::kOk ? geoid : config_.fallback_geoid_separation_m;
    r.position = Geodetic{lat, lon, valt == NmeaValue::kOk ? alt + separation : kNaN};
    r.fields |= nav_field::kPosition;
  }
  emit(r, Kind::kGga, sink);
  return Outcome::kDecoded;
}

// $--RMC,hhmmss.ss,A,llll.ll,a,yyyyy.yy,a,sog,cog,ddmmyy,magvar,E,mode[,navstatus]
NmeaDecoder::Outcome NmeaDecoder::decode_rmc(const NmeaFields& f, RecordSink& sink) {
  if (f.count < 10) return Outcome::kMalformed;
  TimeOfDay tod;
  const NmeaValue time = nmea_time(f[1], tod);
  double lat = 0.0, lon = 0.0, sog = 0.0, cog = 0.0, magvar = 0.0;
  const NmeaValue vlat = nmea_angle(f[3], f[4], true, lat);
  const NmeaValue vlon = nmea_angle(f[5], f[6], false, lon);
  const NmeaValue vsog = nmea_decimal(f[7], sog);
  const NmeaValue vcog = nmea_decimal(f[8], cog);
  const NmeaField& date = f[9];
  const NmeaField& mode = f[12];
  if (time == NmeaValue::kBad || !one_of(f[2], "AV") || vlat == NmeaValue::kBad ||
      vlon == NmeaValue::kBad || vlat != vlon || vsog == NmeaValue::kBad ||
      vcog == NmeaValue::kBad || sog < 0.0 || !in_range(cog, 0.0, 360.0) ||
      nmea_decimal(f[10], magvar) == NmeaValue::kBad || !(f[11].empty() || one_of(f[11], "EW")) ||
      !(mode.empty() || one_of(mode, "ADEFMNPRS")) || !(f[13].empty() || one_of(f[13], "SCUV")) ||
      !(date.empty() || date.n == 6)) {
    return Outcome::kMalformed;
  }
  const bool active = f[2].is('A');
  std::int64_t own_days = 0;
  bool has_date = false;
  if (!date.empty()) {
    NmeaField dd{date.p, 2}, mm{date.p + 2, 2}, yy{date.p + 4, 2};
    std::uint32_t d = 0, m = 0, y = 0;
    if (nmea_uint(dd, 31, d) != NmeaValue::kOk || nmea_uint(mm, 12, m) != NmeaValue::kOk ||
        nmea_uint(yy, 99, y) != NmeaValue::kOk) {
      return Outcome::kMalformed;
    }
    const auto year = static_cast<std::int32_t>(y < 80 ? 2000 + y : 1900 + y);  // 1980-2079
    if (!nmea_days_of_date(year, static_cast<std::int32_t>(m), static_cast<std::int32_t>(d),
                           own_days)) {
      return Outcome::kMalformed;
    }
    has_date = true;
  }
  // With status A the sentence's own date times it; with V the date may be the receiver's
  // unset clock, so only the running date is used.
  const bool dated = active && has_date && time == NmeaValue::kOk;
  Timing timing;
  if (dated) {
    timing.tod_ns = nmea_tod_ns(tod);
    timing.day = date_known_ ? running_day(timing.tod_ns) : own_days;
    if (!utc_to_gps(own_days, tod, timing.stamp.t)) return Outcome::kMalformed;
    timing.stamp.valid = true;
  } else if (time == NmeaValue::kOk && !time_of(tod, timing)) {
    return Outcome::kMalformed;
  }

  NavRecord r = new_record("RMC");
  if (time == NmeaValue::kOk) {
    commit(timing);
    if (dated) observe_date(own_days, timing);
    stamp(r, timing.stamp);
  }
  const char mode_char = mode.empty() ? '\0' : mode.p[0];
  // A status only where the RMC says the class of its fix (fix_status.hpp); else the GGA does.
  NavStatus status = NavStatus::kDegraded;
  if (fix_status::nmea_rmc(active ? 'A' : 'V', mode_char, status)) {
    r.fields = nav_field::kStatus;
    r.status = status;
  }
  r.receiver_status = static_cast<std::uint16_t>((f[2].p[0] << 8) | mode_char);
  // Velocity over ground; a course is needed unless the speed is zero (receivers leave the
  // course empty when standing still).
  if (status != NavStatus::kInvalid && vsog == NmeaValue::kOk &&
      (vcog == NmeaValue::kOk || sog == 0.0)) {
    const double speed = sog * kKnotToMps;
    const double course = vcog == NmeaValue::kOk ? deg_to_rad(cog) : 0.0;
    r.v_n_mps = Eigen::Vector3d(speed * std::cos(course), speed * std::sin(course), kNaN);
    r.fields |= nav_field::kVelocity;
  }
  emit(r, Kind::kRmc, sink);
  return Outcome::kDecoded;
}

// $--ZDA,hhmmss.ss,dd,mm,yyyy,zh,zm
NmeaDecoder::Outcome NmeaDecoder::decode_zda(const NmeaFields& f, RecordSink& sink) {
  if (f.count < 5) return Outcome::kMalformed;
  TimeOfDay tod;
  std::uint32_t d = 0, m = 0, y = 0, zone_min = 0;
  double zone_h = 0.0;
  const NmeaValue time = nmea_time(f[1], tod);
  const NmeaValue vd = nmea_uint(f[2], 31, d);
  const NmeaValue vm = nmea_uint(f[3], 12, m);
  const NmeaValue vy = nmea_uint(f[4], 9999, y);
  if (time == NmeaValue::kBad || vd == NmeaValue::kBad || vm == NmeaValue::kBad ||
      vy == NmeaValue::kBad || (!f[4].empty() && f[4].n != 4) ||
      nmea_decimal(f[5], zone_h) == NmeaValue::kBad || !in_range(zone_h, -13.0, 13.0) ||
      nmea_uint(f[6], 59, zone_min) == NmeaValue::kBad) {
    return Outcome::kMalformed;
  }
  if (time != NmeaValue::kOk || vd != NmeaValue::kOk || vm != NmeaValue::kOk ||
      vy != NmeaValue::kOk) {
    return Outcome::kDecoded;  // a receiver without time sends empty fields
  }
  std::int64_t own_days = 0;
  if (!nmea_days_of_date(static_cast<std::int32_t>(y), static_cast<std::int32_t>(m),
                         static_cast<std::int32_t>(d), own_days)) {
    return Outcome::kMalformed;
  }
  Timing timing;
  timing.tod_ns = nmea_tod_ns(tod);
  timing.day = date_known_ ? running_day(timing.tod_ns) : own_days;
  if (!utc_to_gps(own_days, tod, timing.stamp.t)) return Outcome::kMalformed;
  timing.stamp.valid = true;
  commit(timing);
  observe_date(own_days, timing);

  TimeFix fix;
  fix.protocol = Protocol::kNmea;
  fix.message_id = nmea_message_id("ZDA");
  fix.t_gps = timing.stamp.t;
  fix.time_valid = true;
  fix.utc_offset_valid = false;  // NMEA does not say GPS - UTC: this is the decoder's table
  fix.gps_minus_utc_s = leaps_.gps_minus_utc_s(fix.t_gps);
  ++counters_.records;
  sink.on_time(fix);
  return Outcome::kDecoded;
}

// $--GST,hhmmss.ss,rms,smaj,smin,orient,lat_sd,lon_sd,alt_sd
NmeaDecoder::Outcome NmeaDecoder::decode_gst(const NmeaFields& f, RecordSink& sink) {
  if (f.count < 9) return Outcome::kMalformed;
  TimeOfDay tod;
  const NmeaValue time = nmea_time(f[1], tod);
  // v[i] and got[i] belong to field i: 2 rms, 3/4 semi-major/minor, 5 orientation, 6/7/8
  // latitude/longitude/altitude sigma.
  double v[9] = {};
  NmeaValue got[9] = {};
  bool bad = time == NmeaValue::kBad;
  for (std::size_t i = 2; i <= 8; ++i) {
    got[i] = nmea_decimal(f[i], v[i]);
    bad = bad || got[i] == NmeaValue::kBad || v[i] < 0.0;
  }
  bad = bad || !in_range(v[5], 0.0, 360.0);
  if (bad) return Outcome::kMalformed;
  Timing timing;
  if (time == NmeaValue::kOk && !time_of(tod, timing)) return Outcome::kMalformed;
  if (time == NmeaValue::kOk) commit(timing);
  const NmeaValue vn = got[6], ve = got[7], vd = got[8];
  if (vn != NmeaValue::kOk && ve != NmeaValue::kOk && vd != NmeaValue::kOk) {
    return Outcome::kDecoded;  // no sigmas to give
  }
  NavRecord r = new_record("GST");
  if (time == NmeaValue::kOk) stamp(r, timing.stamp);
  r.fields = nav_field::kPositionSigma;
  r.sigmas.north_m = vn == NmeaValue::kOk ? static_cast<float>(v[6]) : kNaNf;
  r.sigmas.east_m = ve == NmeaValue::kOk ? static_cast<float>(v[7]) : kNaNf;
  r.sigmas.down_m = vd == NmeaValue::kOk ? static_cast<float>(v[8]) : kNaNf;
  emit(r, Kind::kGst, sink);
  return Outcome::kDecoded;
}

// $--HDT,x.x,T
NmeaDecoder::Outcome NmeaDecoder::decode_hdt(const NmeaFields& f, RecordSink& sink) {
  if (f.count < 3) return Outcome::kMalformed;
  double heading = 0.0;
  const NmeaValue vh = nmea_decimal(f[1], heading);
  if (vh == NmeaValue::kBad || !f[2].is('T') || !in_range(heading, 0.0, 360.0)) {
    return Outcome::kMalformed;
  }
  if (vh == NmeaValue::kEmpty || !epoch_known_) return Outcome::kDecoded;
  NavRecord r = new_record("HDT");
  stamp(r, epoch_);
  r.fields = nav_field::kHeading;
  r.attitude.heading_rad = deg_to_rad(heading);
  emit(r, Kind::kHdt, sink);
  return Outcome::kDecoded;
}

// $--THS,x.x,mode (A autonomous, E estimated, M manual, S simulator, V not valid)
NmeaDecoder::Outcome NmeaDecoder::decode_ths(const NmeaFields& f, RecordSink& sink) {
  if (f.count < 3) return Outcome::kMalformed;
  double heading = 0.0;
  const NmeaValue vh = nmea_decimal(f[1], heading);
  if (vh == NmeaValue::kBad || !one_of(f[2], "AEMSV") || !in_range(heading, 0.0, 360.0)) {
    return Outcome::kMalformed;
  }
  if (!epoch_known_) return Outcome::kDecoded;
  const char mode = f[2].p[0];
  NavRecord r = new_record("THS");
  stamp(r, epoch_);
  r.fields = nav_field::kStatus;
  r.receiver_status = static_cast<std::uint16_t>(mode);
  r.status = fix_status::nmea_ths_mode(mode);
  if (r.status != NavStatus::kInvalid && vh == NmeaValue::kOk) {
    r.fields |= nav_field::kHeading;
    r.attitude.heading_rad = deg_to_rad(heading);
  }
  emit(r, Kind::kThs, sink);
  return Outcome::kDecoded;
}

// $PASHR,hhmmss.sss,hhh.hh,T,rrr.rr,ppp.pp,heave,roll_sd,pitch_sd,heading_sd,gnss_q,ins
NmeaDecoder::Outcome NmeaDecoder::decode_pashr(const NmeaFields& f, RecordSink& sink) {
  if (!f[3].is('T')) return Outcome::kUnknown;  // Ashtech $PASHR,<alpha>,... (gpsd)
  if (f.count < 6) return Outcome::kMalformed;
  TimeOfDay tod;
  double heading = 0.0, roll = 0.0, pitch = 0.0, heave = 0.0, sd[3] = {};
  std::uint32_t gnss = 0, ins = 0;
  const NmeaValue time = nmea_time(f[1], tod);
  const NmeaValue vh = nmea_decimal(f[2], heading);
  const NmeaValue vr = nmea_decimal(f[4], roll);
  const NmeaValue vp = nmea_decimal(f[5], pitch);
  NmeaValue vsd[3];
  bool bad = time != NmeaValue::kOk || vh == NmeaValue::kBad || vr == NmeaValue::kBad ||
             vp == NmeaValue::kBad || nmea_decimal(f[6], heave) == NmeaValue::kBad ||
             !in_range(heading, 0.0, 360.0) || !in_range(roll, -180.0, 180.0) ||
             !in_range(pitch, -90.0, 90.0);
  for (std::size_t i = 0; i < 3; ++i) {
    vsd[i] = nmea_decimal(f[7 + i], sd[i]);
    bad = bad || vsd[i] == NmeaValue::kBad || sd[i] < 0.0;
  }
  const NmeaValue vq = nmea_uint(f[10], 9, gnss);
  const NmeaValue vi = nmea_uint(f[11], 9, ins);
  bad = bad || vq == NmeaValue::kBad || vi == NmeaValue::kBad;
  if (bad) return Outcome::kMalformed;
  Timing timing;
  if (!time_of(tod, timing)) return Outcome::kMalformed;
  commit(timing);

  NavRecord r = new_record("ASHR");
  stamp(r, timing.stamp);
  if (vh == NmeaValue::kOk) {
    r.fields |= nav_field::kHeading;
    r.attitude.heading_rad = deg_to_rad(heading);
  }
  if (vr == NmeaValue::kOk) {
    r.fields |= nav_field::kRoll;
    r.attitude.roll_rad = deg_to_rad(roll);
  }
  if (vp == NmeaValue::kOk) {
    r.fields |= nav_field::kPitch;
    r.attitude.pitch_rad = deg_to_rad(pitch);
  }
  if (vsd[0] == NmeaValue::kOk || vsd[1] == NmeaValue::kOk || vsd[2] == NmeaValue::kOk) {
    r.fields |= nav_field::kAttitudeSigma;
    const auto sigma = [&](std::size_t i) {
      return vsd[i] == NmeaValue::kOk ? static_cast<float>(deg_to_rad(sd[i])) : kNaNf;
    };
    r.sigmas.roll_rad = sigma(0);
    r.sigmas.pitch_rad = sigma(1);
    r.sigmas.heading_rad = sigma(2);
  }
  if (vq == NmeaValue::kOk && vi == NmeaValue::kOk) {
    r.fields |= nav_field::kStatus;
    r.status = pashr_status(config_.pashr_dialect, gnss, ins);
    r.receiver_status = static_cast<std::uint16_t>((gnss << 8) | ins);
  }
  emit(r, Kind::kPashr, sink);
  return Outcome::kDecoded;
}

}  // namespace georef::core::decode
