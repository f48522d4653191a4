#include "georef/core/georeferencer.hpp"

#include <cmath>
#include <limits>

#include "georef/core/contract.hpp"

namespace georef::core {
namespace {

constexpr DurationNs kMaxCameraDelay_ns = kNsPerSecond;
constexpr DurationNs kMaxExposure_ns = kNsPerSecond;
constexpr DurationNs kMaxWaitLimit_ns = 60 * kNsPerSecond;

std::uint32_t flags_of_clock(const ClockMapping& mapping) {
  std::uint32_t flags = 0;
  if (mapping.status == ClockStatus::kCoarse) flags |= eo_flag::kClockCoarse;
  if (mapping.status == ClockStatus::kHoldover) flags |= eo_flag::kClockHoldover;
  if (mapping.holdover_exceeded) flags |= eo_flag::kClockHoldoverExceeded;
  return flags;
}

void set_pose_nan(EoRecord& record) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  record.imu = Geodetic{nan, nan, nan};
  record.imu_attitude = RollPitchHeading{nan, nan, nan};
  record.v_n_mps.setConstant(nan);
  record.omega_b_radps.setConstant(nan);
  record.p_c_L.setConstant(nan);
  record.R_L_c.setConstant(nan);
  record.opk_L = OmegaPhiKappa{nan, nan, nan};
  record.camera = Geodetic{nan, nan, nan};
  record.has_grid = false;
  record.opk_M = OmegaPhiKappa{nan, nan, nan};
}

}  // namespace

const char* to_string(EventSource source) {
  switch (source) {
    case EventSource::kHostEdge:
      return "edge";
    case EventSource::kMark1:
      return "mark1";
    case EventSource::kMark2:
      return "mark2";
    case EventSource::kMark3:
      return "mark3";
    case EventSource::kMark4:
      return "mark4";
  }
  return "?";
}

const char* eo_flag::name(int bit) {
  static constexpr const char* kNames[kCount] = {"gap",
                                                 "extrapolated",
                                                 "no-pose",
                                                 "nav-degraded",
                                                 "clock-none",
                                                 "clock-coarse",
                                                 "clock-holdover",
                                                 "clock-holdover-exceeded",
                                                 "late",
                                                 "forced",
                                                 "queue-overflow",
                                                 "grid-out-of-domain",
                                                 "nav-implausible"};
  return bit >= 0 && bit < kCount ? kNames[bit] : "?";
}

ConfigCheck Georeferencer::configure(const GeoreferencerConfig& config, EoSink& sink) {
  configured_ = false;
  if (config.camera_delay_ns < -kMaxCameraDelay_ns || config.camera_delay_ns > kMaxCameraDelay_ns) {
    return ConfigCheck::invalid("camera.delay", "within [-1, 1] s");
  }
  if (config.exposure_ns < 0 || config.exposure_ns > kMaxExposure_ns) {
    return ConfigCheck::invalid("camera.exposure", "within [0, 1] s");
  }
  if (const ConfigCheck c = frame_.configure(config.origin_lat_rad, config.origin_lon_rad);
      !c.ok()) {
    return c;
  }
  if (const ConfigCheck c = mount_.configure(config.mount); !c.ok()) return c;
  if (const ConfigCheck c = history_.configure(config.interpolation); !c.ok()) return c;
  if (config.max_wait_ns < config.interpolation.max_extrapolation_ns ||
      config.max_wait_ns > kMaxWaitLimit_ns) {
    return ConfigCheck::invalid("interpolation.max_wait", ">= max_extrapolation and <= 60 s");
  }
  if (config.grid_enabled) {
    if (const ConfigCheck c =
            grid_.configure(config.grid, config.origin_lat_rad, config.origin_lon_rad);
        !c.ok()) {
      return c;
    }
  }
  if (const ConfigCheck c = clock_.configure(config.clock); !c.ok()) return c;

  config_ = config;
  sink_ = &sink;
  mid_offset_ns_ = config.camera_delay_ns + config.exposure_ns / 2;
  next_event_number_ = 1;
  pending_.clear();
  counters_ = Counters{};
  configured_ = true;
  return ConfigCheck::valid();
}

GpsTime Georeferencer::oldest_pending_mid() const {
  GEOREF_EXPECTS(!pending_.empty());
  return pending_[0].t_mid;
}

NavPushResult Georeferencer::push_nav(const NavSample& sample, bool follows_break) {
  GEOREF_EXPECTS(configured_);
  if (history_.jumps_back(sample.t_gps)) {
    // The receiver's time jumps back and the history will start over: the waiting events are
    // stamped on the time line it leaves, which the new samples would bracket at the wrong place.
    // They are resolved now, forced, with the samples of their own time line.
    resolve_all_forced();
  }
  const NavPushResult result = history_.push(sample, follows_break);
  if (result == NavPushResult::kAccepted) emit_bracketed();
  return result;
}

PpsResult Georeferencer::push_pps(std::int64_t t_mono_ns, GpsTime gps_second) {
  GEOREF_EXPECTS(configured_);
  return clock_.add_pps(t_mono_ns, gps_second);
}

EventResult Georeferencer::push_edge(std::int64_t t_mono_ns) {
  GEOREF_EXPECTS(configured_);
  const ClockMapping mapping = clock_.map(t_mono_ns);
  PendingEvent event{};
  event.event_number = next_event_number_++;
  event.source = EventSource::kHostEdge;
  event.t_mono_ns = t_mono_ns;
  event.clock_status = mapping.status;
  if (!mapping.valid) {
    // No GPS time at all: the event cannot wait for anything. Emit it now, flagged.
    ++counters_.events;
    ++counters_.clock_unmapped;
    event.clock_flags = eo_flag::kClockNone;
    resolve(event, 0);
    return EventResult::kEmitted;
  }
  event.clock_flags = flags_of_clock(mapping);
  event.t_pulse = mapping.t_gps;
  event.t_mid = mapping.t_gps + mid_offset_ns_;
  return accept(event);
}

EventResult Georeferencer::push_mark(GpsTime t_pulse, EventSource source) {
  GEOREF_EXPECTS(configured_);
  PendingEvent event{};
  event.event_number = next_event_number_++;
  event.source = source;
  event.clock_status = ClockStatus::kLocked;  // receiver time: no host clock involved
  event.clock_flags = 0;
  event.t_pulse = t_pulse;
  event.t_mid = t_pulse + mid_offset_ns_;
  return accept(event);
}

EventResult Georeferencer::push_mark_without_time(EventSource source) {
  GEOREF_EXPECTS(configured_);
  PendingEvent event{};
  event.event_number = next_event_number_++;
  event.source = source;
  event.clock_status = ClockStatus::kNone;
  event.clock_flags = eo_flag::kClockNone;
  ++counters_.events;
  ++counters_.marks_without_time;
  resolve(event, 0);
  return EventResult::kEmitted;
}

EventResult Georeferencer::accept(const PendingEvent& event) {
  ++counters_.events;
  if (pending_.empty() && !history_.empty() && event.t_mid <= history_.newest_time()) {
    resolve(event, 0);
    return EventResult::kEmitted;
  }
  if (pending_.full()) {
    ++counters_.queue_overflows;
    if (config_.queue_full_policy == QueueFullPolicy::kRejectNewest) {
      resolve(event, eo_flag::kForced | eo_flag::kQueueOverflow);
      return EventResult::kQueueOverflow;
    }
    PendingEvent oldest;
    pending_.pop_front(oldest);
    resolve(oldest, eo_flag::kForced | eo_flag::kQueueOverflow);
    pending_.push_back(event);
    emit_bracketed();
    return EventResult::kQueueOverflow;
  }
  pending_.push_back(event);
  return EventResult::kQueued;
}

void Georeferencer::emit_bracketed() {
  while (!pending_.empty() && !history_.empty() && pending_[0].t_mid <= history_.newest_time()) {
    PendingEvent event;
    pending_.pop_front(event);
    resolve(event, 0);
  }
}

void Georeferencer::advance_to(GpsTime now) {
  GEOREF_EXPECTS(configured_);
  while (!pending_.empty() && now - pending_[0].t_mid > config_.max_wait_ns) {
    PendingEvent event;
    pending_.pop_front(event);
    resolve(event, eo_flag::kForced);
  }
}

void Georeferencer::on_receiver_time_jump() {
  GEOREF_EXPECTS(configured_);
  resolve_all_forced();
  clock_.forget_pairs();
}

void Georeferencer::flush() {
  GEOREF_EXPECTS(configured_);
  resolve_all_forced();
}

void Georeferencer::resolve_all_forced() {
  while (!pending_.empty()) {
    PendingEvent event;
    pending_.pop_front(event);
    resolve(event, eo_flag::kForced);
  }
}

void Georeferencer::resolve(const PendingEvent& event, std::uint32_t extra_flags) {
  EoRecord record;
  record.event_number = event.event_number;
  record.source = event.source;
  record.t_mono_ns = event.t_mono_ns;
  record.t_pulse = event.t_pulse;
  record.t_mid = event.t_mid;
  record.clock_status = event.clock_status;
  record.flags = event.clock_flags | extra_flags;
  if ((extra_flags & eo_flag::kForced) != 0) ++counters_.forced;

  bool posed = false;
  if ((record.flags & eo_flag::kClockNone) == 0) {
    const InterpolationResult nav = history_.at(event.t_mid);
    record.bracket_ns = nav.bracket_ns;
    record.outside_ns = nav.outside_ns;
    if (!history_.empty() && event.t_mid < history_.oldest_time() && history_.has_evicted()) {
      record.flags |= eo_flag::kLate;  // the samples that covered it have been overwritten
    }
    switch (nav.outcome) {
      case InterpolationOutcome::kInterpolated:
        posed = true;
        break;
      case InterpolationOutcome::kExtrapolated:
        record.flags |= eo_flag::kExtrapolated;
        posed = true;
        break;
      case InterpolationOutcome::kGap:
        record.flags |= eo_flag::kGap;
        break;
      case InterpolationOutcome::kBeforeStart:
      case InterpolationOutcome::kAfterEnd:
      case InterpolationOutcome::kEmpty:
        break;
    }
    if (posed) fill_pose(nav.solution, record);
    if (posed && nav.solution.across_break) record.flags |= eo_flag::kNavImplausible;
    if (posed && nav.solution.status < config_.min_good_status) {
      record.flags |= eo_flag::kNavDegraded;
    }
  }
  if (!posed) {
    record.flags |= eo_flag::kNoPose;
    set_pose_nan(record);
    ++counters_.emitted_no_pose;
  }
  if ((record.flags & eo_flag::kLate) != 0) ++counters_.late;
  ++counters_.emitted;
  sink_->on_eo(record);
}

void Georeferencer::fill_pose(const NavSolutionEcef& nav, EoRecord& record) const {
  const Eigen::Matrix3d R_G_b = nav.q_G_b.toRotationMatrix();
  record.imu = geodetic_from_ecef(nav.p_G);
  const Eigen::Matrix3d R_n_G = R_G_n(record.imu, nav.p_G).transpose();
  record.imu_attitude = rph_from_R_n_b(R_n_G * R_G_b);
  record.v_n_mps = R_n_G * nav.v_G_mps;
  record.omega_b_radps = nav.omega_b_radps;
  record.nav_status = nav.status;
  record.has_sigmas = nav.has_sigmas;
  record.sigmas = nav.sigmas;

  const CameraPoseEcef camera = camera_pose_ecef(nav.p_G, R_G_b, mount_);
  record.p_c_L = frame_.local_from_ecef(camera.p_c_G);
  record.R_L_c = frame_.R_L_G() * camera.R_G_c;
  record.opk_L = opk_from_R(record.R_L_c);
  record.camera = geodetic_from_ecef(camera.p_c_G);

  if (config_.grid_enabled) {
    if (grid_.forward(record.camera, record.camera_grid)) {
      const Eigen::Matrix3d R_enu_G = R_G_enu(record.camera, camera.p_c_G).transpose();
      const Eigen::Matrix3d R_M_c =
          MapGrid::R_M_enu(record.camera_grid.convergence_rad) * R_enu_G * camera.R_G_c;
      record.opk_M = opk_from_R(R_M_c);
      record.has_grid = true;
    } else {
      record.flags |= eo_flag::kGridOutOfDomain;
    }
  }
}

}  // namespace georef::core
