// TcpStream and UdpStream on loopback with the real captures: the NovAtel SPAN TCP stream
// (swri_corrimudata.pcapng) and a NovAtel binary file through a loopback TCP server, the Applanix
// POS display-port broadcast (clearpath_basic_data_smoke.pcap) through a UDP sender; the bytes
// read feed core::decode::DecoderSet and must give what decoding the capture's payloads directly
// gives (`georef decode`). Then the faults: a drop and reconnect mid-flight, a receiver that goes
// silent, a peer that vanishes (half-open), a UDP burst beyond a small socket buffer.
//
// Timing: every wait is a poll loop with a deadline; the only timing assertions are bounds
// derived from the configured periods plus a generous margin (a loaded 2-core machine).
#include "support/fixtures.hpp"

#include <georef/core/decode/decoder_set.hpp>
#include <georef/hal/tcp_stream.hpp>
#include <georef/hal/udp_stream.hpp>

#include <common/capture_file.hpp>

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace georef::hal {
namespace {

using Bytes = std::vector<std::uint8_t>;
constexpr DurationNs kMs = core::kNsPerMillisecond;
// What a loaded machine may add to any configured period before a test calls it a failure.
constexpr DurationNs kMarginNs = 3 * core::kNsPerSecond;

std::string fixture_path(const std::string& relative) {
  return (test::fixtures_dir() / relative).string();
}

// Every record as a line of its values: two decodes are the same when these lists are.
struct RecordingSink : core::decode::RecordSink {
  std::vector<std::string> lines;
  void on_nav(const core::decode::NavRecord& r) override {
    std::ostringstream s;
    s.precision(17);
    s << "nav " << static_cast<int>(r.protocol) << ' ' << r.message_id << ' ' << r.t_gps.ns << ' '
      << r.time_valid << ' ' << r.fields << ' ' << r.position.lat_rad << ' ' << r.position.lon_rad
      << ' ' << r.position.h_ell_m << ' ' << r.attitude.roll_rad << ' ' << r.attitude.pitch_rad
      << ' ' << r.attitude.heading_rad << ' ' << static_cast<int>(r.status);
    lines.push_back(s.str());
  }
  void on_time(const core::decode::TimeFix& f) override {
    lines.push_back("time " + std::to_string(f.message_id) + ' ' + std::to_string(f.t_gps.ns) +
                    ' ' + std::to_string(f.gps_minus_utc_s));
  }
  void on_event(const core::decode::EventMark& m) override {
    lines.push_back("event " + std::to_string(m.t_gps.ns));
  }
  void on_status(const core::decode::StatusNote& n) override {
    lines.push_back(std::string("status ") + n.text);
  }
};

struct Decoded {
  std::vector<std::string> records;
  std::uint64_t frames = 0, checksum_failures = 0, bytes_skipped = 0, bytes_in = 0;
};

// The decoder set in `auto`, fed in the given pieces; the counters of the decoder that locked.
Decoded decode(const std::vector<Bytes>& pieces) {
  core::decode::DecoderSet set(core::decode::ProtocolSelection::kAuto);
  RecordingSink sink;
  for (const Bytes& p : pieces) set.feed(p.data(), p.size(), sink);
  Decoded d;
  d.records = std::move(sink.lines);
  const auto& multi = set.decoders();
  for (std::size_t i = 0; i < multi.size(); ++i) {
    const core::decode::DecoderCounters& k = multi.decoder(i).counters();
    if (k.frames_accepted >= d.frames) {
      d.frames = k.frames_accepted;
      d.checksum_failures = k.checksum_failures;
      d.bytes_skipped = k.bytes_skipped;
      d.bytes_in = k.bytes_in;
    }
  }
  return d;
}

void expect_same_decode(const Decoded& got, const Decoded& want) {
  EXPECT_EQ(got.frames, want.frames);
  EXPECT_EQ(got.checksum_failures, want.checksum_failures);
  EXPECT_EQ(got.bytes_skipped, want.bytes_skipped);
  EXPECT_EQ(got.bytes_in, want.bytes_in);
  ASSERT_EQ(got.records.size(), want.records.size());
  for (std::size_t i = 0; i < got.records.size(); ++i) {
    ASSERT_EQ(got.records[i], want.records[i]) << "record " << i;
  }
}

// A poll loop like the daemon's: maintain, poll with the stream's deadline, read until empty.
// `chunks` gets every delivered chunk; stops when `done()` or at the deadline (false).
bool pump(ByteStream& s, std::vector<Bytes>& chunks, DurationNs deadline_ns,
          const std::function<bool()>& done) {
  std::uint8_t buf[4096];
  while (!done()) {
    const DurationNs now = monotonic_ns();
    if (now >= deadline_ns) return false;
    s.maintain(now);
    DurationNs wait = 20 * kMs;
    if (s.next_maintenance_ns() >= 0) wait = std::min(wait, s.next_maintenance_ns() - now);
    pollfd p{s.poll_fd(), POLLIN, 0};
    poll(&p, p.fd >= 0 ? 1 : 0, static_cast<int>(std::max<DurationNs>(wait, 0) / kMs) + 1);
    for (;;) {
      const ReadResult r = s.read(buf, sizeof buf);
      if (r.status != ReadStatus::kData) break;
      chunks.emplace_back(buf, buf + r.bytes);
    }
  }
  return true;
}

std::size_t total(const std::vector<Bytes>& chunks) {
  std::size_t n = 0;
  for (const Bytes& c : chunks) n += c.size();
  return n;
}

Bytes flat(const std::vector<Bytes>& chunks) {
  Bytes out;
  for (const Bytes& c : chunks) out.insert(out.end(), c.begin(), c.end());
  return out;
}

// --- a loopback TCP receiver -----------------------------------------------------------------

int listen_on(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int on = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 4) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

std::uint16_t port_of(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

// Accepts one client within `timeout_ms`; -1 if none came.
int accept_one(int listen_fd, int timeout_ms) {
  pollfd p{listen_fd, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) != 1) return -1;
  return ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
}

void send_all(int fd, const std::uint8_t* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n <= 0) return;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

// The capture's TCP segments as the receiver sent them, one send() each.
void send_chunks(int fd, const std::vector<Bytes>& chunks, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to; ++i) send_all(fd, chunks[i].data(), chunks[i].size());
}

std::vector<Bytes> payloads(const tools::Capture& c) {
  std::vector<Bytes> out;
  for (const tools::CaptureChunk& k : c.chunks) out.push_back(k.bytes);
  return out;
}

TcpOptions fast_tcp() {
  TcpOptions o;
  o.backoff.initial_ns = 50 * kMs;
  o.backoff.max_ns = 400 * kMs;
  o.silence_timeout_ns = 2 * core::kNsPerSecond;
  return o;
}

// --- address parsing --------------------------------------------------------------------------

TEST(NetAddress, SplitsHostAndPort) {
  HostPort hp;
  std::string error;
  ASSERT_TRUE(split_host_port("192.168.2.3:3001", false, hp, error)) << error;
  EXPECT_EQ(hp.host, "192.168.2.3");
  EXPECT_EQ(hp.port, 3001);
  ASSERT_TRUE(split_host_port("[fe80::1%eth0]:5602", false, hp, error)) << error;
  EXPECT_EQ(hp.host, "fe80::1%eth0");
  ASSERT_TRUE(split_host_port("pos-lv:5602", false, hp, error));
  EXPECT_EQ(hp.host, "pos-lv");
  ASSERT_TRUE(split_host_port(":5600", true, hp, error));
  EXPECT_EQ(hp.host, "");
  EXPECT_EQ(hp.port, 5600);
  EXPECT_FALSE(split_host_port(":5600", false, hp, error));
  EXPECT_FALSE(split_host_port("host", false, hp, error));
  EXPECT_FALSE(split_host_port("host:0", false, hp, error));
  EXPECT_FALSE(split_host_port("host:65536", false, hp, error));
  EXPECT_FALSE(split_host_port("host:http", false, hp, error));
  EXPECT_FALSE(split_host_port("::1:5600", false, hp, error));
  EXPECT_NE(error.find("brackets"), std::string::npos) << error;
  EXPECT_FALSE(split_host_port("[::1]5600", false, hp, error));
}

TEST(TcpStream, RefusesBadTextAndStaysClosed) {
  TcpStream s;
  EXPECT_FALSE(s.open("localhost"));
  EXPECT_EQ(s.state(), StreamState::kClosed);
  EXPECT_NE(s.last_error().find("localhost: open: expected \"host:port\""), std::string::npos)
      << s.last_error();
  EXPECT_EQ(s.last_error().find('\n'), std::string::npos);
  TcpOptions bad;
  bad.silence_timeout_ns = 10 * kMs;
  TcpStream t(bad);
  EXPECT_FALSE(t.open("127.0.0.1:3001"));
  EXPECT_NE(t.last_error().find("silence timeout 10 ms outside"), std::string::npos);
}

// --- TCP: the captures arrive whole -----------------------------------------------------------

TEST(TcpStream, NovatelSpanCaptureDecodesAsTheCaptureDoes) {
  const std::string path = fixture_path("novatel/swri_corrimudata.pcapng");
  REQUIRE_FIXTURE(raw, "novatel/swri_corrimudata.pcapng");
  const tools::Capture capture = tools::read_capture(path);
  ASSERT_FALSE(capture.chunks.empty());
  const std::vector<Bytes> segments = payloads(capture);
  const Decoded want = decode(segments);
  ASSERT_GT(want.frames, 80u);  // CORRIMUDATA, INSPVAX, BESTPOS x ~28 each (fixtures README)

  const int listener = listen_on(0);
  ASSERT_GE(listener, 0);
  std::thread receiver([&] {
    const int c = accept_one(listener, 10'000);
    if (c < 0) return;
    send_chunks(c, segments, 0, segments.size());
    ::close(c);  // the receiver leaves: a drop, which the stream survives
  });
  TcpStream s(fast_tcp());
  ASSERT_TRUE(s.open("127.0.0.1:" + std::to_string(port_of(listener)))) << s.last_error();
  std::vector<Bytes> got;
  const std::size_t want_bytes = total(segments);
  EXPECT_TRUE(pump(s, got, monotonic_ns() + 10 * core::kNsPerSecond,
                   [&] { return total(got) >= want_bytes && s.tcp_counters().drops > 0; }));
  receiver.join();
  ::close(listener);
  EXPECT_EQ(flat(got), flat(segments));
  expect_same_decode(decode(got), want);
  EXPECT_EQ(s.tcp_counters().connects, 1u);
  EXPECT_EQ(s.tcp_counters().drops, 1u);
  EXPECT_EQ(s.counters().bytes, want_bytes);
  EXPECT_NE(s.last_error().find("the receiver closed the connection"), std::string::npos);
  EXPECT_EQ(s.state(), StreamState::kDown);  // and a reconnect is scheduled
  EXPECT_GE(s.next_maintenance_ns(), 0);
}

TEST(TcpStream, KeepaliveIsOnTheSocket) {
  const int listener = listen_on(0);
  ASSERT_GE(listener, 0);
  TcpOptions o = fast_tcp();
  o.keepalive_idle_s = 7;
  o.keepalive_interval_s = 2;
  o.keepalive_count = 4;
  TcpStream s(o);
  ASSERT_TRUE(s.open("localhost:" + std::to_string(port_of(listener)))) << s.last_error();
  const int fd = s.poll_fd();
  ASSERT_GE(fd, 0);
  int v = 0;
  socklen_t len = sizeof v;
  getsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &v, &len);
  EXPECT_EQ(v, 1);
  getsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &v, &len);
  EXPECT_EQ(v, 7);
  getsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &v, &len);
  EXPECT_EQ(v, 2);
  getsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &v, &len);
  EXPECT_EQ(v, 4);
  const int c = accept_one(listener, 5000);
  EXPECT_GE(c, 0);
  std::vector<Bytes> got;
  EXPECT_TRUE(pump(s, got, monotonic_ns() + 5 * core::kNsPerSecond, [&] { return s.connected(); }));
  if (c >= 0) ::close(c);
  ::close(listener);
}

// --- TCP faults ---------------------------------------------------------------------------------

// The receiver's port goes away mid-flight (a switch rebooted, the POS restarted) and comes back
// 0.6 s later: the connects meanwhile are refused and retried with back-off; once the port is
// back the stream reconnects within the back-off's longest wait, and what comes after is decoded.
TEST(TcpStream, DropAndReconnectDuringAFlight) {
  REQUIRE_FIXTURE(ins, "novatel/oem7_ins2.gps");
  std::vector<Bytes> pieces;  // 1 KiB sends, as a receiver's network task writes
  for (std::size_t at = 0; at < ins.size(); at += 1024) {
    pieces.emplace_back(ins.begin() + static_cast<std::ptrdiff_t>(at),
                        ins.begin() + static_cast<std::ptrdiff_t>(std::min(at + 1024, ins.size())));
  }
  const std::size_t cut = pieces.size() / 2;
  const TcpOptions o = fast_tcp();

  int listener = listen_on(0);
  ASSERT_GE(listener, 0);
  const std::uint16_t port = port_of(listener);
  std::atomic<DurationNs> back_at_ns{0};
  std::thread receiver([&] {
    int c = accept_one(listener, 10'000);
    if (c < 0) return;
    send_chunks(c, pieces, 0, cut);
    ::close(c);
    ::close(listener);  // the port is gone: connects are refused
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    listener = listen_on(port);
    back_at_ns = monotonic_ns();
    c = accept_one(listener, 10'000);
    if (c < 0) return;
    send_chunks(c, pieces, cut, pieces.size());
    ::close(c);
  });
  TcpStream s(o);
  ASSERT_TRUE(s.open("127.0.0.1:" + std::to_string(port))) << s.last_error();
  std::vector<Bytes> got;
  DurationNs connected_again_ns = 0;
  const bool done = pump(s, got, monotonic_ns() + 20 * core::kNsPerSecond, [&] {
    if (connected_again_ns == 0 && s.tcp_counters().reconnects > 0) {
      connected_again_ns = monotonic_ns();
    }
    return total(got) >= ins.size() && s.tcp_counters().drops >= 2;
  });
  receiver.join();
  if (listener >= 0) ::close(listener);
  ASSERT_TRUE(done) << s.last_error();
  EXPECT_EQ(flat(got), ins);
  expect_same_decode(decode(got), decode({ins}));
  const TcpCounters& t = s.tcp_counters();
  EXPECT_EQ(t.connects, 2u);
  EXPECT_EQ(t.reconnects, 1u);
  EXPECT_EQ(t.drops, 2u);             // mid-flight, and at the end
  EXPECT_GE(t.connect_failures, 1u);  // refused while the port was away
  EXPECT_GE(s.counters().reopen_attempts, 2u);
  EXPECT_EQ(s.counters().reopens, 1u);
  // Back within the longest back-off wait (plus the loop's margin), not at a fixed period.
  ASSERT_GT(back_at_ns.load(), 0);
  EXPECT_LE(connected_again_ns - back_at_ns.load(), o.backoff.max_ns + kMarginNs);
  std::printf(
      "reconnected %.0f ms after the port came back (bound %.0f ms + margin); %llu "
      "refused connects\n",
      1e-6 * static_cast<double>(connected_again_ns - back_at_ns.load()),
      1e-6 * static_cast<double>(o.backoff.max_ns),
      static_cast<unsigned long long>(t.connect_failures));
}

// A receiver that stops sending on an open connection (its logs were unlogged, its network task
// hung): nothing closes, so only the silence timeout notices. The stream drops the connection
// no earlier than the timeout after the last byte, reconnects, and decodes what comes then.
TEST(TcpStream, SilentReceiverIsDroppedAfterTheSilenceTimeout) {
  REQUIRE_FIXTURE(ins, "novatel/oem7_ins1.gps");
  const std::size_t half = ins.size() / 2;
  TcpOptions o = fast_tcp();
  o.silence_timeout_ns = 300 * kMs;
  const int listener = listen_on(0);
  ASSERT_GE(listener, 0);
  std::atomic<bool> stop{false};
  std::thread receiver([&] {
    const int first = accept_one(listener, 10'000);
    if (first < 0) return;
    send_all(first, ins.data(), half);
    // Silent from here on, the connection left open; the stream's reconnect gets the rest.
    const int second = accept_one(listener, 10'000);
    if (second >= 0) send_all(second, ins.data() + half, ins.size() - half);
    while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ::close(first);
    if (second >= 0) ::close(second);
  });
  TcpStream s(o);
  ASSERT_TRUE(s.open("127.0.0.1:" + std::to_string(port_of(listener)))) << s.last_error();
  std::vector<Bytes> got;
  const bool done = pump(s, got, monotonic_ns() + 20 * core::kNsPerSecond,
                         [&] { return total(got) >= ins.size(); });
  stop = true;
  receiver.join();
  ::close(listener);
  ASSERT_TRUE(done) << s.last_error();
  EXPECT_EQ(flat(got), ins);
  expect_same_decode(decode(got), decode({ins}));
  EXPECT_EQ(s.tcp_counters().silence_drops, 1u);
  EXPECT_EQ(s.tcp_counters().reconnects, 1u);
  EXPECT_EQ(s.counters().hangups, 1u);
}

// The drop's timing against the stream's own clock: no earlier than the timeout after the last
// delivered byte, and within the timeout plus the margin.
TEST(TcpStream, SilenceTimeoutIsMeasuredFromTheLastByte) {
  TcpOptions o = fast_tcp();
  o.silence_timeout_ns = 250 * kMs;
  const int listener = listen_on(0);
  ASSERT_GE(listener, 0);
  std::atomic<bool> stop{false};
  std::thread receiver([&] {
    const int c = accept_one(listener, 10'000);
    if (c < 0) return;
    const std::uint8_t hello[] = {'$', 'G', 'R', 'P'};
    send_all(c, hello, sizeof hello);
    while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ::close(c);
  });
  TcpStream s(o);
  ASSERT_TRUE(s.open("127.0.0.1:" + std::to_string(port_of(listener))));
  std::vector<Bytes> got;
  DurationNs last_byte_ns = 0;
  ASSERT_TRUE(pump(s, got, monotonic_ns() + 10 * core::kNsPerSecond, [&] {
    if (last_byte_ns == 0 && !got.empty()) last_byte_ns = monotonic_ns();
    return s.tcp_counters().silence_drops > 0;
  }));
  const DurationNs dropped_ns = monotonic_ns();
  stop = true;
  receiver.join();
  ::close(listener);
  ASSERT_GT(last_byte_ns, 0);
  // last_byte_ns is taken after the read, so the drop can come a little before timeout after it.
  EXPECT_GE(dropped_ns - last_byte_ns, o.silence_timeout_ns - 20 * kMs);
  EXPECT_LE(dropped_ns - last_byte_ns, o.silence_timeout_ns + kMarginNs);
  EXPECT_NE(s.last_error().find("no byte for 250 ms (silence timeout)"), std::string::npos)
      << s.last_error();
}

// A peer that vanished without FIN or RST (the POS lost power, a cable cut beyond the switch):
// made on loopback by closing the receiver's socket in TCP repair mode, which sends nothing. With
// the silence timeout off, only keepalive can notice: its first probe reaches a kernel that no
// longer knows the connection, whose RST ends it; the stream reconnects. Needs CAP_NET_ADMIN.
TEST(TcpStream, HalfOpenConnectionIsEndedByKeepalive) {
  TcpOptions o = fast_tcp();
  o.silence_timeout_ns = 0;  // keepalive alone
  o.keepalive_idle_s = 1;
  o.keepalive_interval_s = 1;
  o.keepalive_count = 2;
  const int listener = listen_on(0);
  ASSERT_GE(listener, 0);
  TcpStream s(o);
  ASSERT_TRUE(s.open("127.0.0.1:" + std::to_string(port_of(listener))));
  const int c = accept_one(listener, 10'000);
  ASSERT_GE(c, 0);
  const int on = 1;
  if (setsockopt(c, IPPROTO_TCP, TCP_REPAIR, &on, sizeof on) != 0) {
    ::close(c);
    ::close(listener);
    GTEST_SKIP() << "TCP_REPAIR needs CAP_NET_ADMIN (" << std::strerror(errno)
                 << "): the half-open case did not run";
  }
  std::vector<Bytes> got;
  ASSERT_TRUE(pump(s, got, monotonic_ns() + 5 * core::kNsPerSecond, [&] { return s.connected(); }));
  const DurationNs vanished_ns = monotonic_ns();
  ::close(c);  // in repair mode: gone without a segment
  ASSERT_TRUE(pump(s, got, monotonic_ns() + 30 * core::kNsPerSecond, [&] {
    return s.tcp_counters().drops > 0;
  })) << s.last_error();
  const DurationNs noticed_ns = monotonic_ns() - vanished_ns;
  // Keepalive's own bound: idle + interval * count.
  const DurationNs bound_ns =
      (o.keepalive_idle_s + o.keepalive_interval_s * o.keepalive_count) * core::kNsPerSecond;
  EXPECT_LE(noticed_ns, bound_ns + kMarginNs);
  std::printf("half-open connection ended after %.0f ms (%s)\n",
              1e-6 * static_cast<double>(noticed_ns), s.last_error().c_str());
  // And the stream comes back to the port, which still listens (the kernel completes the
  // handshake before accept()).
  EXPECT_TRUE(pump(s, got, monotonic_ns() + 10 * core::kNsPerSecond, [&] {
    return s.tcp_counters().reconnects > 0;
  })) << s.last_error();
  const int again = accept_one(listener, 10'000);
  EXPECT_GE(again, 0);
  if (again >= 0) ::close(again);
  ::close(listener);
}

// Nothing listens: every connect is refused, and the attempts follow the back-off (the first
// after the initial wait, none before its time, the wait growing to its cap).
TEST(TcpStream, RefusedConnectsBackOff) {
  const int probe = listen_on(0);
  const std::uint16_t port = port_of(probe);
  ::close(probe);  // a port nobody listens on
  TcpOptions o = fast_tcp();
  TcpStream s(o);
  s.open("127.0.0.1:" + std::to_string(port));
  std::vector<Bytes> got;
  const DurationNs start = monotonic_ns();
  pump(s, got, start + 1500 * kMs, [] { return false; });
  const TcpCounters& t = s.tcp_counters();
  EXPECT_EQ(t.connects, 0u);
  EXPECT_GE(t.connect_failures, 3u);
  // 1.5 s at 50, 100, 200, 400, 400 ms: at most 6 attempts; a loop without back-off makes 100s.
  EXPECT_LE(t.connect_attempts, 7u);
  EXPECT_NE(s.last_error().find("Connection refused"), std::string::npos) << s.last_error();
}

// --- UDP ----------------------------------------------------------------------------------------

int udp_sender() {
  return ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
}

void send_datagram(int fd, std::uint16_t port, const Bytes& payload) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  ::sendto(fd, payload.data(), payload.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
}

// A free UDP port on loopback (bound and released: nothing else binds ports here).
std::uint16_t free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  const std::uint16_t port = port_of(fd);
  ::close(fd);
  return port;
}

TEST(UdpStream, RefusesBadTextAndABusyPort) {
  UdpStream s;
  EXPECT_FALSE(s.open("5600"));
  EXPECT_EQ(s.state(), StreamState::kClosed);
  EXPECT_NE(s.last_error().find("5600: open: expected \"host:port\""), std::string::npos)
      << s.last_error();
  const std::uint16_t port = free_udp_port();
  UdpStream a, b;
  ASSERT_TRUE(a.open("127.0.0.1:" + std::to_string(port))) << a.last_error();
  EXPECT_FALSE(b.open("127.0.0.1:" + std::to_string(port)));
  EXPECT_EQ(b.state(), StreamState::kDown);  // retried: the other holder may leave
  EXPECT_NE(b.last_error().find("bind: Address already in use"), std::string::npos)
      << b.last_error();
  a.close();
  std::vector<Bytes> got;
  EXPECT_TRUE(pump(b, got, monotonic_ns() + 10 * core::kNsPerSecond,
                   [&] { return b.state() == StreamState::kOpen; }));
  EXPECT_EQ(b.counters().reopens, 1u);
}

// The POS display port's broadcast, datagram by datagram, to a listener on every interface.
TEST(UdpStream, ApplanixDisplayPortDecodesAsTheCaptureDoes) {
  const std::string path = fixture_path("applanix/clearpath_basic_data_smoke.pcap");
  REQUIRE_FIXTURE(raw, "applanix/clearpath_basic_data_smoke.pcap");
  const tools::Capture capture = tools::read_capture(path, 5600);
  const std::vector<Bytes> datagrams = payloads(capture);
  ASSERT_EQ(datagrams.size(), 241u);
  const Decoded want = decode(datagrams);
  // 948 $GRP + 2025 $MSG, each checked here by its 16-bit sum (the fixtures README says 2,937).
  EXPECT_EQ(want.frames, 2973u);
  EXPECT_EQ(want.checksum_failures, 0u);

  UdpOptions o;
  o.receive_buffer_bytes = 1 << 20;
  UdpStream s(o);
  const std::uint16_t port = free_udp_port();
  ASSERT_TRUE(s.open(":" + std::to_string(port))) << s.last_error();
  EXPECT_GE(s.receive_buffer_bytes(), 1 << 20);
  const int tx = udp_sender();
  std::vector<Bytes> got;
  // A window of 8 datagrams in flight: well inside the buffer, so nothing may be dropped.
  std::size_t sent_bytes = 0;
  for (std::size_t i = 0; i < datagrams.size(); i += 8) {
    for (std::size_t k = i; k < std::min(i + 8, datagrams.size()); ++k) {
      send_datagram(tx, port, datagrams[k]);
      sent_bytes += datagrams[k].size();
    }
    ASSERT_TRUE(pump(s, got, monotonic_ns() + 10 * core::kNsPerSecond,
                     [&] { return total(got) >= sent_bytes; }));
  }
  ::close(tx);
  EXPECT_EQ(flat(got), flat(datagrams));
  expect_same_decode(decode(got), want);
  EXPECT_EQ(s.udp_counters().datagrams, datagrams.size());
  EXPECT_EQ(s.udp_counters().kernel_drops, 0u);
  EXPECT_EQ(s.counters().input_drops, 0u);
  // Reads fill the caller's buffer across datagrams: fewer reads than datagrams.
  EXPECT_LT(s.counters().reads, datagrams.size());
}

// A burst beyond a small socket buffer: the kernel drops datagrams; the stream counts every one
// (what was sent = what was received + what was dropped) and reports them as input_drops, and
// what did arrive decodes to whole frames (here each datagram carries whole groups).
TEST(UdpStream, BurstBeyondTheSocketBufferIsCounted) {
  const std::string path = fixture_path("applanix/clearpath_basic_data_smoke.pcap");
  REQUIRE_FIXTURE(raw, "applanix/clearpath_basic_data_smoke.pcap");
  const std::vector<Bytes> datagrams = payloads(tools::read_capture(path, 5600));
  UdpOptions o;
  o.receive_buffer_bytes = 4096;  // the kernel doubles it: a few datagrams' worth
  UdpStream s(o);
  const std::uint16_t port = free_udp_port();
  ASSERT_TRUE(s.open("127.0.0.1:" + std::to_string(port))) << s.last_error();
  const int tx = udp_sender();
  for (const Bytes& d : datagrams) send_datagram(tx, port, d);  // nobody reads meanwhile
  std::vector<Bytes> got;
  pump(s, got, monotonic_ns() + 200 * kMs, [] { return false; });
  // The kernel tells the count with the next datagram it queues: one more after the burst.
  const Bytes marker = datagrams.front();
  send_datagram(tx, port, marker);
  const std::size_t before = total(got);
  ASSERT_TRUE(pump(s, got, monotonic_ns() + 10 * core::kNsPerSecond,
                   [&] { return total(got) >= before + marker.size(); }));
  ::close(tx);
  const UdpCounters& u = s.udp_counters();
  EXPECT_GT(u.kernel_drops, 0u);
  EXPECT_EQ(u.datagrams + u.kernel_drops, datagrams.size() + 1);
  EXPECT_EQ(s.counters().input_drops, u.kernel_drops);
  // What arrived is a subsequence of the datagrams, in order, and decodes without a torn frame.
  Bytes delivered = flat(got);
  ASSERT_GE(delivered.size(), marker.size());
  delivered.resize(delivered.size() - marker.size());  // the burst's part
  std::size_t at = 0, matched = 0;
  std::vector<Bytes> kept;
  for (const Bytes& d : datagrams) {
    if (at + d.size() <= delivered.size() &&
        std::equal(d.begin(), d.end(), delivered.begin() + static_cast<std::ptrdiff_t>(at))) {
      at += d.size();
      ++matched;
      kept.push_back(d);
    }
  }
  kept.push_back(marker);
  EXPECT_EQ(at, delivered.size());
  EXPECT_EQ(matched + 1, u.datagrams);
  const Decoded d = decode(got);
  expect_same_decode(d, decode(kept));
  EXPECT_EQ(d.checksum_failures, 0u);
  std::printf("burst of %zu datagrams into SO_RCVBUF %d: %llu received, %llu dropped\n",
              datagrams.size(), s.receive_buffer_bytes(),
              static_cast<unsigned long long>(u.datagrams),
              static_cast<unsigned long long>(u.kernel_drops));
}

}  // namespace
}  // namespace georef::hal
