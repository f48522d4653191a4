// Batched serial reads ([receiver] read_batch_ms, docs/georefd.md): the same flight played into
// the real georefd twice, once with prompt reads (read_batch_ms = 0) and once batched (100 ms).
// Batched, the daemon reads the port a few times per second instead of at every message, and
// yet: every exposure gets the same EO record as with prompt reads (all columns but the host
// time, which differs by the runs' start), the recording replays to the batched run's EO log byte
// for byte, and each EO appears in the EO log as soon after its camera edge as with prompt reads
// (a camera edge switches to prompt reads until its EO is written; if it did not, the EO would
// wait for the next batch: 50 ms later on average).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <thread>

#include <nlohmann/json.hpp>

#include "daemon/georefd_harness.hpp"

namespace georef::test {
namespace {

struct BatchRun {
  std::string daemon_log;
  std::vector<std::string> lines;      // the EO log's data lines (header dropped)
  std::vector<std::int64_t> appeared;  // CLOCK_MONOTONIC when each line was in the file
  std::vector<double> delay_ms;        // appeared - the event's t_mono_ns (its camera edge)
};

// The number before `key` in the daemon's last status line (0 if absent).
long last_status(const std::string& log, const std::string& key) {
  return std::max(0L, status_number(log, key));
}

// Plays the flight into georefd while a watcher stamps every EO line as it appears in the log.
BatchRun play(const DaemonSetup& setup, const std::string& flight,
              const std::vector<std::string>& player_extra = {}) {
  BatchRun out;
  setup.write_config();
  Process daemon;
  EXPECT_TRUE(daemon.start({setup.binary, "--config", setup.config_path(), "--quiet"},
                           setup.dir + "/georefd.log"));
  std::atomic<bool> done{false};
  std::string text;
  std::thread watcher([&] {
    int fd = -1;
    char buf[65536];
    while (!done.load()) {
      if (fd < 0) fd = ::open(setup.eo_path().c_str(), O_RDONLY | O_CLOEXEC);
      if (fd >= 0) {
        for (;;) {
          const ssize_t n = ::read(fd, buf, sizeof buf);
          if (n <= 0) break;
          const std::int64_t now = mono_ns();
          for (ssize_t i = 0; i < n; ++i) {
            if (buf[i] == '\n') out.appeared.push_back(now);
          }
          text.append(buf, static_cast<std::size_t>(n));
        }
      }
      usleep(250);  // the stamp is late by this at most (plus scheduling)
    }
    if (fd >= 0) ::close(fd);
  });
  Process player;
  std::vector<std::string> player_args = {
      kPlayer, flight, "--pty", setup.pty(), "--edges", setup.edges(), "--start-delay-ms", "300"};
  player_args.insert(player_args.end(), player_extra.begin(), player_extra.end());
  EXPECT_TRUE(player.start(player_args, setup.dir + "/play.log"));
  EXPECT_TRUE(player.wait_for(120.0));
  EXPECT_EQ(player.exit_code(), 0) << slurp(setup.dir + "/play.log");
  usleep(300'000);
  daemon.signal(SIGTERM);
  EXPECT_TRUE(daemon.wait_for(30.0));
  EXPECT_EQ(daemon.exit_code(), 0);
  done = true;
  watcher.join();
  out.daemon_log = slurp(setup.dir + "/georefd.log");
  // The header is the first line.
  std::size_t begin = text.find('\n') + 1;
  out.appeared.erase(out.appeared.begin());
  const Table eo = Table::read(setup.eo_path());
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    const std::size_t end = text.find('\n', begin);
    out.lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
    const double t_edge = eo.number(r, "t_mono_ns");
    if (r < out.appeared.size()) {
      out.delay_ms.push_back(1e-6 * (static_cast<double>(out.appeared[r]) - t_edge));
    }
  }
  return out;
}

// The line without its t_mono_ns column (the host time: the runs started at different times).
std::string without_host_time(const std::string& line, std::size_t column) {
  std::string out;
  std::size_t begin = 0;
  for (std::size_t i = 0;; ++i) {
    const std::size_t comma = line.find(',', begin);
    if (i != column) out += line.substr(begin, comma - begin) + ",";
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return out;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

TEST(GeorefdBatching, BatchedReadsGiveThePromptEoAsPromptlyWithFewerReads) {
  const std::string dir = fresh_dir("batching");
  // 24 s with an exposure every 0.5 s: ~46 events, each a prompt window in the batched run.
  ASSERT_TRUE(simulate(dir, 24.0, {"--pulse-interval-s", "0.5"})) << slurp(dir + "/simstream.log");
  const std::string flight = dir + "/sim/flight.grec";

  DaemonSetup prompt;
  prompt.dir = dir + "/prompt";
  std::filesystem::create_directories(prompt.dir + "/rec");
  prompt.receiver_extra = "read_batch_ms = 0\n";
  const BatchRun a = play(prompt, flight);

  DaemonSetup batched = prompt;
  batched.dir = dir + "/batched";
  std::filesystem::create_directories(batched.dir + "/rec");
  batched.receiver_extra = "read_batch_ms = 100\n";
  const BatchRun b = play(batched, flight);

  // Every exposure, the same EO.
  const Table truth = Table::read(dir + "/sim/truth.csv");
  ASSERT_GE(truth.rows.size(), 40u);
  const long events = static_cast<long>(truth.rows.size());
  ASSERT_EQ(a.lines.size(), truth.rows.size()) << a.daemon_log;
  ASSERT_EQ(b.lines.size(), truth.rows.size()) << b.daemon_log;
  const Table header = Table::read(prompt.eo_path());
  const std::size_t t_mono = header.column("t_mono_ns");
  for (std::size_t i = 0; i < a.lines.size(); ++i) {
    EXPECT_EQ(without_host_time(b.lines[i], t_mono), without_host_time(a.lines[i], t_mono))
        << "EO " << i;
  }
  const TruthComparison c = compare_with_truth(Table::read(batched.eo_path()), truth);
  EXPECT_EQ(c.compared, truth.rows.size());
  EXPECT_LT(c.worst_position_m, 1e-3);

  // The batched recording replays to the batched EO log, byte for byte.
  const std::string replayed = batched.dir + "/replayed.csv";
  ASSERT_EQ(
      run({kGeoref, "replay", batched.recording(), "-o", replayed}, batched.dir + "/replay.log"), 0)
      << slurp(batched.dir + "/replay.log");
  EXPECT_EQ(slurp(replayed), slurp(batched.eo_path()));

  // Batched: far fewer reads of the port, most of them on the batch timer, an edge drain and a
  // prompt window per exposure (no window when the edge's line came so late that the drain at the
  // edge already held the bracket: the player may be late on a loaded machine). Prompt: no
  // batching at all.
  const long reads_a = last_status(a.daemon_log, "reads");
  const long reads_b = last_status(b.daemon_log, "reads");
  EXPECT_EQ(last_status(a.daemon_log, "timed drains"), 0) << a.daemon_log;
  EXPECT_GE(last_status(b.daemon_log, "timed drains"), 24 * 10 / 2) << b.daemon_log;
  EXPECT_GE(last_status(b.daemon_log, "edge drains"), events - 2) << b.daemon_log;
  EXPECT_GE(last_status(b.daemon_log, "prompt windows"), events - 3) << b.daemon_log;
  EXPECT_GT(reads_a, 24 * 200 / 2) << a.daemon_log;  // ~one read per message
  EXPECT_LT(reads_b * 2, reads_a) << b.daemon_log;

  // Latency: how long after its camera edge each EO was in the file. The bracketing solution
  // comes ~25 ms after the edge (mid-exposure 3.5 ms, the next 5 ms epoch, 20 ms receiver
  // latency, transmission); an EO that waited for the next 100 ms batch would come 50 ms later
  // on average. The batched run must be as prompt as the prompt one, to scheduling noise.
  ASSERT_EQ(a.delay_ms.size(), a.lines.size());
  ASSERT_EQ(b.delay_ms.size(), b.lines.size());
  const double a50 = quantile(a.delay_ms, 0.5), b50 = quantile(b.delay_ms, 0.5);
  const double a90 = quantile(a.delay_ms, 0.9), b90 = quantile(b.delay_ms, 0.9);
  std::printf(
      "EO after the camera edge: prompt p50 %.2f ms p90 %.2f ms; batched p50 %.2f ms "
      "p90 %.2f ms; reads %ld vs %ld\n",
      a50, a90, b50, b90, reads_a, reads_b);
  EXPECT_LT(b50, a50 + 5.0);
  EXPECT_LT(b90, a90 + 15.0);
  EXPECT_LT(b50, 45.0);
  // The daemon's own measure (read of the bracket's bytes -> EO written) stays sub-millisecond
  // in both (bounded loosely: the machine may be loaded).
  const std::size_t at = b.daemon_log.rfind("latency p50 ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t p99 = b.daemon_log.find("p99 ", at);
  EXPECT_LT(std::stod(b.daemon_log.substr(p99 + 4)), 5000.0) << b.daemon_log.substr(at, 60);
}

// A stream faster than a tty's 4 KiB line buffer per batch (docs/georefd.md, "More than 4 KiB in
// a batch"): INSPVAX at 500 Hz on a 921600 baud line, 79 kB/s, 7.9 kB per 100 ms batch. A read
// returns at most 4095 bytes from a tty; when the drain took such a read for a short one it left
// the rest in the pty, whose writer then blocked: the player fell 8.6 s behind, PPS edges were
// paired with the wrong seconds and every EO was 70 km off (flagged clock-holdover). Now the
// drain reads on until a read comes back short.
TEST(GeorefdBatching, AStreamFasterThanTheLineBufferIsDrainedInTime) {
  const std::string dir = fresh_dir("batching-fast");
  ASSERT_TRUE(simulate(dir, 20.0,
                       {"--pulse-interval-s", "0.5", "--nav-rate-hz", "500", "--baud", "921600"}))
      << slurp(dir + "/simstream.log");
  DaemonSetup setup;
  setup.dir = dir + "/run";
  std::filesystem::create_directories(setup.dir + "/rec");
  setup.receiver_extra = "read_batch_ms = 100\n";
  const std::string report = setup.dir + "/play.json";
  const BatchRun r = play(setup, dir + "/sim/flight.grec", {"--report", report});

  // The player kept its schedule: the pty never held it back (it blocks when the daemon lags).
  const nlohmann::json played = nlohmann::json::parse(slurp(report));
  const double p99_ms = played["timing_bytes"]["p99_ns"].get<double>() * 1e-6;
  std::printf("player's writes late by p99 %.3f ms; %ld line-buffer refills\n", p99_ms,
              last_status(r.daemon_log, "line-buffer refills"));
  EXPECT_LT(p99_ms, 20.0) << r.daemon_log;
  // Every byte was read, and every exposure has its EO; those on the locked clock are the truth.
  EXPECT_EQ(last_status(r.daemon_log, "bytes"), played["bytes_written"].get<long>())
      << r.daemon_log;
  const Table truth = Table::read(dir + "/sim/truth.csv");
  const Table eo = Table::read(setup.eo_path());
  ASSERT_EQ(eo.rows.size(), truth.rows.size()) << r.daemon_log;
  Table locked = eo;
  locked.rows.clear();
  for (std::size_t i = 0; i < eo.rows.size(); ++i) {
    EXPECT_FALSE(eo.at(i, "lat_deg").empty()) << "EO " << i << " has no pose";
    if (eo.at(i, "clock_status") == "locked" && eo.at(i, "flags").empty()) {
      locked.rows.push_back(eo.rows[i]);
    }
  }
  // The clock locks 16 PPS edges after the first: the last ~4 s of the 20 s, 8 exposures.
  EXPECT_GE(locked.rows.size(), 6u) << r.daemon_log;
  const TruthComparison c = compare_with_truth(locked, truth);
  EXPECT_EQ(c.compared, locked.rows.size());
  EXPECT_LT(c.worst_position_m, 1e-3);
  EXPECT_LT(c.worst_attitude_mgon, 0.1);
}

}  // namespace
}  // namespace georef::test
