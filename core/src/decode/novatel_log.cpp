#include "georef/core/decode/novatel_log.hpp"

#include <cmath>
#include <initializer_list>
#include <optional>

#include "georef/core/decode/fix_status.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"

namespace georef::core::decode::novatel {
namespace {

bool finite_all(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// A WGS84 position as the receiver prints it; heights beyond +-10^7 m are not from a receiver.
bool position_ok(double lat_deg, double lon_deg, double height_m) {
  return finite_all({lat_deg, lon_deg, height_m}) && std::fabs(lat_deg) <= 90.0 &&
         std::fabs(lon_deg) <= 360.0 && std::fabs(height_m) < 1e7;
}

// GPS time of a week and seconds of week found in a log body.
std::optional<GpsTime> body_time(std::int64_t week, double seconds) {
  if (week < 0 || week > kMaxGpsWeek) return std::nullopt;
  return gps_time_from_week_seconds(static_cast<std::int32_t>(week), seconds);
}

void set_pva(const InsPva& log, NavRecord& r) {
  r.position.lat_rad = deg_to_rad(log.lat_deg);
  r.position.lon_rad = deg_to_rad(log.lon_deg);
  r.position.h_ell_m = log.height_m;
  r.v_n_mps = Eigen::Vector3d(log.vn, log.ve, -log.vu);
  r.attitude.roll_rad = deg_to_rad(log.roll_deg);
  r.attitude.pitch_rad = deg_to_rad(log.pitch_deg);
  r.attitude.heading_rad = deg_to_rad(log.azimuth_deg);
  r.status = nav_status_from_ins(log.ins_status);
  r.receiver_status = static_cast<std::uint16_t>(log.ins_status & 0xFFFFu);
  r.fields =
      nav_field::kPosition | nav_field::kVelocity | nav_field::kAttitude | nav_field::kStatus;
}

bool pva_ok(const InsPva& log) {
  return position_ok(log.lat_deg, log.lon_deg, log.height_m) &&
         finite_all({log.vn, log.ve, log.vu, log.roll_deg, log.pitch_deg, log.azimuth_deg});
}

void set_sigmas(const Sigmas& s, NavRecord& r) {
  r.sigmas.north_m = static_cast<float>(s.lat_m);
  r.sigmas.east_m = static_cast<float>(s.lon_m);
  r.sigmas.down_m = static_cast<float>(s.height_m);
  r.sigmas.vn_mps = static_cast<float>(s.vn);
  r.sigmas.ve_mps = static_cast<float>(s.ve);
  r.sigmas.vd_mps = static_cast<float>(s.vu);  // a sigma is the same up or down
  r.sigmas.roll_rad = static_cast<float>(deg_to_rad(s.roll_deg));
  r.sigmas.pitch_rad = static_cast<float>(deg_to_rad(s.pitch_deg));
  r.sigmas.heading_rad = static_cast<float>(deg_to_rad(s.azimuth_deg));
  r.fields |= nav_field::kPositionSigma | nav_field::kVelocitySigma | nav_field::kAttitudeSigma;
}

void start_event(const LogHeader& h, GpsTime t, bool valid, EventMark& out) {
  out = EventMark{};
  out.protocol = h.protocol;
  out.message_id = h.message_id;
  out.input = mark_input(h.message_id);
  out.t_gps = t;
  out.count = 0;  // NovAtel mark logs carry no event counter
  out.solution.protocol = h.protocol;
  out.solution.message_id = h.message_id;
  out.solution.t_gps = t;
  out.solution.time_valid = valid;
}

}  // namespace

LogKind log_kind(std::uint16_t message_id) {
  switch (message_id) {
    case id::kInspvax:
      return LogKind::kInspvax;
    case id::kInspva:
    case id::kInspvas:
      return LogKind::kInspva;
    case id::kInsstdev:
    case id::kInsstdevs:
      return LogKind::kInsstdev;
    case id::kTime:
      return LogKind::kTime;
    case id::kMarkTime:
    case id::kMark1Time:
    case id::kMark2Time:
    case id::kMark3Time:
    case id::kMark4Time:
      return LogKind::kMarkTime;
    case id::kMarkPos:
    case id::kMark2Pos:
    case id::kMark3Pos:
    case id::kMark4Pos:
      return LogKind::kMarkPos;
    case id::kMark1Pva:
    case id::kMark2Pva:
    case id::kMark3Pva:
    case id::kMark4Pva:
      return LogKind::kMarkPva;
    default:
      return LogKind::kUnknown;
  }
}

std::uint8_t mark_input(std::uint16_t message_id) {
  switch (message_id) {
    case id::kMarkTime:
    case id::kMark1Time:
    case id::kMarkPos:
    case id::kMark1Pva:
      return 1;
    case id::kMark2Time:
    case id::kMark2Pos:
    case id::kMark2Pva:
      return 2;
    case id::kMark3Time:
    case id::kMark3Pos:
    case id::kMark3Pva:
      return 3;
    case id::kMark4Time:
    case id::kMark4Pos:
    case id::kMark4Pva:
      return 4;
    default:
      return 0;
  }
}

bool time_status_valid(std::uint32_t status) {
  // Values above SATTIME (200) are not in the table: not a time this decoder can vouch for.
  return (status >= time_status::kCoarse && status <= time_status::kSatTime) ||
         status == time_status::kExact;
}

NavStatus nav_status_from_ins(std::uint32_t ins_status) {
  return fix_status::novatel_ins(ins_status);
}

bool make_inspva(const LogHeader& header, const InsPva& log, NavRecord& out) {
  const std::optional<GpsTime> t = body_time(log.week, log.seconds);
  if (!t || !pva_ok(log)) return false;
  out = NavRecord{};
  out.protocol = header.protocol;
  out.message_id = header.message_id;
  out.t_gps = *t;
  out.time_valid = header.time_valid && log.week != 0;
  set_pva(log, out);
  return true;
}

bool make_inspvax(const LogHeader& header, const InsPvax& log, NavRecord& out) {
  if (!header.time_ok) return false;
  const double h_ell = log.msl_height_m + log.undulation_m;  // MSL + geoid undulation
  if (!position_ok(log.lat_deg, log.lon_deg, h_ell) ||
      !finite_all({log.vn, log.ve, log.vu, log.roll_deg, log.pitch_deg, log.azimuth_deg})) {
    return false;
  }
  InsPva pva;
  pva.lat_deg = log.lat_deg;
  pva.lon_deg = log.lon_deg;
  pva.height_m = h_ell;
  pva.vn = log.vn;
  pva.ve = log.ve;
  pva.vu = log.vu;
  pva.roll_deg = log.roll_deg;
  pva.pitch_deg = log.pitch_deg;
  pva.azimuth_deg = log.azimuth_deg;
  pva.ins_status = log.ins_status;
  out = NavRecord{};
  out.protocol = header.protocol;
  out.message_id = header.message_id;
  out.t_gps = header.t;
  out.time_valid = header.time_valid;
  set_pva(pva, out);
  set_sigmas(log.sigmas, out);
  return true;
}

bool make_insstdev(const LogHeader& header, const Sigmas& log, NavRecord& out) {
  if (!header.time_ok) return false;
  out = NavRecord{};
  out.protocol = header.protocol;
  out.message_id = header.message_id;
  out.t_gps = header.t;
  out.time_valid = header.time_valid;
  set_sigmas(log, out);
  return true;
}

bool make_time(const LogHeader& header, const TimeLog& log, TimeFix& out) {
  if (!header.time_ok) return false;
  out = TimeFix{};
  out.protocol = header.protocol;
  out.message_id = header.message_id;
  out.t_gps = header.t;
  out.time_valid = header.time_valid;
  // utc_offset is UTC - GPS (-18.000000002 in 2019): GPS - UTC is its negative, to the second.
  const double gps_minus_utc = -log.utc_offset_s;
  if (std::isfinite(gps_minus_utc) && gps_minus_utc >= -0.5 && gps_minus_utc < 64.5) {
    out.gps_minus_utc_s = static_cast<std::int32_t>(std::lround(gps_minus_utc));
    out.utc_offset_valid = log.utc_status == kUtcValid;
  }
  return true;
}

bool make_mark_time(const LogHeader& header, const MarkTime& log, EventMark& out, bool& valid) {
  const std::optional<GpsTime> t = body_time(log.week, log.seconds);
  if (!t) return false;
  valid = header.time_valid && log.week != 0;
  start_event(header, *t, valid, out);
  return true;
}

bool make_mark_pos(const LogHeader& header, const MarkPos& log, EventMark& out, bool& valid) {
  const double h_ell = log.msl_height_m + log.undulation_m;
  if (!header.time_ok || !position_ok(log.lat_deg, log.lon_deg, h_ell)) return false;
  valid = header.time_valid;
  start_event(header, header.t, valid, out);
  NavRecord& s = out.solution;
  s.position.lat_rad = deg_to_rad(log.lat_deg);
  s.position.lon_rad = deg_to_rad(log.lon_deg);
  s.position.h_ell_m = h_ell;
  s.sigmas.north_m = static_cast<float>(log.sigma_lat_m);
  s.sigmas.east_m = static_cast<float>(log.sigma_lon_m);
  s.sigmas.down_m = static_cast<float>(log.sigma_height_m);
  s.status = fix_status::novatel_position(log.sol_status, log.pos_type);
  s.receiver_status = static_cast<std::uint16_t>(log.sol_status & 0xFFFFu);
  s.fields = nav_field::kPosition | nav_field::kPositionSigma | nav_field::kStatus;
  out.has_position = true;
  return true;
}

bool make_mark_pva(const LogHeader& header, const InsPva& log, EventMark& out, bool& valid) {
  const std::optional<GpsTime> t = body_time(log.week, log.seconds);
  if (!t || !pva_ok(log)) return false;
  valid = header.time_valid && log.week != 0;
  start_event(header, *t, valid, out);
  set_pva(log, out.solution);
  out.has_position = true;
  return true;
}

}  // namespace georef::core::decode::novatel
