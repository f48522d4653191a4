// The georeferencer end to end: events + navigation -> EO, against the simulator's truth and
// hand-derived cases; the waiting queue, its policies and every flag.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

#include "georef/core/georeferencer.hpp"
#include "georef/core/units.hpp"
#include "sim/flight.hpp"
#include "support/truth.hpp"

namespace georef::core {
namespace {

constexpr DurationNs k200Hz_ns = 5 * kNsPerMillisecond;
const GpsTime kStart = GpsTime::from_ns(1'400'000'000 * kNsPerSecond);

struct CollectingSink : EoSink {
  std::vector<EoRecord> records;
  void on_eo(const EoRecord& record) override { records.push_back(record); }
};

GeoreferencerConfig config_for(const sim::FlightPlan& plan) {
  GeoreferencerConfig config;
  config.origin_lat_rad = deg_to_rad(plan.origin_lat_deg);
  config.origin_lon_rad = deg_to_rad(plan.origin_lon_deg);
  // The seed's mount: boresight near (180, 0, 180), lever arm of a few decimetres.
  config.mount.boresight =
      OmegaPhiKappa{deg_to_rad(180.6665), deg_to_rad(-0.1365), deg_to_rad(179.9778)};
  config.mount.lever_b = Eigen::Vector3d(-0.187, -0.050, 0.275);
  config.camera_delay_ns = 2 * kNsPerMillisecond;
  config.exposure_ns = 3 * kNsPerMillisecond;
  return config;
}

// Independent truth of the camera at the true mid-exposure time: the chain written out from the
// simulator's definition, with hand-multiplied rotations and GeographicLib's frames
// (support/truth.hpp), none of core's.
void expect_matches_truth(const EoRecord& eo, GpsTime true_mid, const sim::Flight& flight,
                          const GeoreferencerConfig& config, double& worst_position_m,
                          double& worst_attitude_rad) {
  const test::TruthFrame truth_frame(flight);
  const test::TruthFrame::Camera truth = truth_frame.camera(flight.at(true_mid), config.mount);
  worst_position_m = std::max(worst_position_m, (eo.p_c_L - truth.p_c_L).norm());
  worst_attitude_rad = std::max(worst_attitude_rad, rotation_angle_between(eo.R_L_c, truth.R_L_c));
  // The camera's geodetic position is the same point as p_c_L (GeographicLib's LocalCartesian
  // agrees with core's L to rounding, ~1e-9 m; 1e-6 m leaves room).
  EXPECT_LT((truth_frame.local_from_geodetic(eo.camera) - eo.p_c_L).norm(), 1e-6);
}

TEST(Georeferencer, ReceiverMarksOnASurveyFlightMatchTheTruth) {
  sim::FlightPlan plan;
  plan.start = kStart;
  const sim::Flight flight(plan);
  const GeoreferencerConfig config = config_for(plan);
  CollectingSink sink;
  static Georeferencer georef;
  ASSERT_TRUE(georef.configure(config, sink).ok());

  // Exposures every 1.7 s at arbitrary sub-sample times. The navigation solution reaches us later
  // than the mark (it is computed after its time of validity): the mark is pushed while the
  // newest sample is still 20 ms before the pulse, so it waits in the queue until bracketed.
  const auto samples = static_cast<std::int64_t>(flight.duration_s() * 200.0);
  GpsTime next_pulse = kStart + kNsPerSecond + 123'457;
  std::vector<GpsTime> pulses;
  for (std::int64_t k = 0; k < samples; ++k) {
    const GpsTime t = kStart + k * k200Hz_ns;
    if (next_pulse - 20 * kNsPerMillisecond <= t) {
      EXPECT_EQ(georef.push_mark(next_pulse), EventResult::kQueued);
      pulses.push_back(next_pulse);
      next_pulse += 1'700 * kNsPerMillisecond + 1;
    }
    ASSERT_EQ(georef.push_nav(flight.nav_sample(t)), NavPushResult::kAccepted);
  }
  georef.flush();
  ASSERT_EQ(sink.records.size(), pulses.size());
  double worst_p = 0.0, worst_a = 0.0;
  for (std::size_t i = 0; i < sink.records.size(); ++i) {
    const EoRecord& eo = sink.records[i];
    ASSERT_TRUE(eo.has_pose()) << i;
    EXPECT_EQ(eo.flags, 0u) << i;
    EXPECT_EQ(eo.event_number, i + 1);
    EXPECT_EQ(eo.source, EventSource::kMark1);
    EXPECT_EQ(eo.t_pulse, pulses[i]);
    // t_mid = pulse + delay + exposure / 2 = pulse + 2 ms + 1.5 ms.
    EXPECT_EQ(eo.t_mid - eo.t_pulse, 3'500'000);
    expect_matches_truth(eo, eo.t_mid, flight, config, worst_p, worst_a);
  }
  std::printf("%zu exposures: max camera position error %.3g mm, attitude %.3g mgon\n",
              sink.records.size(), worst_p * 1e3, rad_to_mgon(worst_a));
  // The requirement: 1 mm and 0.1 mgon.
  EXPECT_LT(worst_p, 1e-3);
  EXPECT_LT(rad_to_mgon(worst_a), 0.1);
  // The implementation's own precision: the IMU point is interpolated to rounding (< 1e-8 m,
  // tests/core/test_nav_history.cpp), and the slerp's attitude error (< 0.04 mgon = 6.3e-7 rad)
  // moves the camera by that times the 0.33 m lever arm, 2e-7 m (measured max 1.4e-7 m). 2e-6 m
  // leaves 10x margin and is 25x below a wrong velocity in the position cubic (0.05 mm).
  EXPECT_LT(worst_p, 2e-6);
  EXPECT_EQ(georef.counters().events, pulses.size());
  EXPECT_EQ(georef.counters().emitted_no_pose, 0u);
}

// Camera edges stamped by the host clock: 40 ppm fast, PPS and edges with +-1 us jitter, one PPS
// in ten lost; then the PPS stops for 70 s. The pulse times and camera positions must stay within
// what the jitter allows, and the holdover must be flagged, then flagged as exceeded.
TEST(Georeferencer, HostEdgesThroughTheClockModelStayWithinTheJitterAndFlagHoldover) {
  sim::FlightPlan plan;
  plan.start = kStart;
  plan.duration_s = 240.0;
  const sim::Flight flight(plan);
  const GeoreferencerConfig config = config_for(plan);
  CollectingSink sink;
  static Georeferencer georef;
  ASSERT_TRUE(georef.configure(config, sink).ok());

  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::int64_t> jitter_ns(-1000, 1000);
  std::uniform_int_distribution<int> lose(0, 9);
  auto host_clock = [](GpsTime t) {
    return 987'654'321'000 + std::llround(static_cast<double>(t - kStart) * (1.0 + 40e-6));
  };
  constexpr std::int64_t kPpsStop_s = 150, kPpsResume_s = 220;
  std::vector<GpsTime> pulses;
  std::vector<double> since_last_pps_s;  // true time from the last PPS delivered to each pulse
  std::int64_t second = 1, last_pps = 0;
  const auto samples = static_cast<std::int64_t>(flight.duration_s() * 200.0);
  for (std::int64_t k = 0; k < samples; ++k) {
    const GpsTime t = kStart + k * k200Hz_ns;
    // Each second: the PPS pair (delivered 0.3 s late, as a receiver's time message follows it),
    // then a camera pulse 0.55 s into the second, handled as the edge arrives.
    if (t >= kStart + second * kNsPerSecond + 560 * kNsPerMillisecond) {
      const GpsTime pps = kStart + second * kNsPerSecond;
      const bool pps_on = second < kPpsStop_s || second >= kPpsResume_s;
      if (pps_on && lose(rng) != 0) {
        georef.push_pps(host_clock(pps) + jitter_ns(rng), pps);
        last_pps = second;
      }
      const GpsTime pulse = pps + 550 * kNsPerMillisecond + 777;
      pulses.push_back(pulse);
      since_last_pps_s.push_back(static_cast<double>(second - last_pps) + 0.55);
      georef.push_edge(host_clock(pulse) + jitter_ns(rng));
      ++second;
    }
    georef.push_nav(flight.nav_sample(t));
  }
  georef.flush();
  ASSERT_EQ(sink.records.size(), pulses.size());

  double worst_time_locked_ns = 0.0, worst_p = 0.0, worst_a = 0.0;
  std::size_t locked = 0, holdover = 0, exceeded = 0;
  for (std::size_t i = 0; i < sink.records.size(); ++i) {
    const EoRecord& eo = sink.records[i];
    ASSERT_TRUE(eo.has_pose()) << i;
    const double time_error_ns = static_cast<double>(std::llabs(eo.t_pulse - pulses[i]));
    if (eo.clock_status == ClockStatus::kLocked) {
      ++locked;
      worst_time_locked_ns = std::max(worst_time_locked_ns, time_error_ns);
      EXPECT_EQ(eo.flags & (eo_flag::kClockCoarse | eo_flag::kClockHoldover), 0u);
      expect_matches_truth(eo, pulses[i] + config.camera_delay_ns + config.exposure_ns / 2, flight,
                           config, worst_p, worst_a);
    }
    // Holdover after 3 s without PPS, exceeded after 60 s (ClockModelConfig defaults). The
    // model measures from the edge it stamped, which is within jitter of the true second.
    const bool in_holdover = (eo.flags & eo_flag::kClockHoldover) != 0;
    const bool beyond = (eo.flags & eo_flag::kClockHoldoverExceeded) != 0;
    EXPECT_EQ(in_holdover, since_last_pps_s[i] > 3.0) << i << ": " << since_last_pps_s[i] << " s";
    EXPECT_EQ(beyond, since_last_pps_s[i] > 60.0) << i << ": " << since_last_pps_s[i] << " s";
    holdover += in_holdover ? 1 : 0;
    exceeded += beyond ? 1 : 0;
  }
  std::printf(
      "host edges: %zu locked, worst pulse time error %.0f ns, camera %.3f mm; "
      "%zu in holdover, %zu beyond the limit\n",
      locked, worst_time_locked_ns, worst_p * 1e3, holdover, exceeded);
  // The mapping's own error stays under the 1 us jitter bound (the clock model's tests); the
  // edge's own stamp adds up to 1 us more.
  EXPECT_LT(worst_time_locked_ns, 2'000.0);
  // 2 us at 70 m/s is 0.14 mm; the interpolation adds micrometres.
  EXPECT_LT(worst_p, 0.2e-3);
  EXPECT_GT(locked, 150u);
  // No PPS from second 150 to 220: edges from ~153 s on are in holdover (70 - 3 s, minus the
  // lost pulse before the stop at most), and from 210 s on beyond the 60 s limit.
  EXPECT_GE(holdover, 60u);
  EXPECT_GE(exceeded, 5u);
}

// Level, unaccelerated flight at the local-frame origin: the hand-derived cases of the chain.
struct HandCase {
  double heading_deg, roll_deg, pitch_deg;
  double omega_deg, phi_deg, kappa_deg;
};

class GeoreferencerHandCases : public ::testing::TestWithParam<HandCase> {};

TEST_P(GeoreferencerHandCases, AttitudeAndLeverArmAtTheOrigin) {
  const HandCase c = GetParam();
  GeoreferencerConfig config;
  config.origin_lat_rad = deg_to_rad(45.0);
  config.origin_lon_rad = deg_to_rad(9.0);
  config.mount.boresight = OmegaPhiKappa{kPi, 0.0, kPi};
  config.mount.lever_b = Eigen::Vector3d(1.0, 2.0, 3.0);
  CollectingSink sink;
  static Georeferencer georef;
  ASSERT_TRUE(georef.configure(config, sink).ok());
  NavSample s;
  s.position = Geodetic{config.origin_lat_rad, config.origin_lon_rad, 0.0};
  s.attitude =
      RollPitchHeading{deg_to_rad(c.roll_deg), deg_to_rad(c.pitch_deg), deg_to_rad(c.heading_deg)};
  s.status = NavStatus::kGood;
  for (int k = 0; k < 3; ++k) {
    s.t_gps = kStart + k * k200Hz_ns;
    ASSERT_EQ(georef.push_nav(s), NavPushResult::kAccepted);
  }
  ASSERT_EQ(georef.push_mark(kStart + 7 * kNsPerMillisecond), EventResult::kEmitted);
  ASSERT_EQ(sink.records.size(), 1u);
  const EoRecord& eo = sink.records[0];
  ASSERT_TRUE(eo.has_pose());
  const double tol_deg = 1e-9;
  EXPECT_NEAR(rad_to_deg(eo.opk_L.omega_rad), c.omega_deg, tol_deg);
  EXPECT_NEAR(rad_to_deg(eo.opk_L.phi_rad), c.phi_deg, tol_deg);
  EXPECT_NEAR(rad_to_deg(wrap_pi(eo.opk_L.kappa_rad - deg_to_rad(c.kappa_deg))), 0.0, tol_deg);
  // The lever arm rotated by R_L_b = NED->ENU * R_n_b, checked componentwise for level flight.
  if (c.roll_deg == 0.0 && c.pitch_deg == 0.0) {
    const double h = deg_to_rad(c.heading_deg);
    // body x forward (north cos h, east sin h), y right (north -sin h, east cos h), z down.
    const double north = 1.0 * std::cos(h) - 2.0 * std::sin(h);
    const double east = 1.0 * std::sin(h) + 2.0 * std::cos(h);
    EXPECT_NEAR(eo.p_c_L.x(), east, 1e-6);
    EXPECT_NEAR(eo.p_c_L.y(), north, 1e-6);
    EXPECT_NEAR(eo.p_c_L.z(), -3.0, 1e-6);
  }
}

// With boresight (180, 0, 180): image x backward, y right wing, camera z up. Derivation in
// docs/frames.md: level flight gives omega = phi = 0, kappa = -(heading + 90 deg); a right roll r
// flying north tilts phi by +r; nose-up pitch p flying north tilts omega by +p.
INSTANTIATE_TEST_SUITE_P(
    LevelAndTilted, GeoreferencerHandCases,
    ::testing::Values(HandCase{0, 0, 0, 0, 0, -90}, HandCase{90, 0, 0, 0, 0, 180},
                      HandCase{180, 0, 0, 0, 0, 90}, HandCase{270, 0, 0, 0, 0, 0},
                      HandCase{0, 20, 0, 0, 20, -90}, HandCase{0, 0, 5, 5, 0, -90},
                      // Flying east banked right 20 deg: the roll now tilts about the L east
                      // axis: R_L_c = [[-1,0,0],[0,-c,-s],[0,-s,c]] -> omega = +20, kappa = 180.
                      HandCase{90, 20, 0, 20, 0, 180}));

TEST(Georeferencer, GridAttitudeIsReferredToGridNorth) {
  GeoreferencerConfig config;
  config.origin_lat_rad = deg_to_rad(45.0);
  config.origin_lon_rad = deg_to_rad(12.0);  // UTM 33 (central meridian 15): 3 deg west of it
  config.mount.boresight = OmegaPhiKappa{kPi, 0.0, kPi};
  config.grid_enabled = true;
  CollectingSink sink;
  static Georeferencer georef;
  ASSERT_TRUE(georef.configure(config, sink).ok());
  NavSample s;
  s.position = Geodetic{config.origin_lat_rad, config.origin_lon_rad, 1000.0};
  s.attitude.heading_rad = deg_to_rad(30.0);
  s.status = NavStatus::kGood;
  for (int k = 0; k < 2; ++k) {
    s.t_gps = kStart + k * k200Hz_ns;
    georef.push_nav(s);
  }
  georef.push_mark(kStart);
  ASSERT_EQ(sink.records.size(), 1u);
  const EoRecord& eo = sink.records[0];
  ASSERT_TRUE(eo.has_grid);
  EXPECT_EQ(eo.flags, 0u);
  // West of the central meridian in the north the convergence is negative: about
  // dlon * sin(lat) = -3 * 0.7071 = -2.12 deg (the spherical approximation, to 0.01 deg).
  const double gamma_deg = rad_to_deg(eo.camera_grid.convergence_rad);
  EXPECT_NEAR(gamma_deg, -3.0 * std::sin(deg_to_rad(45.0)), 0.01);
  // Level flight: kappa = -(heading + 90) in true terms, and grid heading = heading - gamma.
  EXPECT_NEAR(rad_to_deg(wrap_pi(eo.opk_L.kappa_rad - deg_to_rad(-120.0))), 0.0, 1e-6);
  EXPECT_NEAR(rad_to_deg(wrap_pi(eo.opk_M.kappa_rad - deg_to_rad(-(30.0 - gamma_deg + 90.0)))), 0.0,
              1e-9);
  EXPECT_NEAR(eo.opk_M.omega_rad, 0.0, 1e-12);
  EXPECT_NEAR(eo.opk_M.phi_rad, 0.0, 1e-12);
  EXPECT_GT(eo.camera_grid.point_scale, 0.9996);
}

class QueueTest : public ::testing::Test {
 protected:
  void configure(QueueFullPolicy policy) {
    config_.origin_lat_rad = deg_to_rad(45.0);
    config_.origin_lon_rad = deg_to_rad(9.0);
    config_.queue_full_policy = policy;
    ASSERT_TRUE(georef_.configure(config_, sink_).ok());
  }
  void nav_at(GpsTime t, NavStatus status = NavStatus::kGood) {
    NavSample s;
    s.t_gps = t;
    s.position = Geodetic{config_.origin_lat_rad, config_.origin_lon_rad, 500.0};
    s.status = status;
    ASSERT_EQ(georef_.push_nav(s), NavPushResult::kAccepted);
  }
  GeoreferencerConfig config_;
  CollectingSink sink_;
  static inline Georeferencer georef_;
};

TEST_F(QueueTest, EventWaitsUntilBracketedThenEmits) {
  configure(QueueFullPolicy::kResolveOldest);
  nav_at(kStart);
  EXPECT_EQ(georef_.push_mark(kStart + 2 * kNsPerMillisecond), EventResult::kQueued);
  EXPECT_EQ(georef_.pending(), 1u);
  EXPECT_TRUE(sink_.records.empty());
  nav_at(kStart + k200Hz_ns);
  ASSERT_EQ(sink_.records.size(), 1u);
  EXPECT_EQ(sink_.records[0].flags, 0u);
  EXPECT_EQ(sink_.records[0].bracket_ns, k200Hz_ns);
}

TEST_F(QueueTest, FullQueueResolvesTheOldestAndCountsIt) {
  configure(QueueFullPolicy::kResolveOldest);
  nav_at(kStart);
  for (std::size_t i = 0; i < Georeferencer::kQueueCapacity; ++i) {
    EXPECT_EQ(georef_.push_mark(kStart + kNsPerSecond + static_cast<DurationNs>(i)),
              EventResult::kQueued);
  }
  EXPECT_EQ(georef_.push_mark(kStart + 2 * kNsPerSecond), EventResult::kQueueOverflow);
  ASSERT_EQ(sink_.records.size(), 1u);
  const EoRecord& forced = sink_.records[0];
  EXPECT_EQ(forced.event_number, 1u);  // the oldest went out
  EXPECT_NE(forced.flags & eo_flag::kQueueOverflow, 0u);
  EXPECT_NE(forced.flags & eo_flag::kForced, 0u);
  EXPECT_NE(forced.flags & eo_flag::kNoPose, 0u);  // 1 s beyond the navigation
  EXPECT_TRUE(std::isnan(forced.p_c_L.x()));
  EXPECT_EQ(georef_.counters().queue_overflows, 1u);
  EXPECT_EQ(georef_.pending(), Georeferencer::kQueueCapacity);
  georef_.flush();
  EXPECT_EQ(sink_.records.size(), Georeferencer::kQueueCapacity + 1);
  EXPECT_EQ(georef_.counters().events, georef_.counters().emitted);
}

TEST_F(QueueTest, FullQueueRejectingTheNewestEmitsItFlagged) {
  configure(QueueFullPolicy::kRejectNewest);
  nav_at(kStart);
  for (std::size_t i = 0; i < Georeferencer::kQueueCapacity; ++i) {
    georef_.push_mark(kStart + kNsPerSecond + static_cast<DurationNs>(i));
  }
  EXPECT_EQ(georef_.push_mark(kStart + 2 * kNsPerSecond), EventResult::kQueueOverflow);
  ASSERT_EQ(sink_.records.size(), 1u);
  EXPECT_EQ(sink_.records[0].event_number, Georeferencer::kQueueCapacity + 1);
  EXPECT_NE(sink_.records[0].flags & eo_flag::kQueueOverflow, 0u);
}

// A mark the receiver could not time still is an exposure: one record, at once, numbered in
// order, without time or pose; the marks around it wait for their navigation as usual.
TEST_F(QueueTest, MarkWithoutTimeGetsItsRecordFlaggedAtOnce) {
  configure(QueueFullPolicy::kResolveOldest);
  nav_at(kStart);
  EXPECT_EQ(georef_.push_mark(kStart + 2 * kNsPerMillisecond), EventResult::kQueued);
  EXPECT_EQ(georef_.push_mark_without_time(EventSource::kMark2), EventResult::kEmitted);
  ASSERT_EQ(sink_.records.size(), 1u);
  const EoRecord& r = sink_.records[0];
  EXPECT_EQ(r.event_number, 2u);
  EXPECT_EQ(r.source, EventSource::kMark2);
  EXPECT_EQ(r.flags, eo_flag::kClockNone | eo_flag::kNoPose);
  EXPECT_FALSE(r.has_pose());
  nav_at(kStart + k200Hz_ns);  // brackets the first mark
  ASSERT_EQ(sink_.records.size(), 2u);
  EXPECT_EQ(sink_.records[1].event_number, 1u);
  EXPECT_EQ(sink_.records[1].flags, 0u);
  EXPECT_EQ(georef_.counters().marks_without_time, 1u);
  EXPECT_EQ(georef_.counters().events, 2u);
  EXPECT_EQ(georef_.counters().emitted, 2u);
}

TEST_F(QueueTest, NavigationOutageResolvesAfterMaxWaitWithExtrapolationOrNoPose) {
  configure(QueueFullPolicy::kResolveOldest);
  nav_at(kStart);
  nav_at(kStart + k200Hz_ns);
  georef_.push_mark(kStart + k200Hz_ns + 4 * kNsPerMillisecond);  // 4 ms after the last sample
  georef_.push_mark(kStart + 500 * kNsPerMillisecond);            // far after it
  georef_.advance_to(kStart + kNsPerSecond);                      // max_wait 2 s not yet over
  EXPECT_TRUE(sink_.records.empty());
  georef_.advance_to(kStart + 3 * kNsPerSecond);
  ASSERT_EQ(sink_.records.size(), 2u);
  EXPECT_EQ(sink_.records[0].flags, eo_flag::kForced | eo_flag::kExtrapolated);
  EXPECT_EQ(sink_.records[0].outside_ns, 4 * kNsPerMillisecond);
  EXPECT_EQ(sink_.records[1].flags, eo_flag::kForced | eo_flag::kNoPose);
  EXPECT_EQ(georef_.counters().forced, 2u);
}

TEST_F(QueueTest, GapAndDegradedNavigationAreFlagged) {
  configure(QueueFullPolicy::kResolveOldest);
  nav_at(kStart, NavStatus::kDegraded);
  nav_at(kStart + k200Hz_ns, NavStatus::kDegraded);
  georef_.push_mark(kStart + 2 * kNsPerMillisecond);
  georef_.push_mark(kStart + 100 * kNsPerMillisecond);
  nav_at(kStart + 300 * kNsPerMillisecond);  // 295 ms gap
  ASSERT_EQ(sink_.records.size(), 2u);
  EXPECT_EQ(sink_.records[0].flags, eo_flag::kNavDegraded);
  EXPECT_EQ(sink_.records[0].nav_status, NavStatus::kDegraded);
  EXPECT_EQ(sink_.records[1].flags, eo_flag::kGap | eo_flag::kNoPose);
  EXPECT_EQ(sink_.records[1].bracket_ns, 295 * kNsPerMillisecond);
}

TEST_F(QueueTest, LateEventWhoseNavigationLeftTheRingIsEmittedFlagged) {
  configure(QueueFullPolicy::kResolveOldest);
  for (std::size_t k = 0; k < NavHistory::kCapacity + 100; ++k) {
    nav_at(kStart + static_cast<DurationNs>(k) * k200Hz_ns);
  }
  EXPECT_EQ(georef_.push_mark(kStart + 10 * k200Hz_ns), EventResult::kEmitted);
  ASSERT_EQ(sink_.records.size(), 1u);
  EXPECT_EQ(sink_.records[0].flags, eo_flag::kLate | eo_flag::kNoPose);
  EXPECT_EQ(georef_.counters().late, 1u);
}

// "late" means the samples that covered the exposure were overwritten (evicted from the ring);
// an exposure before the first sample ever received is merely before the start: it has no pose
// either, but nothing was lost and the operator must not be told that the navigation came too
// late for it.
TEST(GeoreferencerLate, EvictedIsLateBeforeTheFirstSampleIsNot) {
  GeoreferencerConfig config;
  config.origin_lat_rad = deg_to_rad(45.0);
  config.origin_lon_rad = deg_to_rad(9.0);
  CollectingSink sink;
  // A fresh one (not a static shared with other tests): its history has never evicted anything.
  const auto georef = std::make_unique<Georeferencer>();
  ASSERT_TRUE(georef->configure(config, sink).ok());
  const GpsTime first = kStart + 10 * kNsPerSecond;
  auto nav_at = [&](GpsTime t) {
    NavSample s;
    s.t_gps = t;
    s.position = Geodetic{config.origin_lat_rad, config.origin_lon_rad, 500.0};
    s.status = NavStatus::kGood;
    ASSERT_EQ(georef->push_nav(s), NavPushResult::kAccepted);
  };
  nav_at(first);
  nav_at(first + k200Hz_ns);

  // Before the start: 1 s before the first sample (beyond the 10 ms extrapolation).
  EXPECT_EQ(georef->push_mark(first - kNsPerSecond), EventResult::kEmitted);
  ASSERT_EQ(sink.records.size(), 1u);
  EXPECT_EQ(sink.records[0].flags, eo_flag::kNoPose);
  EXPECT_EQ(sink.records[0].outside_ns, kNsPerSecond);
  EXPECT_EQ(georef->counters().late, 0u);

  // Fill the ring past its capacity: the first 100 samples (500 ms) are overwritten.
  for (std::size_t k = 2; k < NavHistory::kCapacity + 100; ++k) {
    nav_at(first + static_cast<DurationNs>(k) * k200Hz_ns);
  }
  // Late: 10 samples after the first one, a time the history covered and has since lost.
  EXPECT_EQ(georef->push_mark(first + 10 * k200Hz_ns), EventResult::kEmitted);
  ASSERT_EQ(sink.records.size(), 2u);
  EXPECT_EQ(sink.records[1].flags, eo_flag::kLate | eo_flag::kNoPose);
  EXPECT_EQ(georef->counters().late, 1u);
  // And one inside the ring now is neither.
  EXPECT_EQ(georef->push_mark(first + 1000 * k200Hz_ns + 1), EventResult::kEmitted);
  ASSERT_EQ(sink.records.size(), 3u);
  EXPECT_EQ(sink.records[2].flags, 0u);
}

TEST_F(QueueTest, HostEdgeWithoutClockIsEmittedAtOnceFlagged) {
  configure(QueueFullPolicy::kResolveOldest);
  nav_at(kStart);
  EXPECT_EQ(georef_.push_edge(123'456'789), EventResult::kEmitted);
  ASSERT_EQ(sink_.records.size(), 1u);
  EXPECT_EQ(sink_.records[0].flags, eo_flag::kClockNone | eo_flag::kNoPose);
  EXPECT_EQ(sink_.records[0].t_mono_ns, 123'456'789);
  EXPECT_EQ(georef_.counters().clock_unmapped, 1u);
}

TEST(GeoreferencerConfig, RejectsOutOfRangeValuesByName) {
  CollectingSink sink;
  static Georeferencer georef;
  GeoreferencerConfig config;
  config.exposure_ns = -1;
  EXPECT_STREQ(georef.configure(config, sink).field, "camera.exposure");
  config = GeoreferencerConfig{};
  config.origin_lat_rad = 2.0;
  EXPECT_STREQ(georef.configure(config, sink).field, "local_frame.origin_lat");
  config = GeoreferencerConfig{};
  config.mount.lever_b.x() = 1e3;
  EXPECT_STREQ(georef.configure(config, sink).field, "calibration.lever_arm_m");
  config = GeoreferencerConfig{};
  config.max_wait_ns = 0;
  config.interpolation.max_extrapolation_ns = kNsPerMillisecond;
  EXPECT_STREQ(georef.configure(config, sink).field, "interpolation.max_wait");
  config = GeoreferencerConfig{};
  EXPECT_TRUE(georef.configure(config, sink).ok());
}

}  // namespace
}  // namespace georef::core
