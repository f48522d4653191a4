// The real georefd binary end to end: simulator -> stream player -> pty (and edge FIFO) ->
// georefd -> EO log, compared with the simulator's truth; its recording replayed by
// `georef replay` gives the same EO log byte for byte.
//
// Tolerances: the navigation is noise-free, so the EO differs from the truth only by the wire
// resolution of the INSPVAX fields (1e-9 deg lat/lon ~ 0.1 mm, 1 mm height, 1e-9 deg attitude)
// and, for host edges, by the clock model's mapping error (+-1 us edge jitter -> < 1 us after
// lock, 0.07 mm at 70 m/s). The bounds, 1 mm and 0.1 mgon, hold with margin.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <functional>

#include "daemon/georefd_harness.hpp"

namespace georef::test {
namespace {

struct DaemonRun {
  std::string daemon_log;
  int daemon_exit = -1;
  int player_exit = -1;
};

// Starts georefd, plays the simulated recording into it, stops it with SIGTERM.
DaemonRun run_daemon(const DaemonSetup& setup, const std::vector<std::string>& player_options,
                     const std::function<void()>& while_running = {}) {
  DaemonRun out;
  setup.write_config();
  Process daemon;
  EXPECT_TRUE(
      daemon.start({setup.binary, "--config", setup.config_path()}, setup.dir + "/georefd.log"));
  std::vector<std::string> args = {kPlayer,
                                   setup.dir + "/sim/flight.grec",
                                   "--pty",
                                   setup.pty(),
                                   "--edges",
                                   setup.edges(),
                                   "--start-delay-ms",
                                   "300",
                                   "--report",
                                   setup.dir + "/play.json"};
  args.insert(args.end(), player_options.begin(), player_options.end());
  Process player;
  EXPECT_TRUE(player.start(args, setup.dir + "/play.log"));
  if (while_running) while_running();
  EXPECT_TRUE(player.wait_for(300.0)) << "player did not finish";
  out.player_exit = player.exit_code();
  usleep(300'000);  // the daemon's timer resolves the last events (max_wait 2 s is not needed:
                    // the drain at SIGTERM resolves whatever still waits)
  daemon.signal(SIGTERM);
  EXPECT_TRUE(daemon.wait_for(30.0)) << "georefd did not stop on SIGTERM";
  out.daemon_exit = daemon.exit_code();
  out.daemon_log = slurp(setup.dir + "/georefd.log");
  return out;
}

TEST(GeorefdEndToEnd, HostEdgesThroughThePtyMatchTheTruthAndReplayIsIdentical) {
  DaemonSetup setup;
  setup.dir = fresh_dir("host_edges");
  // The allocation-counting build, with status lines every 5 s: the steady state allocates
  // nothing (checked on the last status line while the port was still open).
  setup.binary = kGeorefdAllocCount;
  setup.status_interval_s = 5.0;
  ASSERT_TRUE(simulate(setup.dir, 40.0)) << slurp(setup.dir + "/simstream.log");
  const DaemonRun result = run_daemon(setup, {});
  ASSERT_EQ(result.daemon_exit, 0) << result.daemon_log;
  ASSERT_EQ(result.player_exit, 0) << slurp(setup.dir + "/play.log");

  const Table eo = Table::read(setup.eo_path());
  const Table truth = Table::read(setup.dir + "/sim/truth.csv");
  ASSERT_EQ(truth.rows.size(), 20u);
  EXPECT_EQ(eo.rows.size(), truth.rows.size()) << "every exposure, exactly once";
  const TruthComparison c = compare_with_truth(eo, truth);
  EXPECT_EQ(c.missing, 0u);
  EXPECT_EQ(c.without_pose, 0u);
  EXPECT_EQ(c.compared, truth.rows.size());
  EXPECT_LT(c.worst_position_m, 1e-3);
  EXPECT_LT(c.worst_attitude_mgon, 0.1);
  EXPECT_LT(c.worst_mid_time_ns, 5'000.0);  // a coarse clock (before lock) is within a few us
  // Flags: before the clock model locks (16 PPS pairs) edges are flagged clock-coarse, after it
  // nothing is flagged.
  std::size_t coarse = 0, clean = 0;
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    const std::string& flags = eo.at(r, "flags");
    const std::string& clock = eo.at(r, "clock_status");
    if (clock == "coarse") {
      EXPECT_EQ(flags, "clock-coarse");
      ++coarse;
    } else {
      EXPECT_EQ(clock, "locked");
      EXPECT_EQ(flags, "");
      ++clean;
    }
  }
  EXPECT_GE(coarse, 6u);  // pulses in the first ~16 s
  EXPECT_GE(clean, 10u);
  {
    std::size_t last_open = std::string::npos;
    for (std::size_t at = result.daemon_log.find("georefd: up "); at != std::string::npos;
         at = result.daemon_log.find("georefd: up ", at + 1)) {
      if (result.daemon_log.compare(result.daemon_log.find(';', at), 12, "; port open,") == 0) {
        last_open = at;
      }
    }
    ASSERT_NE(last_open, std::string::npos) << result.daemon_log;
    const std::string line =
        result.daemon_log.substr(last_open, result.daemon_log.find('\n', last_open) - last_open);
    EXPECT_NE(line.find("allocations since start-up 0"), std::string::npos) << line;
    EXPECT_GE(std::stod(line.substr(12)), 30.0) << "a status line late in the flight: " << line;
  }
  RecordProperty("worst_position_mm", std::to_string(c.worst_position_m * 1e3));
  RecordProperty("worst_attitude_mgon", std::to_string(c.worst_attitude_mgon));
  std::printf("host edges: %zu exposures, worst %.4f mm, %.5f mgon, mid time %.0f ns\n", c.compared,
              c.worst_position_m * 1e3, c.worst_attitude_mgon, c.worst_mid_time_ns);

  // What the daemon recorded, replayed: the same EO log, byte for byte.
  const std::string recording = setup.recording();
  ASSERT_FALSE(recording.empty());
  const std::string replayed = setup.dir + "/replayed.csv";
  ASSERT_EQ(run({kGeoref, "replay", recording, "-o", replayed}, setup.dir + "/replay.log"), 0)
      << slurp(setup.dir + "/replay.log");
  EXPECT_EQ(slurp(replayed), slurp(setup.eo_path()));
  const std::string again = setup.dir + "/replayed-again.csv";
  ASSERT_EQ(run({kGeoref, "replay", recording, "-o", again}, setup.dir + "/replay.log"), 0);
  EXPECT_EQ(slurp(again), slurp(replayed));
}

TEST(GeorefdEndToEnd, ApplanixMarksFasterThanRealTimeAsJsonLinesWithALiveFeed) {
  DaemonSetup setup;
  setup.dir = fresh_dir("applanix_marks");
  setup.protocol = "applanix";
  setup.camera_source = "marks";
  setup.pps_source = "none";
  setup.format = "jsonl";
  setup.feed = true;
  ASSERT_TRUE(simulate(setup.dir, 40.0, {"--protocol", "applanix"}));
  std::string feed_text;
  const DaemonRun result = run_daemon(setup, {"--speed", "4"}, [&] {
    // A live-feed client, connected while the flight plays: it sees every record.
    int fd = -1;
    for (int i = 0; i < 200 && fd < 0; ++i) {
      fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
      sockaddr_un addr{};
      addr.sun_family = AF_UNIX;
      std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", setup.socket().c_str());
      if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        ::close(fd);
        fd = -1;
        usleep(10'000);
      }
    }
    ASSERT_GE(fd, 0) << "no live feed at " << setup.socket();
    char buf[8192];
    timeval tv{12, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) break;
      feed_text.append(buf, static_cast<std::size_t>(n));
      if (std::count(feed_text.begin(), feed_text.end(), '\n') >= 20) break;
    }
    ::close(fd);
  });
  ASSERT_EQ(result.daemon_exit, 0) << result.daemon_log;
  const std::string log = slurp(setup.eo_path());
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 20);
  EXPECT_EQ(feed_text, log) << "the live feed carries the EO log's lines";
  EXPECT_NE(log.find("\"source\":\"mark1\""), std::string::npos) << log.substr(0, 400);
  // The recording replays to the same JSON lines.
  const std::string replayed = setup.dir + "/replayed.jsonl";
  ASSERT_EQ(run({kGeoref, "replay", setup.recording(), "-o", replayed}, setup.dir + "/replay.log"),
            0)
      << slurp(setup.dir + "/replay.log");
  EXPECT_EQ(slurp(replayed), log);
}

}  // namespace
}  // namespace georef::test
