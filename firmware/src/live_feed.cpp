#include "georef/firmware/live_feed.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace georef::firmware {

LiveFeed::~LiveFeed() {
  close();
}

bool LiveFeed::open(const std::string& path, unsigned int mode, std::string& error) {
  close();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof addr.sun_path) {
    error = path + ": socket path too long";
    return false;
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      error = path + ": exists and is not a socket (not replaced)";
      return false;
    }
    // A socket file: stale if nobody accepts on it.
    const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const bool live =
        probe >= 0 && ::connect(probe, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    if (probe >= 0) ::close(probe);
    if (live) {
      error = path + ": another process is serving this socket";
      return false;
    }
    ::unlink(path.c_str());
  }
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) {
    error = std::string("socket: ") + std::strerror(errno);
    return false;
  }
  // Created with no access, then given its mode: never briefly open to everyone.
  const mode_t old_mask = ::umask(0777);
  const int bound = ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  const int bind_errno = errno;
  ::umask(old_mask);
  if (bound != 0) {
    error = path + ": bind: " + std::strerror(bind_errno);
    close();
    return false;
  }
  path_ = path;
  if (::chmod(path.c_str(), static_cast<mode_t>(mode)) != 0 || ::listen(listen_fd_, 4) != 0) {
    error = path + ": " + std::strerror(errno);
    close();
    return false;
  }
  return true;
}

void LiveFeed::close() {
  for (std::size_t i = 0; i < kMaxClients; ++i) {
    if (clients_[i] >= 0) ::close(clients_[i]);
    clients_[i] = -1;
  }
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    listen_fd_ = -1;
    if (!path_.empty()) ::unlink(path_.c_str());
  }
  path_.clear();
}

void LiveFeed::accept_clients() {
  if (listen_fd_ < 0) return;
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;  // EAGAIN: none left (other errors: the client went away)
    std::size_t slot = kMaxClients;
    for (std::size_t i = 0; i < kMaxClients; ++i) {
      if (clients_[i] < 0) {
        slot = i;
        break;
      }
    }
    if (slot == kMaxClients) {
      ++counters_.refused;
      ::close(fd);
      continue;
    }
    clients_[slot] = fd;
    ++counters_.accepted;
  }
}

void LiveFeed::drop(std::size_t slot) {
  ::close(clients_[slot]);
  clients_[slot] = -1;
}

void LiveFeed::send_line(const char* line, std::size_t length) {
  bool sent = false;
  for (std::size_t i = 0; i < kMaxClients; ++i) {
    if (clients_[i] < 0) continue;
    char newline = '\n';
    iovec parts[2] = {{const_cast<char*>(line), length}, {&newline, 1}};
    msghdr msg{};
    msg.msg_iov = parts;
    msg.msg_iovlen = 2;
    const ssize_t n = ::sendmsg(clients_[i], &msg, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(length + 1)) {
      sent = true;
      continue;
    }
    // A partial line or a full buffer: the client cannot keep up; a broken pipe: it left.
    if (n < 0 && (errno == EPIPE || errno == ECONNRESET)) {
      ++counters_.closed;
    } else {
      ++counters_.dropped_slow;
    }
    drop(i);
  }
  if (sent) ++counters_.lines;
}

std::size_t LiveFeed::clients() const {
  std::size_t n = 0;
  for (int fd : clients_) n += fd >= 0 ? 1 : 0;
  return n;
}

}  // namespace georef::firmware
