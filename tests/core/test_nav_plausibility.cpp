// The plausibility gate: corrupted solutions are refused and counted, a real jump of the track is
// confirmed by the next solution, and a whole simulated flight with turns passes untouched.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "georef/core/nav_plausibility.hpp"
#include "georef/core/units.hpp"
#include "sim/flight.hpp"

namespace georef::core {
namespace {

constexpr DurationNs k200Hz_ns = 5 * kNsPerMillisecond;

NavPlausibilityGate configured_gate(PlausibilityLimits limits = {}) {
  NavPlausibilityGate gate;
  EXPECT_TRUE(gate.configure(limits).ok());
  return gate;
}

// Straight and level at 60 m/s east, 200 Hz: sample k at t0 + 5 ms k.
NavSample straight(std::int64_t k) {
  NavSample s;
  s.t_gps = GpsTime::from_ns(2300 * kNsPerWeek + 100 * kNsPerSecond) + k * k200Hz_ns;
  const double east_m = 60.0 * 0.005 * static_cast<double>(k);
  // 1 deg of longitude at 45 deg is 78.85 km on the WGS84 ellipsoid (N cos(lat)).
  s.position = Geodetic{deg_to_rad(45.0), deg_to_rad(9.0 + east_m / 78'846.8), 500.0};
  s.v_n_mps = Eigen::Vector3d(0.0, 60.0, 0.0);
  s.attitude.heading_rad = deg_to_rad(90.0);
  s.status = NavStatus::kGood;
  return s;
}

struct Released {
  std::vector<std::int64_t> t_ns;  // since the first sample
  std::vector<bool> breaks;
};

void collect(const GateRelease& r, Released& into) {
  for (int i = 0; i < r.count; ++i) {
    into.t_ns.push_back(r.released[i].sample.t_gps - straight(0).t_gps);
    into.breaks.push_back(r.released[i].follows_break);
  }
}

TEST(NavPlausibilityGate, RefusesASolution66KmOffAndFlagsTheBracketAfterIt) {
  auto gate = configured_gate();
  Released out;
  for (std::int64_t k = 0; k < 20; ++k) {
    NavSample s = straight(k);
    if (k == 10) s.position.lat_rad += deg_to_rad(0.6);  // 66.7 km north: a corrupted digit
    collect(gate.push(s), out);
  }
  ASSERT_EQ(out.t_ns.size(), 19u);
  for (std::size_t i = 0; i < out.t_ns.size(); ++i) {
    const std::int64_t k = static_cast<std::int64_t>(i < 10 ? i : i + 1);
    EXPECT_EQ(out.t_ns[i], k * k200Hz_ns);
    EXPECT_EQ(out.breaks[i], k == 11) << k;  // the solution after the refused one
  }
  EXPECT_EQ(gate.counters().held, 1u);
  EXPECT_EQ(gate.counters().position, 1u);
  EXPECT_EQ(gate.counters().dropped, 1u);
  EXPECT_EQ(gate.counters().confirmed, 0u);
  EXPECT_EQ(gate.counters().passed, 19u);
}

TEST(NavPlausibilityGate, EachTestCatchesItsOwnCorruption) {
  struct Case {
    const char* what;
    void (*corrupt)(NavSample&);
    Implausibility reason;
  };
  const Case cases[] = {
      {"speed 400 m/s", [](NavSample& s) { s.v_n_mps.y() = 400.0; }, Implausibility::kSpeed},
      // 50 m: beyond the 30 m margin plus 60 m/s^2 (5 ms)^2 / 2 = 0.75 mm.
      {"height +50 m", [](NavSample& s) { s.position.h_ell_m += 50.0; }, Implausibility::kPosition},
      // 10 m/s: beyond 3 m/s + 60 m/s^2 * 5 ms = 3.3 m/s.
      {"velocity +10 m/s down", [](NavSample& s) { s.v_n_mps.z() = 10.0; },
       Implausibility::kVelocity},
      // 1 deg: beyond 0.5 deg + 1000 deg/s^2 (5 ms)^2 / 2 = 0.5125 deg from the predicted turn.
      {"pitch 1 deg", [](NavSample& s) { s.attitude.pitch_rad = deg_to_rad(1.0); },
       Implausibility::kAttitude},
      {"heading flipped", [](NavSample& s) { s.attitude.heading_rad += kPi; },
       Implausibility::kAttitude},
  };
  for (const Case& c : cases) {
    auto gate = configured_gate();
    Released out;
    for (std::int64_t k = 0; k < 6; ++k) {
      NavSample s = straight(k);
      if (k == 3) c.corrupt(s);
      collect(gate.push(s), out);
    }
    EXPECT_EQ(out.t_ns.size(), 5u) << c.what;
    EXPECT_EQ(gate.counters().dropped, 1u) << c.what;
    const auto& n = gate.counters();
    const std::uint64_t by_reason[] = {0, n.speed, n.position, n.velocity, n.attitude};
    EXPECT_EQ(by_reason[static_cast<int>(c.reason)], 1u) << c.what;
  }
}

TEST(NavPlausibilityGate, JustInsideTheLimitsPassesAndJustOutsideIsHeld) {
  // Height steps of 29 m and 31 m against the 30 m margin (+0.75 mm of dynamics): the bound is
  // where the documentation says.
  for (const double step_m : {29.0, 31.0}) {
    auto gate = configured_gate();
    Released out;
    for (std::int64_t k = 0; k < 4; ++k) {
      NavSample s = straight(k);
      if (k >= 2) s.position.h_ell_m += step_m;  // a lasting step: confirmed when held
      collect(gate.push(s), out);
    }
    EXPECT_EQ(out.t_ns.size(), 4u);
    EXPECT_EQ(gate.counters().held, step_m < 30.0 ? 0u : 1u) << step_m;
    EXPECT_EQ(gate.counters().dropped, 0u);
  }
}

TEST(NavPlausibilityGate, AFastSteadyRollPassesBecauseTheTurnIsPredicted) {
  // 150 deg/s of roll (a multicopter's flip rate): 0.75 deg between epochs, beyond the 0.5 deg
  // margin, but the turn from the last two solutions predicts it to rounding. Then a 0.6 deg
  // step inside that motion is caught.
  for (const double step_deg : {0.0, 0.6}) {
    auto gate = configured_gate();
    Released out;
    for (std::int64_t k = 0; k < 40; ++k) {
      NavSample s = straight(k);
      s.attitude.roll_rad =
          deg_to_rad(150.0 * 0.005 * static_cast<double>(k) + (k == 20 ? step_deg : 0.0));
      collect(gate.push(s), out);
    }
    // (The second solution, before a rate is known, is held against max_rate_dps: 400 deg/s
    // * 5 ms + 0.5 deg = 2.5 deg, which 0.75 deg passes.)
    EXPECT_EQ(gate.counters().held, step_deg == 0.0 ? 0u : 1u) << step_deg;
    EXPECT_EQ(gate.counters().attitude, step_deg == 0.0 ? 0u : 1u) << step_deg;
    EXPECT_EQ(gate.counters().dropped, step_deg == 0.0 ? 0u : 1u) << step_deg;
    EXPECT_EQ(out.t_ns.size(), step_deg == 0.0 ? 40u : 39u);
  }
}

TEST(NavPlausibilityGate, AfterAGapThePositionBoundGrowsWithTheSquareOfTheTime) {
  // 10 s without solutions: max_accel dt^2 / 2 = 3 km (+30 m). A solution 1 km off the straight
  // line (an average 20 m/s^2 manoeuvre) is possible and passes; 4 km is not.
  for (const double off_m : {1000.0, 4000.0}) {
    auto gate = configured_gate();
    Released out;
    for (std::int64_t k = 0; k < 3; ++k) collect(gate.push(straight(k)), out);
    NavSample later = straight(2002);               // 10 s after straight(2)
    later.position.lat_rad += off_m / 6'367'381.0;  // metres north (meridian radius)
    collect(gate.push(later), out);
    EXPECT_EQ(gate.counters().held, off_m < 3000.0 ? 0u : 1u) << off_m;
  }
}

TEST(NavPlausibilityGate, ARealJumpOfTheTrackIsConfirmedAndMarked) {
  // An RTK re-fix moving the solution 80 m and staying there: held once, confirmed by the next
  // solution, released with the bracket before it marked; nothing dropped.
  auto gate = configured_gate();
  Released out;
  for (std::int64_t k = 0; k < 10; ++k) {
    NavSample s = straight(k);
    if (k >= 5) s.position.h_ell_m += 80.0;
    collect(gate.push(s), out);
  }
  ASSERT_EQ(out.t_ns.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(out.breaks[i], i == 5) << i;
  EXPECT_EQ(gate.counters().confirmed, 1u);
  EXPECT_EQ(gate.counters().dropped, 0u);
}

TEST(NavPlausibilityGate, AHeldSolutionAtTheEndIsDroppedByFlush) {
  auto gate = configured_gate();
  Released out;
  for (std::int64_t k = 0; k < 4; ++k) {
    NavSample s = straight(k);
    if (k == 3) s.position.h_ell_m += 1000.0;
    collect(gate.push(s), out);
  }
  EXPECT_TRUE(gate.holding());
  gate.flush();
  EXPECT_FALSE(gate.holding());
  EXPECT_EQ(out.t_ns.size(), 3u);
  EXPECT_EQ(gate.counters().dropped, 1u);
}

TEST(NavPlausibilityGate, TwoCorruptedInARowAreBothRefused) {
  auto gate = configured_gate();
  Released out;
  for (std::int64_t k = 0; k < 8; ++k) {
    NavSample s = straight(k);
    if (k == 3) s.position.h_ell_m += 500.0;
    if (k == 4) s.position.lat_rad -= deg_to_rad(0.1);
    collect(gate.push(s), out);
  }
  ASSERT_EQ(out.t_ns.size(), 6u);
  EXPECT_EQ(out.t_ns[3], 5 * k200Hz_ns);
  EXPECT_TRUE(out.breaks[3]);
  EXPECT_EQ(gate.counters().dropped, 2u);
}

TEST(NavPlausibilityGate, ACorruptedFirstSolutionIsReplacedByTheTrack) {
  // The first solution has no reference; once the second fails against it and the third
  // continues the second, the track is confirmed. The first stays released (it could not be
  // judged), and the bracket after it is marked.
  auto gate = configured_gate();
  Released out;
  for (std::int64_t k = 0; k < 5; ++k) {
    NavSample s = straight(k);
    if (k == 0) s.position.h_ell_m += 3000.0;
    collect(gate.push(s), out);
  }
  ASSERT_EQ(out.t_ns.size(), 5u);
  EXPECT_TRUE(out.breaks[1]);
  EXPECT_EQ(gate.counters().confirmed, 1u);
}

TEST(NavPlausibilityGate, OutOfOrderAndDuplicatesPassUnjudgedForTheHistory) {
  auto gate = configured_gate();
  Released out;
  collect(gate.push(straight(0)), out);
  collect(gate.push(straight(1)), out);
  NavSample dup = straight(1);
  dup.position.h_ell_m += 1e4;  // would fail, but it is the history's to refuse as a duplicate
  collect(gate.push(dup), out);
  EXPECT_EQ(out.t_ns.size(), 3u);
  EXPECT_EQ(gate.counters().held, 0u);
  collect(gate.push(straight(2)), out);
  EXPECT_EQ(gate.counters().held, 0u) << "the duplicate must not have become the reference";
}

TEST(NavPlausibilityGate, ASolutionBetweenTheReferenceAndAHeldOneIsJudgedToo) {
  // Solution 3 is held (1 km up); then one stamped between 2 and 3 arrives. It is judged against
  // 2 (not passed unjudged ahead of the held one): a good one passes, a corrupted one is refused.
  for (const double off_m : {0.0, 500.0}) {
    auto gate = configured_gate();
    Released out;
    for (std::int64_t k = 0; k < 3; ++k) collect(gate.push(straight(k)), out);
    NavSample held = straight(3);
    held.position.h_ell_m += 1000.0;
    collect(gate.push(held), out);
    NavSample between = straight(2);
    between.t_gps = between.t_gps + k200Hz_ns / 2;
    between.position.h_ell_m += off_m;
    collect(gate.push(between), out);
    EXPECT_EQ(out.t_ns.size(), off_m == 0.0 ? 4u : 3u) << off_m;
    EXPECT_EQ(gate.counters().dropped, off_m == 0.0 ? 0u : 1u) << off_m;
    EXPECT_TRUE(gate.holding());
  }
}

TEST(NavPlausibilityGate, NonFiniteSolutionsNeverBecomeTheReference) {
  auto gate = configured_gate();
  Released out;
  collect(gate.push(straight(0)), out);
  NavSample bad = straight(1);
  bad.v_n_mps.x() = std::nan("");
  collect(gate.push(bad), out);
  collect(gate.push(straight(2)), out);
  // Passed on for the history to refuse and count as invalid; straight(2) is judged against
  // straight(0) and passes.
  ASSERT_EQ(out.t_ns.size(), 3u);
  EXPECT_FALSE(out.breaks[2]);
  EXPECT_EQ(gate.counters().held, 0u);
}

TEST(NavPlausibilityGate, ASimulatedFlightWithTurnsPassesUntouched) {
  // Two strips and a 500 m turn at 70 m/s (1.0 g, 8 deg/s), 200 Hz and, sampled down, 1 Hz: no
  // solution is held. At 1 Hz the turn moves the aircraft 70 m and turns it 8 deg between
  // solutions, which the trapezoid prediction follows to 0.5 m.
  for (const DurationNs period_ns : {k200Hz_ns, kNsPerSecond}) {
    sim::FlightPlan plan;  // two strips of 2 km and the turn between them
    plan.strips = 2;
    plan.strip_length_m = 2000.0;
    plan.start = GpsTime::from_ns(2300 * kNsPerWeek + 200 * kNsPerSecond);
    const sim::Flight flight(plan);
    auto gate = configured_gate();
    std::uint64_t released = 0;
    const auto n = static_cast<std::int64_t>(flight.duration_s() / to_seconds(period_ns));
    for (std::int64_t k = 0; k < n; ++k) {
      released += gate.push(flight.nav_sample(plan.start + k * period_ns)).count;
    }
    EXPECT_EQ(gate.counters().held, 0u) << period_ns;
    EXPECT_EQ(released, static_cast<std::uint64_t>(n));
  }
}

TEST(NavPlausibilityGate, DisabledPassesEverything) {
  PlausibilityLimits limits;
  limits.enabled = false;
  auto gate = configured_gate(limits);
  Released out;
  for (std::int64_t k = 0; k < 4; ++k) {
    NavSample s = straight(k);
    if (k == 2) s.position.h_ell_m += 1e5;
    collect(gate.push(s), out);
  }
  EXPECT_EQ(out.t_ns.size(), 4u);
  EXPECT_EQ(gate.counters().held, 0u);
}

TEST(NavPlausibilityGate, RefusesLimitsOutOfRange) {
  NavPlausibilityGate gate;
  PlausibilityLimits limits;
  limits.max_accel_mps2 = 0.0;
  EXPECT_STREQ(gate.configure(limits).field, "plausibility.max_accel_mps2");
  limits = {};
  limits.position_margin_m = std::nan("");
  EXPECT_STREQ(gate.configure(limits).field, "plausibility.position_margin_m");
  limits = {};
  limits.max_speed_mps = 5000.0;
  EXPECT_STREQ(gate.configure(limits).field, "plausibility.max_speed_mps");
}

}  // namespace
}  // namespace georef::core
