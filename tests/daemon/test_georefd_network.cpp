// georefd reading its receiver over the network: a simulated Applanix flight with receiver
// marks (georef-simstream) played at 4x speed by a loopback TCP server (kind = "tcp") with the
// connection dropped mid-flight, and by a UDP sender (kind = "udp"), one datagram per frame. The
// real daemon binary runs on loopback only; its recording must replay to the same EO log byte for
// byte (every byte read is recorded whatever the kind), and its status line must count the
// network's events.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/georefd_harness.hpp"
#include "georef/core/decode/decoder_set.hpp"
#include "georef/firmware/recording_reader.hpp"

namespace georef::test {
namespace {

struct Frame {
  std::int64_t t_ns = 0;
  std::vector<std::uint8_t> bytes;
};

// The simulated receiver's frames (port 0 of the simulator's recording) with their host times.
std::vector<Frame> frames_of(const std::string& grec) {
  std::vector<Frame> out;
  firmware::rec::RecordingReader reader;
  std::string error;
  if (!reader.open(grec, &error)) {
    ADD_FAILURE() << error;
    return out;
  }
  firmware::rec::Record r;
  while (reader.next(r)) {
    if (r.kind == firmware::rec::RecordKind::kBytes && r.channel == 0)
      out.push_back({r.t_mono_ns, r.bytes});
  }
  return out;
}

// Sleeps until frame `i`'s time at `speed`, counted from `start`.
void wait_for_frame(const std::vector<Frame>& frames, std::size_t i, double speed,
                    std::chrono::steady_clock::time_point start) {
  const auto offset = std::chrono::nanoseconds(
      static_cast<std::int64_t>(static_cast<double>(frames[i].t_ns - frames[0].t_ns) / speed));
  std::this_thread::sleep_until(start + offset);
}

// The receiver marks in frames [from, to): each must give one EO record.
std::size_t marks_in(const std::vector<Frame>& frames, std::size_t from, std::size_t to) {
  struct Marks : core::decode::RecordSink {
    std::size_t n = 0;
    void on_event(const core::decode::EventMark&) override { ++n; }
  } sink;
  core::decode::DecoderSet set(core::decode::ProtocolSelection::kApplanix);
  for (std::size_t i = from; i < to; ++i)
    set.feed(frames[i].bytes.data(), frames[i].bytes.size(), sink);
  return sink.n;
}

std::string config_text(const std::string& dir, const std::string& kind, const std::string& path,
                        const std::string& receiver_extra) {
  return "[receiver]\npath = \"" + path + "\"\nkind = \"" + kind + "\"\nprotocol = \"applanix\"\n" +
         receiver_extra +
         "\n[camera]\nsource = \"marks\"\n\n[pps]\nsource = \"none\"\n\n[frame]\n"
         "origin_lat_deg = 45.2\norigin_lon_deg = 9.15\n\n[output]\neo_log = \"" +
         dir +
         "/eo.jsonl\"\nformat = \"jsonl\"\nstatus_interval_s = 0\n\n[recorder]\ndirectory = \"" +
         dir + "/rec\"\nflush_interval_ms = 100\n";
}

// Waits until the daemon's log says it started (its port is bound or being connected).
bool wait_started(const std::string& log_path, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    if (slurp(log_path).find("georefd: started") != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::size_t lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// Stops the daemon (SIGTERM: drain, close the recording), then replays its recording.
void stop_and_check_replay(Process& daemon, const std::string& dir, const std::string& log_path) {
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(60.0));
  ASSERT_EQ(daemon.exit_code(), 0) << slurp(log_path);
  std::string recording;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/rec")) {
    recording = e.path().string();
  }
  ASSERT_FALSE(recording.empty());
  const std::string replayed = dir + "/replayed.jsonl";
  ASSERT_EQ(run({kGeoref, "replay", recording, "-o", replayed}, dir + "/replay.log"), 0)
      << slurp(dir + "/replay.log");
  EXPECT_EQ(slurp(replayed), slurp(dir + "/eo.jsonl")) << "the replay twin of a network flight";
}

int tcp_listener() {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int on = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 4) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

std::uint16_t local_port(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

int accept_within(int listener, int timeout_ms) {
  pollfd p{listener, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) != 1) return -1;
  return ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
}

bool send_frame(int fd, const std::vector<std::uint8_t>& b) {
  std::size_t at = 0;
  while (at < b.size()) {
    const ssize_t n = ::send(fd, b.data() + at, b.size() - at, MSG_NOSIGNAL);
    if (n <= 0) return false;
    at += static_cast<std::size_t>(n);
  }
  return true;
}

// TCP: the receiver's connection drops at 40 % of the flight, a second of stream is lost, and the
// daemon reconnects. Every mark sent gets its EO record once; the recording replays to the same
// log; the status line counts 2 connects, 1 reconnect and the drops.
TEST(GeorefdNetwork, TcpFlightWithADropReplaysByteForByte) {
  const std::string dir = fresh_dir("network_tcp");
  ASSERT_TRUE(simulate(dir, 24.0, {"--protocol", "applanix"}));
  const std::vector<Frame> frames = frames_of(dir + "/sim/flight.grec");
  ASSERT_GT(frames.size(), 1000u);
  const int listener = tcp_listener();
  ASSERT_GE(listener, 0);
  const std::string path = "127.0.0.1:" + std::to_string(local_port(listener));
  {
    std::ofstream f(dir + "/georefd.toml");
    f << config_text(dir, "tcp", path, "silence_timeout_ms = 1000\n");
  }
  const std::string log_path = dir + "/georefd.log";
  Process daemon;
  ASSERT_TRUE(daemon.start({kGeorefd, "--config", dir + "/georefd.toml"}, log_path));

  const double speed = 4.0;
  const std::size_t cut = frames.size() * 2 / 5;
  // About a second of flight lost while the connection is down (at 200 Hz).
  const std::size_t resume = std::min(frames.size(), cut + 200);
  int c = accept_within(listener, 20'000);
  ASSERT_GE(c, 0) << slurp(log_path);
  auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < cut; ++i) {
    wait_for_frame(frames, i, speed, start);
    ASSERT_TRUE(send_frame(c, frames[i].bytes));
  }
  ::close(c);  // the drop
  c = accept_within(listener, 20'000);
  ASSERT_GE(c, 0) << "no reconnect: " << slurp(log_path);
  start = std::chrono::steady_clock::now() -
          std::chrono::nanoseconds(static_cast<std::int64_t>(
              static_cast<double>(frames[resume].t_ns - frames[0].t_ns) / speed));
  for (std::size_t i = resume; i < frames.size(); ++i) {
    wait_for_frame(frames, i, speed, start);
    ASSERT_TRUE(send_frame(c, frames[i].bytes));
  }
  // Let the last bytes and the EO after them come out, then stop.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(daemon.signal(SIGUSR1));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::string status = slurp(log_path);
  ::close(c);
  ::close(listener);
  stop_and_check_replay(daemon, dir, log_path);

  const std::string eo = slurp(dir + "/eo.jsonl");
  // Every mark sent gets its record; the marks of the lost second are gone with their bytes.
  const std::size_t sent = marks_in(frames, 0, cut) + marks_in(frames, resume, frames.size());
  EXPECT_GE(sent, 8u);
  EXPECT_EQ(lines(eo), sent) << eo.substr(0, 400);
  EXPECT_NE(eo.find("\"source\":\"mark1\""), std::string::npos);
  EXPECT_NE(status.find("tcp: connected, 2 connects (1 reconnects)"), std::string::npos) << status;
  EXPECT_EQ(status_number(status, "reopens"), 1) << status;
  std::printf("TCP flight: %zu EO records%s", lines(eo),
              status.substr(status.rfind("; tcp: ")).c_str());
}

// UDP: one datagram per frame at 4x speed; nothing dropped with the default buffer, the EO log
// has every mark, the recording replays to it, and the status line counts the datagrams.
TEST(GeorefdNetwork, UdpFlightReplaysByteForByte) {
  const std::string dir = fresh_dir("network_udp");
  ASSERT_TRUE(simulate(dir, 16.0, {"--protocol", "applanix"}));
  const std::vector<Frame> frames = frames_of(dir + "/sim/flight.grec");
  ASSERT_GT(frames.size(), 1000u);
  // A free port (bound and released; loopback only).
  const int probe = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(probe, reinterpret_cast<sockaddr*>(&a), sizeof a);
  const std::uint16_t port = local_port(probe);
  ::close(probe);
  {
    std::ofstream f(dir + "/georefd.toml");
    f << config_text(dir, "udp", "127.0.0.1:" + std::to_string(port),
                     "udp_receive_buffer_bytes = 1048576\n");
  }
  const std::string log_path = dir + "/georefd.log";
  Process daemon;
  ASSERT_TRUE(daemon.start({kGeorefd, "--config", dir + "/georefd.toml"}, log_path));
  ASSERT_TRUE(wait_started(log_path, 20.0)) << slurp(log_path);
  const int tx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  a.sin_port = htons(port);
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    wait_for_frame(frames, i, 4.0, start);
    ::sendto(tx, frames[i].bytes.data(), frames[i].bytes.size(), 0, reinterpret_cast<sockaddr*>(&a),
             sizeof a);
  }
  ::close(tx);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(daemon.signal(SIGUSR1));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::string status = slurp(log_path);
  stop_and_check_replay(daemon, dir, log_path);

  const std::string eo = slurp(dir + "/eo.jsonl");
  EXPECT_EQ(lines(eo), marks_in(frames, 0, frames.size())) << eo.substr(0, 400);
  EXPECT_NE(
      status.find("udp: " + std::to_string(frames.size()) + " datagrams, 0 dropped by the kernel"),
      std::string::npos)
      << status;
  std::printf("UDP flight: %zu frames sent, %zu EO records%s", frames.size(), lines(eo),
              status.substr(status.rfind("; udp: ")).c_str());
}

}  // namespace
}  // namespace georef::test
