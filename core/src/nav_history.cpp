#include "georef/core/nav_history.hpp"

#include <cmath>

#include "georef/core/contract.hpp"
#include "georef/core/units.hpp"

namespace georef::core {
namespace {

// Plausibility bounds of a navigation sample; anything beyond is a decoding error, not a flight.
constexpr double kMaxAbsHeight_m = 1.0e6;
constexpr double kMaxSpeed_mps = 1.0e4;
constexpr DurationNs kMaxGapLimit_ns = 10 * kNsPerSecond;

bool finite_vector(const Eigen::Vector3d& v) {
  return v.allFinite();
}

bool plausible(const NavSample& s) {
  const Geodetic& p = s.position;
  if (!std::isfinite(p.lat_rad) || std::fabs(p.lat_rad) > kPi / 2.0) return false;
  if (!std::isfinite(p.lon_rad) || !std::isfinite(p.h_ell_m)) return false;
  if (std::fabs(p.h_ell_m) > kMaxAbsHeight_m) return false;
  if (!finite_vector(s.v_n_mps) || s.v_n_mps.norm() > kMaxSpeed_mps) return false;
  const RollPitchHeading& a = s.attitude;
  if (!std::isfinite(a.roll_rad) || !std::isfinite(a.pitch_rad) || !std::isfinite(a.heading_rad)) {
    return false;
  }
  return s.status != NavStatus::kInvalid;
}

float lerp(float a, float b, double s) {
  return static_cast<float>(static_cast<double>(a) + (static_cast<double>(b) - a) * s);
}

NavSigmas lerp(const NavSigmas& a, const NavSigmas& b, double s) {
  NavSigmas out;
  out.north_m = lerp(a.north_m, b.north_m, s);
  out.east_m = lerp(a.east_m, b.east_m, s);
  out.down_m = lerp(a.down_m, b.down_m, s);
  out.vn_mps = lerp(a.vn_mps, b.vn_mps, s);
  out.ve_mps = lerp(a.ve_mps, b.ve_mps, s);
  out.vd_mps = lerp(a.vd_mps, b.vd_mps, s);
  out.roll_rad = lerp(a.roll_rad, b.roll_rad, s);
  out.pitch_rad = lerp(a.pitch_rad, b.pitch_rad, s);
  out.heading_rad = lerp(a.heading_rad, b.heading_rad, s);
  return out;
}

// Rotation vector (axis * angle, rad) of a unit quaternion, the shortest way round. The
// interpolation runs per exposure with angles of a few mrad between samples: below 1e-2 rad the
// series of angle / sin(angle / 2) is used (error < 1e-16), above it the exact atan2 form.
Eigen::Vector3d rotation_vector(Eigen::Quaterniond q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double sin_half = v.norm();
  if (sin_half < 5e-3) {
    // angle = 2 asin(|v|); 2 asin(x) / x = 2 (1 + x^2/6 + 3 x^4/40 + ...)
    const double x2 = sin_half * sin_half;
    return v * (2.0 * (1.0 + x2 / 6.0 + 3.0 * x2 * x2 / 40.0));
  }
  const double angle = 2.0 * std::atan2(sin_half, q.w());
  return v * (angle / sin_half);
}

// Unit quaternion of a rotation vector (inverse of rotation_vector).
Eigen::Quaterniond quaternion_of(const Eigen::Vector3d& rotation) {
  const double angle = rotation.norm();
  double cos_half = 0.0, sin_half_over_angle = 0.0;
  if (angle < 1e-2) {
    // cos(a/2) and sin(a/2)/a by their series; the next terms are below 1e-18.
    const double a2 = angle * angle;
    cos_half = 1.0 - a2 / 8.0 + a2 * a2 / 384.0 - a2 * a2 * a2 / 46080.0;
    sin_half_over_angle = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0 - a2 * a2 * a2 / 645120.0;
  } else {
    cos_half = std::cos(0.5 * angle);
    sin_half_over_angle = std::sin(0.5 * angle) / angle;
  }
  const Eigen::Vector3d v = rotation * sin_half_over_angle;
  return Eigen::Quaterniond(cos_half, v.x(), v.y(), v.z());
}

// Body rate (w.r.t. G, body axes) that turns q0 into q1 in dt seconds: q1 = q0 * exp(omega dt).
Eigen::Vector3d body_rate(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double dt_s) {
  return rotation_vector(q0.conjugate() * q1) / dt_s;
}

Eigen::Quaterniond rotate_by_rate(const Eigen::Quaterniond& q, const Eigen::Vector3d& omega_b,
                                  double dt_s) {
  return (q * quaternion_of(omega_b * dt_s)).normalized();
}

}  // namespace

const char* to_string(NavStatus status) {
  switch (status) {
    case NavStatus::kInvalid:
      return "invalid";
    case NavStatus::kAligning:
      return "aligning";
    case NavStatus::kDegraded:
      return "degraded";
    case NavStatus::kGood:
      return "good";
  }
  return "?";
}

const char* to_string(InterpolationOutcome outcome) {
  switch (outcome) {
    case InterpolationOutcome::kInterpolated:
      return "interpolated";
    case InterpolationOutcome::kExtrapolated:
      return "extrapolated";
    case InterpolationOutcome::kGap:
      return "gap";
    case InterpolationOutcome::kBeforeStart:
      return "before-start";
    case InterpolationOutcome::kAfterEnd:
      return "after-end";
    case InterpolationOutcome::kEmpty:
      return "empty";
  }
  return "?";
}

ConfigCheck NavHistory::configure(const InterpolationLimits& limits) {
  if (limits.max_gap_ns <= 0 || limits.max_gap_ns > kMaxGapLimit_ns) {
    return ConfigCheck::invalid("interpolation.max_gap_ns", "> 0 and <= 10 s");
  }
  if (limits.max_extrapolation_ns < 0 || limits.max_extrapolation_ns > limits.max_gap_ns) {
    return ConfigCheck::invalid("interpolation.max_extrapolation_ns", ">= 0 and <= max_gap_ns");
  }
  limits_ = limits;
  configured_ = true;
  clear();
  return ConfigCheck::valid();
}

void NavHistory::clear() {
  ring_.clear();
  evicted_since_clear_ = false;
}

const NavHistory::Entry& NavHistory::entry(std::size_t age_index) const {
  return ring_[age_index];
}

GpsTime NavHistory::oldest_time() const {
  GEOREF_EXPECTS(!ring_.empty());
  return entry(0).t_gps;
}

GpsTime NavHistory::newest_time() const {
  GEOREF_EXPECTS(!ring_.empty());
  return entry(ring_.size() - 1).t_gps;
}

NavPushResult NavHistory::push(const NavSample& sample, bool follows_break) {
  GEOREF_EXPECTS(configured_);
  if (!plausible(sample)) {
    ++counters_.rejected_invalid;
    return NavPushResult::kRejectedInvalid;
  }
  if (!ring_.empty() && sample.t_gps <= newest_time()) {
    if (!jumps_back(sample.t_gps)) {
      ++counters_.rejected_out_of_order;
      return NavPushResult::kRejectedOutOfOrder;
    }
    // The receiver's time jumped back: start over on its new time line (see Counters).
    ++counters_.time_jumps_back;
    clear();
  }
  const Geodetic& p = sample.position;
  const Eigen::Matrix3d R_G_n_here = R_G_n(p.lat_rad, p.lon_rad);
  Entry e;
  e.t_gps = sample.t_gps;
  e.p_G = ecef_from_geodetic(p);
  e.v_G_mps = R_G_n_here * sample.v_n_mps;
  e.q_G_b = Eigen::Quaterniond(R_G_n_here * R_n_b_from_rph(sample.attitude)).normalized();
  e.sigmas = sample.sigmas;
  e.status = sample.status;
  e.has_sigmas = sample.has_sigmas;
  e.follows_break = follows_break;

  if (ring_.push_back_evicting(e)) {
    ++counters_.evicted;
    evicted_since_clear_ = true;
  }
  ++counters_.accepted;
  return NavPushResult::kAccepted;
}

NavSolutionEcef NavHistory::interpolate(const Entry& e0, const Entry& e1, GpsTime t) const {
  const double dt_s = to_seconds(e1.t_gps - e0.t_gps);
  const double s = static_cast<double>(t - e0.t_gps) / static_cast<double>(e1.t_gps - e0.t_gps);
  const double s2 = s * s, s3 = s2 * s;
  // Cubic Hermite basis; h00 + h01 = 1, so p0 is factored out to keep the ECEF magnitude out of
  // the rounding of the small terms.
  const double h10 = s3 - 2.0 * s2 + s;
  const double h01 = -2.0 * s3 + 3.0 * s2;
  const double h11 = s3 - s2;
  const double dh10 = 3.0 * s2 - 4.0 * s + 1.0;
  const double dh01 = -6.0 * s2 + 6.0 * s;
  const double dh11 = 3.0 * s2 - 2.0 * s;
  const Eigen::Vector3d dp = e1.p_G - e0.p_G;

  NavSolutionEcef out;
  out.t_gps = t;
  out.p_G = e0.p_G + h10 * dt_s * e0.v_G_mps + h01 * dp + h11 * dt_s * e1.v_G_mps;
  out.v_G_mps = dh10 * e0.v_G_mps + (dh01 / dt_s) * dp + dh11 * e1.v_G_mps;
  // Slerp written as q0 * exp(s * log(q0^-1 q1)): the same curve, and the logarithm is the body
  // rate we report anyway, so the interpolation costs no further trigonometry.
  const Eigen::Vector3d delta = rotation_vector(e0.q_G_b.conjugate() * e1.q_G_b);
  out.q_G_b = (e0.q_G_b * quaternion_of(s * delta)).normalized();
  out.omega_b_radps = delta / dt_s;
  out.status = e0.status < e1.status ? e0.status : e1.status;
  out.has_sigmas = e0.has_sigmas && e1.has_sigmas;
  if (out.has_sigmas) out.sigmas = lerp(e0.sigmas, e1.sigmas, s);
  out.across_break = e1.follows_break;
  return out;
}

NavSolutionEcef NavHistory::extrapolate(const Entry& edge, const Entry& neighbour,
                                        GpsTime t) const {
  // Constant velocity and constant body rate from the edge sample: the first-order prediction;
  // only used within max_extrapolation_ns.
  const double dt_s = to_seconds(t - edge.t_gps);
  NavSolutionEcef out;
  out.t_gps = t;
  out.p_G = edge.p_G + dt_s * edge.v_G_mps;
  out.v_G_mps = edge.v_G_mps;
  if (&edge != &neighbour) {
    const bool edge_is_newer = edge.t_gps > neighbour.t_gps;
    const Entry& older = edge_is_newer ? neighbour : edge;
    const Entry& newer = edge_is_newer ? edge : neighbour;
    out.omega_b_radps = body_rate(older.q_G_b, newer.q_G_b, to_seconds(newer.t_gps - older.t_gps));
  }
  out.q_G_b = rotate_by_rate(edge.q_G_b, out.omega_b_radps, dt_s);
  out.status = edge.status;
  out.has_sigmas = edge.has_sigmas;
  out.sigmas = edge.sigmas;
  return out;
}

InterpolationResult NavHistory::at(GpsTime t_gps) const {
  GEOREF_EXPECTS(configured_);
  InterpolationResult result;
  if (ring_.empty()) return result;  // kEmpty

  const Entry& oldest = entry(0);
  const Entry& newest = entry(ring_.size() - 1);
  if (t_gps < oldest.t_gps || t_gps > newest.t_gps) {
    const bool before = t_gps < oldest.t_gps;
    const Entry& edge = before ? oldest : newest;
    const Entry& neighbour = ring_.size() > 1 ? entry(before ? 1 : ring_.size() - 2) : edge;
    result.outside_ns = before ? oldest.t_gps - t_gps : t_gps - newest.t_gps;
    if (result.outside_ns <= limits_.max_extrapolation_ns) {
      result.outcome = InterpolationOutcome::kExtrapolated;
      result.solution = extrapolate(edge, neighbour, t_gps);
    } else {
      result.outcome =
          before ? InterpolationOutcome::kBeforeStart : InterpolationOutcome::kAfterEnd;
    }
    return result;
  }
  if (ring_.size() == 1) {  // t equals the only sample's time
    result.outcome = InterpolationOutcome::kInterpolated;
    result.solution = extrapolate(oldest, oldest, t_gps);
    return result;
  }

  // Largest index i with t_i <= t, limited to size-2 so that (i, i+1) is a pair.
  std::size_t lo = 0, hi = ring_.size() - 1;  // invariant: t_lo <= t, and t_hi > t or hi = size-1
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (entry(mid).t_gps <= t_gps) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const Entry& e0 = entry(lo);
  const Entry& e1 = entry(lo + 1);
  result.bracket_ns = e1.t_gps - e0.t_gps;
  if (result.bracket_ns > limits_.max_gap_ns) {
    result.outcome = InterpolationOutcome::kGap;
    return result;
  }
  result.outcome = InterpolationOutcome::kInterpolated;
  result.solution = interpolate(e0, e1, t_gps);
  return result;
}

}  // namespace georef::core
