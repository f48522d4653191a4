// The per-exposure georeferencer: camera events + navigation -> exterior orientation.
//
// Events arrive as host-clock edges (mapped to GPS time by the clock model at arrival) or as
// receiver event marks (already GPS time). Each waits in a fixed queue until the navigation
// history brackets its mid-exposure time
//     t_mid = t_pulse + camera_delay_ns + exposure_ns / 2,
// then becomes an EoRecord: the IMU solution interpolated at t_mid, and the camera's projection
// centre and attitude in L (and geodetic, and optionally on a map grid) through the calibrated
// boresight and lever arm. Nothing is lost: an event that can never be bracketed is emitted
// flagged; a full queue resolves by the configured, counted policy. Records reach the EoSink
// in arrival order.
//
// Memory: everything lives inside this object (see capacities.hpp); no allocation after
// configure(). Not thread-safe: one thread feeds it (the daemon's event loop).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "georef/core/camera_mount.hpp"
#include "georef/core/capacities.hpp"
#include "georef/core/clock_model.hpp"
#include "georef/core/config_check.hpp"
#include "georef/core/eo_record.hpp"
#include "georef/core/local_frame.hpp"
#include "georef/core/map_grid.hpp"
#include "georef/core/nav_history.hpp"
#include "georef/core/ring.hpp"

namespace georef::core {

/// What to do with a new event when kPendingEvents are already waiting.
enum class QueueFullPolicy : std::uint8_t {
  kResolveOldest,  ///< emit the oldest waiting event now (extrapolated or no pose), queue the new
  kRejectNewest,   ///< emit the new event now with what the history has, keep the queue
};

struct GeoreferencerConfig {
  CameraMount mount;               ///< boresight and lever arm
  DurationNs camera_delay_ns = 0;  ///< pulse to start of exposure, in [-1 s, 1 s]
  DurationNs exposure_ns = 0;      ///< exposure time, in [0, 1 s]

  double origin_lat_rad = 0.0;  ///< local frame L origin, see LocalFrame
  double origin_lon_rad = 0.0;

  bool grid_enabled = false;  ///< also project the camera to a map grid
  MapGridConfig grid;         ///< UTM zone 0 = the zone of the L origin

  InterpolationLimits interpolation;
  /// How long (GPS time, ns) an event waits for navigation after its mid-exposure time before
  /// advance_to() resolves it with what there is; in [max_extrapolation_ns, 60 s]. Default 2 s.
  DurationNs max_wait_ns = 2 * kNsPerSecond;
  QueueFullPolicy queue_full_policy = QueueFullPolicy::kResolveOldest;
  /// Samples below this status flag the EO kNavDegraded.
  NavStatus min_good_status = NavStatus::kGood;

  ClockModelConfig clock;
};

enum class EventResult : std::uint8_t {
  kQueued,        ///< waiting for navigation
  kEmitted,       ///< resolved at once (already bracketed, late, or without a clock)
  kQueueOverflow  ///< the queue was full; the policy emitted one event early
};

class Georeferencer {
 public:
  static constexpr std::size_t kQueueCapacity = capacity::kPendingEvents;

  struct Counters {
    std::uint64_t events = 0;   ///< events received
    std::uint64_t emitted = 0;  ///< records emitted
    std::uint64_t emitted_no_pose = 0;
    std::uint64_t late = 0;
    std::uint64_t forced = 0;  ///< resolved by advance_to() or flush()
    std::uint64_t queue_overflows = 0;
    std::uint64_t clock_unmapped = 0;      ///< host edges with no clock mapping
    std::uint64_t marks_without_time = 0;  ///< push_mark_without_time() calls
  };

  Georeferencer() = default;
  Georeferencer(const Georeferencer&) = delete;
  Georeferencer& operator=(const Georeferencer&) = delete;

  /// Validates and applies the configuration; clears history, queue and counters. `sink` must
  /// outlive this object and is called for every record.
  ConfigCheck configure(const GeoreferencerConfig& config, EoSink& sink);

  /// A navigation solution (time-ordered); emits every waiting event it brackets. A solution more
  /// than max_gap_ns older than the newest is a jump of the receiver's time back: the waiting
  /// events are resolved first (`forced`, with what the history has) and the history starts over
  /// (NavHistory::Counters::time_jumps_back).
  /// `follows_break`: the plausibility gate refused a solution between this one and the previous
  /// (or the track jumped here); exposures interpolated in the bracket are flagged
  /// nav-implausible.
  NavPushResult push_nav(const NavSample& sample, bool follows_break = false);
  /// A PPS edge at host time t_mono_ns, known to mark GPS second `gps_second`.
  PpsResult push_pps(std::int64_t t_mono_ns, GpsTime gps_second);
  /// A camera pulse edge at host time t_mono_ns (CLOCK_MONOTONIC).
  EventResult push_edge(std::int64_t t_mono_ns);
  /// A receiver event mark: the pulse at GPS time t_pulse, from mark input `source`.
  EventResult push_mark(GpsTime t_pulse, EventSource source = EventSource::kMark1);
  /// A receiver event mark whose time the receiver could not give in GPS time (its time base,
  /// week or GPS-UTC not yet known): the exposure happened, so it gets its EO record at once,
  /// flagged kClockNone | kNoPose (no time, so no pose), with its event number.
  EventResult push_mark_without_time(EventSource source = EventSource::kMark1);

  /// The receiver's time jumped (forward or back; the caller, which knows the host arrival
  /// times, detects it): the waiting events are stamped on the time line it left. They are
  /// resolved now (`forced`, with what the history has), and the clock model forgets its PPS
  /// pairs, whose GPS labels came from the old time line (ClockModel::forget_pairs).
  void on_receiver_time_jump();
  /// Resolves events whose mid-exposure time is more than max_wait_ns before `now` (the daemon
  /// calls it from its timer with the clock model's current GPS time).
  void advance_to(GpsTime now);
  /// End of stream: resolves every waiting event with what the history has.
  void flush();

  [[nodiscard]] std::size_t pending() const { return pending_.size(); }
  /// Mid-exposure time of the oldest waiting event; requires pending() > 0.
  [[nodiscard]] GpsTime oldest_pending_mid() const;
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const NavHistory& history() const { return history_; }
  [[nodiscard]] const ClockModel& clock() const { return clock_; }
  [[nodiscard]] const LocalFrame& local_frame() const { return frame_; }
  [[nodiscard]] const GeoreferencerConfig& config() const { return config_; }

 private:
  struct PendingEvent {
    std::uint32_t event_number;
    EventSource source;
    ClockStatus clock_status;
    std::uint32_t clock_flags;
    std::int64_t t_mono_ns;
    GpsTime t_pulse;
    GpsTime t_mid;
  };

  EventResult accept(const PendingEvent& event);
  void resolve(const PendingEvent& event, std::uint32_t extra_flags);
  void emit_bracketed();
  void resolve_all_forced();  // every waiting event, oldest first, flagged kForced
  void fill_pose(const NavSolutionEcef& nav, EoRecord& record) const;

  bool configured_ = false;
  GeoreferencerConfig config_;
  EoSink* sink_ = nullptr;
  LocalFrame frame_;
  MapGrid grid_;
  CameraMountModel mount_;
  NavHistory history_;
  ClockModel clock_;
  DurationNs mid_offset_ns_ = 0;
  std::uint32_t next_event_number_ = 1;

  Ring<PendingEvent, kQueueCapacity> pending_;  // in arrival order
  Counters counters_;
};

}  // namespace georef::core
