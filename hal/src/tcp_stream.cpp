// ByteStream over a TCP client connection (see tcp_stream.hpp).
#include <georef/hal/error_text.hpp>
#include <georef/hal/tcp_stream.hpp>

#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>

#include <utility>

namespace georef::hal {
namespace {

constexpr DurationNs kMinSilenceNs = 100 * core::kNsPerMillisecond;
constexpr DurationNs kMaxSilenceNs = 600 * core::kNsPerSecond;

bool parse_port(std::string_view text, std::uint16_t& out) {
  if (text.empty() || text.size() > 5) return false;
  unsigned int v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<unsigned int>(c - '0');
  }
  if (v == 0 || v > 65535) return false;
  out = static_cast<std::uint16_t>(v);
  return true;
}

// A connection that ended on its own, as opposed to one we could not make.
bool is_drop_errno(int err) {
  return err == ECONNRESET || err == ETIMEDOUT || err == EPIPE || err == ECONNABORTED ||
         err == EHOSTUNREACH || err == ENETUNREACH || err == ENETDOWN || err == EHOSTDOWN;
}

}  // namespace

bool split_host_port(std::string_view text, bool host_optional, HostPort& out, std::string& error) {
  std::string_view host;
  std::string_view port;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      error = "\"[address]:port\" with the IPv6 address in brackets";
      return false;
    }
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) {
      error = "\"host:port\" (no ':port')";
      return false;
    }
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    // An unbracketed IPv6 literal is ambiguous ("::1:5600"): ask for the brackets.
    if (host.find(':') != std::string_view::npos) {
      error = "an IPv6 address in brackets, \"[" + std::string(host) + "]:port\"";
      return false;
    }
  }
  if (host.empty() && !host_optional) {
    error = "\"host:port\" (the host is missing)";
    return false;
  }
  if (!parse_port(port, out.port)) {
    error = "a port in [1, 65535] after the ':', not \"" + std::string(port) + "\"";
    return false;
  }
  out.host = std::string(host);
  return true;
}

std::string validate(const TcpOptions& o) {
  if (o.silence_timeout_ns != 0 &&
      (o.silence_timeout_ns < kMinSilenceNs || o.silence_timeout_ns > kMaxSilenceNs)) {
    return "silence timeout " + std::to_string(o.silence_timeout_ns / 1'000'000) +
           " ms outside [100, 600000] ms (or 0: off)";
  }
  if (o.keepalive_idle_s < 1 || o.keepalive_idle_s > 3600 || o.keepalive_interval_s < 1 ||
      o.keepalive_interval_s > 3600 || o.keepalive_count < 1 || o.keepalive_count > 100) {
    return "keepalive idle/interval outside [1, 3600] s or count outside [1, 100]";
  }
  if (!valid(o.backoff)) return "invalid back-off";
  return "";
}

TcpStream::TcpStream(TcpOptions options) : options_(options), backoff_(options.backoff) {
  if (options_.clock == nullptr) options_.clock = &monotonic_ns;
}

TcpStream::~TcpStream() {
  close_socket();
}

bool TcpStream::open(const std::string& host_port) {
  close();
  name_ = host_port;
  addresses_.clear();
  address_lengths_.clear();
  next_address_ = 0;
  std::string reason = validate(options_);
  if (reason.empty() && !split_host_port(host_port, false, target_, reason)) {
    reason = "expected " + reason;
  }
  if (!reason.empty()) {
    ++counters_.errors;
    last_error_ = error_text(name_, "open", reason);
    return false;
  }
  const DurationNs now = options_.clock();
  opened_by_maintain_ = false;
  return resolve(now) && start_connect(now);
}

void TcpStream::close() {
  close_socket();
  state_ = StreamState::kClosed;
  backoff_.reset();
}

void TcpStream::close_socket() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  connecting_ = false;
}

bool TcpStream::resolve(DurationNs now_ns) {
  if (!addresses_.empty()) return true;
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* list = nullptr;
  const std::string port = std::to_string(target_.port);
  const int rc = getaddrinfo(target_.host.c_str(), port.c_str(), &hints, &list);
  if (rc != 0) {
    lost(now_ns,
         error_text(name_, "resolve", rc == EAI_SYSTEM ? std::strerror(errno) : gai_strerror(rc)),
         true);
    return false;
  }
  for (const addrinfo* a = list; a != nullptr; a = a->ai_next) {
    sockaddr_storage s{};
    std::memcpy(&s, a->ai_addr, a->ai_addrlen);
    addresses_.push_back(s);
    address_lengths_.push_back(static_cast<socklen_t>(a->ai_addrlen));
  }
  freeaddrinfo(list);
  return true;
}

bool TcpStream::start_connect(DurationNs now_ns) {
  ++tcp_.connect_attempts;
  const sockaddr_storage& address = addresses_[next_address_];
  const socklen_t length = address_lengths_[next_address_];
  next_address_ = (next_address_ + 1) % addresses_.size();
  fd_ = ::socket(address.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, IPPROTO_TCP);
  if (fd_ < 0) {
    lost(now_ns, errno_text(name_, "socket", errno), true);
    return false;
  }
  const int on = 1;
  bool ok = setsockopt(fd_, SOL_SOCKET, SO_KEEPALIVE, &on, sizeof on) == 0;
  ok = ok && setsockopt(fd_, IPPROTO_TCP, TCP_KEEPIDLE, &options_.keepalive_idle_s,
                        sizeof options_.keepalive_idle_s) == 0;
  ok = ok && setsockopt(fd_, IPPROTO_TCP, TCP_KEEPINTVL, &options_.keepalive_interval_s,
                        sizeof options_.keepalive_interval_s) == 0;
  ok = ok && setsockopt(fd_, IPPROTO_TCP, TCP_KEEPCNT, &options_.keepalive_count,
                        sizeof options_.keepalive_count) == 0;
  if (!ok) {
    lost(now_ns, errno_text(name_, "set keepalive", errno), true);
    return false;
  }
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), length) != 0 &&
      errno != EINPROGRESS) {
    lost(now_ns, errno_text(name_, "connect", errno), true);
    return false;
  }
  // On loopback the handshake may already be complete; check_handshake() finds out either way.
  connecting_ = true;
  got_data_ = false;
  activity_ns_ = now_ns;
  state_ = StreamState::kOpen;
  check_handshake(now_ns);
  return state_ == StreamState::kOpen;
}

void TcpStream::check_handshake(DurationNs now_ns) {
  if (!connecting_) return;
  int err = 0;
  socklen_t len = sizeof err;
  if (getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len) != 0) err = errno;
  if (err != 0) {
    lost(now_ns, errno_text(name_, "connect", err), true);
    return;
  }
  pollfd p{fd_, POLLOUT, 0};
  if (poll(&p, 1, 0) == 1 && (p.revents & POLLOUT) != 0) handshake_done();
}

void TcpStream::handshake_done() {
  connecting_ = false;
  ++tcp_.connects;
  if (tcp_.connects > 1) ++tcp_.reconnects;
  if (opened_by_maintain_) ++counters_.reopens;
}

void TcpStream::lost(DurationNs now_ns, std::string error, bool failed_connect) {
  if (failed_connect) {
    ++counters_.errors;
    ++tcp_.connect_failures;
  } else {
    ++counters_.hangups;
    ++tcp_.drops;
  }
  close_socket();
  last_error_ = std::move(error);
  state_ = StreamState::kDown;
  backoff_.failed(now_ns);
}

ReadResult TcpStream::read(std::uint8_t* buf, std::size_t cap) {
  ReadResult r;
  r.status = ReadStatus::kDown;
  if (state_ != StreamState::kOpen) {
    r.t_mono_ns = options_.clock();
    return r;
  }
  if (connecting_) check_handshake(options_.clock());
  if (state_ != StreamState::kOpen) {
    r.t_mono_ns = options_.clock();
    return r;
  }
  const ssize_t n = connecting_ ? -1 : ::recv(fd_, buf, cap, 0);
  const int err = connecting_ ? EAGAIN : errno;
  r.t_mono_ns = options_.clock();  // stamped at return: the chunk's host time
  if (n > 0) {
    r.status = ReadStatus::kData;
    r.bytes = static_cast<std::size_t>(n);
    counters_.bytes += r.bytes;
    ++counters_.reads;
    activity_ns_ = r.t_mono_ns;
    if (!got_data_) {
      // Only a connection that delivers resets the wait: a port that accepts and closes at once
      // (another client holds it, say) is retried at a growing interval, not every 100 ms.
      got_data_ = true;
      backoff_.reset();
    }
    return r;
  }
  if (n == 0 && cap > 0) {
    lost(r.t_mono_ns, error_text(name_, "read", "the receiver closed the connection"), false);
    return r;
  }
  if (n == 0 || err == EAGAIN || err == EWOULDBLOCK || err == EINTR) {
    r.status = ReadStatus::kWouldBlock;
    ++counters_.empty_reads;
    return r;
  }
  // An error before any byte on a fresh connection is still a failed connect for the counters.
  lost(r.t_mono_ns, errno_text(name_, "read", err), !is_drop_errno(err));
  return r;
}

bool TcpStream::maintain(DurationNs now_mono_ns) {
  if (state_ == StreamState::kOpen) {
    check_handshake(now_mono_ns);
    if (state_ != StreamState::kOpen || options_.silence_timeout_ns == 0 ||
        now_mono_ns < activity_ns_ + options_.silence_timeout_ns) {
      return false;
    }
    int waiting = 0;
    if (!connecting_ && ioctl(fd_, FIONREAD, &waiting) == 0 && waiting > 0) {
      activity_ns_ = now_mono_ns;  // bytes arrived; the caller has not read them yet
      return false;
    }
    const std::string ms = std::to_string(options_.silence_timeout_ns / 1'000'000);
    if (connecting_) {
      ++tcp_.connect_timeouts;
      lost(now_mono_ns, error_text(name_, "connect", "no handshake within " + ms + " ms"), true);
    } else {
      ++tcp_.silence_drops;
      lost(now_mono_ns, error_text(name_, "read", "no byte for " + ms + " ms (silence timeout)"),
           false);
    }
    return false;
  }
  if (state_ != StreamState::kDown || !backoff_.due(now_mono_ns)) return false;
  ++counters_.reopen_attempts;
  opened_by_maintain_ = true;
  return resolve(now_mono_ns) && start_connect(now_mono_ns);
}

DurationNs TcpStream::next_maintenance_ns() const {
  if (state_ == StreamState::kOpen) {
    return options_.silence_timeout_ns > 0 ? activity_ns_ + options_.silence_timeout_ns : -1;
  }
  return state_ == StreamState::kDown && backoff_.scheduled() ? backoff_.next_attempt_ns() : -1;
}

}  // namespace georef::hal
