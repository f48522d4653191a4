// georefd under faults, the real binary through the pty: the cable pulled and put back, a gap
// in the navigation, garbage on the line, a burst of pulses beyond the event queue, and the PPS
// lost. The daemon keeps running, every exposure still gets exactly one EO record, every affected
// record is flagged, and its counters agree with what the player injected.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "daemon/georefd_harness.hpp"

namespace georef::test {
namespace {

// The EO row whose pulse time is within 1 ms of `t_s` (seconds of week), or -1.
long row_at_pulse(const Table& eo, double t_s) {
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    if (!eo.at(r, "pulse_time_s").empty() && std::abs(eo.number(r, "pulse_time_s") - t_s) < 1e-3) {
      return static_cast<long>(r);
    }
  }
  return -1;
}

TEST(GeorefdFaults, UnplugGapGarbageBurstAndLostPps) {
  DaemonSetup setup;
  setup.dir = fresh_dir("faults");
  setup.status_interval_s = 100.0;
  ASSERT_TRUE(simulate(setup.dir, 60.0)) << slurp(setup.dir + "/simstream.log");
  setup.write_config();

  Process daemon;
  ASSERT_TRUE(
      daemon.start({setup.binary, "--config", setup.config_path()}, setup.dir + "/georefd.log"));
  // Fault times are seconds after the recording's first event (the flight's start, to ~1 ms).
  const int burst = 150;
  Process player;
  ASSERT_TRUE(player.start({kPlayer,
                            setup.dir + "/sim/flight.grec",
                            "--pty",
                            setup.pty(),
                            "--edges",
                            setup.edges(),
                            "--start-delay-ms",
                            "300",
                            "--report",
                            setup.dir + "/play.json",
                            "--max-block-ms",
                            "10000",
                            "--unplug-at",
                            "12",
                            "--unplug-for",
                            "2",  // pulse 7 (13.0 s) has no navigation
                            "--garbage-at",
                            "20",
                            "--garbage-bytes",
                            "5000",  // between frames
                            "--burst-at",
                            "26.3",
                            "--burst-count",
                            std::to_string(burst),
                            "--burst-spacing-ms",
                            "0.02",
                            "--gap-at",
                            "32.9",
                            "--gap-for",
                            "0.3",  // pulse 17 (33.0 s) is in the gap
                            "--drop-pps-after",
                            "40.5"},  // last PPS at 40 s: holdover from 43 s
                           setup.dir + "/play.log"));
  ASSERT_TRUE(player.wait_for(200.0));
  ASSERT_EQ(player.exit_code(), 0) << slurp(setup.dir + "/play.log");
  usleep(300'000);
  ASSERT_TRUE(daemon.signal(SIGUSR1));  // a status line on request
  usleep(200'000);
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  EXPECT_EQ(daemon.exit_code(), 0);
  const std::string log = slurp(setup.dir + "/georefd.log");
  const nlohmann::json report = nlohmann::json::parse(slurp(setup.dir + "/play.json"));

  const Table eo = Table::read(setup.eo_path());
  const Table truth = Table::read(setup.dir + "/sim/truth.csv");
  ASSERT_EQ(truth.rows.size(), 30u);
  EXPECT_EQ(eo.rows.size(), truth.rows.size() + burst) << "one EO per edge, faults or not";

  const double t_start = truth.number(0, "pulse_time_s") - 1.000123457;  // the span's start
  for (std::size_t t = 0; t < truth.rows.size(); ++t) {
    const double pulse = truth.number(t, "pulse_time_s");
    const double at = pulse - t_start;
    const long r = row_at_pulse(eo, pulse);
    ASSERT_GE(r, 0) << "exposure at " << at << " s has no EO record";
    const std::string& flags = eo.at(static_cast<std::size_t>(r), "flags");
    SCOPED_TRACE("exposure at " + std::to_string(at) + " s, flags " + flags);
    if ((at > 12 && at < 14.5) || (at > 32.9 && at < 33.3)) {
      EXPECT_TRUE(flags.find("gap") != std::string::npos ||
                  flags.find("no-pose") != std::string::npos);
    } else if (at > 43.0) {
      EXPECT_NE(flags.find("clock-holdover"), std::string::npos);
    } else if (at > 17) {  // locked by then (16 PPS pairs), no fault around it
      EXPECT_EQ(flags, "");
    }
  }
  // The burst: 150 edges in 3 ms cannot all wait in the 64-event queue; the policy resolves the
  // oldest early, each one flagged queue-overflow, and the daemon's drop counter says as many.
  const std::size_t overflows = count_flag(eo, "queue-overflow");
  EXPECT_GE(overflows, static_cast<std::size_t>(burst - 64));
  EXPECT_EQ(status_number(log, "no pose"), static_cast<long>(count_flag(eo, "no-pose")));
  const std::size_t queue_at = log.rfind("drops: queue ");
  ASSERT_NE(queue_at, std::string::npos);
  EXPECT_EQ(std::stoul(log.substr(queue_at + 13)), overflows);

  // The injected faults in the daemon's counters.
  EXPECT_GE(status_number(log, "reopens"), 1) << "the pty was reopened after the unplug";
  EXPECT_GE(status_number(log, "bytes skipped"), 5000) << "the garbage was skipped";
  EXPECT_EQ(report["injected"]["garbage"]["bytes"].get<long>(), 5000);
  // Every byte the player got into the pty reached the decoders (the player counts what a
  // hang-up discarded unread).
  const long delivered = report["bytes_written"].get<long>() -
                         report["bytes_unread_at_end"].get<long>() -
                         report["injected"]["unplug"]["bytes_unread_at_unplug"].get<long>();
  const std::size_t port_at = log.rfind("; port ");
  ASSERT_NE(port_at, std::string::npos);
  const std::size_t comma = log.find(", ", port_at);
  EXPECT_EQ(std::stol(log.substr(comma + 2)), delivered) << log.substr(port_at, 80);
  const long pps_sent = report["edges_written"].get<long>() - 30 - burst;
  const nlohmann::json plan = nlohmann::json::parse(slurp(setup.dir + "/sim/plan.json"));
  EXPECT_EQ(report["injected"]["drop_pps"]["edges_dropped"].get<long>(),
            plan["pps_edges"].get<long>() - pps_sent);
  EXPECT_EQ(status_number(log, "PPS"), pps_sent);
  EXPECT_NE(log.find("clock holdover"), std::string::npos) << "the status says the PPS is gone";
  EXPECT_GE(std::count(log.begin(), log.end(), '\n'), 3) << log;  // start, SIGUSR1, stop
}

}  // namespace
}  // namespace georef::test

namespace georef::test {
namespace {

// A flight across the end of a GPS week (604800 s): the NovAtel headers and marks carry week and
// milliseconds of week, the EO log week and seconds of week; nothing may jump by a week.
TEST(GeorefdFaults, FlightAcrossAGpsWeekRollover) {
  DaemonSetup setup;
  setup.dir = fresh_dir("week_rollover");
  setup.camera_source = "marks";
  setup.pps_source = "none";
  ASSERT_TRUE(simulate(setup.dir, 30.0, {"--start-week", "2238", "--start-tow-s", "604785"}))
      << slurp(setup.dir + "/simstream.log");
  setup.write_config();
  Process daemon;
  ASSERT_TRUE(
      daemon.start({setup.binary, "--config", setup.config_path()}, setup.dir + "/georefd.log"));
  ASSERT_EQ(run({kPlayer, setup.dir + "/sim/flight.grec", "--pty", setup.pty(), "--speed", "4",
                 "--start-delay-ms", "300", "--max-block-ms", "10000"},
                setup.dir + "/play.log"),
            0);
  usleep(300'000);
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  const Table eo = Table::read(setup.eo_path());
  const Table truth = Table::read(setup.dir + "/sim/truth.csv");
  ASSERT_EQ(truth.rows.size(), 15u);
  EXPECT_EQ(eo.rows.size(), truth.rows.size());
  std::size_t before = 0, after = 0;
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    const long week = std::stol(eo.at(r, "gps_week"));
    EXPECT_TRUE(week == 2238 || week == 2239) << week;
    (week == 2238 ? before : after) += 1;
    EXPECT_EQ(eo.at(r, "gps_week"), truth.at(r, "mid_gps_week"));
    EXPECT_EQ(eo.at(r, "flags"), "") << "row " << r;
  }
  EXPECT_GE(before, 5u);
  EXPECT_GE(after, 5u);
  const TruthComparison c = compare_with_truth(eo, truth);
  EXPECT_EQ(c.compared, truth.rows.size());
  EXPECT_LT(c.worst_position_m, 1e-3);
  EXPECT_LT(c.worst_attitude_mgon, 0.1);
  EXPECT_LT(c.worst_mid_time_ns, 1.0) << "marks: exact times";
}

}  // namespace
}  // namespace georef::test
