// The exterior orientation of one exposure, as the georeferencer emits it.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "georef/core/clock_model.hpp"
#include "georef/core/geodetic.hpp"
#include "georef/core/gps_time.hpp"
#include "georef/core/map_grid.hpp"
#include "georef/core/nav_sample.hpp"
#include "georef/core/rotation.hpp"

namespace georef::core {

/// Where an event came from.
enum class EventSource : std::uint8_t {
  kHostEdge = 0,  ///< a GPIO edge stamped with the host clock, mapped by the clock model
  kMark1 = 1,     ///< receiver event mark input 1..4, already in GPS time
  kMark2 = 2,
  kMark3 = 3,
  kMark4 = 4,
};
const char* to_string(EventSource source);

/// Quality flags of an EO record (bit set). A record without kNoPose carries a pose; the other
/// bits say how far to trust it.
namespace eo_flag {
inline constexpr std::uint32_t kGap = 1u << 0;           ///< bracketing samples > max_gap apart
inline constexpr std::uint32_t kExtrapolated = 1u << 1;  ///< beyond the history, within the limit
inline constexpr std::uint32_t kNoPose = 1u << 2;        ///< no navigation within limits: pose NaN
inline constexpr std::uint32_t kNavDegraded = 1u << 3;   ///< status below the configured minimum
/// No GPS time: a host edge without any clock mapping, or a receiver mark without a valid time.
inline constexpr std::uint32_t kClockNone = 1u << 4;
inline constexpr std::uint32_t kClockCoarse = 1u << 5;    ///< clock mapping not yet locked
inline constexpr std::uint32_t kClockHoldover = 1u << 6;  ///< no recent PPS: free-running clock
inline constexpr std::uint32_t kClockHoldoverExceeded = 1u << 7;  ///< beyond the holdover limit
inline constexpr std::uint32_t kLate = 1u << 8;    ///< its time had already left the history ring
inline constexpr std::uint32_t kForced = 1u << 9;  ///< resolved before bracketed (wait, flush)
inline constexpr std::uint32_t kQueueOverflow = 1u << 10;    ///< resolved early: queue was full
inline constexpr std::uint32_t kGridOutOfDomain = 1u << 11;  ///< grid requested, point outside
/// Interpolated across a break the plausibility gate found: a solution it refused lay between
/// the bracketing samples, or the track jumped there (NavPlausibilityGate).
inline constexpr std::uint32_t kNavImplausible = 1u << 12;
inline constexpr int kCount = 13;
/// Short lower-case names, index = bit number ("gap", "extrapolated", ...).
const char* name(int bit);
}  // namespace eo_flag

struct EoRecord {
  std::uint32_t event_number = 0;  ///< 1, 2, ... in order of arrival
  EventSource source = EventSource::kHostEdge;
  std::int64_t t_mono_ns = 0;  ///< host clock of the edge (host-edge events), else 0
  GpsTime t_pulse;             ///< the event's own GPS time (mapped edge or mark)
  GpsTime t_mid;               ///< mid-exposure: pulse + camera delay + exposure / 2
  ClockStatus clock_status = ClockStatus::kNone;  ///< at the edge (host-edge events)
  std::uint32_t flags = 0;
  DurationNs bracket_ns = 0;  ///< interval between the samples used (0 if none)
  DurationNs outside_ns = 0;  ///< extrapolation distance (0 if interpolated)

  // The IMU solution at t_mid (the nav.csv columns). NaN when flags has kNoPose.
  Geodetic imu;
  RollPitchHeading imu_attitude;
  Eigen::Vector3d v_n_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_b_radps = Eigen::Vector3d::Zero();  ///< body rate w.r.t. the Earth
  NavStatus nav_status = NavStatus::kInvalid;
  bool has_sigmas = false;
  NavSigmas sigmas;

  // The camera at t_mid, with the calibrated boresight and lever arm.
  Eigen::Vector3d p_c_L = Eigen::Vector3d::Zero();  ///< projection centre in L, metres
  Eigen::Matrix3d R_L_c = Eigen::Matrix3d::Identity();
  OmegaPhiKappa opk_L;  ///< of R_L_c
  Geodetic camera;      ///< projection centre, WGS84
  bool has_grid = false;
  GridPoint camera_grid;  ///< projection centre on the grid, with convergence and point scale
  OmegaPhiKappa opk_M;    ///< of R_M_c (attitude referred to grid north)

  [[nodiscard]] bool has_pose() const { return (flags & eo_flag::kNoPose) == 0; }
};

/// Receives EO records. The georeferencer calls it synchronously from push_*/advance/flush; it
/// must not call back into the georeferencer.
class EoSink {
 public:
  virtual ~EoSink() = default;
  virtual void on_eo(const EoRecord& record) = 0;
};

}  // namespace georef::core
