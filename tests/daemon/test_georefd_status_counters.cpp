// The status line's port counters on a real u-blox capture: those of the decoder carrying the
// navigation (UBX), not of the NMEA decoder, which sees the '$' bytes inside UBX frames. georefd
// reads the capture file itself (kind "fd") and exits at its end with a last status line.
#include <filesystem>
#include <string>

#include "daemon/georefd_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::test {
namespace {

std::string status_line(const std::string& log) {
  const std::size_t at = log.rfind("georefd: up ");
  if (at == std::string::npos) return {};
  return log.substr(at, log.find('\n', at) - at);
}

void run_on_capture(const char* fixture, const std::string& protocol) {
  const std::filesystem::path capture = fixtures_dir() / fixture;
  if (!std::filesystem::exists(capture)) {
    GTEST_SKIP() << "fixture " << fixture << " NOT FOUND: this test did NOT run";
  }
  DaemonSetup setup;
  setup.dir = fresh_dir(std::string("status_counters_") + protocol + "_" + capture.stem().string());
  setup.protocol = protocol;
  setup.camera_source = "marks";
  setup.pps_source = "none";
  // The capture itself as the port: a plain file read to its end.
  std::filesystem::create_symlink(capture, setup.pty());
  setup.write_config();
  Process daemon;
  ASSERT_TRUE(daemon.start({setup.binary, "--config", setup.config_path(), "--exit-on-input-end"},
                           setup.dir + "/georefd.log"));
  ASSERT_TRUE(daemon.wait_for(60.0));
  const std::string log = slurp(setup.dir + "/georefd.log");
  EXPECT_EQ(daemon.exit_code(), 0) << log;
  const std::string line = status_line(log);
  ASSERT_FALSE(line.empty()) << log;
  SCOPED_TRACE(line);
  const long size = static_cast<long>(std::filesystem::file_size(capture));
  EXPECT_NE(line.find(", " + std::to_string(size) + " bytes, protocol ubx, "), std::string::npos);
  EXPECT_EQ(status_number(log, "checksum failures"), 0);
  EXPECT_GT(status_number(log, "frames"), 0);
}

// The F9R sensor-fusion capture (NAV-PVAT, NAV-ATT, ESF-STATUS, NAV-COV): 738 '$' bytes inside
// its UBX frames, which the status line once showed as NMEA checksum failures.
TEST(GeorefdStatusCounters, F9rCaptureThroughAutoShowsUbxWithoutChecksumFailures) {
  run_on_capture("ublox/pyubx2_pygpsdata-SF-calibration.log", "auto");
}

TEST(GeorefdStatusCounters, NeoM8lCaptureThroughUbloxShowsUbxWithoutChecksumFailures) {
  run_on_capture("ublox/gpsd_ublox-neo-m8l.log", "ublox");
}

}  // namespace
}  // namespace georef::test
