// georefd's signals and its systemd protocol, the real binary end to end.
//
// SIGHUP (log rotation, docs/georefd.md "Signals"): while a flight plays, the EO log is renamed
// aside twice, as logrotate does, each time followed by SIGHUP. The daemon runs on, opens a new
// EO log at its path with the header once, and the three files' records together are the
// flight's records: each exposure exactly once, in order, byte for byte those of the replay of
// the daemon's own recording (which SIGHUP does not touch: one recording), and the live feed
// (not reopened) carried all of them to a client connected throughout.
//
// sd_notify (docs/georefd.md "systemd"): georefd under a NOTIFY_SOCKET the test binds, with
// WATCHDOG_USEC = 1 s: READY=1 (with a STATUS=) once its inputs and outputs are open,
// WATCHDOG=1 every 500 ms while idle and while a flight plays, STOPPING=1 at SIGTERM as the last
// message, every message from the daemon's pid. With WATCHDOG_PID naming another process, the
// watchdog is not the daemon's: no WATCHDOG=1.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <mutex>
#include <thread>

#include "daemon/georefd_harness.hpp"

namespace georef::test {
namespace {

std::size_t lines_in(const std::string& path) {
  const std::string text = slurp(path);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// The lines of a file, split at '\n' (the last one complete).
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) break;
    out.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return out;
}

// Waits up to 10 s for `path` to exist (the player's pty link).
bool wait_for_path(const std::string& path) {
  for (int i = 0; i < 1000; ++i) {
    if (std::filesystem::exists(path)) return true;
    usleep(10'000);
  }
  return false;
}

int connect_feed(const std::string& path) {
  for (int i = 0; i < 300; ++i) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) return fd;
    ::close(fd);
    usleep(10'000);
  }
  return -1;
}

TEST(GeorefdSignals, SighupReopensTheEoLogAfterRotationAndLosesNothing) {
  DaemonSetup setup;
  setup.dir = fresh_dir("sighup");
  setup.camera_source = "marks";
  setup.pps_source = "none";
  setup.feed = true;
  // 20 s with an exposure every 0.5 s, played at 4x: 40 records in 5 s.
  ASSERT_TRUE(simulate(setup.dir, 20.0, {"--pulse-interval-s", "0.5"}))
      << slurp(setup.dir + "/simstream.log");
  const Table truth = Table::read(setup.dir + "/sim/truth.csv");
  ASSERT_GE(truth.rows.size(), 38u);
  setup.write_config();
  // The player first (its pty there before the daemon starts: no reopen back-off to wait for).
  Process player;
  ASSERT_TRUE(player.start({kPlayer, setup.dir + "/sim/flight.grec", "--pty", setup.pty(),
                            "--speed", "4", "--start-delay-ms", "1000", "--max-block-ms", "10000"},
                           setup.dir + "/play.log"));
  ASSERT_TRUE(wait_for_path(setup.pty())) << slurp(setup.dir + "/play.log");
  Process daemon;
  ASSERT_TRUE(
      daemon.start({setup.binary, "--config", setup.config_path()}, setup.dir + "/georefd.log"));
  const int feed = connect_feed(setup.socket());
  ASSERT_GE(feed, 0) << "no live feed at " << setup.socket();
  struct Close {
    int fd;
    ~Close() { ::close(fd); }
  } close_feed{feed};
  std::string feed_text;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    char buf[8192];
    pollfd p{feed, POLLIN, 0};
    while (!done.load()) {
      if (::poll(&p, 1, 20) <= 0) continue;
      const ssize_t n = ::read(feed, buf, sizeof buf);
      if (n <= 0) break;
      feed_text.append(buf, static_cast<std::size_t>(n));
    }
  });
  struct Join {  // the reader stops with the test, failed or not
    std::atomic<bool>& done;
    std::thread& thread;
    ~Join() {
      done = true;
      if (thread.joinable()) thread.join();
    }
  } join{done, reader};

  // Rotate twice: after ~13 records in the current file, as logrotate would (rename, SIGHUP).
  const std::string eo = setup.eo_path();
  const std::string rotated[2] = {eo + ".1", eo + ".2"};
  int rotations = 0;
  const std::int64_t deadline = mono_ns() + 60'000'000'000;
  while (rotations < 2 && mono_ns() < deadline && !player.wait_for(0.0)) {
    if (lines_in(eo) >= 1 + 13) {
      ASSERT_EQ(::rename(eo.c_str(), rotated[rotations].c_str()), 0);
      ASSERT_TRUE(daemon.signal(SIGHUP));
      ++rotations;
    }
    usleep(5'000);
  }
  ASSERT_EQ(rotations, 2) << "the flight ended before both rotations";
  ASSERT_TRUE(player.wait_for(120.0));
  ASSERT_EQ(player.exit_code(), 0) << slurp(setup.dir + "/play.log");
  usleep(300'000);
  EXPECT_TRUE(daemon.signal(SIGUSR1)) << "georefd kept running";
  usleep(100'000);
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  EXPECT_EQ(daemon.exit_code(), 0);
  done = true;
  reader.join();
  const std::string log = slurp(setup.dir + "/georefd.log");
  EXPECT_EQ(log.find("the EO log"), std::string::npos) << "no EO log error: " << log;
  const std::size_t drops = log.rfind("eo-log ");
  ASSERT_NE(drops, std::string::npos);
  EXPECT_EQ(std::stol(log.substr(drops + 7)), 0) << "no EO log write failed";

  // Each file: the header once, first; then its records. Together: every exposure once, in order.
  const std::string files[3] = {rotated[0], rotated[1], eo};
  std::vector<std::string> records;
  std::string header;
  for (const std::string& f : files) {
    const std::vector<std::string> lines = lines_of(slurp(f));
    ASSERT_GE(lines.size(), 2u) << f << ": a header and records";
    if (header.empty()) header = lines[0];
    EXPECT_EQ(lines[0], header) << f << ": its header";
    EXPECT_EQ(lines[0].rfind("image,", 0), 0u) << f;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      EXPECT_NE(lines[i], header) << f << ": the header once";
      records.push_back(lines[i]);
    }
  }
  ASSERT_EQ(records.size(), truth.rows.size()) << "every exposure once across the rotations";
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i].substr(0, records[i].find(',')), truth.at(i, "number")) << "record " << i;
  }
  // The records are right (each against the truth) ...
  {
    std::ofstream joined(setup.dir + "/joined.csv");
    joined << header << '\n';
    for (const std::string& r : records) joined << r << '\n';
  }
  const TruthComparison c = compare_with_truth(Table::read(setup.dir + "/joined.csv"), truth);
  EXPECT_EQ(c.compared, truth.rows.size());
  EXPECT_EQ(c.missing, 0u);
  EXPECT_LT(c.worst_position_m, 1e-3);
  // ... and byte for byte those of an uninterrupted run: the replay of the daemon's recording,
  // one file across both SIGHUPs.
  std::size_t recordings = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(setup.dir + "/rec")) {
    ++recordings;
  }
  EXPECT_EQ(recordings, 1u) << "SIGHUP does not start a new recording";
  const std::string replayed = setup.dir + "/replayed.csv";
  ASSERT_EQ(run({kGeoref, "replay", setup.recording(), "-o", replayed}, setup.dir + "/replay.log"),
            0)
      << slurp(setup.dir + "/replay.log");
  const std::vector<std::string> uninterrupted = lines_of(slurp(replayed));
  ASSERT_EQ(uninterrupted.size(), records.size() + 1);
  EXPECT_EQ(uninterrupted[0], header);
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i], uninterrupted[i + 1]) << "record " << i;
  }
  // The live feed is not reopened: its client, connected throughout, got every record.
  std::string all;
  for (const std::string& r : records) all += r + "\n";
  EXPECT_EQ(feed_text, all) << "the live feed across the rotations";
}

// A UNIX datagram socket standing in for systemd's notify socket; messages with arrival times
// and senders.
class NotifySocket {
 public:
  struct Message {
    std::int64_t t_ns = 0;
    pid_t pid = 0;
    std::string text;
  };

  explicit NotifySocket(const std::string& path) : path_(path) {
    ::unlink(path.c_str());
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    bound_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_PASSCRED, &one, sizeof one);
    thread_ = std::thread([this] { loop(); });
  }
  ~NotifySocket() {
    done_ = true;
    thread_.join();
    if (fd_ >= 0) ::close(fd_);
    ::unlink(path_.c_str());
  }
  [[nodiscard]] bool bound() const { return bound_; }
  /// Stops reading (after what has arrived) and returns every message.
  std::vector<Message> take() {
    usleep(50'000);
    done_ = true;
    thread_.join();
    thread_ = std::thread([] {});
    return messages_;
  }
  /// The first message containing `what`, waited for up to `seconds`; its arrival time or -1.
  std::int64_t wait_for(const std::string& what, double seconds) {
    const std::int64_t deadline = mono_ns() + static_cast<std::int64_t>(seconds * 1e9);
    while (mono_ns() < deadline) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const Message& m : messages_) {
          if (m.text.find(what) != std::string::npos) return m.t_ns;
        }
      }
      usleep(2'000);
    }
    return -1;
  }

 private:
  void loop() {
    char buf[4096];
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(ucred))];
    pollfd p{fd_, POLLIN, 0};
    while (!done_.load()) {
      if (::poll(&p, 1, 5) <= 0) continue;
      iovec iov{buf, sizeof buf};
      msghdr msg{};
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof control;
      const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
      if (n < 0) continue;
      Message m;
      m.t_ns = mono_ns();
      m.text.assign(buf, static_cast<std::size_t>(n));
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_CREDENTIALS) {
          ucred cred{};
          std::memcpy(&cred, CMSG_DATA(c), sizeof cred);
          m.pid = cred.pid;
        }
      }
      std::lock_guard<std::mutex> lock(mutex_);
      messages_.push_back(m);
    }
  }

  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
  std::atomic<bool> done_{false};
  std::mutex mutex_;
  std::vector<Message> messages_;
  std::thread thread_;
};

// The environment of the next child: NOTIFY_SOCKET and the watchdog's variables (restored after).
class NotifyEnvironment {
 public:
  NotifyEnvironment(const std::string& socket, const std::string& watchdog_usec,
                    const std::string& watchdog_pid) {
    ::setenv("NOTIFY_SOCKET", socket.c_str(), 1);
    ::setenv("WATCHDOG_USEC", watchdog_usec.c_str(), 1);
    if (watchdog_pid.empty()) {
      ::unsetenv("WATCHDOG_PID");
    } else {
      ::setenv("WATCHDOG_PID", watchdog_pid.c_str(), 1);
    }
  }
  ~NotifyEnvironment() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
  NotifyEnvironment(const NotifyEnvironment&) = delete;
  NotifyEnvironment& operator=(const NotifyEnvironment&) = delete;
};

TEST(GeorefdSignals, SdNotifyReadyWatchdogAndStopping) {
  DaemonSetup setup;
  setup.dir = fresh_dir("sd_notify");
  setup.camera_source = "marks";
  setup.pps_source = "none";
  setup.feed = true;
  ASSERT_TRUE(simulate(setup.dir, 8.0)) << slurp(setup.dir + "/simstream.log");
  setup.write_config();
  NotifySocket notify(setup.dir + "/notify.sock");
  ASSERT_TRUE(notify.bound());
  // 1 s: pings every 500 ms, so that the bound below (a gap shorter than WATCHDOG_USEC) leaves
  // the scheduler 500 ms of slack on a loaded machine (at 200 ms a loaded CI saw a 207 ms gap).
  const std::int64_t watchdog_usec = 1'000'000;
  Process player;
  ASSERT_TRUE(player.start({kPlayer, setup.dir + "/sim/flight.grec", "--pty", setup.pty(),
                            "--speed", "4", "--start-delay-ms", "1000", "--max-block-ms", "10000"},
                           setup.dir + "/play.log"));
  ASSERT_TRUE(wait_for_path(setup.pty())) << slurp(setup.dir + "/play.log");
  Process daemon;
  {
    const NotifyEnvironment env(setup.dir + "/notify.sock", std::to_string(watchdog_usec), "");
    ASSERT_TRUE(daemon.start({setup.binary, "--config", setup.config_path(), "--quiet"},
                             setup.dir + "/georefd.log"));
  }
  const std::int64_t t_start = mono_ns();
  ASSERT_GE(notify.wait_for("READY=1", 10.0), 0) << slurp(setup.dir + "/georefd.log");
  // READY=1 means the outputs and inputs are open: the EO log (with its header), the feed's
  // socket and the edge FIFO's reader are there when it arrives.
  EXPECT_EQ(lines_in(setup.eo_path()), 1u) << "the EO log is open when READY=1 comes";
  EXPECT_TRUE(std::filesystem::exists(setup.socket())) << "the feed listens when READY=1 comes";
  ASSERT_TRUE(player.wait_for(60.0));
  ASSERT_EQ(player.exit_code(), 0) << slurp(setup.dir + "/play.log");
  usleep(1'600'000);  // idle for 3 ping periods: no input (the port is gone), yet it pings
  const std::int64_t t_term = mono_ns();
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  EXPECT_EQ(daemon.exit_code(), 0);
  const std::vector<NotifySocket::Message> messages = notify.take();
  ASSERT_FALSE(messages.empty());
  EXPECT_EQ(lines_in(setup.eo_path()), 1u + 4u) << "the flight's 4 exposures were processed";

  // The order: READY=1 (with a STATUS=) first, then only watchdog pings, STOPPING=1 last.
  EXPECT_NE(messages.front().text.find("READY=1"), std::string::npos) << messages.front().text;
  EXPECT_NE(messages.front().text.find("STATUS="), std::string::npos) << messages.front().text;
  EXPECT_NE(messages.back().text.find("STOPPING=1"), std::string::npos) << messages.back().text;
  EXPECT_GE(messages.back().t_ns, t_term) << "STOPPING=1 after SIGTERM";
  std::vector<std::int64_t> pings;
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const NotifySocket::Message& m = messages[i];
    EXPECT_EQ(m.pid, daemon.pid()) << "from the daemon: " << m.text;
    if (i == 0 || i + 1 == messages.size()) continue;
    EXPECT_EQ(m.text, "WATCHDOG=1");
    pings.push_back(m.t_ns);
  }
  // WATCHDOG=1 every WATCHDOG_USEC / 2 (500 ms), from READY=1 to SIGTERM, idle or busy: never a
  // gap of WATCHDOG_USEC, after which systemd would kill it.
  ASSERT_GE(pings.size(), 6u);
  const std::int64_t half_ns = watchdog_usec * 1000 / 2;
  std::vector<std::int64_t> gaps;
  gaps.push_back(pings.front() - messages.front().t_ns);
  for (std::size_t i = 1; i < pings.size(); ++i) gaps.push_back(pings[i] - pings[i - 1]);
  gaps.push_back(messages.back().t_ns - pings.back());
  std::int64_t worst = 0;
  for (const std::int64_t g : gaps) worst = std::max(worst, g);
  std::vector<std::int64_t> sorted = gaps;
  std::sort(sorted.begin(), sorted.end());
  const std::int64_t median = sorted[sorted.size() / 2];
  std::printf("%zu pings over %.2f s; gap median %.1f ms, worst %.1f ms\n", pings.size(),
              1e-9 * static_cast<double>(t_term - t_start), 1e-6 * static_cast<double>(median),
              1e-6 * static_cast<double>(worst));
  EXPECT_LT(worst, watchdog_usec * 1000) << "a ping gap of WATCHDOG_USEC: systemd would kill it";
  EXPECT_GE(median, half_ns * 9 / 10) << "pinged more often than needed";
  EXPECT_LE(median, half_ns * 12 / 10) << "pinged less often than WATCHDOG_USEC / 2";
  const double span_s = 1e-9 * static_cast<double>(messages.back().t_ns - messages.front().t_ns);
  EXPECT_GE(static_cast<double>(pings.size()), span_s / (1e-9 * static_cast<double>(half_ns)) * 0.8)
      << "about one ping per WATCHDOG_USEC / 2";
}

TEST(GeorefdSignals, NoWatchdogPingsWhenTheWatchdogIsAnotherProcesses) {
  DaemonSetup setup;
  setup.dir = fresh_dir("sd_notify_other_pid");
  setup.camera_source = "marks";
  setup.pps_source = "none";
  setup.write_config();
  NotifySocket notify(setup.dir + "/notify.sock");
  ASSERT_TRUE(notify.bound());
  Process daemon;
  {
    // sd_watchdog_enabled(): WATCHDOG_PID names the process the watchdog is for.
    const NotifyEnvironment env(setup.dir + "/notify.sock", "200000", std::to_string(getpid()));
    ASSERT_TRUE(daemon.start({setup.binary, "--config", setup.config_path(), "--quiet"},
                             setup.dir + "/georefd.log"));
  }
  ASSERT_GE(notify.wait_for("READY=1", 10.0), 0) << slurp(setup.dir + "/georefd.log");
  usleep(500'000);
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  EXPECT_EQ(daemon.exit_code(), 0);
  const std::vector<NotifySocket::Message> messages = notify.take();
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_NE(messages[0].text.find("READY=1"), std::string::npos);
  EXPECT_NE(messages[1].text.find("STOPPING=1"), std::string::npos);
}

}  // namespace
}  // namespace georef::test
