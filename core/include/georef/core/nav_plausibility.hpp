// The plausibility gate between the decoders and the navigation history.
//
// A checksum lets corrupted frames through at a small but real rate (a 16-bit Fletcher sum one
// in 65,536 of the frames a noisy line damages; measured: at a bit error rate of 3e-3 a NAV-PVT
// 66 km off came out `good`). The gate holds each solution against the last one it passed, by
// what an aircraft can do in the time between them (dt):
//  - speed:    |v| <= max_speed_mps;
//  - position: |p - p_ref - (v_ref + v) dt / 2| <= max_accel_mps2 dt^2 / 2 + position_margin_m,
//              in the geocentric frame (so that no pole or date line is special);
//  - velocity: |v - v_ref| <= max_accel_mps2 dt + velocity_margin_mps;
//  - attitude: angle(R_G_b predicted, R_G_b) <= max_angular_accel_dps2 dt^2 / 2 +
//              attitude_margin_deg, the prediction turning R_G_b_ref on at the rate of the last
//              two solutions passed (when they were at most 1 s apart); without that rate,
//              angle(R_G_b_ref, R_G_b) <= max_rate_dps dt + attitude_margin_deg.
// A solution that fails is held, not dropped, and the next one decides:
//  - it continues the held one (passes the same tests against it): the track really moved (a
//    receiver reset, an RTK re-fix, limits set too tight). The held solution is released, marked
//    `follows_break`, and then the new one;
//  - else it continues the reference: the held solution was corrupted. It is dropped and counted,
//    and the new one is released marked `follows_break` (a solution between it and its
//    predecessor was refused);
//  - else neither: the held one is dropped and the new one held in its place.
// The history marks the bracket after a `follows_break` sample, so that an exposure interpolated
// across it is flagged (eo_flag::kNavImplausible). Jumps of the receiver's time are not this
// gate's job: the time-line gate before the assembler (decode::TimeLineGate) takes them, and
// restart() begins a new reference after one. Fixed memory, no allocation, cannot fail.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "georef/core/config_check.hpp"
#include "georef/core/nav_sample.hpp"

namespace georef::core {

/// What an aircraft can do. The defaults pass a jet transport's and a multicopter's motion with
/// margin (they are for corruption, not for manoeuvres) and fail any corrupted coordinate digit
/// above a few tens of metres.
struct PlausibilityLimits {
  bool enabled = true;
  /// Largest speed over ground, m/s, in (0, 3000]. Default 350 (Mach 1 at sea level).
  double max_speed_mps = 350.0;
  /// Largest acceleration, m/s^2, in (0, 1000]. Default 60 (6 g).
  double max_accel_mps2 = 60.0;
  /// Largest angular rate, deg/s, in (0, 3600]. Default 400. Bounds the attitude step only
  /// where no rate is known yet (the first solutions, or after more than 1 s).
  double max_rate_dps = 400.0;
  /// Largest angular acceleration, deg/s^2, in (0, 1e5]. Default 1000 (a light aircraft in
  /// turbulence stays within a few hundred).
  double max_angular_accel_dps2 = 1000.0;
  /// Position allowance beyond the dynamics: noise, RTK fixed/float switches, m, in [0, 1e5].
  double position_margin_m = 30.0;
  /// Velocity allowance beyond the dynamics, m/s, in [0, 1000].
  double velocity_margin_mps = 3.0;
  /// Attitude allowance beyond the dynamics, deg, in [0, 180]. Default 0.5: a hundred times an
  /// INS's attitude noise between two epochs; a corrupted angle of a degree fails at 200 Hz.
  double attitude_margin_deg = 0.5;
};

/// Which test a held solution failed first (for the counters).
enum class Implausibility : std::uint8_t { kNone, kSpeed, kPosition, kVelocity, kAttitude };
const char* to_string(Implausibility reason);

/// One solution the gate lets through.
struct GatedSample {
  NavSample sample;
  /// A solution was refused between this one and the previous released, or this one starts a
  /// confirmed jump of the track: the bracket before it is not to be trusted.
  bool follows_break = false;
};

/// What one push releases, oldest first: 0, 1 or 2 solutions.
struct GateRelease {
  GatedSample released[2];
  int count = 0;
};

class NavPlausibilityGate {
 public:
  struct Counters {
    std::uint64_t passed = 0;     ///< released at once
    std::uint64_t held = 0;       ///< failed a test against the reference and were held
    std::uint64_t dropped = 0;    ///< refused as implausible (held and not confirmed)
    std::uint64_t confirmed = 0;  ///< held and confirmed by the next solution: released
    /// Held solutions by the first test they failed.
    std::uint64_t speed = 0, position = 0, velocity = 0, attitude = 0;
  };

  ConfigCheck configure(const PlausibilityLimits& limits);

  /// A solution (time-ordered, as the assembler emits them). Solutions not later than the
  /// reference pass unchecked: out-of-order handling is the history's. One between the reference
  /// and a held solution is judged against the reference alone.
  GateRelease push(const NavSample& sample);
  /// End of stream: a solution still held was never confirmed; it is dropped (and counted).
  void flush();
  /// Forget the reference (after a jump of the receiver's time): the next solution starts anew.
  void restart();

  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] bool holding() const { return holding_; }

 private:
  struct State {  // a solution in G, for the tests
    GpsTime t_gps;
    Eigen::Vector3d p_G;
    Eigen::Vector3d v_G_mps;
    Eigen::Matrix3d R_G_b;
    bool has_rate = false;  // omega_G_radps is the rate from the previous solution passed
    Eigen::Vector3d omega_G_radps = Eigen::Vector3d::Zero();  // R_G_b's rate, G axes
  };
  [[nodiscard]] static State state_of(const NavSample& sample);
  [[nodiscard]] Implausibility test(const State& reference, const State& candidate) const;
  void count_hold(Implausibility reason);

  PlausibilityLimits limits_;
  bool configured_ = false;
  bool have_reference_ = false;
  State reference_{};
  bool holding_ = false;
  NavSample held_{};
  State held_state_{};
  bool pending_break_ = false;  // the next release follows a refused solution
  Counters counters_;
};

}  // namespace georef::core
