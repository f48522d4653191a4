// georef-play: plays a recording (.grec) or a receiver capture into a pseudo-terminal or a FIFO at
// the original timing, with the recorded edges into an edge FIFO, and injects faults for the
// daemon's tests (docs/player.md). Needs no root.
//
// Exit codes: 0 played to the end, 1 error (one line on stderr), 130 / 143 stopped by SIGINT /
// SIGTERM (the summary is still printed and the symlink removed), CLI11's codes for bad usage.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/capture_file.hpp"
#include "georef/firmware/recording_format.hpp"
#include "georef/firmware/recording_reader.hpp"
#include "georef/hal/clock.hpp"

namespace {

namespace rec = georef::firmware::rec;

constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::int64_t kNsPerS = 1'000'000'000;

volatile sig_atomic_t g_stop = 0;
extern "C" void on_signal(int signo) {
  g_stop = signo;
}

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string errno_text(const std::string& what) {
  return what + ": " + std::strerror(errno);
}

// Sleeps until CLOCK_MONOTONIC reaches `t` (TIMER_ABSTIME), in slices of at most 50 ms so that a
// signal arriving just before a sleep cannot delay the stop. False if stopped.
bool sleep_until(std::int64_t t) {
  for (;;) {
    if (g_stop != 0) return false;
    const std::int64_t now = georef::hal::monotonic_ns();
    if (now >= t) return true;
    const std::int64_t target = std::min(t, now + 50 * kNsPerMs);
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(target / kNsPerS);
    ts.tv_nsec = static_cast<long>(target % kNsPerS);
    const int rc = ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    if (rc != 0 && rc != EINTR) return false;
  }
}

// --- Options ------------------------------------------------------------------------------------

struct Options {
  std::string input;
  std::string pty_link;
  std::string fifo;
  std::string edges;
  std::vector<std::string> line_fifos;  // "LINE=PATH": that line's edges into their own FIFO
  std::string report;
  int port = 0;
  int capture_port = 0;
  std::uint32_t baud = 460'800;
  double speed = 1.0;
  double start_delay_ms = 500.0;
  bool wait_reader = false;
  double hold_ms = 0.0;
  double drain_ms = 500.0;
  double max_block_ms = 200.0;
  int camera_line = 0;
  int pps_line = 1;
  std::uint64_t seed = 1;
  // Faults (recording seconds after the first played event; durations in recording seconds).
  std::optional<double> unplug_at, unplug_for;
  std::optional<double> gap_at, gap_for;
  std::optional<double> garbage_at;
  std::size_t garbage_bytes = 0;
  std::optional<double> burst_at;
  int burst_count = 0;
  double burst_spacing_ms = 0.0;
  std::optional<double> drop_pps_after;
};

// --- What is played -----------------------------------------------------------------------------

struct Chunk {
  std::int64_t t = 0;  // recording time at which it is written
  std::vector<std::uint8_t> bytes;
};

struct Edge {
  std::int64_t t_write = 0;  // recording time at which its line is written (the read time)
  std::int64_t t_edge = 0;   // recording time of the edge itself (the kernel stamp)
  std::uint16_t line = 0;
  bool rising = true;
  bool injected = false;
};

struct Input {
  std::string kind;  // recording, pcap, pcapng, raw
  std::vector<Chunk> chunks;
  std::vector<Edge> edges;
  std::uint64_t other_port_chunks = 0;
  std::uint64_t other_records = 0;
  std::string damage;  // a one-line note if the recording is not clean
};

bool is_recording(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  std::uint8_t magic[8] = {};
  const bool ok = std::fread(magic, 1, 8, f) == 8;
  std::fclose(f);
  return ok && std::equal(magic, magic + 8, rec::kFileMagic.begin());
}

Input load(const Options& o) {
  Input in;
  if (is_recording(o.input)) {
    in.kind = "recording";
    rec::RecordingReader reader;
    std::string error;
    if (!reader.open(o.input, &error)) throw Failure(o.input + ": " + error);
    rec::Record r;
    while (reader.next(r)) {
      if (r.kind == rec::RecordKind::kBytes) {
        if (r.channel != o.port) {
          ++in.other_port_chunks;
          continue;
        }
        in.chunks.push_back(Chunk{r.t_mono_ns, std::move(r.bytes)});
        r.bytes.clear();
      } else if (r.kind == rec::RecordKind::kEdge) {
        Edge e;
        e.t_edge = r.edge.t_kernel_ns;
        e.t_write = std::max(r.edge.t_read_ns, r.edge.t_kernel_ns);
        e.line = r.edge.line;
        e.rising = r.edge.edge == rec::EdgeKind::kRising;
        in.edges.push_back(e);
      } else {
        ++in.other_records;
      }
    }
    const rec::ReadReport& rep = reader.report();
    if (!rep.clean()) {
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "recording not clean: %llu damaged regions, torn tail %s, %llu incomplete "
                    "records (played what is valid)",
                    static_cast<unsigned long long>(rep.damaged_regions),
                    rep.tail_torn ? "yes" : "no",
                    static_cast<unsigned long long>(rep.incomplete_records));
      in.damage = msg;
    }
  } else {
    georef::tools::Capture cap;
    try {
      cap = georef::tools::read_capture(o.input, static_cast<std::uint16_t>(o.capture_port));
    } catch (const georef::tools::CaptureError& e) {
      throw Failure(o.input + ": " + e.what());
    }
    // A damaged pcap/pcapng plays up to the damage, as a damaged recording plays what is valid.
    if (cap.damage) in.damage = georef::tools::describe_damage(*cap.damage);
    if (cap.kind == georef::tools::Capture::Kind::kRaw) {
      // A plain byte file: paced at the baud rate, 10 bits per byte (8N1), in pieces of about
      // 1 ms of line time; each piece is written when its last byte would have arrived.
      in.kind = "raw";
      if (o.baud == 0) throw Failure("--baud: must be > 0");
      const std::vector<std::uint8_t> all = georef::tools::concatenated(cap);
      const std::size_t piece = std::max<std::size_t>(1, o.baud / 10 / 1000);
      for (std::size_t at = 0; at < all.size(); at += piece) {
        const std::size_t n = std::min(piece, all.size() - at);
        const auto end = static_cast<double>(at + n);
        Chunk c;
        c.t = std::llround(end * 10.0 * 1e9 / o.baud);
        c.bytes.assign(all.begin() + static_cast<std::ptrdiff_t>(at),
                       all.begin() + static_cast<std::ptrdiff_t>(at + n));
        in.chunks.push_back(std::move(c));
      }
    } else {
      in.kind = cap.kind == georef::tools::Capture::Kind::kPcap ? "pcap" : "pcapng";
      for (auto& c : cap.chunks) {
        if (c.bytes.empty()) continue;
        in.chunks.push_back(Chunk{c.t_capture_ns, std::move(c.bytes)});
      }
      // Capture order; a packet stamped earlier than its predecessor is written right after it.
      for (std::size_t i = 1; i < in.chunks.size(); ++i)
        in.chunks[i].t = std::max(in.chunks[i].t, in.chunks[i - 1].t);
    }
  }
  return in;
}

// --- Outputs ------------------------------------------------------------------------------------

enum class WriteResult { kWritten, kOverrun, kNoReader, kStopped };

// Writes all of `data` to a non-blocking descriptor, waiting at most `max_block_ns` for room.
// `overrun` (in/out): while set, a chunk that finds no room is dropped at once (a UART overrun).
WriteResult write_chunk(int fd, const std::uint8_t* data, std::size_t n, std::int64_t max_block_ns,
                        bool& overrun, std::size_t& written) {
  written = 0;
  const std::int64_t deadline = georef::hal::monotonic_ns() + (overrun ? 0 : max_block_ns);
  while (written < n) {
    const ssize_t w = ::write(fd, data + written, n - written);
    if (w > 0) {
      written += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) {
      if (g_stop != 0) return WriteResult::kStopped;
      continue;
    }
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      const std::int64_t now = georef::hal::monotonic_ns();
      if (now >= deadline) {
        overrun = true;
        return WriteResult::kOverrun;
      }
      pollfd p{fd, POLLOUT, 0};
      const auto wait_ms = static_cast<int>(std::min<std::int64_t>(
          50, std::max<std::int64_t>(1, (deadline - now + kNsPerMs - 1) / kNsPerMs)));
      ::poll(&p, 1, wait_ms);
      if (g_stop != 0) return WriteResult::kStopped;
      continue;
    }
    return WriteResult::kNoReader;  // EPIPE (FIFO reader left), EIO
  }
  overrun = false;
  return WriteResult::kWritten;
}

// Creates a FIFO if missing; refuses another kind of file.
void ensure_fifo(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISFIFO(st.st_mode)) throw Failure(path + ": exists and is not a FIFO");
    return;
  }
  if (::mkfifo(path.c_str(), 0660) != 0 && errno != EEXIST) throw Failure(errno_text(path));
}

// Opens a FIFO for writing: blocking until a reader opens (wait_reader), else O_RDWR so that the
// open never blocks and a write never fails for want of a reader (the pipe buffers 64 KiB).
// Returns -1 if interrupted by a signal.
int open_fifo(const std::string& path, bool wait_reader) {
  int fd = -1;
  if (wait_reader) {
    do {
      fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    } while (fd < 0 && errno == EINTR && g_stop == 0);
    if (fd < 0 && g_stop != 0) return -1;
  } else {
    fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  }
  if (fd < 0) throw Failure(errno_text(path));
  const int fl = ::fcntl(fd, F_GETFL);
  ::fcntl(fd, F_SETFL, fl | O_NONBLOCK);
  return fd;
}

// A pseudo-terminal pair with LINK -> the slave device; the player keeps a slave descriptor of its
// own open (the "keeper") so that the slave's input queue survives the reader closing and
// reopening, writes never fail for want of a reader, and the unread bytes can be counted.
class Pty {
 public:
  explicit Pty(std::string link) : link_(std::move(link)) {}
  ~Pty() {
    close_pair();
    remove_link();
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  void check_link_free() const {
    struct stat st {};
    if (::lstat(link_.c_str(), &st) == 0 && !S_ISLNK(st.st_mode))
      throw Failure(link_ + ": exists and is not a symlink (not replaced)");
  }

  // Opens a new pair and (re)points the link at its slave atomically (symlink + rename).
  void plug() {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (master_ < 0) throw Failure(errno_text("posix_openpt"));
    if (::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
      throw Failure(errno_text("grantpt/unlockpt"));
    char name[128];
    if (::ptsname_r(master_, name, sizeof name) != 0) throw Failure(errno_text("ptsname"));
    slave_ = name;
    keeper_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
    if (keeper_ < 0) throw Failure(errno_text(slave_));
    termios t{};
    if (::tcgetattr(keeper_, &t) != 0) throw Failure(errno_text("tcgetattr " + slave_));
    ::cfmakeraw(&t);
    ::cfsetispeed(&t, B460800);
    ::cfsetospeed(&t, B460800);
    if (::tcsetattr(keeper_, TCSANOW, &t) != 0) throw Failure(errno_text("tcsetattr " + slave_));
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
    const std::string tmp = link_ + ".tmp." + std::to_string(::getpid());
    ::unlink(tmp.c_str());
    if (::symlink(name, tmp.c_str()) != 0) throw Failure(errno_text(tmp));
    if (::rename(tmp.c_str(), link_.c_str()) != 0) {
      ::unlink(tmp.c_str());
      throw Failure(errno_text(link_));
    }
    linked_ = true;
  }

  // The cable is pulled: the reader's slave sees a hang-up (the master closes), the link goes
  // away (as udev removes a by-id link). Returns the bytes left unread in the slave's queue, which
  // the hang-up discards.
  std::int64_t unplug() {
    const std::int64_t unread = take_unread();
    remove_link();  // first: a reader woken by the hang-up must not find the old slave
    close_pair();
    return unread;
  }

  int fd() const { return master_; }
  const std::string& slave() const { return slave_; }
  const std::string& link() const { return link_; }
  // Bytes in the slave's input queue, not yet read. The poll() first makes the line discipline
  // take what is still in the tty's flip buffer (n_tty_poll flushes the buffer work), so that
  // FIONREAD counts every byte written so far.
  std::int64_t unread() const {
    if (keeper_ < 0) return -1;
    pollfd p{keeper_, POLLIN, 0};
    ::poll(&p, 1, 0);
    int unread = 0;
    if (::ioctl(keeper_, FIONREAD, &unread) != 0) return -1;
    return unread;
  }

  // What the reader has not read, taken out and counted just before a hang-up discards it:
  // FIONREAD sees only the line discipline's 4 KiB, and a reader that drains seldom (georefd's
  // batches) leaves more behind it in the pty's buffer, which moves on only as reads make room.
  // A reader reading at the same time takes some; each byte is counted once, by who reads it.
  std::int64_t take_unread() {
    if (keeper_ < 0) return -1;
    std::int64_t taken = 0;
    std::uint8_t buf[4096];
    for (;;) {
      const ssize_t n = ::read(keeper_, buf, sizeof buf);
      if (n > 0) {
        taken += n;
        continue;
      }
      pollfd p{keeper_, POLLIN, 0};  // waits for the buffer work: what is left comes in
      if (::poll(&p, 1, 0) <= 0 || (p.revents & POLLIN) == 0) return taken;
    }
  }

  void close_pair() {
    if (master_ >= 0) ::close(master_);
    if (keeper_ >= 0) ::close(keeper_);
    master_ = keeper_ = -1;
  }
  // Removes the link if it still points at our slave (never someone else's link).
  void remove_link() {
    if (!linked_) return;
    char target[256];
    const ssize_t n = ::readlink(link_.c_str(), target, sizeof target - 1);
    if (n > 0) {
      target[n] = '\0';
      if (slave_ == target) ::unlink(link_.c_str());
    }
    linked_ = false;
  }

 private:
  std::string link_;
  std::string slave_;
  int master_ = -1;
  int keeper_ = -1;
  bool linked_ = false;
};

// --- Statistics ---------------------------------------------------------------------------------

struct Lateness {
  std::vector<std::int64_t> ns;
  void add(std::int64_t v) { ns.push_back(v); }
  nlohmann::json json() const {
    if (ns.empty()) return {{"count", 0}};
    std::vector<std::int64_t> s = ns;
    std::sort(s.begin(), s.end());
    const std::size_t i99 = std::min(s.size() - 1, (s.size() * 99 + 99) / 100 - 1);
    double sum = 0;
    for (auto v : s) sum += static_cast<double>(v);
    return {{"count", s.size()},
            {"min_ns", s.front()},
            {"mean_ns", std::llround(sum / static_cast<double>(s.size()))},
            {"p50_ns", s[s.size() / 2]},
            {"p99_ns", s[i99]},
            {"max_ns", s.back()}};
  }
  std::string line(const char* what) const {
    const nlohmann::json j = json();
    char buf[200];
    if (ns.empty()) {
      std::snprintf(buf, sizeof buf, "  timing %s: none written\n", what);
    } else {
      std::snprintf(buf, sizeof buf,
                    "  timing %s: %zu writes, late by max %.3f ms, p99 %.3f ms, mean %.3f ms\n",
                    what, ns.size(), j["max_ns"].get<double>() * 1e-6,
                    j["p99_ns"].get<double>() * 1e-6, j["mean_ns"].get<double>() * 1e-6);
    }
    return buf;
  }
};

std::string hex(const std::vector<std::uint8_t>& b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (auto v : b) {
    s.push_back(d[v >> 4]);
    s.push_back(d[v & 15]);
  }
  return s;
}

// --- Checking the options -----------------------------------------------------------------------

// Edge destinations: --line-fifo LINE=PATH first, else --edges.
using LineFifos = std::vector<std::pair<unsigned, std::string>>;

LineFifos parse_line_fifos(const Options& o) {
  LineFifos line_fifos;
  for (const std::string& spec : o.line_fifos) {
    const std::size_t eq = spec.find('=');
    char* end = nullptr;
    const unsigned long line = eq == std::string::npos ? 0 : std::strtoul(spec.c_str(), &end, 10);
    if (eq == std::string::npos || eq == 0 || end != spec.c_str() + eq || eq + 1 == spec.size() ||
        line > 65535)
      throw Failure("--line-fifo '" + spec + "': expected LINE=PATH");
    line_fifos.emplace_back(static_cast<unsigned>(line), spec.substr(eq + 1));
  }
  return line_fifos;
}

bool has_destination(const Options& o, const LineFifos& line_fifos, unsigned line) {
  if (!o.edges.empty()) return true;
  for (const auto& lf : line_fifos)
    if (lf.first == line) return true;
  return false;
}

// Whether the bytes are played (into a pty or a FIFO), not only the edges.
bool plays_bytes(const Options& o) {
  return !o.pty_link.empty() || !o.fifo.empty();
}

// Refuses options that cannot be played, before anything is read or opened. Returns the parsed
// --line-fifo destinations.
LineFifos check_options(const Options& o) {
  if (!(o.speed > 0.0) || !std::isfinite(o.speed)) throw Failure("--speed: must be > 0");
  LineFifos line_fifos = parse_line_fifos(o);
  if (o.pty_link.empty() && o.fifo.empty() && o.edges.empty() && line_fifos.empty())
    throw Failure(
        "nothing to play into: give --pty LINK, --fifo PATH, --edges PATH and/or --line-fifo");
  if (!o.pty_link.empty() && !o.fifo.empty()) throw Failure("--pty and --fifo: give one");
  if (o.unplug_at && !plays_bytes(o)) throw Failure("--unplug-at needs --pty or --fifo");
  if (o.unplug_at && !(*o.unplug_for > 0.0)) throw Failure("--unplug-for: must be > 0");
  if (o.gap_at && !(*o.gap_for > 0.0)) throw Failure("--gap-for: must be > 0");
  if (o.burst_at && !has_destination(o, line_fifos, static_cast<unsigned>(o.camera_line)))
    throw Failure("--burst-at needs --edges or --line-fifo for the camera line");
  if (o.burst_at && (o.burst_count <= 0 || o.burst_spacing_ms < 0.0))
    throw Failure("--burst-count: must be > 0, --burst-spacing-ms >= 0");
  return line_fifos;
}

// Loads the input, warns if it is damaged, refuses it if nothing is left to play.
Input open_input(const Options& o) {
  Input in = load(o);
  if (!in.damage.empty())
    std::fprintf(stderr, "georef-play: %s: %s\n", o.input.c_str(), in.damage.c_str());
  if (in.chunks.empty() && in.edges.empty()) throw Failure(o.input + ": nothing to play");
  return in;
}

// --- The schedule -------------------------------------------------------------------------------

enum class EventKind : std::uint8_t {
  kUnplug = 0,
  kReplug = 1,
  kGarbage = 2,
  kEdge = 3,
  kChunk = 4
};
struct Event {
  std::int64_t t = 0;
  EventKind kind = EventKind::kChunk;
  std::size_t index = 0;
};

// What is played, in recording time, with the faults applied to it.
struct Schedule {
  std::int64_t t0 = 0;
  std::vector<Chunk> chunks;
  std::vector<Edge> edges;
  std::vector<std::uint8_t> garbage;
  std::vector<Event> events;         // in time order; `index` into chunks or edges
  std::uint64_t edges_unrouted = 0;  // edges of lines with no destination: not played
  std::uint64_t unplug_chunks = 0, unplug_bytes = 0;
  nlohmann::json injected = nlohmann::json::object();  // the faults counted so far

  // The recording time `s` seconds after t0.
  std::int64_t at(double s) const { return t0 + std::llround(s * 1e9); }
};

// t0: the first event of the input (a byte chunk of the port or an edge).
std::int64_t first_event_time(const Input& in) {
  std::int64_t t0 = INT64_MAX;
  if (!in.chunks.empty()) t0 = in.chunks.front().t;
  for (const Edge& e : in.edges) t0 = std::min({t0, e.t_edge, e.t_write});
  return t0;
}

// Edges: dropped PPS, injected bursts, then only those of lines with a destination.
void schedule_edges(const Options& o, const LineFifos& line_fifos, const Input& in, Schedule& s) {
  std::vector<Edge>& edges = s.edges;
  std::uint64_t pps_dropped = 0;
  for (const Edge& e : in.edges) {
    if (o.drop_pps_after && e.line == o.pps_line && e.t_edge >= s.at(*o.drop_pps_after)) {
      ++pps_dropped;
      continue;
    }
    edges.push_back(e);
  }
  if (o.drop_pps_after)
    s.injected["drop_pps"] = {
        {"after_s", *o.drop_pps_after}, {"line", o.pps_line}, {"edges_dropped", pps_dropped}};
  if (o.burst_at) {
    for (int k = 0; k < o.burst_count; ++k) {
      Edge e;
      e.t_edge = e.t_write = s.at(*o.burst_at) + std::llround(k * o.burst_spacing_ms * 1e6);
      e.line = static_cast<std::uint16_t>(o.camera_line);
      e.injected = true;
      edges.push_back(e);
    }
    std::stable_sort(edges.begin(), edges.end(),
                     [](const Edge& a, const Edge& b) { return a.t_write < b.t_write; });
  }
  std::vector<Edge> routed;
  for (const Edge& e : edges) {
    if (has_destination(o, line_fifos, e.line)) {
      routed.push_back(e);
    } else {
      ++s.edges_unrouted;
    }
  }
  edges.swap(routed);
}

// Byte chunks: the gap and the unplugged span drop theirs. Then the garbage to insert.
void schedule_bytes(const Options& o, Input& in, Schedule& s) {
  const bool serial = plays_bytes(o);
  std::uint64_t gap_chunks = 0, gap_bytes = 0;
  if (serial) {
    for (Chunk& c : in.chunks) {
      if (o.gap_at && c.t >= s.at(*o.gap_at) && c.t < s.at(*o.gap_at + *o.gap_for)) {
        ++gap_chunks;
        gap_bytes += c.bytes.size();
        continue;
      }
      if (o.unplug_at && c.t >= s.at(*o.unplug_at) && c.t < s.at(*o.unplug_at + *o.unplug_for)) {
        ++s.unplug_chunks;
        s.unplug_bytes += c.bytes.size();
        continue;
      }
      s.chunks.push_back(std::move(c));
    }
  }
  if (o.gap_at)
    s.injected["gap"] = {{"at_s", *o.gap_at},
                         {"for_s", *o.gap_for},
                         {"chunks_dropped", gap_chunks},
                         {"bytes_dropped", gap_bytes}};
  if (o.garbage_at && serial) {
    std::mt19937_64 rng(o.seed);
    s.garbage.resize(o.garbage_bytes);
    for (auto& b : s.garbage) b = static_cast<std::uint8_t>(rng() >> 56);
  }
}

// Every chunk, edge and fault as one event, in time order (on a tie: by kind, as EventKind lists
// them).
void schedule_events(const Options& o, Schedule& s) {
  std::vector<Event>& events = s.events;
  events.reserve(s.chunks.size() + s.edges.size() + 3);
  for (std::size_t i = 0; i < s.chunks.size(); ++i)
    events.push_back({s.chunks[i].t, EventKind::kChunk, i});
  for (std::size_t i = 0; i < s.edges.size(); ++i)
    events.push_back({s.edges[i].t_write, EventKind::kEdge, i});
  if (o.unplug_at) {
    events.push_back({s.at(*o.unplug_at), EventKind::kUnplug, 0});
    events.push_back({s.at(*o.unplug_at + *o.unplug_for), EventKind::kReplug, 0});
  }
  if (o.garbage_at && plays_bytes(o))
    events.push_back({s.at(*o.garbage_at), EventKind::kGarbage, 0});
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    return a.t != b.t ? a.t < b.t : a.kind < b.kind;
  });
}

// Takes the input's chunks (`in.chunks` is left moved from).
Schedule make_schedule(const Options& o, const LineFifos& line_fifos, Input& in) {
  Schedule s;
  s.t0 = first_event_time(in);
  schedule_edges(o, line_fifos, in, s);
  schedule_bytes(o, in, s);
  schedule_events(o, s);
  return s;
}

// --- Opening the outputs ------------------------------------------------------------------------

// The serial output (a pty or a FIFO) and the edge FIFOs. Not closed by a destructor: on an error
// only the pty is cleaned up (the link removed), as the process exits anyway.
struct Outputs {
  std::optional<Pty> pty;
  int serial_fd = -1, edge_fd = -1;
  std::vector<std::pair<unsigned, int>> line_fds;

  int serial_out() const { return pty ? pty->fd() : serial_fd; }
  int edge_fd_for(unsigned line) const {
    for (const auto& lf : line_fds)
      if (lf.first == line) return lf.second;
    return edge_fd;
  }
  void close_all() {
    if (serial_fd >= 0) ::close(serial_fd);
    if (edge_fd >= 0) ::close(edge_fd);
    serial_fd = edge_fd = -1;
    for (auto& lf : line_fds) {
      if (lf.second >= 0) ::close(lf.second);
      lf.second = -1;
    }
    pty.reset();
  }
};

// Opens the outputs in order (pty, FIFOs, edge FIFOs); a signal while waiting for a FIFO's reader
// leaves the rest unopened (-1).
void open_outputs(const Options& o, const LineFifos& line_fifos, Outputs& out) {
  if (!o.pty_link.empty()) {
    out.pty.emplace(o.pty_link);
    out.pty->check_link_free();
    out.pty->plug();
    std::printf("georef-play: pty %s -> %s\n", o.pty_link.c_str(), out.pty->slave().c_str());
  }
  if (!o.fifo.empty()) ensure_fifo(o.fifo);
  if (!o.edges.empty()) ensure_fifo(o.edges);
  if (!o.fifo.empty()) {
    out.serial_fd = open_fifo(o.fifo, o.wait_reader);
    if (out.serial_fd >= 0) std::printf("georef-play: fifo %s\n", o.fifo.c_str());
  }
  if (!o.edges.empty() && g_stop == 0) {
    out.edge_fd = open_fifo(o.edges, o.wait_reader);
    if (out.edge_fd >= 0) std::printf("georef-play: edges %s\n", o.edges.c_str());
  }
  for (const auto& lf : line_fifos) {
    if (g_stop != 0) break;
    ensure_fifo(lf.second);
    const int fd = open_fifo(lf.second, o.wait_reader);
    if (fd >= 0) std::printf("georef-play: line %u edges %s\n", lf.first, lf.second.c_str());
    out.line_fds.emplace_back(lf.first, fd);
  }
}

// --- The pacing loop ----------------------------------------------------------------------------

// What the pacing loop counts.
struct Counts {
  Lateness byte_late, edge_late;
  std::uint64_t chunks_written = 0, bytes_written = 0, edges_written = 0, injected_edges = 0;
  std::uint64_t overrun_chunks = 0, overrun_bytes = 0, no_reader_bytes = 0, edges_lost = 0;
  std::int64_t unread_at_unplug = 0, hangup_mono = 0, replug_mono = 0;
  std::uint64_t bytes_before_unplug = 0, garbage_offset = 0;
};

// Plays the schedule's events, each when CLOCK_MONOTONIC reaches start + (t - t0) / speed.
class Pacer {
 public:
  Pacer(const Options& o, const Schedule& s, Outputs& out, std::int64_t start)
      : o_(o), s_(s), out_(out), start_(start), max_block_(std::llround(o.max_block_ms * 1e6)) {}

  // Until the last event or a signal.
  void run() {
    for (const Event& ev : s_.events) {
      const std::int64_t scheduled = mono_of(ev.t);
      if (!sleep_until(scheduled)) break;
      switch (ev.kind) {
        case EventKind::kChunk: {
          reopen_fifo_if_needed();
          const Chunk& c = s_.chunks[ev.index];
          write_bytes(c.bytes.data(), c.bytes.size(), scheduled);
          break;
        }
        case EventKind::kGarbage:
          c_.garbage_offset = c_.bytes_written;
          write_bytes(s_.garbage.data(), s_.garbage.size(), scheduled);
          break;
        case EventKind::kEdge:
          write_edge(s_.edges[ev.index], scheduled);
          break;
        case EventKind::kUnplug:
          unplug();
          break;
        case EventKind::kReplug:
          replug();
          break;
      }
    }
  }

  Counts take_counts() { return std::move(c_); }

 private:
  std::int64_t mono_of(std::int64_t t) const {
    return start_ + std::llround(static_cast<double>(t - s_.t0) / o_.speed);
  }

  void write_bytes(const std::uint8_t* data, std::size_t n, std::int64_t scheduled) {
    const int fd = out_.serial_out();
    if (fd < 0) {
      c_.no_reader_bytes += n;
      return;
    }
    std::size_t written = 0;
    const WriteResult r = write_chunk(fd, data, n, max_block_, overrun_, written);
    c_.byte_late.add(georef::hal::monotonic_ns() - scheduled);
    c_.bytes_written += written;
    if (r == WriteResult::kOverrun) {
      ++c_.overrun_chunks;
      c_.overrun_bytes += n - written;
    } else if (r == WriteResult::kNoReader) {
      c_.no_reader_bytes += n - written;
      // The FIFO's reader left: wait for the next.
      if (!out_.pty && out_.serial_fd >= 0 && o_.wait_reader) {
        ::close(out_.serial_fd);
        out_.serial_fd = ::open(o_.fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);  // -1: ENXIO
      }
    }
    if (written == n) ++c_.chunks_written;
  }

  void reopen_fifo_if_needed() {
    if (!out_.pty && out_.serial_fd < 0 && !o_.fifo.empty() && !unplugged_)
      out_.serial_fd = ::open(o_.fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
  }

  void write_edge(const Edge& e, std::int64_t scheduled) {
    char line[96];
    const int n =
        std::snprintf(line, sizeof line, "edge %u %s %" PRId64 "\n", static_cast<unsigned>(e.line),
                      e.rising ? "rise" : "fall", mono_of(e.t_edge));
    const ssize_t w = ::write(out_.edge_fd_for(e.line), line, static_cast<std::size_t>(n));
    c_.edge_late.add(georef::hal::monotonic_ns() - scheduled);
    if (w == n) {
      ++c_.edges_written;
      c_.injected_edges += e.injected ? 1 : 0;
    } else {
      ++c_.edges_lost;  // the pipe is full (nobody reads) or a partial write
    }
  }

  void unplug() {
    c_.bytes_before_unplug = c_.bytes_written;
    if (out_.pty) {
      c_.unread_at_unplug = out_.pty->unplug();
    } else if (out_.serial_fd >= 0) {
      ::close(out_.serial_fd);
      out_.serial_fd = -1;
    }
    unplugged_ = true;
    c_.hangup_mono = georef::hal::monotonic_ns();
    std::printf("georef-play: unplugged at mono_ns=%" PRId64 "\n", c_.hangup_mono);
    std::fflush(stdout);
  }

  void replug() {
    if (out_.pty) {
      out_.pty->plug();
      std::printf("georef-play: replugged %s -> %s\n", out_.pty->link().c_str(),
                  out_.pty->slave().c_str());
    } else {
      out_.serial_fd = open_fifo(o_.fifo, o_.wait_reader);
    }
    unplugged_ = false;
    c_.replug_mono = georef::hal::monotonic_ns();
    std::fflush(stdout);
  }

  const Options& o_;
  const Schedule& s_;
  Outputs& out_;
  const std::int64_t start_;
  const std::int64_t max_block_;
  bool overrun_ = false;
  bool unplugged_ = false;
  Counts c_;
};

// Prints the mapping of recording time onto CLOCK_MONOTONIC; returns the start, --start-delay-ms
// from now.
std::int64_t announce_start(const Options& o, std::int64_t t0) {
  const std::int64_t start = georef::hal::monotonic_ns() + std::llround(o.start_delay_ms * 1e6);
  std::printf("georef-play: start_mono_ns=%" PRId64 " t0_ns=%" PRId64 " speed=%.17g\n", start, t0,
              o.speed);
  std::fflush(stdout);
  return start;
}

// The end: let the reader drain the pty (a hang-up discards what it has not read), then hold.
// Returns the bytes left unread in the pty (-1 without one).
std::int64_t drain_and_hold(const Options& o, Outputs& out) {
  if (out.pty && g_stop == 0) {
    const std::int64_t drain_end = georef::hal::monotonic_ns() + std::llround(o.drain_ms * 1e6);
    while (g_stop == 0 && out.pty->unread() > 0 && georef::hal::monotonic_ns() < drain_end)
      sleep_until(georef::hal::monotonic_ns() + kNsPerMs);
  }
  if (g_stop == 0 && o.hold_ms > 0)
    sleep_until(georef::hal::monotonic_ns() + std::llround(o.hold_ms * 1e6));
  return out.pty ? out.pty->take_unread() : -1;
}

// --- The report ---------------------------------------------------------------------------------

// How the play went: its span on CLOCK_MONOTONIC, the counts, the faults injected.
struct Outcome {
  std::int64_t start = 0, end = 0;
  std::int64_t unread_at_end = -1;
  Counts counts;
  nlohmann::json injected;
};

// The schedule's faults with what the pacing loop counted of the unplug, garbage and burst.
nlohmann::json injected_faults(const Options& o, const Schedule& s, const Counts& c) {
  nlohmann::json injected = s.injected;
  if (o.unplug_at) {
    injected["unplug"] = {{"at_s", *o.unplug_at},
                          {"for_s", *o.unplug_for},
                          {"chunks_dropped", s.unplug_chunks},
                          {"bytes_dropped", s.unplug_bytes},
                          {"bytes_written_before", c.bytes_before_unplug},
                          {"bytes_unread_at_unplug", c.unread_at_unplug},
                          {"unplug_mono_ns", c.hangup_mono},
                          {"replug_mono_ns", c.replug_mono}};
  }
  if (o.garbage_at && plays_bytes(o)) {
    injected["garbage"] = {{"at_s", *o.garbage_at},
                           {"bytes", s.garbage.size()},
                           {"seed", o.seed},
                           {"stream_offset", c.garbage_offset},
                           {"hex", hex(s.garbage)}};
  }
  if (o.burst_at) {
    injected["burst"] = {{"at_s", *o.burst_at},
                         {"count", o.burst_count},
                         {"spacing_ms", o.burst_spacing_ms},
                         {"line", o.camera_line},
                         {"edges_written", c.injected_edges}};
  }
  return injected;
}

void print_summary(const Options& o, const Input& in, const Outcome& r) {
  const Counts& c = r.counts;
  std::printf("georef-play: %s (%s): %llu chunks, %llu bytes, %llu edges written in %.3f s%s\n",
              o.input.c_str(), in.kind.c_str(), static_cast<unsigned long long>(c.chunks_written),
              static_cast<unsigned long long>(c.bytes_written),
              static_cast<unsigned long long>(c.edges_written),
              static_cast<double>(r.end - r.start) * 1e-9, g_stop != 0 ? " (stopped)" : "");
  std::fputs(c.byte_late.line("bytes").c_str(), stdout);
  std::fputs(c.edge_late.line("edges").c_str(), stdout);
  if (c.overrun_bytes + c.no_reader_bytes + c.edges_lost > 0)
    std::printf("  lost: %llu bytes to overruns (%llu chunks), %llu without a reader, %llu edges\n",
                static_cast<unsigned long long>(c.overrun_bytes),
                static_cast<unsigned long long>(c.overrun_chunks),
                static_cast<unsigned long long>(c.no_reader_bytes),
                static_cast<unsigned long long>(c.edges_lost));
  for (auto it = r.injected.begin(); it != r.injected.end(); ++it)
    std::printf("  injected %s: %s\n", it.key().c_str(), it.value().dump().c_str());
  std::fflush(stdout);
}

// --report FILE: written as FILE.tmp, then renamed over FILE.
void write_report(const Options& o, const Input& in, const Schedule& s, const Outcome& r) {
  const Counts& c = r.counts;
  nlohmann::json j = {{"input", o.input},
                      {"kind", in.kind},
                      {"port", o.port},
                      {"speed", o.speed},
                      {"start_mono_ns", r.start},
                      {"t0_ns", s.t0},
                      {"end_mono_ns", r.end},
                      {"stopped", g_stop != 0},
                      {"chunks_written", c.chunks_written},
                      {"bytes_written", c.bytes_written},
                      {"edges_written", c.edges_written},
                      {"other_port_chunks", in.other_port_chunks},
                      {"overrun_chunks", c.overrun_chunks},
                      {"overrun_bytes", c.overrun_bytes},
                      {"no_reader_bytes", c.no_reader_bytes},
                      {"edges_lost", c.edges_lost},
                      {"edges_unrouted", s.edges_unrouted},
                      {"bytes_unread_at_end", r.unread_at_end},
                      {"timing_bytes", c.byte_late.json()},
                      {"timing_edges", c.edge_late.json()},
                      {"injected", r.injected}};
  const std::string tmp = o.report + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << j.dump(2) << "\n";
    if (!f) throw Failure(tmp + ": write failed");
  }
  if (std::rename(tmp.c_str(), o.report.c_str()) != 0) throw Failure(errno_text(o.report));
}

// --- Playing ------------------------------------------------------------------------------------

int play(const Options& o) {
  const LineFifos line_fifos = check_options(o);
  Input in = open_input(o);
  const Schedule s = make_schedule(o, line_fifos, in);

  Outputs out;
  open_outputs(o, line_fifos, out);
  Outcome r;
  r.start = announce_start(o, s.t0);
  Pacer pacer(o, s, out, r.start);
  pacer.run();
  r.unread_at_end = drain_and_hold(o, out);
  r.end = georef::hal::monotonic_ns();
  out.close_all();

  r.counts = pacer.take_counts();
  r.injected = injected_faults(o, s, r.counts);
  print_summary(o, in, r);
  if (!o.report.empty()) write_report(o, in, s, r);
  if (g_stop != 0) return 128 + g_stop;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "georef-play: plays a georefd recording (.grec) or a receiver capture (raw bytes paced at "
      "--baud, pcap/pcapng at packet times) into a pseudo-terminal (--pty LINK) or a FIFO at the "
      "original timing; recorded edges go into an edge FIFO (--edges) as lines 'edge <line> "
      "<rise|fall> <t_mono_ns>'. Fault times are recording seconds after the first event.",
      "georef-play"};
  app.set_version_flag("--version", "georef-play 0.1.0");
  app.add_option("input", o.input, "recording (.grec) or capture file")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--pty", o.pty_link, "create a pty pair; LINK becomes a symlink to its slave");
  app.add_option("--fifo", o.fifo, "write the bytes into this FIFO (created if missing)");
  app.add_option("--edges", o.edges, "write the edges into this FIFO (created if missing)");
  app.add_option("--line-fifo", o.line_fifos,
                 "LINE=PATH: that line's edges into their own FIFO instead (repeatable)");
  app.add_option("--port", o.port, "recording: the port whose bytes are played")
      ->capture_default_str();
  app.add_option("--capture-port", o.capture_port, "pcap/pcapng: only this UDP/TCP port");
  app.add_option("--baud", o.baud, "raw capture: line rate, 10 bits per byte")
      ->capture_default_str();
  app.add_option("--speed", o.speed, "playback speed factor")->capture_default_str();
  app.add_option("--start-delay-ms", o.start_delay_ms, "wait before the first event")
      ->capture_default_str();
  app.add_flag("--wait-reader", o.wait_reader, "FIFOs: block until a reader opens them");
  app.add_option("--hold-ms", o.hold_ms, "keep the outputs open this long at the end")
      ->capture_default_str();
  app.add_option("--drain-ms", o.drain_ms,
                 "pty: at the end, wait at most this long for the reader to empty the queue")
      ->capture_default_str();
  app.add_option("--max-block-ms", o.max_block_ms,
                 "longest wait for room in the pty/FIFO before a chunk's rest is dropped")
      ->capture_default_str();
  app.add_option("--camera-line", o.camera_line, "line of the injected burst edges")
      ->capture_default_str();
  app.add_option("--pps-line", o.pps_line, "line of the PPS edges (--drop-pps-after)")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the garbage bytes")->capture_default_str();
  app.add_option("--report", o.report, "write counts, timing and injected faults as JSON");
  auto* ua = app.add_option("--unplug-at", o.unplug_at, "S: pull the cable (hang-up)");
  auto* uf = app.add_option("--unplug-for", o.unplug_for, "S: ... for this long (bytes lost)");
  ua->needs(uf);
  uf->needs(ua);
  auto* ga = app.add_option("--gap-at", o.gap_at, "S: drop the byte chunks of a span");
  auto* gf = app.add_option("--gap-for", o.gap_for, "S: ... this long");
  ga->needs(gf);
  gf->needs(ga);
  auto* ka = app.add_option("--garbage-at", o.garbage_at, "S: insert random bytes");
  auto* kb = app.add_option("--garbage-bytes", o.garbage_bytes, "N: ... this many");
  ka->needs(kb);
  kb->needs(ka);
  auto* ba = app.add_option("--burst-at", o.burst_at, "S: extra camera edges");
  auto* bc = app.add_option("--burst-count", o.burst_count, "N: ... this many");
  auto* bs = app.add_option("--burst-spacing-ms", o.burst_spacing_ms, "X: ... this far apart");
  ba->needs(bc);
  bc->needs(ba);
  bs->needs(ba);
  app.add_option("--drop-pps-after", o.drop_pps_after, "S: stop sending PPS edges");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: sleeps, opens and writes return EINTR
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  ::signal(SIGPIPE, SIG_IGN);

  try {
    return play(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "georef-play: %s\n", e.what());
    return 1;
  }
}
