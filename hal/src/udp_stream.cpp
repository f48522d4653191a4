// ByteStream over a listening UDP socket (see udp_stream.hpp).
#include <georef/hal/error_text.hpp>
#include <georef/hal/udp_stream.hpp>

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>

#include <algorithm>
#include <utility>

namespace georef::hal {
namespace {

constexpr int kMaxReceiveBufferBytes = 64 * 1024 * 1024;

}  // namespace

std::string validate(const UdpOptions& o) {
  if (o.receive_buffer_bytes < 0 || o.receive_buffer_bytes > kMaxReceiveBufferBytes) {
    return "receive buffer " + std::to_string(o.receive_buffer_bytes) +
           " bytes outside [0, 67108864]";
  }
  if (!valid(o.backoff)) return "invalid back-off";
  return "";
}

UdpStream::UdpStream(UdpOptions options)
    : options_(options),
      backoff_(options.backoff),
      datagram_(std::make_unique<std::uint8_t[]>(kMaxDatagramBytes)) {
  if (options_.clock == nullptr) options_.clock = &monotonic_ns;
}

UdpStream::~UdpStream() {
  close_socket();
}

bool UdpStream::open(const std::string& bind_port) {
  close();
  name_ = bind_port;
  std::string reason = validate(options_);
  if (reason.empty() && !split_host_port(bind_port, true, target_, reason)) {
    reason = "expected " + reason;
  }
  if (!reason.empty()) {
    ++counters_.errors;
    last_error_ = error_text(name_, "open", reason);
    return false;
  }
  return bind_socket(options_.clock());
}

void UdpStream::close() {
  close_socket();
  state_ = StreamState::kClosed;
  backoff_.reset();
}

void UdpStream::close_socket() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  granted_buffer_bytes_ = 0;
  datagram_size_ = datagram_offset_ = 0;
}

void UdpStream::failed(DurationNs now_ns, std::string error) {
  ++counters_.errors;
  close_socket();
  last_error_ = std::move(error);
  state_ = StreamState::kDown;
  backoff_.failed(now_ns);
}

bool UdpStream::bind_socket(DurationNs now_ns) {
  sockaddr_storage address{};
  socklen_t length = 0;
  if (target_.host.empty()) {
    // Every IPv4 interface: what receives the display port's broadcasts.
    auto* a = reinterpret_cast<sockaddr_in*>(&address);
    a->sin_family = AF_INET;
    a->sin_addr.s_addr = htonl(INADDR_ANY);
    a->sin_port = htons(target_.port);
    length = sizeof(sockaddr_in);
  } else {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    addrinfo* list = nullptr;
    const std::string port = std::to_string(target_.port);
    const int rc = getaddrinfo(target_.host.c_str(), port.c_str(), &hints, &list);
    if (rc != 0) {
      failed(now_ns, error_text(name_, "resolve",
                                rc == EAI_SYSTEM ? std::strerror(errno) : gai_strerror(rc)));
      return false;
    }
    std::memcpy(&address, list->ai_addr, list->ai_addrlen);
    length = static_cast<socklen_t>(list->ai_addrlen);
    freeaddrinfo(list);
  }
  fd_ = ::socket(address.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, IPPROTO_UDP);
  if (fd_ < 0) {
    failed(now_ns, errno_text(name_, "socket", errno));
    return false;
  }
  const int on = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) {
    failed(now_ns, errno_text(name_, "set SO_RXQ_OVFL", errno));
    return false;
  }
  if (options_.receive_buffer_bytes > 0) {
    // SO_RCVBUFFORCE passes rmem_max with CAP_NET_ADMIN; without it, SO_RCVBUF is capped.
    const int want = options_.receive_buffer_bytes;
    if (setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0 &&
        setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &want, sizeof want) != 0) {
      failed(now_ns, errno_text(name_, "set SO_RCVBUF", errno));
      return false;
    }
  }
  socklen_t len = sizeof granted_buffer_bytes_;
  getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &granted_buffer_bytes_, &len);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), length) != 0) {
    failed(now_ns, errno_text(name_, "bind", errno));
    return false;
  }
  kernel_drops_seen_ = 0;  // a new socket counts from 0
  state_ = StreamState::kOpen;
  backoff_.reset();
  last_error_.clear();
  return true;
}

// One datagram into datagram_, with the kernel's drop count; false when none is queued (or on
// an error, which leaves the stream down).
bool UdpStream::receive_one() {
  iovec iov{datagram_.get(), kMaxDatagramBytes};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(std::uint32_t))];
  msghdr m{};
  m.msg_iov = &iov;
  m.msg_iovlen = 1;
  m.msg_control = control;
  m.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &m, MSG_DONTWAIT);
  if (n < 0) {
    const int err = errno;
    // ECONNREFUSED and friends are ICMP errors of earlier sends; a listener sends nothing, but
    // they must not take it down.
    if (err != EAGAIN && err != EWOULDBLOCK && err != EINTR && err != ECONNREFUSED) {
      failed(options_.clock(), errno_text(name_, "recvmsg", err));
    }
    return false;
  }
  ++udp_.datagrams;
  if ((m.msg_flags & MSG_TRUNC) != 0) ++udp_.truncated;
  for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      // The socket's running count when this datagram was queued: what is new was lost before
      // it (unsigned arithmetic survives the 32-bit wrap).
      const std::uint32_t lost = drops - kernel_drops_seen_;
      kernel_drops_seen_ = drops;
      udp_.kernel_drops += lost;
      counters_.input_drops += lost;
    }
  }
  datagram_size_ = static_cast<std::size_t>(n);
  datagram_offset_ = 0;
  return true;
}

ReadResult UdpStream::read(std::uint8_t* buf, std::size_t cap) {
  ReadResult r;
  std::size_t filled = 0;
  while (state_ == StreamState::kOpen && filled < cap) {
    if (datagram_offset_ == datagram_size_ && !receive_one()) break;
    const std::size_t take = std::min(cap - filled, datagram_size_ - datagram_offset_);
    std::memcpy(buf + filled, datagram_.get() + datagram_offset_, take);
    datagram_offset_ += take;
    filled += take;
  }
  r.t_mono_ns = options_.clock();  // stamped at return: the chunk's host time
  if (filled > 0) {
    // Bytes read before a failure are still delivered; the failure shows at the next read.
    r.status = ReadStatus::kData;
    r.bytes = filled;
    counters_.bytes += filled;
    ++counters_.reads;
  } else if (state_ == StreamState::kOpen) {
    r.status = ReadStatus::kWouldBlock;
    ++counters_.empty_reads;
  } else {
    r.status = ReadStatus::kDown;
  }
  return r;
}

int UdpStream::poll_fd() const {
  return state_ == StreamState::kOpen ? fd_ : -1;
}

bool UdpStream::maintain(DurationNs now_mono_ns) {
  if (state_ != StreamState::kDown || !backoff_.due(now_mono_ns)) return false;
  ++counters_.reopen_attempts;
  if (!bind_socket(now_mono_ns)) return false;
  ++counters_.reopens;
  return true;
}

DurationNs UdpStream::next_maintenance_ns() const {
  return state_ == StreamState::kDown && backoff_.scheduled() ? backoff_.next_attempt_ns() : -1;
}

}  // namespace georef::hal
