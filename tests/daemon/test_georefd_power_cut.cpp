// Power cut: georefd is killed with SIGKILL at 100 random moments while a flight plays into its
// port (a new daemon is started after each kill, as systemd would). Every recording opens; it
// lost at most the flush interval before the kill; and its replay reproduces the EO log that the
// killed daemon had written, line for line, up to the last events of that lost interval.
#include <gtest/gtest.h>

#include <time.h>

#include <cstdlib>
#include <random>

#include "daemon/georefd_harness.hpp"
#include "georef/firmware/recording_reader.hpp"

namespace georef::test {
namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  for (std::size_t nl = text.find('\n'); nl != std::string::npos; nl = text.find('\n', begin)) {
    out.push_back(text.substr(begin, nl - begin));
    begin = nl + 1;
  }
  return out;
}

TEST(GeorefdPowerCut, HundredKillsEachRecordingReopensAndReplaysTheWrittenLog) {
  const int kills =
      std::getenv("GEOREF_POWER_CUTS") ? std::atoi(std::getenv("GEOREF_POWER_CUTS")) : 100;
  const double speed = 5.0;
  const double flush_ms = 100.0;
  DaemonSetup base;
  base.dir = fresh_dir("power_cut");
  base.camera_source = "marks";  // in-stream times: faster than real time is fine
  base.pps_source = "none";
  base.flush_interval_ms = flush_ms;
  // Enough flight for the kills (0.25-1.25 s each) at `speed`, with 5 exposures per second.
  const double flight_s = std::max(20.0, kills * 0.85 * speed + 10.0);
  ASSERT_TRUE(simulate(base.dir, flight_s, {"--pulse-interval-s", "0.2"}))
      << slurp(base.dir + "/simstream.log");

  Process player;
  ASSERT_TRUE(
      player.start({kPlayer, base.dir + "/sim/flight.grec", "--pty", base.pty(), "--speed",
                    std::to_string(speed), "--start-delay-ms", "200", "--max-block-ms", "50"},
                   base.dir + "/play.log"));
  std::mt19937_64 rng(20261213);
  std::uniform_int_distribution<int> life_ms(250, 1250);
  struct Life {
    std::string dir;
    std::int64_t t_kill_ns = 0;
  };
  std::vector<Life> lives;
  for (int i = 0; i < kills; ++i) {
    DaemonSetup s = base;
    s.dir = base.dir + "/run" + std::to_string(i);
    std::filesystem::create_directories(s.dir + "/rec");
    s.write_config();
    // The pty is the player's: the daemon's config points at it.
    {
      std::string text = slurp(s.config_path());
      const std::string from = "path = \"" + s.pty() + "\"";
      text.replace(text.find(from), from.size(), "path = \"" + base.pty() + "\"");
      std::ofstream(s.config_path()) << text;
    }
    Process daemon;
    ASSERT_TRUE(
        daemon.start({kGeorefd, "--config", s.config_path(), "-q"}, s.dir + "/georefd.log"));
    // A life counts from the recording's creation (the daemon's start-up done: on a loaded
    // machine that alone took more than the shortest life), so that at least 250 ms pass, more
    // than the 100 ms flush interval and the 150 ms of scheduling margin below, before the kill.
    const std::int64_t give_up_ns = mono_ns() + 20 * 1'000'000'000LL;
    const auto recording_started = [&] {
      for (const auto& e : std::filesystem::directory_iterator(s.dir + "/rec")) {
        if (e.is_regular_file() && e.file_size() > 0) return true;
      }
      return false;
    };
    while (!recording_started() && mono_ns() < give_up_ns) usleep(2'000);
    ASSERT_TRUE(recording_started()) << slurp(s.dir + "/georefd.log");
    usleep(static_cast<useconds_t>(life_ms(rng)) * 1000);
    lives.push_back({s.dir, mono_ns()});
    ASSERT_TRUE(daemon.signal(SIGKILL));
    ASSERT_TRUE(daemon.wait_for(10.0));
    EXPECT_EQ(daemon.exit_code(), 128 + SIGKILL);
  }
  player.signal(SIGTERM);
  player.wait_for(10.0);

  std::size_t live_lines = 0, matched_lines = 0, torn_tails = 0;
  double worst_loss_ms = 0.0;
  for (const Life& life : lives) {
    SCOPED_TRACE(life.dir);
    std::string recording;
    for (const auto& e : std::filesystem::directory_iterator(life.dir + "/rec"))
      recording = e.path();
    ASSERT_FALSE(recording.empty());
    firmware::rec::RecordingReader reader;
    std::string error;
    ASSERT_TRUE(reader.open(recording, &error)) << error;
    firmware::rec::Record record;
    std::int64_t last_ns = 0;
    while (reader.next(record)) last_ns = record.t_mono_ns;
    const auto& report = reader.report();
    EXPECT_TRUE(report.header_valid);
    EXPECT_EQ(report.damaged_regions, 0u) << "only the tail may be torn";
    torn_tails += report.tail_torn ? 1 : 0;
    ASSERT_GT(report.records, 0u) << "the configuration is on disk after the first flush";
    // Lost: what came after the last record on disk. The daemon writes a chunk once the flush
    // interval has passed, at its next loop turn (<= 5 ms later at 200 Hz input); 150 ms of
    // margin for a loaded machine's scheduling.
    const double loss_ms = 1e-6 * static_cast<double>(life.t_kill_ns - last_ns);
    worst_loss_ms = std::max(worst_loss_ms, loss_ms);
    EXPECT_LT(loss_ms, flush_ms + 150.0);

    const std::string replayed = life.dir + "/replayed.csv";
    const auto live = lines_of(slurp(life.dir + "/eo.csv"));
    // Exit 3: the replay produced no EO record (a short life on a loaded machine); then the live
    // log may hold only records of the lost interval.
    const int code = run({kGeoref, "replay", recording, "-o", replayed}, life.dir + "/replay.log");
    ASSERT_TRUE(code == 0 || code == 3) << slurp(life.dir + "/replay.log");
    // On exit 3 the replay writes nothing (it never replaces an output with a header-only file):
    // its log is then the header alone, which the live log starts with too.
    const auto again =
        code == 3 ? std::vector<std::string>(live.begin(), live.begin() + (live.empty() ? 0 : 1))
                  : lines_of(slurp(replayed));
    std::size_t common = 0;
    while (common < live.size() && common < again.size() && live[common] == again[common]) ++common;
    // Beyond the common part, the live log may hold the records of the lost interval (at 25
    // exposures per second of wall time, <= 0.25 s: 7 records), and the replay the events that
    // were still waiting when its data ended, resolved at its end: flagged forced, or bracketed
    // by the data's last epoch. The assembler emits an epoch when the next one begins, or at the
    // end of the data; so when the kill came after that epoch's bytes and before the next
    // epoch's, the replay has one exposure that the live daemon had not written yet.
    EXPECT_GE(common + 7, live.size()) << "live " << live.size() << ", replay " << again.size();
    const long long last_live_event =
        live.size() > 1 ? std::atoll(live.back().c_str()) : -1;  // -1: no record
    std::size_t bracketed_at_end = 0;
    for (std::size_t i = common; i < again.size(); ++i) {
      if (again[i].find("forced") != std::string::npos) continue;
      ++bracketed_at_end;
      EXPECT_GT(std::atoll(again[i].c_str()), last_live_event) << again[i];
    }
    EXPECT_LE(bracketed_at_end, 1u) << "replay records beyond the live log, not forced";
    live_lines += live.empty() ? 0 : live.size() - 1;  // without the header
    matched_lines += common > 0 ? common - 1 : 0;
  }
  std::printf(
      "%zu power cuts: worst loss %.1f ms (flush interval %.0f ms), %zu torn tails, "
      "%zu of %zu live EO lines reproduced by the replays\n",
      lives.size(), worst_loss_ms, flush_ms, torn_tails, matched_lines, live_lines);
  EXPECT_GT(matched_lines, live_lines * 9 / 10);
}

}  // namespace
}  // namespace georef::test
