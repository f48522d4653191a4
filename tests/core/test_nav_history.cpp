// Navigation history: the ring's bookkeeping, and interpolation against the analytic truth of a
// simulated flight with turns sampled at 200 Hz.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "georef/core/nav_history.hpp"
#include "georef/core/units.hpp"
#include "sim/flight.hpp"
#include "support/truth.hpp"

namespace georef::core {
namespace {

constexpr DurationNs k200Hz_ns = 5 * kNsPerMillisecond;

NavSample stationary_sample(GpsTime t, double heading_deg) {
  NavSample s;
  s.t_gps = t;
  s.position = Geodetic{deg_to_rad(45.0), deg_to_rad(9.0), 100.0};
  s.attitude.heading_rad = deg_to_rad(heading_deg);
  s.status = NavStatus::kGood;
  return s;
}

NavHistory configured_history(InterpolationLimits limits = {}) {
  NavHistory history;
  EXPECT_TRUE(history.configure(limits).ok());
  return history;
}

struct Errors {
  double position_m = 0.0;
  double velocity_mps = 0.0;
  double attitude_rad = 0.0;
  int queries = 0;
};

// Flies `plan` at 200 Hz through a history; after every sample, queries the midpoint and a
// quarter point of the newest interval (as the georeferencer does with a mid-exposure time) and
// compares with the truth there.
Errors fly_and_compare(const sim::FlightPlan& plan) {
  const sim::Flight flight(plan);
  const test::TruthFrame truth_frame(flight);  // L and the attitudes without core's rotations
  static NavHistory history;                   // 2048 samples: keep it off the test's stack
  EXPECT_TRUE(history.configure(InterpolationLimits{}).ok());
  Errors worst;
  const auto samples = static_cast<std::int64_t>(flight.duration_s() * 200.0);
  for (std::int64_t k = 0; k < samples; ++k) {
    const GpsTime t = plan.start + k * k200Hz_ns;
    EXPECT_EQ(history.push(flight.nav_sample(t)), NavPushResult::kAccepted);
    if (k == 0) continue;
    for (const DurationNs back : {k200Hz_ns / 2, 3 * k200Hz_ns / 4, 1'234'567L}) {
      const GpsTime q = t - back;
      const InterpolationResult r = history.at(q);
      EXPECT_EQ(r.outcome, InterpolationOutcome::kInterpolated);
      const sim::TruthState truth = flight.at(q);
      // Compared in L, where the simulator defines the flight (p_L, v_L, attitude).
      const Eigen::Vector3d p_L = truth_frame.local_from_ecef(r.solution.p_G);
      const Eigen::Vector3d v_L = truth_frame.R_L_G() * r.solution.v_G_mps;
      const Eigen::Matrix3d R_L_b = truth_frame.R_L_G() * r.solution.q_G_b.toRotationMatrix();
      worst.position_m = std::max(worst.position_m, (p_L - truth.p_L).norm());
      worst.velocity_mps = std::max(worst.velocity_mps, (v_L - truth.v_L).norm());
      worst.attitude_rad =
          std::max(worst.attitude_rad, rotation_angle_between(R_L_b, truth_frame.R_L_b(truth)));
      ++worst.queries;
    }
  }
  return worst;
}

TEST(NavHistoryInterpolation, SurveyFlightWithTurnsAt200HzMeetsMillimetreAndTenthMgon) {
  sim::FlightPlan plan;  // 6 strips of 6 km, 5 turns of 180 deg with 25 deg bank
  plan.start = GpsTime::from_ns(1'400'000'000 * kNsPerSecond);
  const Errors e = fly_and_compare(plan);
  std::printf(
      "survey flight, %d queries: max position %.3g mm, velocity %.3g mm/s, attitude %.3g mgon\n",
      e.queries, e.position_m * 1e3, e.velocity_mps * 1e3, rad_to_mgon(e.attitude_rad));
  // The requirement: < 1 mm and < 0.1 mgon at mid-exposure.
  EXPECT_LT(e.position_m, 1e-3);
  EXPECT_LT(rad_to_mgon(e.attitude_rad), 0.1);
  EXPECT_LT(e.velocity_mps, 1e-3);
  // The implementation's own precision. Cubic Hermite's error is <= dt^4 max|p''''| / 384: with
  // dt = 5 ms and |p''''| < 1 m/s^4 in these turns (a = 9.8 m/s^2 turning at 0.14 rad/s, ramped
  // over 5 s) that is < 2e-12 m, so what remains is rounding: ECEF coordinates of 6.4e6 m carry
  // 1e-9 m, the geodetic round trip a few nm (measured max 5.4e-9 m). 1e-6 m leaves 180x margin
  // and is still 60x below what a wrong velocity in the cubic costs (dt^2 |a| / 4 = 6e-5 m).
  EXPECT_LT(e.position_m, 1e-6);
  // The slope of the cubic takes dp / dt: 1.5 x 2 nm / 5 ms = 6e-7 m/s of rounding, and the
  // simulator's own velocity agrees with its positions to ~1e-6 m/s (measured max 1.9e-6 m/s).
  // 2e-5 m/s leaves 10x margin; a wrong velocity costs |a| dt / 2 = 0.025 m/s at s = 0.25.
  EXPECT_LT(e.velocity_mps, 2e-5);
  EXPECT_GT(e.queries, 100'000);
}

TEST(NavHistoryInterpolation, FlightNearTheNorthPoleHasNoSingularity) {
  // The local-frame origin 5.5 km from the pole; the strips pass within ~3 km of it, where the
  // heading relative to local north turns fast. Interpolation in ECEF does not care.
  sim::FlightPlan plan;
  plan.origin_lat_deg = 89.95;
  plan.origin_lon_deg = 0.0;
  plan.start_north_m = 2000.0;
  plan.strips = 2;
  plan.strip_length_m = 6000.0;
  plan.start = GpsTime::from_ns(1'400'000'000 * kNsPerSecond);
  const Errors e = fly_and_compare(plan);
  std::printf("polar flight, %d queries: max position %.3g mm, attitude %.3g mgon\n", e.queries,
              e.position_m * 1e3, rad_to_mgon(e.attitude_rad));
  EXPECT_LT(e.position_m, 1e-3);
  EXPECT_LT(rad_to_mgon(e.attitude_rad), 0.1);
  // Rounding only, as for the survey flight (measured max 3.9e-9 m).
  EXPECT_LT(e.position_m, 1e-6);
}

// The trajectory of a cubic polynomial in G, sampled with its exact velocity: p(tau) = p0 + v0 tau
// + a tau^2 / 2 + j tau^3 / 6. Cubic Hermite interpolation reproduces any cubic exactly (the
// interpolant is the unique cubic with the two end values and slopes), so everything the
// history returns between samples is the truth up to rounding.
struct CubicTrajectory {
  Eigen::Vector3d p0_G, v0_G_mps, a_G_mps2, j_G_mps3;
  GpsTime t0;

  [[nodiscard]] Eigen::Vector3d p_G(GpsTime t) const {
    const double tau = to_seconds(t - t0);
    return p0_G + tau * (v0_G_mps + tau * (a_G_mps2 / 2.0 + tau * j_G_mps3 / 6.0));
  }
  [[nodiscard]] Eigen::Vector3d v_G_mps(GpsTime t) const {
    const double tau = to_seconds(t - t0);
    return v0_G_mps + tau * (a_G_mps2 + tau * j_G_mps3 / 2.0);
  }
  [[nodiscard]] NavSample sample(GpsTime t) const {
    NavSample s;
    s.t_gps = t;
    s.position = geodetic_from_ecef(p_G(t));
    // NED velocity at the sample's own position, with the frame written out independently.
    s.v_n_mps =
        test::geographiclib_R_G_n(s.position.lat_rad, s.position.lon_rad).transpose() * v_G_mps(t);
    s.status = NavStatus::kGood;
    return s;
  }
};

TEST(NavHistoryInterpolation, CubicTrajectoryIsReproducedToRounding) {
  // Near Pavia at 1000 m, 64 m/s, accelerating at 10 m/s^2 with a jerk of 1 m/s^3: more than a
  // survey aircraft does, so that every Hermite term weighs.
  const Eigen::Matrix3d R_G_n_start = test::geographiclib_R_G_n(deg_to_rad(45.2), deg_to_rad(9.15));
  const CubicTrajectory traj{
      ecef_from_geodetic(Geodetic{deg_to_rad(45.2), deg_to_rad(9.15), 1000.0}),
      R_G_n_start * Eigen::Vector3d(50.0, 40.0, -2.0),
      R_G_n_start * Eigen::Vector3d(6.0, -8.0, 1.0), R_G_n_start * Eigen::Vector3d(0.8, 0.6, -0.3),
      GpsTime::from_ns(1'400'000'000 * kNsPerSecond)};
  NavHistory history = configured_history();
  constexpr int kSamples = 21;  // 100 ms at 200 Hz
  for (int k = 0; k < kSamples; ++k) {
    ASSERT_EQ(history.push(traj.sample(traj.t0 + k * k200Hz_ns)), NavPushResult::kAccepted);
  }
  double worst_p_m = 0.0, worst_v_mps = 0.0;
  for (int k = 0; k + 1 < kSamples; ++k) {
    // s = 0.1, 0.25, 0.5, 0.75, 0.9 of each interval.
    for (const DurationNs into : {500'000L, 1'250'000L, 2'500'000L, 3'750'000L, 4'500'000L}) {
      const GpsTime t = traj.t0 + k * k200Hz_ns + into;
      const InterpolationResult r = history.at(t);
      ASSERT_EQ(r.outcome, InterpolationOutcome::kInterpolated);
      worst_p_m = std::max(worst_p_m, (r.solution.p_G - traj.p_G(t)).norm());
      worst_v_mps = std::max(worst_v_mps, (r.solution.v_G_mps - traj.v_G_mps(t)).norm());
    }
  }
  std::printf("cubic trajectory: max position %.3g m, velocity %.3g m/s\n", worst_p_m, worst_v_mps);
  // Rounding only: the ECEF coordinates (6.4e6 m) carry 1e-9 m, the geodetic round trip of each
  // sample a few nm, the truth's own evaluation 1e-9 m: ~1e-8 m at worst. 1e-6 m has 100x margin
  // and is 60x below the error of the cubic with its end velocities swapped,
  // dt (v1 - v0)(s - s^2) = dt^2 |a| / 4 = 6e-5 m at s = 0.5.
  EXPECT_LT(worst_p_m, 1e-6);
  // The slope takes (dh01 / dt) dp: 1.5 / 5 ms x 2 x a few nm = ~5e-6 m/s of rounding at most;
  // 2e-5 m/s has 4x margin and is 1000x below the swapped velocities' error
  // (v1 - v0)(1 - 2s) = |a| dt / 2 = 0.025 m/s at s = 0.25.
  EXPECT_LT(worst_v_mps, 2e-5);
}

NavSample status_sample(GpsTime t, NavStatus status) {
  NavSample s = stationary_sample(t, 0.0);
  s.status = status;
  return s;
}

TEST(NavHistoryInterpolation, StatusIsTheWorseOfTheBracketInEitherOrder) {
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  struct Case {
    NavStatus first, second, worse;
  };
  // The worse of each pair, by hand (good > degraded > aligning), in both orders.
  const Case cases[] = {{NavStatus::kGood, NavStatus::kDegraded, NavStatus::kDegraded},
                        {NavStatus::kDegraded, NavStatus::kGood, NavStatus::kDegraded},
                        {NavStatus::kDegraded, NavStatus::kAligning, NavStatus::kAligning},
                        {NavStatus::kAligning, NavStatus::kGood, NavStatus::kAligning},
                        {NavStatus::kGood, NavStatus::kGood, NavStatus::kGood}};
  for (const auto& [first, second, worse] : cases) {
    NavHistory history = configured_history();
    ASSERT_EQ(history.push(status_sample(t0, first)), NavPushResult::kAccepted);
    ASSERT_EQ(history.push(status_sample(t0 + k200Hz_ns, second)), NavPushResult::kAccepted);
    for (const DurationNs into : {1'000'000L, 2'500'000L, 4'000'000L}) {
      const InterpolationResult r = history.at(t0 + into);
      ASSERT_EQ(r.outcome, InterpolationOutcome::kInterpolated);
      // Compared by name, so that a failure reads "good" / "degraded", not bytes.
      EXPECT_STREQ(to_string(r.solution.status), to_string(worse))
          << to_string(first) << " then " << to_string(second) << ", " << into << " ns in";
    }
  }
}

TEST(NavHistoryInterpolation, SigmasAreLinearInTime) {
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  NavSample s0 = stationary_sample(t0, 0.0);
  NavSample s1 = stationary_sample(t0 + k200Hz_ns, 0.0);
  s0.has_sigmas = s1.has_sigmas = true;
  // Each field its own pair, some growing and some shrinking, so that a field read from the
  // wrong place, or the ends or s reversed, shows.
  s0.sigmas = NavSigmas{0.05f, 0.06f, 0.10f, 0.010f, 0.012f, 0.020f, 1e-4f, 2e-4f, 4e-4f};
  s1.sigmas = NavSigmas{0.09f, 0.02f, 0.30f, 0.030f, 0.004f, 0.060f, 5e-4f, 6e-4f, 8e-4f};
  NavHistory history = configured_history();
  ASSERT_EQ(history.push(s0), NavPushResult::kAccepted);
  ASSERT_EQ(history.push(s1), NavPushResult::kAccepted);
  // A quarter of the way from s0 to s1: s0 + (s1 - s0) / 4, by hand.
  const InterpolationResult r = history.at(t0 + k200Hz_ns / 4);
  ASSERT_EQ(r.outcome, InterpolationOutcome::kInterpolated);
  ASSERT_TRUE(r.solution.has_sigmas);
  const NavSigmas& q = r.solution.sigmas;
  // The sigmas are floats (6e-8 relative: < 2e-8 absolute for these); 1e-7 for the centimetre
  // ones and 1e-10 for the 1e-4 rad ones are far inside the half span (>= 2e-3 and 2e-4) by
  // which the three-quarter point or the reversed ends would differ.
  EXPECT_NEAR(q.north_m, 0.06, 1e-7);
  EXPECT_NEAR(q.east_m, 0.05, 1e-7);
  EXPECT_NEAR(q.down_m, 0.15, 1e-7);
  EXPECT_NEAR(q.vn_mps, 0.015, 1e-7);
  EXPECT_NEAR(q.ve_mps, 0.010, 1e-7);
  EXPECT_NEAR(q.vd_mps, 0.030, 1e-7);
  EXPECT_NEAR(q.roll_rad, 2e-4, 1e-10);
  EXPECT_NEAR(q.pitch_rad, 3e-4, 1e-10);
  EXPECT_NEAR(q.heading_rad, 5e-4, 1e-10);
  // Without sigmas at one end there are none.
  s1.has_sigmas = false;
  s1.t_gps = t0 + 2 * k200Hz_ns;
  ASSERT_EQ(history.push(s1), NavPushResult::kAccepted);
  EXPECT_FALSE(history.at(t0 + k200Hz_ns + k200Hz_ns / 4).solution.has_sigmas);
}

TEST(NavHistoryInterpolation, HeadingWrapsThroughNorth) {
  NavHistory history = configured_history();
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  ASSERT_EQ(history.push(stationary_sample(t0, 359.9)), NavPushResult::kAccepted);
  ASSERT_EQ(history.push(stationary_sample(t0 + k200Hz_ns, 0.1)), NavPushResult::kAccepted);
  const InterpolationResult r = history.at(t0 + k200Hz_ns / 2);
  ASSERT_EQ(r.outcome, InterpolationOutcome::kInterpolated);
  const Geodetic& p = stationary_sample(t0, 0).position;
  const Eigen::Matrix3d R_n_b = test::geographiclib_R_G_n(p.lat_rad, p.lon_rad).transpose() *
                                r.solution.q_G_b.toRotationMatrix();
  const double heading = rph_from_R_n_b(R_n_b).heading_rad;
  // Halfway between 359.9 and 0.1 is 0 (or 360), not 180.
  EXPECT_LT(std::min(heading, 2 * kPi - heading), deg_to_rad(1e-9));
  // Turning 0.2 deg in 5 ms: 40 deg/s about the vertical (body z, down): +z rate.
  EXPECT_NEAR(r.solution.omega_b_radps.z(), deg_to_rad(0.2) / 0.005, 1e-9);
}

TEST(NavHistoryLimits, GapIsFlaggedNotGuessed) {
  NavHistory history = configured_history();  // max gap 50 ms
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  ASSERT_EQ(history.push(stationary_sample(t0, 10)), NavPushResult::kAccepted);
  ASSERT_EQ(history.push(stationary_sample(t0 + 200 * kNsPerMillisecond, 10)),
            NavPushResult::kAccepted);
  const InterpolationResult r = history.at(t0 + 100 * kNsPerMillisecond);
  EXPECT_EQ(r.outcome, InterpolationOutcome::kGap);
  EXPECT_EQ(r.bracket_ns, 200 * kNsPerMillisecond);
  EXPECT_FALSE(r.has_solution());
}

TEST(NavHistoryLimits, TheLimitsThemselvesAreInside) {
  // The documented ranges are closed: samples exactly max_gap_ns apart are interpolated, and a
  // time exactly max_extrapolation_ns beyond the history is extrapolated (one ns more is not).
  NavHistory history = configured_history();  // 50 ms, 10 ms
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  const DurationNs gap_ns = 50 * kNsPerMillisecond, out_ns = 10 * kNsPerMillisecond;
  ASSERT_EQ(history.push(stationary_sample(t0, 10)), NavPushResult::kAccepted);
  ASSERT_EQ(history.push(stationary_sample(t0 + gap_ns, 10)), NavPushResult::kAccepted);
  EXPECT_EQ(history.at(t0 + gap_ns / 2).outcome, InterpolationOutcome::kInterpolated);
  EXPECT_EQ(history.at(t0 + gap_ns + out_ns).outcome, InterpolationOutcome::kExtrapolated);
  EXPECT_EQ(history.at(t0 + gap_ns + out_ns + 1).outcome, InterpolationOutcome::kAfterEnd);
  EXPECT_EQ(history.at(t0 - out_ns).outcome, InterpolationOutcome::kExtrapolated);
  EXPECT_EQ(history.at(t0 - out_ns - 1).outcome, InterpolationOutcome::kBeforeStart);
  ASSERT_EQ(history.push(stationary_sample(t0 + 2 * gap_ns + 1, 10)), NavPushResult::kAccepted);
  EXPECT_EQ(history.at(t0 + gap_ns + gap_ns / 2).outcome, InterpolationOutcome::kGap);
}

TEST(NavHistoryLimits, ExtrapolatesOnlyWithinTheLimit) {
  NavHistory history = configured_history();  // max extrapolation 10 ms
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  NavSample s0 = stationary_sample(t0, 0);
  s0.v_n_mps = Eigen::Vector3d(50.0, 0.0, 0.0);
  NavSample s1 = s0;
  s1.t_gps = t0 + k200Hz_ns;
  // Move 25 cm north in 5 ms: a meridian arc of 0.25 m at 45 deg is 0.25 / 6367.4 km rad.
  s1.position.lat_rad += 0.25 / 6'367'380.0;
  ASSERT_EQ(history.push(s0), NavPushResult::kAccepted);
  ASSERT_EQ(history.push(s1), NavPushResult::kAccepted);

  const InterpolationResult ahead = history.at(s1.t_gps + 8 * kNsPerMillisecond);
  EXPECT_EQ(ahead.outcome, InterpolationOutcome::kExtrapolated);
  EXPECT_EQ(ahead.outside_ns, 8 * kNsPerMillisecond);
  // Constant velocity: 50 m/s for 8 ms = 0.4 m beyond the last sample.
  const Eigen::Vector3d p1_G = ecef_from_geodetic(s1.position);
  EXPECT_NEAR((ahead.solution.p_G - p1_G).norm(), 0.4, 1e-6);

  EXPECT_EQ(history.at(s1.t_gps + 11 * kNsPerMillisecond).outcome, InterpolationOutcome::kAfterEnd);
  EXPECT_EQ(history.at(t0 - 9 * kNsPerMillisecond).outcome, InterpolationOutcome::kExtrapolated);
  EXPECT_EQ(history.at(t0 - 11 * kNsPerMillisecond).outcome, InterpolationOutcome::kBeforeStart);
  // Exactly on a sample: that sample.
  const InterpolationResult on = history.at(t0);
  EXPECT_EQ(on.outcome, InterpolationOutcome::kInterpolated);
  EXPECT_NEAR((on.solution.p_G - ecef_from_geodetic(s0.position)).norm(), 0.0, 1e-9);
}

TEST(NavHistoryRing, RejectsOutOfOrderAndInvalidAndCountsThem) {
  NavHistory history = configured_history();
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  EXPECT_EQ(history.push(stationary_sample(t0, 0)), NavPushResult::kAccepted);
  EXPECT_EQ(history.push(stationary_sample(t0, 0)), NavPushResult::kRejectedOutOfOrder);
  EXPECT_EQ(history.push(stationary_sample(t0 - 1, 0)), NavPushResult::kRejectedOutOfOrder);
  NavSample bad = stationary_sample(t0 + k200Hz_ns, 0);
  bad.position.lat_rad = std::nan("");
  EXPECT_EQ(history.push(bad), NavPushResult::kRejectedInvalid);
  bad = stationary_sample(t0 + k200Hz_ns, 0);
  bad.position.lat_rad = deg_to_rad(91.0);
  EXPECT_EQ(history.push(bad), NavPushResult::kRejectedInvalid);
  bad = stationary_sample(t0 + k200Hz_ns, 0);
  bad.status = NavStatus::kInvalid;
  EXPECT_EQ(history.push(bad), NavPushResult::kRejectedInvalid);
  EXPECT_EQ(history.counters().accepted, 1u);
  EXPECT_EQ(history.counters().rejected_out_of_order, 2u);
  EXPECT_EQ(history.counters().rejected_invalid, 3u);
  EXPECT_EQ(history.size(), 1u);
}

TEST(NavHistoryRing, OverwritesTheOldestWhenFull) {
  static NavHistory history;
  ASSERT_TRUE(history.configure(InterpolationLimits{}).ok());
  const GpsTime t0 = GpsTime::from_ns(1'000 * kNsPerSecond);
  const std::size_t n = NavHistory::kCapacity + 10;
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(history.push(stationary_sample(t0 + static_cast<DurationNs>(k) * k200Hz_ns, 0)),
              NavPushResult::kAccepted);
  }
  EXPECT_EQ(history.size(), NavHistory::kCapacity);
  EXPECT_EQ(history.counters().evicted, 10u);
  EXPECT_EQ(history.oldest_time(), t0 + 10 * k200Hz_ns);
  EXPECT_EQ(history.newest_time(), t0 + static_cast<DurationNs>(n - 1) * k200Hz_ns);
  EXPECT_EQ(history.at(t0 + 5 * k200Hz_ns).outcome, InterpolationOutcome::kBeforeStart);
  EXPECT_EQ(history.at(t0 + 1000 * k200Hz_ns + 1).outcome, InterpolationOutcome::kInterpolated);
}

TEST(NavHistoryConfig, RejectsLimitsOutOfRange) {
  NavHistory history;
  EXPECT_FALSE(history.configure(InterpolationLimits{0, 0}).ok());
  EXPECT_FALSE(history.configure(InterpolationLimits{20 * kNsPerSecond, 0}).ok());
  const ConfigCheck c = history.configure(InterpolationLimits{kNsPerSecond, 2 * kNsPerSecond});
  ASSERT_FALSE(c.ok());
  EXPECT_STREQ(c.field, "interpolation.max_extrapolation_ns");
}

}  // namespace
}  // namespace georef::core
