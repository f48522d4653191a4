// The live feed: the EO log's lines on a UNIX stream socket, for a moving-map display or a
// camera controller on the same computer. No network listener: the socket file's mode and group
// decide who may connect. A client that does not keep up (its socket buffer is full) is
// disconnected and counted; it never slows the daemon. Fixed memory: kMaxClients slots.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace georef::firmware {

struct LiveFeedCounters {
  std::uint64_t accepted = 0;
  std::uint64_t refused = 0;  ///< all slots taken
  std::uint64_t dropped_slow = 0;
  std::uint64_t closed = 0;  ///< clients that hung up
  std::uint64_t lines = 0;   ///< lines sent (to at least one client)
};

class LiveFeed {
 public:
  static constexpr std::size_t kMaxClients = 8;

  LiveFeed() = default;
  ~LiveFeed();
  LiveFeed(const LiveFeed&) = delete;
  LiveFeed& operator=(const LiveFeed&) = delete;

  /// Binds and listens at `path` with file mode `mode`. A stale socket file (nobody listening) is
  /// replaced; a live one or any other file is an error.
  bool open(const std::string& path, unsigned int mode, std::string& error);
  void close();

  int listen_fd() const { return listen_fd_; }
  /// Accepts waiting clients (call when listen_fd() is readable).
  void accept_clients();
  /// Sends a line (plus newline) to every client.
  void send_line(const char* line, std::size_t length);
  std::size_t clients() const;
  const LiveFeedCounters& counters() const { return counters_; }

 private:
  void drop(std::size_t slot);

  std::string path_;
  int listen_fd_ = -1;
  int clients_[kMaxClients] = {-1, -1, -1, -1, -1, -1, -1, -1};
  LiveFeedCounters counters_;
};

}  // namespace georef::firmware
