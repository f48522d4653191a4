#include "georef/core/nav_plausibility.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "georef/core/contract.hpp"
#include "georef/core/geodetic.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"

namespace georef::core {

const char* to_string(Implausibility reason) {
  switch (reason) {
    case Implausibility::kNone:
      return "none";
    case Implausibility::kSpeed:
      return "speed";
    case Implausibility::kPosition:
      return "position";
    case Implausibility::kVelocity:
      return "velocity";
    case Implausibility::kAttitude:
      return "attitude";
  }
  return "?";
}

namespace {
bool within(double value, double low, double high) {
  return std::isfinite(value) && value >= low && value <= high;
}
}  // namespace

ConfigCheck NavPlausibilityGate::configure(const PlausibilityLimits& limits) {
  if (!within(limits.max_speed_mps, 1e-9, 3000.0)) {
    return ConfigCheck::invalid("plausibility.max_speed_mps", "> 0 and <= 3000");
  }
  if (!within(limits.max_accel_mps2, 1e-9, 1000.0)) {
    return ConfigCheck::invalid("plausibility.max_accel_mps2", "> 0 and <= 1000");
  }
  if (!within(limits.max_rate_dps, 1e-9, 3600.0)) {
    return ConfigCheck::invalid("plausibility.max_rate_dps", "> 0 and <= 3600");
  }
  if (!within(limits.max_angular_accel_dps2, 1e-9, 1e5)) {
    return ConfigCheck::invalid("plausibility.max_angular_accel_dps2", "> 0 and <= 100000");
  }
  if (!within(limits.position_margin_m, 0.0, 1e5)) {
    return ConfigCheck::invalid("plausibility.position_margin_m", ">= 0 and <= 100000");
  }
  if (!within(limits.velocity_margin_mps, 0.0, 1000.0)) {
    return ConfigCheck::invalid("plausibility.velocity_margin_mps", ">= 0 and <= 1000");
  }
  if (!within(limits.attitude_margin_deg, 0.0, 180.0)) {
    return ConfigCheck::invalid("plausibility.attitude_margin_deg", ">= 0 and <= 180");
  }
  limits_ = limits;
  configured_ = true;
  counters_ = Counters{};
  restart();
  return ConfigCheck::valid();
}

void NavPlausibilityGate::restart() {
  have_reference_ = false;
  holding_ = false;
  pending_break_ = false;
}

NavPlausibilityGate::State NavPlausibilityGate::state_of(const NavSample& sample) {
  State s;
  s.t_gps = sample.t_gps;
  s.p_G = ecef_from_geodetic(sample.position);
  const Eigen::Matrix3d R_G_n_here = R_G_n(sample.position.lat_rad, sample.position.lon_rad);
  s.v_G_mps = R_G_n_here * sample.v_n_mps;
  s.R_G_b = R_G_n_here * R_n_b_from_rph(sample.attitude);
  return s;
}

Implausibility NavPlausibilityGate::test(const State& reference, const State& candidate) const {
  // Written so that a NaN fails every comparison (push() lets non-finite solutions by unjudged).
  const double dt_s = to_seconds(candidate.t_gps - reference.t_gps);
  if (!(candidate.v_G_mps.norm() <= limits_.max_speed_mps)) return Implausibility::kSpeed;
  const Eigen::Vector3d predicted_G =
      reference.p_G + 0.5 * dt_s * (reference.v_G_mps + candidate.v_G_mps);
  const double position_bound_m =
      0.5 * limits_.max_accel_mps2 * dt_s * dt_s + limits_.position_margin_m;
  if (!((candidate.p_G - predicted_G).norm() <= position_bound_m)) {
    return Implausibility::kPosition;
  }
  const double velocity_bound_mps = limits_.max_accel_mps2 * dt_s + limits_.velocity_margin_mps;
  if (!((candidate.v_G_mps - reference.v_G_mps).norm() <= velocity_bound_mps)) {
    return Implausibility::kVelocity;
  }
  // Against the Earth, not the local level: the transport of n along the track (a few mdeg/s
  // at jet speed) is then not part of the angle.
  if (reference.has_rate) {
    const Eigen::Vector3d turn_G = reference.omega_G_radps * dt_s;
    const double turn_rad = turn_G.norm();
    const Eigen::Matrix3d R_turn =
        turn_rad > 0.0 ? Eigen::AngleAxisd(turn_rad, turn_G / turn_rad).toRotationMatrix()
                       : Eigen::Matrix3d::Identity();
    const double bound_rad = deg_to_rad(0.5 * limits_.max_angular_accel_dps2 * dt_s * dt_s +
                                        limits_.attitude_margin_deg);
    if (!(rotation_angle_between(R_turn * reference.R_G_b, candidate.R_G_b) <= bound_rad)) {
      return Implausibility::kAttitude;
    }
  } else {
    const double bound_rad = deg_to_rad(limits_.max_rate_dps * dt_s + limits_.attitude_margin_deg);
    if (!(rotation_angle_between(reference.R_G_b, candidate.R_G_b) <= bound_rad)) {
      return Implausibility::kAttitude;
    }
  }
  return Implausibility::kNone;
}

void NavPlausibilityGate::count_hold(Implausibility reason) {
  ++counters_.held;
  switch (reason) {
    case Implausibility::kSpeed:
      ++counters_.speed;
      break;
    case Implausibility::kPosition:
      ++counters_.position;
      break;
    case Implausibility::kVelocity:
      ++counters_.velocity;
      break;
    case Implausibility::kAttitude:
      ++counters_.attitude;
      break;
    case Implausibility::kNone:
      break;
  }
}

GateRelease NavPlausibilityGate::push(const NavSample& sample) {
  GEOREF_EXPECTS(configured_);
  GateRelease out;
  const auto release = [&](const NavSample& s, const State& state, bool follows_break) {
    out.released[out.count++] = GatedSample{s, follows_break};
    State next = state;
    // The rate for the next prediction, from this pair when it is close enough to be one motion.
    const DurationNs dt_ns = state.t_gps - reference_.t_gps;
    next.has_rate = have_reference_ && dt_ns > 0 && dt_ns <= kNsPerSecond;
    if (next.has_rate) {
      const Eigen::AngleAxisd turn(state.R_G_b * reference_.R_G_b.transpose());
      next.omega_G_radps = turn.axis() * (turn.angle() / to_seconds(dt_ns));
    }
    reference_ = next;
    have_reference_ = true;
  };
  if (!limits_.enabled) {
    ++counters_.passed;
    out.released[out.count++] = GatedSample{sample, false};
    return out;
  }
  const State candidate = state_of(sample);
  if (!candidate.p_G.allFinite() || !candidate.v_G_mps.allFinite() ||
      !candidate.R_G_b.allFinite()) {
    // The history refuses it (kRejectedInvalid, counted there); it must not become the
    // reference, nor be judged against one.
    out.released[out.count++] = GatedSample{sample, false};
    return out;
  }
  if (have_reference_ && sample.t_gps <= reference_.t_gps) {
    // Not later than the newest solution passed: the history refuses it (out of order or a
    // duplicate, counted there); no test.
    out.released[out.count++] = GatedSample{sample, false};
    return out;
  }
  if (holding_ && sample.t_gps <= held_state_.t_gps) {
    // Between the reference and the held solution (the stream stepped back a little): judged
    // against the reference alone; the held one still waits for a later solution.
    if (have_reference_ && test(reference_, candidate) == Implausibility::kNone) {
      ++counters_.passed;
      release(sample, candidate, pending_break_);
      pending_break_ = false;
    } else {
      ++counters_.dropped;
      pending_break_ = true;
    }
    return out;
  }
  if (!have_reference_ && !holding_) {
    // The first solution: only what it says of itself can be tested.
    if (!(candidate.v_G_mps.norm() <= limits_.max_speed_mps)) {
      count_hold(Implausibility::kSpeed);
      held_ = sample;
      held_state_ = candidate;
      holding_ = true;
      return out;
    }
    ++counters_.passed;
    release(sample, candidate, false);
    return out;
  }
  if (holding_) {
    const bool continues_held = test(held_state_, candidate) == Implausibility::kNone;
    if (continues_held) {
      ++counters_.confirmed;
      ++counters_.passed;
      holding_ = false;
      release(held_, held_state_, true);
      release(sample, candidate, false);
      pending_break_ = false;
      return out;
    }
    ++counters_.dropped;
    holding_ = false;
    pending_break_ = true;
    if (!have_reference_) {  // the first solution was the one held: this one starts anew
      ++counters_.passed;
      release(sample, candidate, true);
      pending_break_ = false;
      return out;
    }
  }
  const Implausibility reason = test(reference_, candidate);
  if (reason == Implausibility::kNone) {
    ++counters_.passed;
    release(sample, candidate, pending_break_);
    pending_break_ = false;
    return out;
  }
  count_hold(reason);
  held_ = sample;
  held_state_ = candidate;
  // Whether the next solution continues the held one is judged with the reference's rate: the
  // rate from the reference to the held solution is what is in question.
  held_state_.has_rate = reference_.has_rate;
  held_state_.omega_G_radps = reference_.omega_G_radps;
  holding_ = true;
  return out;
}

void NavPlausibilityGate::flush() {
  if (holding_) {
    ++counters_.dropped;
    holding_ = false;
  }
}

}  // namespace georef::core
