// The navigation history: a fixed-capacity ring of solutions, and interpolation inside it.
//
// Samples are stored in the geocentric frame G (position p_G, velocity v_G, attitude q_G_b), so
// that interpolation has no singularity at the poles, heading needs no wrap-around handling, and
// the transport of the local-level frame along the trajectory is accounted for:
//  - position: cubic Hermite between the bracketing samples with their velocities;
//  - velocity: derivative of that Hermite curve;
//  - attitude: quaternion slerp of q_G_b (as q0 * exp(s log(q0^-1 q1))); angular rate from the
//    bracketing pair.
// Beyond the configured gap and extrapolation limits the answer says so instead of guessing.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>

#include "georef/core/capacities.hpp"
#include "georef/core/config_check.hpp"
#include "georef/core/nav_sample.hpp"
#include "georef/core/ring.hpp"

namespace georef::core {

struct InterpolationLimits {
  /// Longest interval between two samples that is interpolated, ns, in (0, 10 s]. Default 50 ms:
  /// at 200 Hz up to 9 lost samples; across more the attitude error of a slerp grows past mgon.
  DurationNs max_gap_ns = 50 * kNsPerMillisecond;
  /// Furthest a solution is extrapolated beyond the first or last sample, ns, in [0, max_gap_ns].
  DurationNs max_extrapolation_ns = 10 * kNsPerMillisecond;
};

/// What a query found.
enum class InterpolationOutcome : std::uint8_t {
  kInterpolated,  ///< bracketed by two samples no further apart than max_gap_ns
  kExtrapolated,  ///< within max_extrapolation_ns of the first or last sample
  kGap,           ///< bracketed, but by samples further apart than max_gap_ns: no solution
  kBeforeStart,   ///< earlier than the oldest sample by more than the limit: no solution
  kAfterEnd,      ///< later than the newest sample by more than the limit: not yet known
  kEmpty,         ///< no samples at all
};
const char* to_string(InterpolationOutcome outcome);

/// A navigation solution at an arbitrary time, in G.
struct NavSolutionEcef {
  GpsTime t_gps;
  Eigen::Vector3d p_G = Eigen::Vector3d::Zero();      ///< ECEF metres
  Eigen::Vector3d v_G_mps = Eigen::Vector3d::Zero();  ///< ECEF velocity (Earth-fixed), m/s
  Eigen::Quaterniond q_G_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_b_radps = Eigen::Vector3d::Zero();  ///< rate of b w.r.t. G, body axes
  NavStatus status = NavStatus::kInvalid;                   ///< the worse of the bracketing samples
  bool has_sigmas = false;
  NavSigmas sigmas;  ///< linear in time between the bracketing samples
  /// The bracket spans a break the plausibility gate found (NavHistory::push's follows_break).
  bool across_break = false;
};

struct InterpolationResult {
  InterpolationOutcome outcome = InterpolationOutcome::kEmpty;
  /// Interval between the bracketing samples (interpolated, gap) or 0.
  DurationNs bracket_ns = 0;
  /// Distance beyond the first/last sample (extrapolated, before start, after end) or 0.
  DurationNs outside_ns = 0;
  /// Valid when outcome is kInterpolated or kExtrapolated.
  NavSolutionEcef solution;

  [[nodiscard]] bool has_solution() const {
    return outcome == InterpolationOutcome::kInterpolated ||
           outcome == InterpolationOutcome::kExtrapolated;
  }
};

enum class NavPushResult : std::uint8_t {
  kAccepted,
  kRejectedOutOfOrder,  ///< time not after the newest sample (duplicates included)
  kRejectedInvalid,     ///< non-finite or out-of-range field, or status kInvalid
};

class NavHistory {
 public:
  static constexpr std::size_t kCapacity = capacity::kNavHistorySamples;

  struct Counters {
    std::uint64_t accepted = 0;
    std::uint64_t rejected_out_of_order = 0;
    std::uint64_t rejected_invalid = 0;
    std::uint64_t evicted = 0;  ///< oldest samples overwritten by newer ones
    /// Samples more than max_gap_ns older than the newest: the receiver's time jumped back. The
    /// history was cleared (its samples belong to a time line the receiver left) and the sample
    /// accepted, so that no event is interpolated in samples of the abandoned time line.
    std::uint64_t time_jumps_back = 0;
  };

  NavHistory() = default;
  ConfigCheck configure(const InterpolationLimits& limits);

  /// Converts the sample to G and appends it; when full, the oldest sample is overwritten.
  /// `follows_break`: the bracket between the previous sample and this one is not to be trusted
  /// (the plausibility gate refused a solution in it, or the track jumped): an interpolation in
  /// it says so (NavSolutionEcef::across_break).
  NavPushResult push(const NavSample& sample, bool follows_break = false);

  /// The solution at t_gps. Never allocates; O(log n).
  [[nodiscard]] InterpolationResult at(GpsTime t_gps) const;

  [[nodiscard]] std::size_t size() const { return ring_.size(); }
  [[nodiscard]] bool empty() const { return ring_.empty(); }
  /// Whether a sample of time `t` is a jump of the receiver's time back (push() then clears the
  /// history, Counters::time_jumps_back): more than max_gap_ns older than the newest sample.
  [[nodiscard]] bool jumps_back(GpsTime t) const {
    return !ring_.empty() && newest_time() - t > limits_.max_gap_ns;
  }
  /// Whether samples of the current time line have been overwritten (since the last clear():
  /// a jump back starts a new line, whose beginning nothing has evicted).
  [[nodiscard]] bool has_evicted() const { return evicted_since_clear_; }
  [[nodiscard]] GpsTime oldest_time() const;
  [[nodiscard]] GpsTime newest_time() const;
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const InterpolationLimits& limits() const { return limits_; }
  void clear();

 private:
  struct Entry {
    GpsTime t_gps;
    Eigen::Vector3d p_G;
    Eigen::Vector3d v_G_mps;
    Eigen::Quaterniond q_G_b;
    NavSigmas sigmas;
    NavStatus status;
    bool has_sigmas;
    bool follows_break;
  };

  [[nodiscard]] const Entry& entry(std::size_t age_index) const;  // 0 = oldest
  [[nodiscard]] NavSolutionEcef interpolate(const Entry& e0, const Entry& e1, GpsTime t) const;
  [[nodiscard]] NavSolutionEcef extrapolate(const Entry& edge, const Entry& neighbour,
                                            GpsTime t) const;

  bool configured_ = false;
  InterpolationLimits limits_;
  Ring<Entry, kCapacity> ring_;
  bool evicted_since_clear_ = false;
  Counters counters_;
};

}  // namespace georef::core
