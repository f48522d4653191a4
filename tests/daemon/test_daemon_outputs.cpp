// georefd's outputs and its edge-FIFO input, each against an independent expectation: the JSON
// line carries the CSV row's values (parsed back by nlohmann), the EO log appends and survives
// rotation, the live feed delivers lines and drops a client that does not read, and edge lines
// parse exactly or are refused.
#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "georef/core/units.hpp"
#include "georef/firmware/edge_fifo.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/firmware/eo_jsonl.hpp"
#include "georef/firmware/eo_log.hpp"
#include "georef/firmware/live_feed.hpp"

namespace georef::firmware {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(s);
  while (std::getline(in, item, sep)) out.push_back(item);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

core::EoRecord sample_record(bool with_pose) {
  core::EoRecord r;
  r.event_number = 42;
  r.source = core::EventSource::kHostEdge;
  r.t_mono_ns = 123'456'789'012;
  r.t_pulse = core::GpsTime::from_ns(1'400'000'000'123'456'789);
  r.t_mid = r.t_pulse + 2'500'000;
  r.clock_status = core::ClockStatus::kLocked;
  r.flags =
      with_pose ? core::eo_flag::kExtrapolated : core::eo_flag::kNoPose | core::eo_flag::kForced;
  r.imu = core::Geodetic{core::deg_to_rad(45.19), core::deg_to_rad(9.16), 2480.125};
  r.imu_attitude = core::RollPitchHeading{0.01, -0.02, 1.5};
  r.v_n_mps = Eigen::Vector3d(70.0, -1.5, 0.25);
  r.nav_status = core::NavStatus::kGood;
  r.p_c_L = Eigen::Vector3d(1234.5678, -987.6543, 2400.1234);
  r.opk_L = core::OmegaPhiKappa{0.001, -0.002, 3.0};
  r.camera = r.imu;
  return r;
}

TEST(EoJsonLines, CarriesTheCsvRowValues) {
  for (bool with_pose : {true, false}) {
    const core::EoRecord r = sample_record(with_pose);
    char row[1024], json[4096];
    const std::size_t nr = format_eo_csv_row(r, row, sizeof row);
    const std::size_t nj = format_eo_json_line(r, json, sizeof json);
    ASSERT_GT(nr, 0u);
    ASSERT_GT(nj, 0u);
    const nlohmann::json j = nlohmann::json::parse(std::string(json, nj));
    const auto names = split(eo_csv_header(), ',');
    const auto values = split(std::string(row, nr), ',');
    ASSERT_EQ(names.size(), values.size());
    ASSERT_EQ(j.size(), names.size());
    for (std::size_t i = 0; i < names.size(); ++i) {
      const nlohmann::json& v = j.at(names[i]);
      if (names[i] == "source" || names[i] == "nav_status" || names[i] == "clock_status" ||
          names[i] == "flags") {
        EXPECT_EQ(v.get<std::string>(), values[i]) << names[i];
      } else if (values[i].empty()) {
        EXPECT_TRUE(v.is_null()) << names[i];
      } else {
        EXPECT_EQ(v.get<double>(), std::stod(values[i])) << names[i];
      }
    }
    if (with_pose) {
      EXPECT_NEAR(j["x_L_m"].get<double>(), 1234.5678, 1e-9);
    }
    EXPECT_EQ(j["image"].get<int>(), 42);
    EXPECT_EQ(j["flags"].get<std::string>(), with_pose ? "extrapolated" : "no-pose|forced");
  }
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(EoLog, HeaderOnceAppendsAndFollowsRotation) {
  const std::string path = ::testing::TempDir() + "/eo_log_test.csv";
  ::unlink(path.c_str());
  ::unlink((path + ".1").c_str());
  std::string error;
  {
    EoLog log;
    ASSERT_TRUE(log.open(path, "a,b", error)) << error;
    ASSERT_TRUE(log.write_line("1,2", 3));
  }
  {
    EoLog log;  // a restarted daemon continues the same file: no second header
    ASSERT_TRUE(log.open(path, "a,b", error)) << error;
    ASSERT_TRUE(log.write_line("3,4", 3));
    ASSERT_EQ(::rename(path.c_str(), (path + ".1").c_str()), 0);  // logrotate moves it
    ASSERT_TRUE(log.write_line("5,6", 3));                        // still into the moved file
    ASSERT_TRUE(log.reopen(error)) << error;                      // SIGHUP
    ASSERT_TRUE(log.write_line("7,8", 3));
    EXPECT_EQ(log.counters().lines, 3u);
    EXPECT_EQ(log.counters().reopens, 1u);
  }
  EXPECT_EQ(slurp(path + ".1"), "a,b\n1,2\n3,4\n5,6\n");
  EXPECT_EQ(slurp(path), "a,b\n7,8\n");
  EoLog bad;
  EXPECT_FALSE(bad.open("/nonexistent-dir/eo.csv", "", error));
  EXPECT_NE(error.find("/nonexistent-dir/eo.csv: cannot open the EO log"), std::string::npos);
}

TEST(ExpandTimePattern, Utc) {
  // 2026-12-13 10:21:44 UTC = 1797157304 s since 1970 (date -u -d @1797157304).
  EXPECT_EQ(expand_time_pattern("eo-%Y%m%dT%H%M%SZ.csv", 1797157304), "eo-20261213T102144Z.csv");
  EXPECT_EQ(expand_time_pattern("plain.csv", 1797157304), "plain.csv");
}

int connect_to(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

TEST(LiveFeed, DeliversLinesAndDropsAClientThatDoesNotRead) {
  const std::string path = ::testing::TempDir() + "/georefd_feed_test.sock";
  LiveFeed feed;
  std::string error;
  ASSERT_TRUE(feed.open(path, 0640, error)) << error;
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  const int reader = connect_to(path);
  const int sleeper = connect_to(path);
  ASSERT_GE(reader, 0);
  ASSERT_GE(sleeper, 0);
  feed.accept_clients();
  ASSERT_EQ(feed.clients(), 2u);
  feed.send_line("hello", 5);
  char buf[64] = {};
  ASSERT_EQ(::read(reader, buf, sizeof buf), 6);
  EXPECT_EQ(std::string(buf, 6), "hello\n");
  // The sleeper never reads: once its socket buffer is full it is dropped, the reader stays.
  const std::string line(1000, 'x');
  for (int i = 0; i < 2000 && feed.clients() == 2; ++i) {
    feed.send_line(line.data(), line.size());
    char drain[2048];
    while (::recv(reader, drain, sizeof drain, MSG_DONTWAIT) > 0) {
    }
  }
  EXPECT_EQ(feed.clients(), 1u);
  EXPECT_EQ(feed.counters().dropped_slow, 1u);
  LiveFeed second;  // a live socket is never taken over
  EXPECT_FALSE(second.open(path, 0640, error));
  EXPECT_NE(error.find("another process is serving"), std::string::npos);
  ::close(reader);
  ::close(sleeper);
  feed.close();
  EXPECT_NE(::access(path.c_str(), F_OK), 0) << "the socket file is removed at close";

  // A stale socket file (nobody listening) is replaced.
  {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ::close(fd);
  }
  ASSERT_TRUE(feed.open(path, 0600, error)) << error;
  feed.close();
  // Any other file is never replaced.
  { std::ofstream(path) << "not a socket"; }
  EXPECT_FALSE(feed.open(path, 0600, error));
  EXPECT_NE(error.find("exists and is not a socket"), std::string::npos);
  ::unlink(path.c_str());
}

TEST(EdgeFifo, ParsesLinesExactly) {
  FifoEdge e;
  const std::string good = "edge 1 rise 1234567890123";
  ASSERT_TRUE(parse_edge_line(good.data(), good.size(), e));
  EXPECT_EQ(e.line, 1u);
  EXPECT_TRUE(e.rising);
  EXPECT_EQ(e.t_mono_ns, 1234567890123);
  const std::string fall = "edge 0 fall 5\r";
  ASSERT_TRUE(parse_edge_line(fall.data(), fall.size(), e));
  EXPECT_FALSE(e.rising);
  EXPECT_EQ(e.t_mono_ns, 5);
  for (const char* bad :
       {"edge", "edge 1 rise", "edge x rise 5", "edge 1 up 5", "edge 1 rise -5", "edge 1 rise 5 6",
        "edg 1 rise 5", "edge 70000 rise 5", "edge 1 rise 99999999999999999999"}) {
    EXPECT_FALSE(parse_edge_line(bad, std::strlen(bad), e)) << bad;
  }
}

TEST(EdgeFifo, ReadsAPipeAndCountsGarbage) {
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  EdgeFifo fifo;
  ASSERT_TRUE(fifo.stream().adopt(p[0], "test pipe", true));
  const std::string text =
      "edge 0 rise 100\ngarbage\nedge 1 rise 200\n" + std::string(300, 'z') + "\nedge 0 fa";
  ASSERT_EQ(::write(p[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  std::vector<FifoEdge> got;
  fifo.service([&](const FifoEdge& e) { got.push_back(e); });
  const std::string rest = "ll 300\n";
  ASSERT_EQ(::write(p[1], rest.data(), rest.size()), static_cast<ssize_t>(rest.size()));
  fifo.service([&](const FifoEdge& e) { got.push_back(e); });
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].t_mono_ns, 100);
  EXPECT_EQ(got[1].line, 1u);
  EXPECT_EQ(got[2].t_mono_ns, 300);
  EXPECT_FALSE(got[2].rising);
  EXPECT_GT(got[2].t_read_ns, 0);
  EXPECT_EQ(fifo.counters().malformed, 1u);
  EXPECT_EQ(fifo.counters().too_long, 1u);
  ::close(p[1]);
}

}  // namespace
}  // namespace georef::firmware
