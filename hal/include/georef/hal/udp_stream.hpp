// A ByteStream over a UDP socket that listens: the Applanix POS display port (broadcast to 5600)
// or a UDP real-time port. Datagrams are appended to the byte stream in arrival order; the
// decoders find the frames (a datagram boundary is not taken for a frame boundary). Datagrams
// the kernel drops because the socket buffer was full are counted from SO_RXQ_OVFL: the stream
// then has a gap, reported in StreamCounters::input_drops.
//
// Not a DeviceStream: the drop count is a counter DeviceStream keeps no door for, and the socket
// never hangs up; what is shared is the Backoff (a bind that fails, e.g. an address not yet
// configured at boot, is retried) and the StreamCounters.
#pragma once

#include <georef/hal/backoff.hpp>
#include <georef/hal/byte_stream.hpp>
#include <georef/hal/tcp_stream.hpp>  // split_host_port

#include <cstdint>
#include <memory>
#include <string>

namespace georef::hal {

struct UdpOptions {
  /// SO_RCVBUF to ask for, bytes: what a burst (or a batched read's wait) may queue before the
  /// kernel drops datagrams. Linux doubles the value for its bookkeeping and caps the request at
  /// net.core.rmem_max (4 MiB here; 208 KiB on a stock kernel) unless the process has
  /// CAP_NET_ADMIN (then SO_RCVBUFFORCE is used); receive_buffer_bytes() says what was granted.
  /// [0, 64 MiB]; 0 keeps the kernel's default (net.core.rmem_default).
  int receive_buffer_bytes = 0;
  BackoffConfig backoff{};
  ClockFn clock = &monotonic_ns;
};

/// Returns an empty string if the options are in range, else what is wrong.
std::string validate(const UdpOptions& o);

struct UdpCounters {
  std::uint64_t datagrams = 0;     ///< datagrams received
  std::uint64_t kernel_drops = 0;  ///< datagrams the kernel dropped (also in input_drops)
  std::uint64_t truncated = 0;     ///< datagrams longer than 64 KiB (cannot happen over IPv4)
};

class UdpStream final : public ByteStream {
 public:
  /// The largest datagram read whole (the IPv4 maximum is 65,507 payload bytes).
  static constexpr std::size_t kMaxDatagramBytes = 65536;

  explicit UdpStream(UdpOptions options = {});
  ~UdpStream() override;

  /// Binds "[bind_address]:port": ":5600" or "0.0.0.0:5600" (every IPv4 interface; receives
  /// broadcasts), "192.168.2.10:5600" (one interface; on Linux that one gets no broadcasts),
  /// "[::]:5600" (IPv4 and IPv6), or a host name (resolved at each bind attempt). False with
  /// last_error() if the text or the options are invalid (closed), or if the bind failed (down,
  /// retried with back-off).
  bool open(const std::string& bind_port);
  void close();

  /// Copies the queued datagrams into `buf` in arrival order until it is full or the socket is
  /// empty (a datagram that does not fit goes on in the next read), so that a read shorter than
  /// `cap` means "drained", as for a tty.
  ReadResult read(std::uint8_t* buf, std::size_t cap) override;
  int poll_fd() const override;
  bool maintain(DurationNs now_mono_ns) override;
  DurationNs next_maintenance_ns() const override;
  StreamState state() const override { return state_; }
  const StreamCounters& counters() const override { return counters_; }
  const std::string& last_error() const override { return last_error_; }
  const std::string& name() const override { return name_; }

  const UdpCounters& udp_counters() const { return udp_; }
  /// SO_RCVBUF as the kernel reports it (bytes, its doubled value); 0 while not bound.
  int receive_buffer_bytes() const { return granted_buffer_bytes_; }
  /// The bound port (what `open` asked for).
  std::uint16_t port() const { return target_.port; }

 private:
  bool bind_socket(DurationNs now_ns);
  void failed(DurationNs now_ns, std::string error);
  void close_socket();
  bool receive_one();

  UdpOptions options_;
  std::string name_;
  std::string last_error_;
  HostPort target_;
  StreamCounters counters_;
  UdpCounters udp_;
  Backoff backoff_;
  StreamState state_ = StreamState::kClosed;
  int fd_ = -1;
  int granted_buffer_bytes_ = 0;
  std::uint32_t kernel_drops_seen_ = 0;  // the socket's last reported drop count (wraps)
  // One datagram, read whole and handed out over as many reads as the caller's buffer needs.
  std::unique_ptr<std::uint8_t[]> datagram_;
  std::size_t datagram_size_ = 0;
  std::size_t datagram_offset_ = 0;
};

}  // namespace georef::hal
