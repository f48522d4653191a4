// The on-board pipeline, shared by georefd (live), `georef replay` (recordings and captures) and
// the hardware-in-the-loop tests: receiver bytes -> decoders -> navigation assembler -> history;
// camera edges and PPS edges (host clock) and receiver event marks -> georeferencer -> EO sink.
// No I/O and no clock of its own: every input carries its host CLOCK_MONOTONIC time, so a replay
// of the same inputs gives the same EO, bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/decode/nav_assembler.hpp"
#include "georef/core/decode/time_line_gate.hpp"
#include "georef/core/georeferencer.hpp"
#include "georef/core/nav_plausibility.hpp"

namespace georef::firmware {

struct PipelineConfig {
  core::decode::ProtocolSelection protocol = core::decode::ProtocolSelection::kAuto;
  core::decode::NavAssemblerConfig assembler;
  core::GeoreferencerConfig georeferencer;
  /// What a solution may do between two epochs (core/nav_plausibility.hpp): beyond it a solution
  /// is held, and refused unless the next confirms it.
  core::PlausibilityLimits plausibility;
  /// Where camera events come from: the receiver's event marks (MARKxTIME, Group 5/6, TIM-TM2)
  /// or the host's camera edges (GPIO, through the clock model). One source: the other is
  /// counted and ignored, so that a camera wired to both never gives two EO per exposure.
  bool events_from_marks = true;
  /// Largest plausible latency of a navigation solution behind its time of validity, ns: a PPS
  /// edge is paired with the GPS second nearest to (latest solution time + time since it arrived),
  /// which is unambiguous while the latency stays below half a second. (0, 500 ms).
  core::DurationNs max_nav_latency_ns = 400 * core::kNsPerMillisecond;
  /// Whether on_bytes() gets the bytes' real host arrival times. False for a capture without
  /// timestamps (a plain file): a forward jump of the receiver's time cannot then be told from a
  /// gap in the stream, so only jumps back are detected (PipelineCounters).
  bool arrival_times_known = true;
};

struct PipelineCounters {
  std::uint64_t byte_chunks = 0;
  std::uint64_t bytes = 0;
  std::uint64_t camera_edges = 0;
  std::uint64_t camera_edges_ignored = 0;  ///< events come from marks
  std::uint64_t marks_ignored = 0;         ///< events come from edges
  std::uint64_t pps_edges = 0;
  std::uint64_t pps_unpaired = 0;  ///< PPS before any navigation time: cannot be paired
  std::uint64_t marks = 0;
  std::uint64_t marks_without_time = 0;
  std::uint64_t nav_samples = 0;
  std::uint64_t nav_rejected = 0;  ///< samples the history refused (out of order, invalid)
  /// Samples the plausibility gate refused (a jump of position, velocity or attitude beyond
  /// PipelineConfig::plausibility that the next solution did not continue), and jumps it
  /// confirmed (released, the bracket before them flagged nav-implausible).
  std::uint64_t nav_implausible = 0;
  std::uint64_t nav_jumps_confirmed = 0;
  /// Timed records off the receiver's time line that the next epoch did not continue (a
  /// corrupted week or second): dropped (core/decode/time_line_gate.hpp).
  std::uint64_t nav_records_off_time_line = 0;
  std::uint64_t time_fixes = 0;
  /// Jumps of the receiver's time, confirmed by the epoch after them: back by more than max_gap
  /// (the assembler's and the history's rule), forward by more than the host time since the
  /// previous solution plus max_nav_latency + 500 ms (a gap in the stream is not a jump).
  std::uint64_t receiver_time_jumps_back = 0;
  std::uint64_t receiver_time_jumps_forward = 0;
  /// The newest accepted solution's status and time (for status lines); kInvalid before any.
  core::NavStatus last_nav_status = core::NavStatus::kInvalid;
  core::GpsTime last_nav_time;
};

class Pipeline {
 public:
  Pipeline();
  ~Pipeline();  // out of line: the sinks are private types
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Validates and starts; `sink` receives every EO record. Allocates once (the decoders).
  core::ConfigCheck configure(const PipelineConfig& config, core::EoSink& sink);

  /// Bytes from the receiver port, received at host time t_mono_ns.
  void on_bytes(std::int64_t t_mono_ns, const std::uint8_t* data, std::size_t size);
  /// A camera exposure edge stamped by the host clock.
  void on_camera_edge(std::int64_t t_mono_ns);
  /// A camera event whose GPS time is known from elsewhere (a CSV of event times given to a
  /// replay): treated like a receiver event mark on input 1.
  void on_event_gps(core::GpsTime t_pulse);
  /// A PPS edge stamped by the host clock.
  void on_pps_edge(std::int64_t t_mono_ns);
  /// The event loop's timer: releases events the navigation will never bracket.
  void on_timer(std::int64_t t_mono_ns);
  /// End of input: everything still waiting is emitted (flagged).
  void finish();

  [[nodiscard]] const PipelineCounters& counters() const { return counters_; }
  /// The newest navigation time seen (any record with a valid time; it follows a jump back) and
  /// the host time of the read that brought it; false before any.
  [[nodiscard]] bool newest_nav_time(core::GpsTime* t_gps, std::int64_t* read_mono_ns) const {
    if (!have_nav_time_) return false;
    *t_gps = last_nav_gps_;
    *read_mono_ns = last_nav_arrival_mono_ns_;
    return true;
  }
  [[nodiscard]] const core::Georeferencer& georeferencer() const { return *georef_; }
  [[nodiscard]] const core::decode::DecoderSet& decoders() const { return *decoders_; }
  [[nodiscard]] const core::decode::NavAssembler& assembler() const { return assembler_; }

 private:
  class Records;  // the decoders' sink
  class Samples;  // the assembler's sink
  class OnLine;   // the time-line gate's sink

  void on_nav_record(const core::decode::NavRecord& record);
  void on_gated_record(const core::decode::NavRecord& record, std::int64_t t_arrival_mono_ns,
                       bool starts_new_line);
  void on_mark(const core::decode::EventMark& mark);
  void on_time(const core::decode::TimeFix& fix);

  PipelineConfig config_;
  std::unique_ptr<core::decode::DecoderSet> decoders_;
  std::unique_ptr<core::Georeferencer> georef_;
  core::decode::TimeLineGate time_line_;
  core::decode::NavAssembler assembler_;
  core::NavPlausibilityGate plausibility_;
  std::unique_ptr<Records> records_;
  std::unique_ptr<Samples> samples_;
  std::unique_ptr<OnLine> on_line_;
  PipelineCounters counters_;
  // The newest navigation time and when its bytes arrived: pairs PPS edges with GPS seconds and
  // tells the timer the receiver's time. It follows the receiver's time when that jumps back.
  bool have_nav_time_ = false;
  core::GpsTime last_nav_gps_;
  std::int64_t last_nav_arrival_mono_ns_ = 0;
  std::int64_t current_chunk_mono_ns_ = 0;
  // An epoch the time-line gate dropped: the first sample after hole_after_ follows a break.
  bool hole_pending_ = false;
  core::GpsTime hole_after_;
};

}  // namespace georef::firmware
