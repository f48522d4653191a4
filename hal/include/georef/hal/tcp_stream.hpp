// A ByteStream over a TCP client connection: a receiver's network port (NovAtel ICOM, the
// Applanix POS real-time or logging port). Connects without blocking, and reconnects with the
// shared Backoff when the connection is refused, dropped (EOF, RST, keepalive timeout) or silent.
//
// Not a DeviceStream: a TCP connection has a phase DeviceStream does not know (the handshake in
// progress) and a deadline while open (the silence timeout), so it runs its own small state
// machine around the same Backoff and the same StreamCounters.
#pragma once

#include <georef/hal/backoff.hpp>
#include <georef/hal/byte_stream.hpp>

#include <sys/socket.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace georef::hal {

/// "host:port" split into its parts (the port checked, the host not resolved).
struct HostPort {
  std::string host;  ///< a name, an IPv4 literal or an IPv6 literal without its brackets
  std::uint16_t port = 0;
};

/// Splits "host:port", "[v6-literal]:port" or, if `host_optional`, ":port" (empty host). The
/// port is a decimal in [1, 65535]. False with a one-line reason in `error`.
bool split_host_port(std::string_view text, bool host_optional, HostPort& out, std::string& error);

struct TcpOptions {
  /// No byte on an open connection for this long (and none waiting in the socket) drops it and
  /// reconnects; the same bound applies to a handshake in progress (the connect timeout).
  /// Catches a receiver that went silent and a connection whose peer vanished. Set it above the
  /// longest interval between the receiver's messages. ns, [100 ms, 600 s]; 0: no check.
  DurationNs silence_timeout_ns = 2 * core::kNsPerSecond;
  /// TCP keepalive (SO_KEEPALIVE): the kernel probes a connection idle for `keepalive_idle_s`
  /// every `keepalive_interval_s` and ends it after `keepalive_count` unanswered probes (the read
  /// then fails with ETIMEDOUT, a drop). A backstop for a long or disabled silence timeout; a
  /// streaming receiver keeps the connection busy, so it costs nothing then. s, [1, 3600];
  /// count [1, 100].
  int keepalive_idle_s = 2;
  int keepalive_interval_s = 1;
  int keepalive_count = 3;
  BackoffConfig backoff{};
  ClockFn clock = &monotonic_ns;
};

/// Returns an empty string if the options are in range, else what is wrong.
std::string validate(const TcpOptions& o);

struct TcpCounters {
  std::uint64_t connect_attempts = 0;  ///< connects started (the first one included)
  std::uint64_t connects = 0;          ///< handshakes completed
  std::uint64_t connect_failures = 0;  ///< refused, unreachable, timed out (see below), ...
  std::uint64_t connect_timeouts = 0;  ///< of those: no handshake within silence_timeout
  std::uint64_t drops = 0;             ///< established connections lost (any reason)
  std::uint64_t silence_drops = 0;     ///< of those: no byte within silence_timeout
  std::uint64_t reconnects = 0;        ///< handshakes completed after the first
};

class TcpStream final : public ByteStream {
 public:
  explicit TcpStream(TcpOptions options = {});
  ~TcpStream() override;

  /// Parses `host_port` ("host:port", "[v6]:port") and starts the first connect. The host is
  /// resolved here (getaddrinfo: literals at once, names through /etc/hosts or DNS, which can
  /// block), once: reconnects reuse the addresses, in turn. If it cannot be resolved now, it is
  /// resolved again at each reconnect attempt until it is. False with last_error() if the text
  /// or the options are invalid (the stream stays closed) or if the first attempt failed at once
  /// (the stream is down and maintain() retries with back-off).
  bool open(const std::string& host_port);
  /// Closes the connection; no reconnect is scheduled.
  void close();

  ReadResult read(std::uint8_t* buf, std::size_t cap) override;
  /// The socket from the start of a connect on (a refused or failed handshake wakes a poll for
  /// POLLIN with POLLERR/POLLHUP); -1 while down.
  int poll_fd() const override { return state_ == StreamState::kOpen ? fd_ : -1; }
  /// Reconnects when the back-off wait has passed; while open, completes a handshake and applies
  /// the silence timeout. Returns true when a new socket was opened (re-read poll_fd()).
  bool maintain(DurationNs now_mono_ns) override;
  /// While open: the silence deadline; while down: the next attempt; else -1.
  DurationNs next_maintenance_ns() const override;
  /// kOpen from the start of a connect (see connected()), kDown while waiting to reconnect.
  StreamState state() const override { return state_; }
  const StreamCounters& counters() const override { return counters_; }
  const std::string& last_error() const override { return last_error_; }
  const std::string& name() const override { return name_; }

  /// True once the handshake of the current connection has completed.
  bool connected() const { return state_ == StreamState::kOpen && !connecting_; }
  const TcpCounters& tcp_counters() const { return tcp_; }

 private:
  // Each leaves the stream down with a reconnect scheduled when it fails.
  bool resolve(DurationNs now_ns);
  bool start_connect(DurationNs now_ns);
  void check_handshake(DurationNs now_ns);
  void handshake_done();
  void lost(DurationNs now_ns, std::string error, bool failed_connect);
  void close_socket();

  TcpOptions options_;
  std::string name_;
  std::string last_error_;
  HostPort target_;
  std::vector<sockaddr_storage> addresses_;
  std::vector<socklen_t> address_lengths_;
  std::size_t next_address_ = 0;
  StreamCounters counters_;
  TcpCounters tcp_;
  Backoff backoff_;
  StreamState state_ = StreamState::kClosed;
  int fd_ = -1;
  bool connecting_ = false;
  bool opened_by_maintain_ = false;  // the current socket is a reopen (StreamCounters::reopens)
  bool got_data_ = false;       // the current connection delivered a byte (resets the back-off)
  DurationNs activity_ns_ = 0;  // connect start, last delivered byte or last bytes seen waiting
};

}  // namespace georef::hal
