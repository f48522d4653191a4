#include "sim/stream_generator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "georef/core/gps_week.hpp"
#include "georef/core/rotation.hpp"

namespace georef::sim {
namespace {

using core::DurationNs;
using core::GpsTime;
using core::kNsPerSecond;

constexpr int kBitsPerByte = 10;                  // 8N1: start bit, 8 data bits, stop bit
constexpr std::int64_t kGpsEpochUnixDays = 3657;  // 1980-01-06 in days since 1970-01-01
constexpr std::int64_t kSecondsPerDay = 86'400;

// The UTC date of a day count since 1970-01-01 (H. Hinnant's civil_from_days, written here
// rather than taken from core/utc.hpp so that the TIME log is an independent check).
struct Civil {
  std::int64_t year;
  std::int64_t month;
  std::int64_t day;
};
Civil civil_from_days(std::int64_t z) {
  z += 719'468;
  const std::int64_t era = (z >= 0 ? z : z - 146'096) / 146'097;
  const std::int64_t doe = z - era * 146'097;
  const std::int64_t yoe = (doe - doe / 1'460 + doe / 36'524 - doe / 146'096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  const std::int64_t day = doy - (153 * mp + 2) / 5 + 1;
  const std::int64_t month = mp < 10 ? mp + 3 : mp - 9;
  return {yoe + era * 400 + (month <= 2 ? 1 : 0), month, day};
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}

// Seconds of week as a double: ns_of_week (< 2^53) / 1e9, correctly rounded, so that a decoder
// rounding back to the ns recovers the exact time.
double wire_seconds_of_week(GpsTime t) {
  return static_cast<double>(core::to_week_time(t).ns_of_week) / 1e9;
}

std::uint32_t week_of(GpsTime t) {
  const std::int32_t w = core::to_week_time(t).week;
  if (w < 0) throw std::invalid_argument("simulate_streams: time before the GPS epoch");
  return static_cast<std::uint32_t>(w);
}

// An angle in degrees in [0, 360) from radians in [0, 2 pi) (rounding can reach 360).
double azimuth_deg(double rad) {
  double deg = core::rad_to_deg(rad);
  if (deg >= 360.0) deg -= 360.0;
  if (deg < 0.0) deg += 360.0;
  return deg;
}

float to_f(double v) {
  return static_cast<float>(v);
}

novatel::StdDevs stddevs(const core::NavSigmas& s) {
  return {s.north_m,
          s.east_m,
          s.down_m,
          s.vn_mps,
          s.ve_mps,
          s.vd_mps,
          to_f(core::rad_to_deg(s.roll_rad)),
          to_f(core::rad_to_deg(s.pitch_rad)),
          to_f(core::rad_to_deg(s.heading_rad))};
}

struct Pending {
  GpsTime ready;
  GpsTime valid;
  std::uint16_t id = 0;
  std::uint64_t order = 0;  // ties of `ready` keep the order of generation
  std::vector<std::uint8_t> bytes;
};

class Builder {
 public:
  Builder(const Flight& flight, const StreamPlan& plan) : flight_(flight), plan_(plan) {}

  void nav(GpsTime t, bool with_sigmas) {
    const TruthState truth = flight_.at(t);
    if (plan_.protocol == StreamProtocol::kNovatel) {
      if (plan_.novatel_nav_log == NovatelNavLog::kInspvax) {
        novatel::LongHeader h = header(label(t));
        novatel::append_inspvax(start(t + plan_.nav_latency_ns, t, novatel::id::kInspvax), h,
                                inspvax_from_truth(truth, plan_));
      } else {
        const novatel::Inspva v = inspva_from_truth(truth, label(t));
        const novatel::LongHeader h = header(label(t));
        novatel::append_inspvas(start(t + plan_.nav_latency_ns, t, novatel::id::kInspvas), h.week,
                                h.ms, v);
      }
      if (with_sigmas && plan_.novatel_insstdev) {
        novatel::InsStdev s;
        s.sigmas = stddevs(plan_.sigmas);
        novatel::append_insstdev(start(t + plan_.nav_latency_ns, t, novatel::id::kInsstdev),
                                 header(label(t)), s);
      }
    } else {
      applanix::append_group1(start(t + plan_.nav_latency_ns, t, 1), time_distance(t),
                              group1_from_truth(flight_, truth));
      if (with_sigmas && plan_.applanix_group2) {
        const core::NavSigmas& s = plan_.sigmas;
        applanix::Group2 g;
        g.north_m = s.north_m;
        g.east_m = s.east_m;
        g.down_m = s.down_m;
        g.vn_mps = s.vn_mps;
        g.ve_mps = s.ve_mps;
        g.vd_mps = s.vd_mps;
        g.roll_deg = to_f(core::rad_to_deg(s.roll_rad));
        g.pitch_deg = to_f(core::rad_to_deg(s.pitch_rad));
        g.heading_deg = to_f(core::rad_to_deg(s.heading_rad));
        g.ellipse_major_m = std::max(s.north_m, s.east_m);
        g.ellipse_minor_m = std::min(s.north_m, s.east_m);
        applanix::append_group2(start(t + plan_.nav_latency_ns, t, 2), time_distance(t), g);
      }
    }
  }

  void second(GpsTime t_true) {
    const GpsTime ready = t_true + plan_.time_latency_ns;
    const GpsTime t = label(t_true);
    if (plan_.protocol == StreamProtocol::kNovatel) {
      novatel::TimeLog log;
      log.offset_s = 0.0;
      log.offset_std_s = 1e-10;
      log.utc_offset_s = -static_cast<double>(plan_.gps_minus_utc_s);
      const std::int64_t utc_ns =
          t.ns - static_cast<std::int64_t>(plan_.gps_minus_utc_s) * kNsPerSecond;
      const std::int64_t utc_s = floor_div(utc_ns, kNsPerSecond);
      const std::int64_t ms_of_second = (utc_ns - utc_s * kNsPerSecond) / core::kNsPerMillisecond;
      const std::int64_t day = floor_div(utc_s, kSecondsPerDay);
      const std::int64_t sod = utc_s - day * kSecondsPerDay;
      const Civil date = civil_from_days(day + kGpsEpochUnixDays);
      log.utc_year = static_cast<std::uint32_t>(date.year);
      log.utc_month = static_cast<std::uint8_t>(date.month);
      log.utc_day = static_cast<std::uint8_t>(date.day);
      log.utc_hour = static_cast<std::uint8_t>(sod / 3600);
      log.utc_minute = static_cast<std::uint8_t>(sod / 60 % 60);
      log.utc_ms = static_cast<std::uint32_t>(sod % 60 * 1000 + ms_of_second);
      log.utc_status = 1;
      novatel::append_time(start(ready, t_true, novatel::id::kTime), header(t), log);
    } else {
      applanix::Group3 g;
      g.week = week_of(t);
      g.gps_minus_utc_s = static_cast<double>(plan_.gps_minus_utc_s);
      g.geoid_separation_m = plan_.undulation_m;
      for (std::uint16_t prn = 1; prn <= 8; ++prn) {
        applanix::Group3Channel c;
        c.prn = static_cast<std::uint16_t>(prn * 3);
        c.status = 8;
        c.azimuth_deg = static_cast<float>(prn) * 45.0f;
        c.elevation_deg = 15.0f + static_cast<float>(prn) * 8.0f;
        c.l1_snr_dbhz = 45.0f;
        c.l2_snr_dbhz = 38.0f;
        g.channels.push_back(c);
      }
      applanix::append_group3(start(ready, t_true, 3), time_distance(t_true), g);
    }
  }

  void mark(const PulseTruth& pulse) {
    const GpsTime t = label(pulse.t_pulse);
    const GpsTime ready = pulse.t_pulse + plan_.mark_latency_ns;
    if (plan_.protocol == StreamProtocol::kNovatel) {
      // "Logs triggered by a mark event have the estimated GPS reference time of the mark event
      // in their header" (to 1 ms); the body has it to 10 ns.
      novatel::LongHeader h = header(t);
      h.message_id = plan_.novatel_mark_id;
      novatel::MarkTime m;
      m.week = week_of(t);
      m.seconds = wire_seconds_of_week(t);
      m.offset_s = 0.0;
      m.offset_std_s = 1e-10;
      m.utc_offset_s = -static_cast<double>(plan_.gps_minus_utc_s);
      m.clock_status = 0;  // VALID
      novatel::append_mark_time(start(ready, pulse.t_pulse, plan_.novatel_mark_id), h, m);
    } else {
      applanix::append_event(start(ready, pulse.t_pulse, 5), time_distance(pulse.t_pulse), 1,
                             pulse.number);
    }
  }

  std::vector<Pending>& pending() { return pending_; }

 private:
  std::vector<std::uint8_t>& start(GpsTime ready, GpsTime valid, std::uint16_t id) {
    Pending& p = pending_.emplace_back();
    p.ready = ready;
    p.valid = valid;
    p.id = id;
    p.order = pending_.size();
    return p.bytes;
  }

  static novatel::LongHeader header(GpsTime t) {
    novatel::LongHeader h;
    novatel::set_header_time(h, t);
    return h;
  }

  // The time the receiver sends for true time `t` (StreamPlan::label_shift_ns).
  GpsTime label(GpsTime t) const {
    const double t_s = core::to_seconds(t - flight_.plan().start);
    const bool shifted = t_s >= plan_.label_shift_begin_s && t_s < plan_.label_shift_end_s;
    return shifted ? t + plan_.label_shift_ns : t;
  }

  // Time 1 is the receiver's GPS time; Time 2 (POS time) and the distance count on regardless.
  applanix::TimeDistance time_distance(GpsTime t) const {
    const double t_s = core::to_seconds(t - flight_.plan().start);
    applanix::TimeDistance td;
    td.time1 = wire_seconds_of_week(label(t));
    td.time1_type = applanix::kGpsTime;
    td.time2 = t_s + plan_.pos_power_on_s;
    td.time2_type = applanix::kPosTime;
    td.distance_m = flight_.plan().speed_mps * t_s;
    td.distance_type = applanix::kPosDistance;
    return td;
  }

  const Flight& flight_;
  const StreamPlan& plan_;
  std::vector<Pending> pending_;
};

void check_plan(const Flight& flight, const StreamPlan& plan, double end_s) {
  if (plan.nav_rate_hz < 1 || plan.nav_rate_hz > 1000 || 1000 % plan.nav_rate_hz != 0) {
    throw std::invalid_argument("StreamPlan: nav_rate_hz must divide 1000");
  }
  if (plan.sigma_rate_hz < 1 || plan.nav_rate_hz % plan.sigma_rate_hz != 0) {
    throw std::invalid_argument("StreamPlan: sigma_rate_hz must divide nav_rate_hz");
  }
  if (!(plan.begin_s >= 0.0) || !(end_s > plan.begin_s) || end_s > flight.duration_s()) {
    throw std::invalid_argument("StreamPlan: span outside the flight");
  }
  if (plan.pulse_interval_ns <= 0 || plan.first_pulse_ns < 0 || plan.exposure_ns < 0) {
    throw std::invalid_argument("StreamPlan: pulse interval, first pulse, exposure");
  }
  if (plan.baud == 0) throw std::invalid_argument("StreamPlan: baud");
  if (plan.nav_latency_ns < 0 || plan.time_latency_ns < 0 || plan.mark_latency_ns < 0) {
    throw std::invalid_argument("StreamPlan: latencies must not be negative");
  }
  if (plan.novatel_mark_id != novatel::id::kMark1Time &&
      plan.novatel_mark_id != novatel::id::kMarkTime) {
    throw std::invalid_argument("StreamPlan: novatel_mark_id must be 1130 or 231");
  }
}

}  // namespace

HostClock::HostClock(const HostClockPlan& plan, GpsTime epoch)
    : plan_(plan), epoch_(epoch), rng_(plan.seed) {}

std::int64_t HostClock::at(GpsTime t) const {
  return plan_.offset_ns +
         std::llround(static_cast<double>(t - epoch_) * (1.0 + plan_.drift_ppm * 1e-6));
}

std::int64_t HostClock::stamp(GpsTime t) {
  if (plan_.edge_jitter_ns <= 0) return at(t);
  std::uniform_int_distribution<std::int64_t> jitter(-plan_.edge_jitter_ns, plan_.edge_jitter_ns);
  return at(t) + jitter(rng_);
}

std::vector<std::uint8_t> SimulatedStreams::bytes() const {
  std::size_t n = 0;
  for (const StreamChunk& c : chunks) n += c.bytes.size();
  std::vector<std::uint8_t> out;
  out.reserve(n);
  for (const StreamChunk& c : chunks) out.insert(out.end(), c.bytes.begin(), c.bytes.end());
  return out;
}

std::size_t SimulatedStreams::count(std::uint16_t message_id) const {
  return static_cast<std::size_t>(
      std::count_if(chunks.begin(), chunks.end(),
                    [message_id](const StreamChunk& c) { return c.message_id == message_id; }));
}

novatel::Inspvax inspvax_from_truth(const TruthState& truth, const StreamPlan& plan) {
  novatel::Inspvax v;
  v.ins_status = 3;  // INS_SOLUTION_GOOD
  v.pos_type = 56;   // INS_RTKFIXED
  v.lat_deg = core::rad_to_deg(truth.geo.lat_rad);
  v.lon_deg = core::rad_to_deg(truth.geo.lon_rad);
  // The undulation goes out as a float; the MSL height is computed from the float's value so
  // that MSL + undulation gives back the ellipsoidal height to double precision.
  v.undulation_m = plan.undulation_m;
  v.msl_height_m = truth.geo.h_ell_m - static_cast<double>(plan.undulation_m);
  v.vn_mps = truth.v_n.x();
  v.ve_mps = truth.v_n.y();
  v.vu_mps = -truth.v_n.z();
  v.roll_deg = core::rad_to_deg(truth.rph.roll_rad);
  v.pitch_deg = core::rad_to_deg(truth.rph.pitch_rad);
  v.azimuth_deg = azimuth_deg(truth.rph.heading_rad);
  v.sigmas = stddevs(plan.sigmas);
  v.extended_status = 0;
  v.time_since_update_s = 0;
  return v;
}

novatel::Inspva inspva_from_truth(const TruthState& truth, GpsTime t) {
  novatel::Inspva v;
  v.week = week_of(t);
  v.seconds = wire_seconds_of_week(t);
  v.lat_deg = core::rad_to_deg(truth.geo.lat_rad);
  v.lon_deg = core::rad_to_deg(truth.geo.lon_rad);
  v.height_m = truth.geo.h_ell_m;
  v.vn_mps = truth.v_n.x();
  v.ve_mps = truth.v_n.y();
  v.vu_mps = -truth.v_n.z();
  v.roll_deg = core::rad_to_deg(truth.rph.roll_rad);
  v.pitch_deg = core::rad_to_deg(truth.rph.pitch_rad);
  v.azimuth_deg = azimuth_deg(truth.rph.heading_rad);
  v.ins_status = 3;
  return v;
}

applanix::Group1 group1_from_truth(const Flight& flight, const TruthState& truth) {
  applanix::Group1 g;
  g.lat_deg = core::rad_to_deg(truth.geo.lat_rad);
  g.lon_deg = core::rad_to_deg(truth.geo.lon_rad);
  g.altitude_m = truth.geo.h_ell_m;  // the decoder takes Altitude as ellipsoidal (UNVERIFIED)
  g.vn_mps = to_f(truth.v_n.x());
  g.ve_mps = to_f(truth.v_n.y());
  g.vd_mps = to_f(truth.v_n.z());
  g.roll_deg = core::rad_to_deg(truth.rph.roll_rad);
  g.pitch_deg = core::rad_to_deg(truth.rph.pitch_rad);
  g.heading_deg = azimuth_deg(truth.rph.heading_rad);
  g.wander_deg = 0.0;
  g.track_deg = to_f(azimuth_deg(core::wrap_two_pi(std::atan2(truth.v_n.y(), truth.v_n.x()))));
  g.speed_mps = to_f(std::hypot(truth.v_n.x(), truth.v_n.y()));
  // Body rates and accelerations by central differences over +-1 ms (relative to local level,
  // kinematic acceleration without gravity): plausible values, not read by the decoder.
  const double h = 1e-3;
  const double t0 = std::max(0.0, truth.t_s - h);
  const double t1 = std::min(flight.duration_s(), truth.t_s + h);
  if (t1 > t0) {
    const TruthState a = flight.at(t0);
    const TruthState b = flight.at(t1);
    const Eigen::Matrix3d W = core::R_n_b_from_rph(a.rph).transpose() * core::R_n_b_from_rph(b.rph);
    const Eigen::Vector3d rate =
        Eigen::Vector3d(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1)) /
        (2.0 * (t1 - t0));
    const Eigen::Vector3d acc_b =
        core::R_n_b_from_rph(truth.rph).transpose() * ((b.v_n - a.v_n) / (t1 - t0));
    g.rate_long_dps = to_f(core::rad_to_deg(rate.x()));
    g.rate_trans_dps = to_f(core::rad_to_deg(rate.y()));
    g.rate_down_dps = to_f(core::rad_to_deg(rate.z()));
    g.acc_long_mps2 = to_f(acc_b.x());
    g.acc_trans_mps2 = to_f(acc_b.y());
    g.acc_down_mps2 = to_f(acc_b.z());
  }
  g.alignment_status = 0;  // full navigation
  return g;
}

SimulatedStreams simulate_streams(const Flight& flight_in, const StreamPlan& plan) {
  // A Flight continues its integration from the previous query, so its truth depends on the
  // query history at the 1e-12 m level: a fresh one makes the bytes a function of the plans.
  const Flight flight(flight_in.plan());
  const double end_s = plan.end_s < 0.0 ? flight.duration_s() : plan.end_s;
  check_plan(flight, plan, end_s);
  const GpsTime t0 = flight.plan().start;
  const DurationNs period = kNsPerSecond / plan.nav_rate_hz;
  const DurationNs sigma_period = kNsPerSecond / plan.sigma_rate_hz;
  const GpsTime begin = t0 + std::llround(plan.begin_s * 1e9);
  const GpsTime end = t0 + static_cast<DurationNs>(std::floor(end_s * 1e9));

  SimulatedStreams out;
  // Navigation times: the multiples of the period (GPS scale) within [begin, end].
  for (GpsTime t = GpsTime::from_ns(-floor_div(-begin.ns, period) * period); t <= end;
       t += period) {
    out.nav_times.push_back(t);
  }
  if (out.nav_times.size() < 2) throw std::invalid_argument("StreamPlan: span too short");
  const GpsTime first = out.nav_times.front();
  const GpsTime last = out.nav_times.back();

  // TIME / Group 3: at the first sample (the decoder needs a week before the first Group 1) and
  // at every whole second.
  const GpsTime first_second = GpsTime::from_ns(-floor_div(-first.ns, kNsPerSecond) * kNsPerSecond);
  if (first_second != first) out.seconds.push_back(first);
  for (GpsTime s = first_second; s <= last; s += kNsPerSecond) out.seconds.push_back(s);

  // Pulses.
  const DurationNs mid_offset = plan.camera_delay_ns + plan.exposure_ns / 2;
  std::uint32_t number = 1;
  for (GpsTime p = begin + plan.first_pulse_ns; p + mid_offset + period <= last;
       p += plan.pulse_interval_ns) {
    out.pulses.push_back(PulseTruth{number++, p, p + mid_offset});
  }

  Builder builder(flight, plan);
  for (GpsTime s : out.seconds) builder.second(s);
  for (GpsTime t : out.nav_times) builder.nav(t, t.ns % sigma_period == 0);
  if (plan.receiver_marks) {
    for (const PulseTruth& p : out.pulses) builder.mark(p);
  }

  // The serial line: in order of readiness, each message as soon as the line is free.
  std::vector<Pending>& pending = builder.pending();
  std::sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) {
    return a.ready != b.ready ? a.ready < b.ready : a.order < b.order;
  });
  const HostClock clock(plan.host_clock, t0);
  GpsTime line_free = pending.front().ready;
  double busy_ns = 0.0;
  out.chunks.reserve(pending.size());
  for (Pending& p : pending) {
    const GpsTime start = std::max(p.ready, line_free);
    const double tx_ns = static_cast<double>(p.bytes.size()) * kBitsPerByte * 1e9 / plan.baud;
    busy_ns += tx_ns;
    const GpsTime arrival = start + std::llround(tx_ns);
    out.max_queueing_ns = std::max(out.max_queueing_ns, start - p.ready);
    line_free = arrival;
    StreamChunk& c = out.chunks.emplace_back();
    c.t_arrival = arrival;
    c.t_host_ns = clock.at(arrival);
    c.t_ready = p.ready;
    c.t_valid = p.valid;
    c.message_id = p.id;
    c.bytes = std::move(p.bytes);
  }
  out.line_load = busy_ns / static_cast<double>(last - first + period);
  if (out.line_load >= 1.0) {
    throw std::invalid_argument("StreamPlan: the serial line is overloaded (raise the baud rate)");
  }

  // Host edges, stamped in time order (the jitter sequence follows from the seed), then sorted
  // by their stamps.
  HostClock stamper(plan.host_clock, t0);
  std::size_t next_pulse = 0;
  const auto stamp_pulses_before = [&](GpsTime limit) {
    for (; next_pulse < out.pulses.size() && out.pulses[next_pulse].t_pulse < limit; ++next_pulse) {
      const PulseTruth& p = out.pulses[next_pulse];
      out.edges.push_back(
          HostEdge{EdgeKind::kCamera, stamper.stamp(p.t_pulse), p.t_pulse, p.number});
    }
  };
  if (plan.pps) {
    for (GpsTime s = first_second; s <= last; s += kNsPerSecond) {
      stamp_pulses_before(s);
      out.edges.push_back(HostEdge{EdgeKind::kPps, stamper.stamp(s), s, 0});
    }
  }
  stamp_pulses_before(GpsTime::from_ns(std::numeric_limits<std::int64_t>::max()));
  std::stable_sort(out.edges.begin(), out.edges.end(),
                   [](const HostEdge& a, const HostEdge& b) { return a.t_host_ns < b.t_host_ns; });
  return out;
}

}  // namespace georef::sim
