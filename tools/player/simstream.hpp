// georef-simstream: a simulated flight's on-board streams (sim::simulate_streams) written as a
// georefd recording (.grec) with the truth of every exposure beside it (docs/player.md).
//
// The recording is what georefd would have recorded on the aircraft: the receiver's bytes on
// port 0, one bytes record per frame with the host time of the arrival of its last byte; camera
// pulses as rising edges on line 0 and PPS as rising edges on line 1, with t_kernel_ns = t_read_ns
// = the simulated host stamp. Records are appended in host-time order, as the daemon's event loop
// would.
#pragma once

#include <cstdint>
#include <string>

#include "sim/flight.hpp"
#include "sim/stream_generator.hpp"

namespace georef::tools::player {

struct SimstreamOptions {
  std::string protocol = "novatel";  ///< novatel | applanix
  int nav_rate_hz = 200;
  std::uint32_t baud = 460'800;  ///< the receiver's serial line (10 bits a byte); 9600..4000000
  double begin_s = 0.0;          ///< since the flight's start
  double duration_s = 60.0;      ///< of the span streamed
  double pulse_interval_s = 2.0;
  double camera_delay_ms = 2.0;
  double exposure_ms = 3.0;
  bool marks = true;  ///< receiver event marks (MARK1TIME / Group 5)
  bool pps = true;
  std::uint64_t seed = 1;  ///< the host clock's edge jitter
  /// GPS time of the flight's start: week and seconds of week (a start shortly before 604800 s
  /// flies across a week rollover).
  int start_week = 2238;
  double start_tow_s = 86'400 + 9 * 3600 + 12 * 60;
  std::string out_dir;
};

/// File names inside the output directory.
inline constexpr const char* kSimRecordingName = "flight.grec";
inline constexpr const char* kSimTruthName = "truth.csv";
inline constexpr const char* kSimPlanName = "plan.json";

/// The recorder's line numbering used by simstream (and georefd's default, RecordedLines).
inline constexpr std::uint16_t kCameraLine = 0;
inline constexpr std::uint16_t kPpsLine = 1;
inline constexpr std::uint16_t kReceiverPort = 0;

/// The flight simulated (the sample flight's area; by default GPS week 2238, Monday 09:12).
sim::FlightPlan simstream_flight_plan(const SimstreamOptions& options = {});
/// The stream plan for these options. Throws std::invalid_argument with a one-line reason.
sim::StreamPlan simstream_stream_plan(const SimstreamOptions& options);

struct SimstreamResult {
  std::string recording;  ///< path of the recording written
  std::uint64_t chunks = 0, bytes = 0, camera_edges = 0, pps_edges = 0, exposures = 0;
  double line_load = 0.0;
};

/// Simulates and writes DIR/flight.grec, DIR/truth.csv and DIR/plan.json (DIR is created if
/// missing). Never overwrites: if any of the three exists, throws std::runtime_error before
/// writing anything; each file is created with O_EXCL.
SimstreamResult run_simstream(const SimstreamOptions& options);

}  // namespace georef::tools::player
