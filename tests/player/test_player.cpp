// The hardware-in-the-loop players (tools/player, docs/player.md), run as the daemon's tests run
// them: georef-simstream writes a 10 s simulated flight as a recording; georef-play plays it into a
// pty (read here through the symlink, as georefd's FdStream would), a FIFO and an edge FIFO, at
// 2-5x speed to keep the suite short; the faults it injects must show exactly as counted.
//
// Timing thresholds. The player sleeps with clock_nanosleep(TIMER_ABSTIME) and writes at once; the
// reader here stamps each read with CLOCK_MONOTONIC right after it returns, so "lateness" is the
// player's wake-up latency + the write + the pty's flip-buffer work + this process's wake-up.
// On a quiet machine that is ~0.2 ms (p99 0.25 ms measured). The machine running the suite is
// shared (2 cores, other workers' builds; load average 3-4): a woken thread can wait behind the
// compilers for a CFS period (sched_latency is 12 ms on 2 CPUs), and one run under a compile
// burst measured p99 6.7 ms. So the bound is p99 < 10 ms (still far inside the 20 ms latency the
// receiver itself adds, and the daemon stamps chunks by their read time anyway) and max < 100 ms
// to catch a real stall. Nothing may ever arrive early (lateness >= 0): that would mean the
// schedule is wrong. Edge *values* are exact whatever the load (checked to the nanosecond).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "georef/firmware/recording_reader.hpp"
#include "georef/hal/clock.hpp"
#include "georef/hal/fd_stream.hpp"
#include "player/simstream.hpp"
#include "sim/flight.hpp"
#include "sim/stream_generator.hpp"

namespace {

namespace rec = georef::firmware::rec;
namespace fs = std::filesystem;
using georef::tools::player::SimstreamOptions;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

// The test's own clock reads are the HAL's (the player and the daemon stamp with it too).
std::int64_t mono_now() {
  return georef::hal::monotonic_ns();
}

// --- Processes ----------------------------------------------------------------------------------

struct Child {
  pid_t pid = -1;
  int out = -1;  // its stdout
  std::string text;

  static Child spawn(const std::vector<std::string>& args) {
    int p[2];
    EXPECT_EQ(pipe(p), 0);
    Child c;
    c.pid = fork();
    if (c.pid == 0) {
      dup2(p[1], 1);
      close(p[0]);
      close(p[1]);
      std::vector<char*> argv;
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(p[1]);
    c.out = p[0];
    return c;
  }
  // Reads stdout until a line containing `key` (returns it) or the timeout / end.
  std::string line_with(const std::string& key, int timeout_ms = 10'000) {
    const std::int64_t end = mono_now() + timeout_ms * kMs;
    for (;;) {
      std::size_t nl;
      while ((nl = text.find('\n', consumed_)) != std::string::npos) {
        const std::string line = text.substr(consumed_, nl - consumed_);
        consumed_ = nl + 1;
        if (line.find(key) != std::string::npos) return line;
      }
      if (mono_now() > end) return {};
      pollfd pf{out, POLLIN, 0};
      if (poll(&pf, 1, 50) > 0) {
        char buf[4096];
        const ssize_t n = read(out, buf, sizeof buf);
        if (n <= 0) return {};
        text.append(buf, static_cast<std::size_t>(n));
      }
    }
  }
  int wait() {
    char buf[4096];
    ssize_t n;
    while ((n = read(out, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
    close(out);
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  std::size_t consumed_ = 0;
};

int run(const std::vector<std::string>& args, std::string* out = nullptr) {
  Child c = Child::spawn(args);
  const int code = c.wait();
  if (out != nullptr) *out = c.text;
  return code;
}

// The start line: "georef-play: start_mono_ns=S t0_ns=T speed=X".
struct Mapping {
  std::int64_t start = 0, t0 = 0;
  double speed = 1.0;
  std::int64_t mono(std::int64_t t) const {
    return start + std::llround(static_cast<double>(t - t0) / speed);
  }
};
Mapping parse_start(const std::string& line) {
  Mapping m;
  long long s = 0, t = 0;
  const char* p = std::strstr(line.c_str(), "start_mono_ns=");
  EXPECT_NE(p, nullptr) << line;
  if (p == nullptr) return m;
  EXPECT_EQ(std::sscanf(p, "start_mono_ns=%lld t0_ns=%lld speed=%lf", &s, &t, &m.speed), 3);
  m.start = s;
  m.t0 = t;
  return m;
}

// --- The recording ------------------------------------------------------------------------------

struct Chunk {
  std::int64_t t;
  std::vector<std::uint8_t> bytes;
};
struct Recorded {
  std::vector<Chunk> chunks;  // port 0
  std::vector<rec::EdgeRecord> edges;
  std::int64_t t0 = 0;
};

Recorded read_recording(const std::string& path) {
  Recorded r;
  rec::RecordingReader reader;
  std::string error;
  EXPECT_TRUE(reader.open(path, &error)) << error;
  rec::Record record;
  while (reader.next(record)) {
    if (record.kind == rec::RecordKind::kBytes && record.channel == 0)
      r.chunks.push_back({record.t_mono_ns, record.bytes});
    if (record.kind == rec::RecordKind::kEdge) r.edges.push_back(record.edge);
  }
  EXPECT_TRUE(reader.report().clean());
  r.t0 = r.chunks.empty() ? INT64_MAX : r.chunks.front().t;
  for (const auto& e : r.edges) r.t0 = std::min(r.t0, e.t_kernel_ns);
  return r;
}

std::vector<std::uint8_t> concat(const std::vector<Chunk>& chunks, std::int64_t from,
                                 std::int64_t to) {
  std::vector<std::uint8_t> out;
  for (const auto& c : chunks)
    if (c.t >= from && c.t < to) out.insert(out.end(), c.bytes.begin(), c.bytes.end());
  return out;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return nlohmann::json::parse(in);
}

// --- Reading like the daemon --------------------------------------------------------------------

struct Arrival {
  std::size_t end_offset;  // bytes received after this read
  std::int64_t t;
};

// Reads `fd` until a hang-up / end of file (or the timeout), stamping every read.
// Returns why it stopped: "hup" (read 0 / EIO / POLLHUP) or "timeout".
std::string read_until_hangup(int fd, std::vector<std::uint8_t>& data,
                              std::vector<Arrival>& arrivals, int timeout_ms,
                              std::int64_t* hangup_t = nullptr) {
  const std::int64_t end = mono_now() + timeout_ms * kMs;
  std::vector<std::uint8_t> buf(65536);
  while (mono_now() < end) {
    pollfd pf{fd, POLLIN, 0};
    const int pr = poll(&pf, 1, 100);
    if (pr <= 0) continue;
    const ssize_t n = read(fd, buf.data(), buf.size());
    const std::int64_t now = mono_now();
    if (n > 0) {
      data.insert(data.end(), buf.begin(), buf.begin() + n);
      arrivals.push_back({data.size(), now});
      continue;
    }
    if (n == 0 || (n < 0 && errno == EIO) || (pf.revents & (POLLHUP | POLLERR))) {
      if (hangup_t != nullptr) *hangup_t = now;
      return "hup";
    }
  }
  return "timeout";
}

// Lateness of every chunk: the arrival of its last byte minus its scheduled time.
std::vector<std::int64_t> lateness(const std::vector<Chunk>& chunks, const Mapping& m,
                                   const std::vector<Arrival>& arrivals) {
  std::vector<std::int64_t> out;
  std::size_t offset = 0, a = 0;
  for (const auto& c : chunks) {
    offset += c.bytes.size();
    while (a < arrivals.size() && arrivals[a].end_offset < offset) ++a;
    if (a == arrivals.size()) break;
    out.push_back(arrivals[a].t - m.mono(c.t));
  }
  return out;
}

std::int64_t percentile(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

int open_slave(const std::string& link) {
  const int fd = open(link.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd >= 0) {
    termios t{};
    if (tcgetattr(fd, &t) == 0) {
      cfmakeraw(&t);
      tcsetattr(fd, TCSANOW, &t);
    }
  }
  return fd;
}

// --- Fixture ------------------------------------------------------------------------------------

class Player : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/georef-player-XXXXXX";
    const char* base = std::getenv("TMPDIR");
    std::string t = base != nullptr ? std::string(base) + "/georef-player-XXXXXX" : tmpl;
    std::vector<char> buf(t.begin(), t.end());
    buf.push_back('\0');
    ASSERT_NE(mkdtemp(buf.data()), nullptr);
    dir_ = buf.data();
    std::string out;
    ASSERT_EQ(run({GEOREF_SIMSTREAM, "--duration-s", "10", "--pulse-interval-s", "1.5", "--out",
                   dir_ + "/sim"},
                  &out),
              0)
        << out;
    recording_ = read_recording(dir_ + "/sim/flight.grec");
    ASSERT_GT(recording_.chunks.size(), 1000u);
    ASSERT_GT(recording_.edges.size(), 10u);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return dir_ + "/" + name; }
  static std::string rec_path() { return dir_ + "/sim/flight.grec"; }
  std::int64_t at(double s) const { return recording_.t0 + std::llround(s * 1e9); }

  static std::string dir_;
  static Recorded recording_;
};
std::string Player::dir_;
Recorded Player::recording_;

// --- georef-simstream ---------------------------------------------------------------------------

TEST_F(Player, SimstreamRecordsTheSimulatedStreamsExactly) {
  SimstreamOptions o;
  o.duration_s = 10;
  o.pulse_interval_s = 1.5;
  const georef::sim::Flight flight(georef::tools::player::simstream_flight_plan());
  const auto streams =
      georef::sim::simulate_streams(flight, georef::tools::player::simstream_stream_plan(o));
  EXPECT_EQ(concat(recording_.chunks, INT64_MIN, INT64_MAX), streams.bytes());
  ASSERT_EQ(recording_.chunks.size(), streams.chunks.size());
  for (std::size_t i = 0; i < streams.chunks.size(); ++i)
    ASSERT_EQ(recording_.chunks[i].t, streams.chunks[i].t_host_ns);
  ASSERT_EQ(recording_.edges.size(), streams.edges.size());
  std::size_t cameras = 0;
  for (std::size_t i = 0; i < streams.edges.size(); ++i) {
    const auto& e = recording_.edges[i];
    const bool camera = streams.edges[i].kind == georef::sim::EdgeKind::kCamera;
    cameras += camera ? 1 : 0;
    EXPECT_EQ(e.line, camera ? 0 : 1);
    EXPECT_EQ(e.t_kernel_ns, streams.edges[i].t_host_ns);
    EXPECT_EQ(e.t_read_ns, streams.edges[i].t_host_ns);
    EXPECT_EQ(e.edge, rec::EdgeKind::kRising);
    if (camera) {
      EXPECT_EQ(e.sequence, streams.edges[i].number);
    }
  }
  EXPECT_EQ(cameras, streams.pulses.size());

  // truth.csv: one row per exposure, numbered as the pulses.
  std::ifstream truth(path("sim/truth.csv"));
  std::string line;
  std::size_t rows = 0;
  while (std::getline(truth, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("number,", 0) == 0) continue;
    EXPECT_EQ(std::stoul(line.substr(0, line.find(','))), ++rows);
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 13) << line;
  }
  EXPECT_EQ(rows, streams.pulses.size());
  const auto plan = read_json(path("sim/plan.json"));
  EXPECT_EQ(plan["protocol"], "novatel");
  EXPECT_EQ(plan["exposures"], streams.pulses.size());
  EXPECT_EQ(plan["camera_line"], 0);
  EXPECT_EQ(plan["pps_line"], 1);

  // Never overwrites: a second run into the same directory fails and leaves the files alone.
  const auto size = fs::file_size(rec_path());
  std::string out;
  EXPECT_EQ(run({GEOREF_SIMSTREAM, "--duration-s", "1", "--out", path("sim")}, &out), 1);
  EXPECT_EQ(fs::file_size(rec_path()), size);
  EXPECT_NE(run({GEOREF_SIMSTREAM, "--protocol", "sirf", "--out", path("x")}, &out), 0);
}

TEST_F(Player, SimstreamApplanixWithoutMarksOrPps) {
  std::string out;
  ASSERT_EQ(run({GEOREF_SIMSTREAM, "--protocol", "applanix", "--nav-rate-hz", "100", "--duration-s",
                 "5", "--begin-s", "30", "--no-marks", "--no-pps", "--out", path("applanix")},
                &out),
            0)
      << out;
  const Recorded r = read_recording(path("applanix/flight.grec"));
  EXPECT_GT(r.chunks.size(), 400u);
  for (const auto& e : r.edges) EXPECT_EQ(e.line, 0);  // camera only
  EXPECT_EQ(r.edges.size(), 2u);                       // pulses at 1 s and 3 s
}

// --- georef-play: bytes into a pty --------------------------------------------------------------

TEST_F(Player, PtyDeliversTheRecordedBytesOnSchedule) {
  const std::string link = path("pty-bytes"), report = path("pty-bytes.json");
  Child player =
      Child::spawn({GEOREF_PLAY, rec_path(), "--pty", link, "--speed", "2", "--start-delay-ms",
                    "300", "--report", report, "--max-block-ms", "10000"});
  const Mapping m = parse_start(player.line_with("start_mono_ns="));
  EXPECT_EQ(m.t0, recording_.t0);
  EXPECT_EQ(m.speed, 2.0);
  const int fd = open_slave(link);
  ASSERT_GE(fd, 0) << link << ": " << std::strerror(errno);
  std::vector<std::uint8_t> data;
  std::vector<Arrival> arrivals;
  EXPECT_EQ(read_until_hangup(fd, data, arrivals, 20'000), "hup");
  close(fd);
  EXPECT_EQ(player.wait(), 0) << player.text;
  EXPECT_FALSE(fs::exists(fs::symlink_status(link))) << "the player removes its symlink";

  const auto expected = concat(recording_.chunks, INT64_MIN, INT64_MAX);
  ASSERT_EQ(data.size(), expected.size());
  EXPECT_TRUE(data == expected);
  const auto late = lateness(recording_.chunks, m, arrivals);
  ASSERT_EQ(late.size(), recording_.chunks.size());
  const std::int64_t p99 = percentile(late, 0.99), mx = percentile(late, 1.0);
  std::printf("pty at 2x: %zu chunks, lateness min %.3f p50 %.3f p99 %.3f max %.3f ms\n",
              late.size(), static_cast<double>(*std::min_element(late.begin(), late.end())) / 1e6,
              static_cast<double>(percentile(late, 0.5)) / 1e6, static_cast<double>(p99) / 1e6,
              static_cast<double>(mx) / 1e6);
  EXPECT_GE(*std::min_element(late.begin(), late.end()), 0) << "a chunk arrived early";
  EXPECT_LT(p99, 10 * kMs);
  EXPECT_LT(mx, 100 * kMs);

  const auto j = read_json(report);
  std::printf("player's own write lateness: p99 %.3f max %.3f ms\n",
              j["timing_bytes"]["p99_ns"].get<double>() / 1e6,
              j["timing_bytes"]["max_ns"].get<double>() / 1e6);
  EXPECT_EQ(j["chunks_written"], recording_.chunks.size());
  EXPECT_EQ(j["bytes_written"], expected.size());
  EXPECT_EQ(j["bytes_unread_at_end"], 0);
  EXPECT_EQ(j["start_mono_ns"], m.start);
  EXPECT_LT(j["timing_bytes"]["p99_ns"].get<std::int64_t>(), 10 * kMs);
}

// --- Edges into an edge FIFO, bytes into a FIFO -------------------------------------------------

struct EdgeLine {
  unsigned line;
  bool rising;
  std::int64_t t;
  std::int64_t arrival;
};

std::vector<EdgeLine> parse_edge_lines(const std::string& text,
                                       const std::vector<std::int64_t>& arrival_of_line) {
  std::vector<EdgeLine> out;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l)) {
    unsigned line = 0;
    char kind[8] = {};
    long long t = 0;
    int used = 0;
    EXPECT_EQ(std::sscanf(l.c_str(), "edge %u %7s %lld%n", &line, kind, &t, &used), 3) << l;
    EXPECT_EQ(static_cast<std::size_t>(used), l.size()) << "trailing text: " << l;
    EXPECT_TRUE(std::strcmp(kind, "rise") == 0 || std::strcmp(kind, "fall") == 0) << l;
    const std::size_t k = out.size();
    out.push_back({line, std::strcmp(kind, "rise") == 0, t,
                   k < arrival_of_line.size() ? arrival_of_line[k] : 0});
  }
  return out;
}

// Reads a FIFO's lines with the arrival time of each.
struct LineReader {
  std::string text;
  std::vector<std::int64_t> arrivals;
  void take(const char* p, std::size_t n, std::int64_t now) {
    for (std::size_t i = 0; i < n; ++i)
      if (p[i] == '\n') arrivals.push_back(now);
    text.append(p, n);
  }
};

TEST_F(Player, EdgeFifoCarriesEveryEdgeAtItsExactMappedTime) {
  const std::string edges = path("edges.fifo"), bytes = path("bytes.fifo");
  ASSERT_EQ(mkfifo(edges.c_str(), 0600), 0);
  ASSERT_EQ(mkfifo(bytes.c_str(), 0600), 0);
  // Readers first (as the daemon: non-blocking, before the writer), then the player waits for them.
  const int efd = open(edges.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  const int bfd = open(bytes.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  ASSERT_GE(efd, 0);
  ASSERT_GE(bfd, 0);
  Child player = Child::spawn({GEOREF_PLAY, rec_path(), "--fifo", bytes, "--edges", edges,
                               "--wait-reader", "--speed", "4", "--start-delay-ms", "200"});
  const Mapping m = parse_start(player.line_with("start_mono_ns="));
  LineReader lines;
  std::vector<std::uint8_t> data;
  bool edges_open = true, bytes_open = true;
  const std::int64_t end = mono_now() + 20 * kS;
  char buf[65536];
  while ((edges_open || bytes_open) && mono_now() < end) {
    pollfd pf[2] = {{efd, POLLIN, 0}, {bfd, POLLIN, 0}};
    if (poll(pf, 2, 100) <= 0) continue;
    if (edges_open && (pf[0].revents != 0)) {
      const ssize_t n = read(efd, buf, sizeof buf);
      if (n > 0) lines.take(buf, static_cast<std::size_t>(n), mono_now());
      if (n == 0) edges_open = false;
    }
    if (bytes_open && (pf[1].revents != 0)) {
      const ssize_t n = read(bfd, buf, sizeof buf);
      if (n > 0) data.insert(data.end(), buf, buf + n);
      if (n == 0) bytes_open = false;
    }
  }
  close(efd);
  close(bfd);
  EXPECT_EQ(player.wait(), 0) << player.text;
  EXPECT_TRUE(data == concat(recording_.chunks, INT64_MIN, INT64_MAX));

  const auto got = parse_edge_lines(lines.text, lines.arrivals);
  ASSERT_EQ(got.size(), recording_.edges.size());
  std::vector<std::int64_t> late;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const auto& e = recording_.edges[i];
    EXPECT_EQ(got[i].line, e.line);
    EXPECT_EQ(got[i].rising, e.edge == rec::EdgeKind::kRising);
    // Exact: start + (t - t0) / speed, reconstructed from the printed mapping.
    EXPECT_EQ(got[i].t, m.start + std::llround(static_cast<double>(e.t_kernel_ns - m.t0) / 4.0));
    late.push_back(got[i].arrival - got[i].t);
  }
  EXPECT_GE(*std::min_element(late.begin(), late.end()), 0) << "an edge line arrived early";
  std::printf("edge lines at 4x: %zu, lateness p50 %.3f max %.3f ms\n", late.size(),
              static_cast<double>(percentile(late, 0.5)) / 1e6,
              static_cast<double>(percentile(late, 1.0)) / 1e6);
  // Few lines: the maximum, bounded more loosely (the stamp inside the line carries the timing).
  EXPECT_LT(percentile(late, 1.0), 20 * kMs);
}

TEST_F(Player, BurstAndDroppedPpsEdges) {
  const std::string edges = path("burst.fifo"), report = path("burst.json");
  Child player =
      Child::spawn({GEOREF_PLAY, rec_path(), "--edges", edges, "--speed", "5", "--start-delay-ms",
                    "200", "--burst-at", "3.25", "--burst-count", "5", "--burst-spacing-ms", "20",
                    "--drop-pps-after", "6", "--report", report});
  const Mapping m = parse_start(player.line_with("start_mono_ns="));
  // Without --wait-reader the player holds the FIFO open read-write: lines wait in the pipe.
  const int efd = open(edges.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  ASSERT_GE(efd, 0);
  LineReader lines;
  char buf[4096];
  const std::int64_t end = mono_now() + 20 * kS;
  while (mono_now() < end) {
    pollfd pf{efd, POLLIN, 0};
    if (poll(&pf, 1, 100) <= 0) continue;
    const ssize_t n = read(efd, buf, sizeof buf);
    if (n <= 0) break;
    lines.take(buf, static_cast<std::size_t>(n), mono_now());
  }
  close(efd);
  EXPECT_EQ(player.wait(), 0) << player.text;

  std::vector<EdgeLine> expected;
  std::uint64_t pps_dropped = 0;
  for (const auto& e : recording_.edges) {
    if (e.line == 1 && e.t_kernel_ns >= at(6.0)) {
      ++pps_dropped;
      continue;
    }
    expected.push_back({e.line, true, m.mono(e.t_kernel_ns), e.t_read_ns});
  }
  for (int k = 0; k < 5; ++k) {
    const std::int64_t t = at(3.25) + k * 20 * kMs;
    expected.push_back({0, true, m.mono(t), t});
  }
  std::stable_sort(expected.begin(), expected.end(),
                   [](const EdgeLine& a, const EdgeLine& b) { return a.arrival < b.arrival; });
  const auto got = parse_edge_lines(lines.text, lines.arrivals);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].line, expected[i].line) << i;
    EXPECT_EQ(got[i].t, expected[i].t) << i;
  }
  EXPECT_GE(pps_dropped, 4u);  // seconds 6.. of the 10 s span
  const auto j = read_json(report);
  EXPECT_EQ(j["injected"]["burst"]["edges_written"], 5);
  EXPECT_EQ(j["injected"]["drop_pps"]["edges_dropped"], pps_dropped);
  EXPECT_EQ(j["edges_written"], expected.size());
}

// One FIFO per line (the daemon's camera and PPS inputs each read their own FIFO: two readers of
// one FIFO would split its lines between them).
TEST_F(Player, LineFifosSeparateCameraAndPps) {
  const std::string cam = path("cam.fifo"), pps = path("pps.fifo");
  ASSERT_EQ(mkfifo(cam.c_str(), 0600), 0);
  ASSERT_EQ(mkfifo(pps.c_str(), 0600), 0);
  const int cfd = open(cam.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  const int pfd = open(pps.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  ASSERT_GE(cfd, 0);
  ASSERT_GE(pfd, 0);
  Child player =
      Child::spawn({GEOREF_PLAY, rec_path(), "--line-fifo", "0=" + cam, "--line-fifo", "1=" + pps,
                    "--wait-reader", "--speed", "10", "--start-delay-ms", "100"});
  const Mapping m = parse_start(player.line_with("start_mono_ns="));
  LineReader lc, lp;
  bool c_open = true, p_open = true;
  char buf[4096];
  for (const std::int64_t end = mono_now() + 20 * kS; (c_open || p_open) && mono_now() < end;) {
    pollfd pf[2] = {{cfd, POLLIN, 0}, {pfd, POLLIN, 0}};
    if (poll(pf, 2, 100) <= 0) continue;
    if (c_open && pf[0].revents != 0) {
      const ssize_t n = read(cfd, buf, sizeof buf);
      if (n > 0) lc.take(buf, static_cast<std::size_t>(n), mono_now());
      if (n == 0) c_open = false;
    }
    if (p_open && pf[1].revents != 0) {
      const ssize_t n = read(pfd, buf, sizeof buf);
      if (n > 0) lp.take(buf, static_cast<std::size_t>(n), mono_now());
      if (n == 0) p_open = false;
    }
  }
  close(cfd);
  close(pfd);
  EXPECT_EQ(player.wait(), 0) << player.text;
  const auto c = parse_edge_lines(lc.text, lc.arrivals), p = parse_edge_lines(lp.text, lp.arrivals);
  std::vector<std::int64_t> want_c, want_p;
  for (const auto& e : recording_.edges)
    (e.line == 0 ? want_c : want_p).push_back(m.mono(e.t_kernel_ns));
  ASSERT_EQ(c.size(), want_c.size());
  ASSERT_EQ(p.size(), want_p.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(c[i].line, 0u);
    EXPECT_EQ(c[i].t, want_c[i]);
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p[i].line, 1u);
    EXPECT_EQ(p[i].t, want_p[i]);
  }
}

// --- Faults in the byte stream ------------------------------------------------------------------

TEST_F(Player, UnplugHangsUpAndTheReopenedLinkCarriesTheRest) {
  const std::string link = path("pty-unplug"), report = path("unplug.json");
  Child player = Child::spawn({GEOREF_PLAY, rec_path(), "--pty", link, "--speed", "2",
                               "--start-delay-ms", "300", "--unplug-at", "3", "--unplug-for", "1",
                               "--report", report, "--max-block-ms", "10000"});
  const Mapping m = parse_start(player.line_with("start_mono_ns="));
  int fd = open_slave(link);
  ASSERT_GE(fd, 0);
  std::vector<std::uint8_t> before, after;
  std::vector<Arrival> arrivals;
  std::int64_t hangup = 0;
  ASSERT_EQ(read_until_hangup(fd, before, arrivals, 10'000, &hangup), "hup");
  close(fd);
  // Reopen by path, as FdStream does after a hang-up (here every 2 ms).
  std::int64_t reopened = 0;
  fd = -1;
  for (const std::int64_t end = mono_now() + 10 * kS; fd < 0 && mono_now() < end;) {
    fd = open_slave(link);
    if (fd < 0) {
      EXPECT_EQ(errno, ENOENT) << "the link is gone while unplugged: " << std::strerror(errno);
      usleep(2000);
    }
  }
  reopened = mono_now();
  ASSERT_GE(fd, 0);
  arrivals.clear();
  EXPECT_EQ(read_until_hangup(fd, after, arrivals, 10'000), "hup");
  close(fd);
  EXPECT_EQ(player.wait(), 0) << player.text;

  const std::int64_t unplug_sched = m.mono(at(3.0)), replug_sched = m.mono(at(4.0));
  std::printf("unplug: hang-up seen %.3f ms after its time, reopened %.3f ms after the replug\n",
              static_cast<double>(hangup - unplug_sched) / 1e6,
              static_cast<double>(reopened - replug_sched) / 1e6);
  EXPECT_GE(hangup, unplug_sched);
  EXPECT_LT(hangup, unplug_sched + 50 * kMs);
  EXPECT_GE(reopened, replug_sched);
  EXPECT_LT(reopened, replug_sched + 50 * kMs);

  const auto j = read_json(report)["injected"]["unplug"];
  const auto expected_before = concat(recording_.chunks, INT64_MIN, at(3.0));
  const auto expected_after = concat(recording_.chunks, at(4.0), INT64_MAX);
  std::uint64_t dropped_chunks = 0, dropped_bytes = 0;
  for (const auto& c : recording_.chunks) {
    if (c.t >= at(3.0) && c.t < at(4.0)) {
      ++dropped_chunks;
      dropped_bytes += c.bytes.size();
    }
  }
  EXPECT_EQ(j["chunks_dropped"], dropped_chunks);
  EXPECT_EQ(j["bytes_dropped"], dropped_bytes);
  EXPECT_EQ(j["bytes_written_before"], expected_before.size());
  // The hang-up discards what the reader had not read yet (the player counts it just before).
  const auto unread = j["bytes_unread_at_unplug"].get<std::int64_t>();
  EXPECT_GE(unread, 0);
  EXPECT_LE(before.size(), expected_before.size());
  EXPECT_GE(static_cast<std::int64_t>(before.size()),
            static_cast<std::int64_t>(expected_before.size()) - unread);
  EXPECT_TRUE(std::equal(before.begin(), before.end(), expected_before.begin()));
  EXPECT_TRUE(after == expected_after) << after.size() << " vs " << expected_after.size();
}

// The daemon's own reader (hal::FdStream, open by path, reopen with back-off) across an unplug.
TEST_F(Player, DaemonFdStreamReopensAfterTheUnplug) {
  const std::string link = path("pty-fdstream"), report = path("fdstream.json");
  Child player = Child::spawn({GEOREF_PLAY, rec_path(), "--pty", link, "--speed", "4",
                               "--start-delay-ms", "200", "--unplug-at", "3", "--unplug-for", "1",
                               "--report", report, "--max-block-ms", "10000"});
  const Mapping m = parse_start(player.line_with("start_mono_ns="));
  georef::hal::FdOptions fo;
  fo.backoff.initial_ns = 5 * kMs;
  fo.backoff.max_ns = 20 * kMs;
  georef::hal::FdStream stream(fo);
  ASSERT_TRUE(stream.open_path(link)) << stream.last_error();
  std::vector<std::uint8_t> data;
  std::uint8_t buf[65536];
  const std::int64_t end = m.mono(recording_.chunks.back().t) + 300 * kMs;
  while (mono_now() < end) {
    const int fd = stream.poll_fd();
    if (fd >= 0) {
      pollfd pf{fd, POLLIN, 0};
      poll(&pf, 1, 5);
    } else {
      usleep(1000);
    }
    const auto r = stream.read(buf, sizeof buf);
    if (r.status == georef::hal::ReadStatus::kData) data.insert(data.end(), buf, buf + r.bytes);
    if (stream.state() == georef::hal::StreamState::kDown) stream.maintain(mono_now());
  }
  EXPECT_EQ(player.wait(), 0) << player.text;
  // Two hang-ups: the unplug and the player's exit (its link then stays gone: no second reopen).
  EXPECT_EQ(stream.counters().hangups, 2u);
  EXPECT_EQ(stream.counters().reopens, 1u);

  const auto j = read_json(report)["injected"]["unplug"];
  const auto before = concat(recording_.chunks, INT64_MIN, at(3.0));
  const auto after = concat(recording_.chunks, at(4.0), INT64_MAX);
  ASSERT_GE(data.size(), after.size());
  const std::size_t head = data.size() - after.size();
  EXPECT_TRUE(std::equal(after.begin(), after.end(), data.begin() + static_cast<long>(head)));
  EXPECT_LE(head, before.size());
  EXPECT_GE(static_cast<std::int64_t>(head), static_cast<std::int64_t>(before.size()) -
                                                 j["bytes_unread_at_unplug"].get<std::int64_t>());
  EXPECT_TRUE(std::equal(data.begin(), data.begin() + static_cast<long>(head), before.begin()));
}

TEST_F(Player, GarbageAndGapChangeTheStreamExactlyAsCounted) {
  const std::string link = path("pty-faults"), report = path("faults.json");
  Child player = Child::spawn(
      {GEOREF_PLAY,        rec_path(), "--pty",          link,   "--speed",         "5",
       "--start-delay-ms", "300",      "--garbage-at",   "2",    "--garbage-bytes", "100",
       "--seed",           "7",        "--gap-at",       "5",    "--gap-for",       "0.5",
       "--report",         report,     "--max-block-ms", "10000"});
  parse_start(player.line_with("start_mono_ns="));
  const int fd = open_slave(link);
  ASSERT_GE(fd, 0);
  std::vector<std::uint8_t> data;
  std::vector<Arrival> arrivals;
  EXPECT_EQ(read_until_hangup(fd, data, arrivals, 20'000), "hup");
  close(fd);
  EXPECT_EQ(player.wait(), 0) << player.text;

  const auto j = read_json(report)["injected"];
  const std::string hex = j["garbage"]["hex"];
  ASSERT_EQ(hex.size(), 200u);
  std::vector<std::uint8_t> garbage;
  for (std::size_t i = 0; i < hex.size(); i += 2)
    garbage.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
  auto expected = concat(recording_.chunks, INT64_MIN, at(2.0));
  EXPECT_EQ(j["garbage"]["stream_offset"], expected.size());
  expected.insert(expected.end(), garbage.begin(), garbage.end());
  const auto middle = concat(recording_.chunks, at(2.0), at(5.0));
  expected.insert(expected.end(), middle.begin(), middle.end());
  const auto tail = concat(recording_.chunks, at(5.5), INT64_MAX);
  expected.insert(expected.end(), tail.begin(), tail.end());
  EXPECT_EQ(data.size(), expected.size());
  EXPECT_TRUE(data == expected);
  EXPECT_EQ(j["gap"]["bytes_dropped"], concat(recording_.chunks, at(5.0), at(5.5)).size());
  std::uint64_t gap_chunks = 0;
  for (const auto& c : recording_.chunks) gap_chunks += c.t >= at(5.0) && c.t < at(5.5) ? 1 : 0;
  EXPECT_EQ(j["gap"]["chunks_dropped"], gap_chunks);
}

// --- Raw captures, signals, usage ---------------------------------------------------------------

TEST_F(Player, RawCaptureIsPacedAtTheBaudRate) {
  const std::string raw = path("capture.bin"), fifo = path("raw.fifo");
  const auto bytes = concat(recording_.chunks, INT64_MIN, INT64_MAX);
  std::ofstream(raw, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  Child player = Child::spawn({GEOREF_PLAY, raw, "--fifo", fifo, "--baud", "460800", "--speed", "5",
                               "--start-delay-ms", "200"});
  const Mapping m = parse_start(player.line_with("start_mono_ns="));
  const int fd = open(fifo.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  std::vector<std::uint8_t> data;
  std::vector<Arrival> arrivals;
  EXPECT_EQ(read_until_hangup(fd, data, arrivals, 20'000), "hup");
  close(fd);
  EXPECT_EQ(player.wait(), 0) << player.text;
  EXPECT_TRUE(data == bytes);
  // The last byte is due after bytes * 10 / baud s of line time.
  const double line_s = static_cast<double>(bytes.size()) * 10.0 / 460800.0;
  ASSERT_FALSE(arrivals.empty());
  const double took_s = static_cast<double>(arrivals.back().t - m.start) * 1e-9;
  EXPECT_NEAR(took_s, line_s / 5.0, 0.05);
  EXPECT_EQ(m.t0, std::llround(46.0 * 10.0 * 1e9 / 460800.0));  // first 1 ms piece: 46 bytes
}

TEST_F(Player, SigtermStopsCleanlyAndRemovesTheLink) {
  const std::string link = path("pty-term");
  Child player = Child::spawn({GEOREF_PLAY, rec_path(), "--pty", link, "--start-delay-ms", "100"});
  player.line_with("start_mono_ns=");
  ASSERT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  usleep(300'000);
  kill(player.pid, SIGTERM);
  EXPECT_EQ(player.wait(), 128 + SIGTERM) << player.text;
  EXPECT_FALSE(fs::exists(fs::symlink_status(link)));
  EXPECT_NE(player.text.find("(stopped)"), std::string::npos) << player.text;
}

TEST_F(Player, RefusesBadUsageWithOneLine) {
  std::string out;
  // A regular file where the link should go is never replaced.
  const std::string file = path("not-a-link");
  std::ofstream(file) << "keep me\n";
  EXPECT_EQ(run({GEOREF_PLAY, rec_path(), "--pty", file}, &out), 1);
  EXPECT_TRUE(fs::is_regular_file(file));
  EXPECT_EQ(run({GEOREF_PLAY, rec_path()}, &out), 1);  // no output given
  EXPECT_EQ(run({GEOREF_PLAY, rec_path(), "--pty", path("l"), "--speed", "0"}, &out), 1);
  EXPECT_NE(run({GEOREF_PLAY, rec_path(), "--pty", path("l"), "--unplug-at", "1"}, &out), 0);
  EXPECT_FALSE(fs::exists(fs::symlink_status(path("l"))));
}

}  // namespace
