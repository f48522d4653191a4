// The time-line gate: a jump of the receiver's time is believed only when the next epoch confirms
// it.
//
// A receiver's time can jump for real (a reset, a replayed log, a week rollover it mishandles),
// and the pipeline then resolves the waiting exposures and starts the history anew. But a
// corrupted frame that passes its checksum can carry a wrong week too (measured: at a bit error
// rate of 1e-2 a wrong week came through NAV-TIMEGPS and ZDA), and one such record would clear
// the history and force every waiting exposure. So a timed record off the time line is held:
//  - off the line means older than the line's newest time by more than jump_back_ns, or newer by
//    more than the host time elapsed since that record plus forward_tolerance_ns (a gap in the
//    stream moves both clocks alike); without host arrival times, or between records of the same
//    read (which share its time: a stalled reader gets many epochs at once), newer by more than
//    forward_limit_ns;
//  - records of the held epoch (same time, or on the held line but not later) are held with it,
//    up to capacity::kHeldRecords;
//  - a record on the held line and later than the held epoch confirms the jump: the held records
//    are released, the first marked `starts_new_line`, and then the new one;
//  - a record on the established line drops the held records (counted);
//  - a record on neither drops them and is held in their place.
// Records without a valid time pass: they carry no time to judge. Fixed memory, cannot fail.
#pragma once

#include <array>
#include <cstdint>

#include "georef/core/capacities.hpp"
#include "georef/core/config_check.hpp"
#include "georef/core/decode/records.hpp"

namespace georef::core::decode {

struct TimeLineGateConfig {
  /// A record older than the line's newest by more than this is off the line, ns, > 0 (the
  /// history's max_gap_ns, whose rule for a jump back this is).
  DurationNs jump_back_ns = 50 * kNsPerMillisecond;
  /// Allowed excess of the GPS time elapsed over the host time elapsed, ns, > 0 (the receiver's
  /// latency spread plus how late a batched read stamps: max latency + 500 ms in the daemon).
  DurationNs forward_tolerance_ns = 700 * kNsPerMillisecond;
  /// Without arrival times: the largest step forward on the line, ns, > 0. Default 60 s.
  DurationNs forward_limit_ns = 60 * kNsPerSecond;
  /// Whether the host arrival times passed with each record are real (false for a capture
  /// without timestamps, a plain file).
  bool arrival_times_known = true;
};

/// Receives the records the gate lets through, in order.
class TimedRecordSink {
 public:
  virtual ~TimedRecordSink() = default;
  /// `t_arrival_mono_ns`: the host time the record's bytes arrived. `starts_new_line`: the first
  /// record of a confirmed jump of the receiver's time.
  virtual void on_gated_record(const NavRecord& record, std::int64_t t_arrival_mono_ns,
                               bool starts_new_line) = 0;
};

class TimeLineGate {
 public:
  struct Counters {
    std::uint64_t held_epochs = 0;      ///< epochs found off the line and held
    std::uint64_t dropped_records = 0;  ///< held records never confirmed (and overflow)
    std::uint64_t confirmed_jumps = 0;  ///< held epochs confirmed: real jumps
  };

  ConfigCheck configure(const TimeLineGateConfig& config);
  void on_record(const NavRecord& record, std::int64_t t_arrival_mono_ns, TimedRecordSink& sink);
  /// End of stream: held records were never confirmed; they are dropped (and counted).
  void flush();
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] bool holding() const { return held_count_ > 0; }
  /// The newest time on the established line (valid once a timed record has passed): where a
  /// dropped epoch left a hole, which the pipeline marks in the history.
  [[nodiscard]] GpsTime line_time() const { return line_.t_gps; }

 private:
  struct Line {
    GpsTime t_gps;  // newest time on the line
    std::int64_t t_arrival_mono_ns = 0;
  };
  struct Held {
    NavRecord record;
    std::int64_t t_arrival_mono_ns = 0;
  };
  [[nodiscard]] bool on_line(const Line& line, const NavRecord& record,
                             std::int64_t t_arrival_mono_ns) const;
  static void advance(Line& line, const NavRecord& record, std::int64_t t_arrival_mono_ns);
  void hold(const NavRecord& record, std::int64_t t_arrival_mono_ns);
  void drop_held();

  TimeLineGateConfig config_;
  bool configured_ = false;
  bool have_line_ = false;
  Line line_{};
  Line held_line_{};
  GpsTime held_epoch_;  // time of the first held record
  std::array<Held, capacity::kHeldRecords> held_{};
  std::size_t held_count_ = 0;
  Counters counters_;
};

}  // namespace georef::core::decode
