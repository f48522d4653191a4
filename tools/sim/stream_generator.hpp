// The on-board streams of a simulated calibration flight, with the truth beside them.
//
// From a sim::Flight and a StreamPlan this produces what the daemon would see on the aircraft:
//  * the receiver's byte stream on one serial port -- NovAtel OEM7 binary (INSPVAX or INSPVAS at
//    the navigation rate, TIME each second, optionally INSSTDEV and MARK1TIME / MARKTIME event
//    marks) or Applanix POS groups (Group 1 at the navigation rate, Group 2, Group 3 each second,
//    optionally Group 5 event marks) -- as one chunk per frame, each with the host time at which
//    its last byte arrived;
//  * the host-clock edges: a PPS edge at every GPS second and the camera's exposure pulses,
//    stamped by a simulated host CLOCK_MONOTONIC (offset, drift, uniform jitter, fixed seed);
//  * the truth of every exposure: the pulse's GPS time and the mid-exposure time.
//
// Navigation content is the flight's truth, noise-free: the decoded records equal the truth at
// their times up to the precision of the wire fields (see the encoders). Time of validity of the
// navigation messages: multiples of the navigation period on the GPS time scale (whole ms).
//
// Transport: a message is ready to send at its time of validity plus a latency (navigation,
// time message, mark); it goes out on a serial line at `baud` (10 bits per byte, 8N1) as soon as
// the line is free, in order of readiness, so a message can wait behind the previous one. The
// chunk's GPS arrival time is the end of its transmission; its host time is the host clock at
// that instant (without jitter: reads are not edges).
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "georef/core/gps_time.hpp"
#include "georef/core/nav_sample.hpp"
#include "georef/core/units.hpp"
#include "sim/applanix_encoder.hpp"
#include "sim/flight.hpp"
#include "sim/novatel_encoder.hpp"

namespace georef::sim {

enum class StreamProtocol : std::uint8_t { kNovatel, kApplanix };
/// The NovAtel navigation log: INSPVAX (long header, MSL height + undulation, sigmas, header
/// time at 1 ms) or INSPVAS (short header, ellipsoidal height, body time).
enum class NovatelNavLog : std::uint8_t { kInspvax, kInspvas };

/// The simulated host clock: host(t) = offset + (t - FlightPlan::start) * (1 + drift), and each
/// edge stamp adds a uniform jitter in [-edge_jitter_ns, +edge_jitter_ns].
struct HostClockPlan {
  std::int64_t offset_ns = 4'711 * core::kNsPerSecond;  ///< host time at FlightPlan::start
  double drift_ppm = 25.0;                              ///< the host clock runs fast by this
  std::int64_t edge_jitter_ns = 1'000;
  std::uint64_t seed = 1;
};

class HostClock {
 public:
  HostClock(const HostClockPlan& plan, core::GpsTime epoch);
  /// The host time of GPS time `t`, without jitter.
  [[nodiscard]] std::int64_t at(core::GpsTime t) const;
  /// An edge at GPS time `t` as the host stamps it (with jitter; advances the generator).
  std::int64_t stamp(core::GpsTime t);

 private:
  HostClockPlan plan_;
  core::GpsTime epoch_;
  std::mt19937_64 rng_;
};

struct StreamPlan {
  StreamProtocol protocol = StreamProtocol::kNovatel;
  int nav_rate_hz = 200;  ///< 100 or 200 typically; must divide 1000 (whole-ms sample times)

  /// The part of the flight streamed, s since FlightPlan::start; end_s < 0: to the flight's end.
  double begin_s = 0.0;
  double end_s = -1.0;

  // Exposures: pulses every pulse_interval_ns from begin + first_pulse_ns while the mid-exposure
  // time is at least one navigation period before the last navigation sample.
  core::DurationNs first_pulse_ns = 1'000'123'457;  ///< off the sample grid on purpose
  core::DurationNs pulse_interval_ns = 2 * core::kNsPerSecond;
  core::DurationNs camera_delay_ns = 2 * core::kNsPerMillisecond;  ///< pulse to start of exposure
  core::DurationNs exposure_ns = 3 * core::kNsPerMillisecond;
  bool receiver_marks = true;  ///< MARK1TIME (NovAtel) / Group 5 (Applanix) for every pulse
  std::uint16_t novatel_mark_id = novatel::id::kMark1Time;  ///< or novatel::id::kMarkTime (231)
  bool pps = true;  ///< a PPS edge at every whole GPS second of the span

  // Receiver output.
  NovatelNavLog novatel_nav_log = NovatelNavLog::kInspvax;
  bool novatel_insstdev = false;  ///< INSSTDEV at sigma_rate_hz
  bool applanix_group2 = true;    ///< Group 2 at sigma_rate_hz
  int sigma_rate_hz = 1;          ///< must divide nav_rate_hz
  int gps_minus_utc_s = 18;
  float undulation_m = 47.25f;   ///< geoid above the ellipsoid (INSPVAX, Group 3 geoid sep.)
  double pos_power_on_s = 1800;  ///< Applanix Time 2 (POS time) = s since power-on
  /// The sigmas sent (INSPVAX, INSSTDEV, Group 2): Flight::nav_sample's POS/AV 510 values.
  core::NavSigmas sigmas{0.06f,
                         0.06f,
                         0.10f,
                         0.005f,
                         0.005f,
                         0.005f,
                         static_cast<float>(core::mgon_to_rad(8.0)),
                         static_cast<float>(core::mgon_to_rad(8.0)),
                         static_cast<float>(core::mgon_to_rad(10.0))};

  /// A wrong receiver time (a re-labelled clock): every time the receiver sends -- solution,
  /// TIME / Group 3, event marks -- is off by label_shift_ns for times of validity in
  /// [label_shift_begin_s, label_shift_end_s) since FlightPlan::start, so its time jumps forward
  /// at the begin and back at the end. The truth, the transport and the PPS edges (physical
  /// seconds) are not shifted; StreamChunk::t_valid stays the true time. 0: none.
  core::DurationNs label_shift_ns = 0;
  double label_shift_begin_s = 0.0;
  double label_shift_end_s = 0.0;

  // Transport.
  core::DurationNs nav_latency_ns = 20 * core::kNsPerMillisecond;   ///< validity -> ready
  core::DurationNs time_latency_ns = 5 * core::kNsPerMillisecond;   ///< second -> TIME / Group 3
  core::DurationNs mark_latency_ns = 10 * core::kNsPerMillisecond;  ///< pulse -> mark log
  std::uint32_t baud = 460'800;  ///< the line load must stay below 1 (INSPVAX at 200 Hz: 0.69)

  HostClockPlan host_clock;
};

/// One frame as it arrived on the port.
struct StreamChunk {
  std::int64_t t_host_ns = 0;    ///< host time of the arrival of its last byte
  core::GpsTime t_arrival;       ///< the same instant on the GPS scale (truth)
  core::GpsTime t_ready;         ///< when the receiver had it ready to send
  core::GpsTime t_valid;         ///< its time of validity (solution, second, event)
  std::uint16_t message_id = 0;  ///< NovAtel message id or Applanix group number
  std::vector<std::uint8_t> bytes;
};

enum class EdgeKind : std::uint8_t { kPps, kCamera };

struct HostEdge {
  EdgeKind kind = EdgeKind::kPps;
  std::int64_t t_host_ns = 0;  ///< as the host stamped it (with jitter)
  core::GpsTime t_true;        ///< when it happened (a whole GPS second for PPS)
  std::uint32_t number = 0;    ///< camera pulse number (1, 2, ...), 0 for PPS
};

struct PulseTruth {
  std::uint32_t number = 0;  ///< 1, 2, ... (the Applanix event pulse number)
  core::GpsTime t_pulse;     ///< the pulse edge, GPS
  core::GpsTime t_mid;       ///< mid-exposure: pulse + camera delay + exposure / 2
};

struct SimulatedStreams {
  std::vector<StreamChunk> chunks;       ///< in arrival order
  std::vector<HostEdge> edges;           ///< PPS and camera edges in host-time order
  std::vector<PulseTruth> pulses;        ///< in time order
  std::vector<core::GpsTime> nav_times;  ///< times of validity of the navigation messages
  std::vector<core::GpsTime> seconds;    ///< times of the TIME / Group 3 messages
  double line_load = 0.0;                ///< share of the line's capacity used over the span
  core::DurationNs max_queueing_ns = 0;  ///< longest wait of a ready message for the line

  /// All chunks' bytes, concatenated in arrival order.
  [[nodiscard]] std::vector<std::uint8_t> bytes() const;
  /// Number of frames with this message id / group.
  [[nodiscard]] std::size_t count(std::uint16_t message_id) const;
};

/// Simulates the streams: the same plans give the same bytes and edges (the generator uses its own
/// Flight built from flight.plan()). Throws std::invalid_argument for an impossible plan (rates,
/// span outside the flight, a line load >= 1).
SimulatedStreams simulate_streams(const Flight& flight, const StreamPlan& plan);

/// The wire content of a truth state (exposed for tools and tests).
novatel::Inspvax inspvax_from_truth(const TruthState& truth, const StreamPlan& plan);
novatel::Inspva inspva_from_truth(const TruthState& truth, core::GpsTime t);
applanix::Group1 group1_from_truth(const Flight& flight, const TruthState& truth);

}  // namespace georef::sim
