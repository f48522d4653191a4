// georefd.toml: a complete configuration is read into the values the pipeline gets, and every
// kind of mistake is rejected with the file, line and column of the offending key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "georef/core/units.hpp"
#include "georef/firmware/daemon_config.hpp"

namespace georef::firmware {
namespace {

const char* kGood = R"([receiver]
path = "/dev/ttyS1"
protocol = "novatel"
baud = 460800
parity = "none"

[camera]
source = "gpio"
chip = "gpiochip0"
line = 17
edge = "falling"
debounce_ms = 0.5
delay_ms = 2.5
exposure_ms = 4

[pps]
source = "kernel"
device = "/dev/pps0"

[calibration]
boresight_opk_deg = [180.6665, -0.1365, 179.9778]
lever_arm_m = [-0.187, -0.05, 0.275]

[frame]
origin_lat_deg = 45.19
origin_lon_deg = 9.16
grid = "utm"

[navigation]
max_gap_ms = 60
max_extrapolation_ms = 5

[output]
eo_log = "/var/lib/georef/eo-%Y%m%d.csv"
format = "jsonl"
feed_socket = "/run/georef/eo.sock"
feed_socket_mode = "0640"
status_interval_s = 30

[recorder]
directory = "/var/lib/georef"
flush_interval_ms = 250

[realtime]
lock_memory = true
sched_fifo_priority = 20
)";

TEST(DaemonConfig, ReadsEverySection) {
  const ConfigResult r = parse_daemon_config(kGood, "georefd.toml");
  ASSERT_TRUE(r.config) << r.error;
  const DaemonConfig& c = *r.config;
  EXPECT_EQ(c.port_path, "/dev/ttyS1");
  EXPECT_EQ(c.port_kind, PortKind::kSerial);
  EXPECT_EQ(c.pipeline.protocol, core::decode::ProtocolSelection::kNovatel);
  EXPECT_EQ(c.serial.baud, 460800);
  EXPECT_EQ(c.camera.kind, EdgeInputKind::kGpio);
  EXPECT_FALSE(c.pipeline.events_from_marks);
  EXPECT_EQ(c.camera.gpio.chip, "gpiochip0");
  EXPECT_EQ(c.camera.gpio.offset, 17u);
  EXPECT_EQ(c.camera.gpio.edges, hal::EdgeSelect::kFalling);
  EXPECT_EQ(c.camera.gpio.debounce_ns, 500'000);
  EXPECT_EQ(c.pipeline.georeferencer.camera_delay_ns, 2'500'000);
  EXPECT_EQ(c.pipeline.georeferencer.exposure_ns, 4'000'000);
  EXPECT_EQ(c.pps.kind, EdgeInputKind::kKernelPps);
  EXPECT_EQ(c.pps.device, "/dev/pps0");
  EXPECT_NEAR(c.pipeline.georeferencer.mount.boresight.omega_rad, core::deg_to_rad(180.6665),
              1e-15);
  EXPECT_NEAR(c.pipeline.georeferencer.mount.lever_b.z(), 0.275, 1e-15);
  EXPECT_NEAR(c.pipeline.georeferencer.origin_lat_rad, core::deg_to_rad(45.19), 1e-15);
  EXPECT_TRUE(c.pipeline.georeferencer.grid_enabled);
  EXPECT_EQ(c.pipeline.georeferencer.grid.kind, core::MapGridConfig::Kind::kUtm);
  EXPECT_EQ(c.pipeline.georeferencer.interpolation.max_gap_ns, 60'000'000);
  EXPECT_EQ(c.pipeline.georeferencer.interpolation.max_extrapolation_ns, 5'000'000);
  EXPECT_EQ(c.eo_format, EoFormat::kJsonLines);
  EXPECT_EQ(c.feed_socket_mode, 0640u);
  EXPECT_EQ(c.status_interval_s, 30.0);
  EXPECT_TRUE(c.recorder_enabled);
  EXPECT_EQ(c.recorder_flush_interval_ns, 250'000'000);
  EXPECT_TRUE(c.lock_memory);
  EXPECT_EQ(c.sched_fifo_priority, 20);
  EXPECT_EQ(c.source_text, kGood);
}

// Replaces the first occurrence of `from` in the good configuration.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = kGood;
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

struct BadCase {
  const char* from;
  const char* to;
  const char* expected_error;  // the whole message must contain this
};

TEST(DaemonConfig, RejectsEachMistakeWithItsLine) {
  const BadCase cases[] = {
      {"baud = 460800", "buad = 460800", "georefd.toml:4:1: receiver.buad: unknown key"},
      {"baud = 460800", "baud = \"fast\"", "georefd.toml:4:8: receiver.baud: expected an integer"},
      {"baud = 460800", "baud = 0", "receiver.baud: expected an integer in [50, 4000000], not 0"},
      {"protocol = \"novatel\"", "protocol = \"sirf\"",
       "georefd.toml:3:12: receiver.protocol: expected one of"},
      {"source = \"gpio\"", "source = \"laser\"",
       "georefd.toml:8:10: camera.source: expected one of marks, gpio, edge-fifo"},
      {"line = 17\n", "", "[camera] line: missing"},
      {"edge = \"falling\"", "edge = \"both\"", "camera.edge: expected one of rising, falling"},
      {"exposure_ms = 4", "exposure_ms = -4",
       "camera.exposure_ms: expected a number in [0, 1000], not -4"},
      {"[pps]", "[ppps]", "georefd.toml:16:2: [ppps]: unknown section"},
      {"lever_arm_m = [-0.187, -0.05, 0.275]", "lever_arm_m = [-0.187, -0.05]",
       "calibration.lever_arm_m: expected an array of 3 numbers"},
      {"lever_arm_m = [-0.187, -0.05, 0.275]", "lever_arm_m = [-0.187, -0.05, 275.0]",
       "[calibration]: calibration.lever_arm_m: expected three finite values within +-100 m"},
      {"origin_lat_deg = 45.19", "origin_lat_deg = 95.19",
       "frame.origin_lat_deg: expected a number in [-90, 90], not 95.19"},
      {"origin_lon_deg = 9.16\n", "", "[frame] origin_lon_deg: missing"},
      {"max_extrapolation_ms = 5", "max_extrapolation_ms = 500", "max_extrapolation"},
      {"format = \"jsonl\"", "format = \"xml\"",
       "output.format: expected one of csv, jsonl, not \"xml\""},
      {"feed_socket_mode = \"0640\"", "feed_socket_mode = \"rw\"",
       "output.feed_socket_mode: expected an octal file mode"},
      {"flush_interval_ms = 250", "flush_interval_ms = 5",
       "recorder.flush_interval_ms: expected a number in [10, 10000], not 5"},
      {"lock_memory = true", "lock_memory = 1", "realtime.lock_memory: expected true or false"},
      {"sched_fifo_priority = 20", "sched_fifo_priority = 120", "realtime.sched_fifo_priority"},
      {"[receiver]\n", "[receiver\n", "georefd.toml:1:"},  // a TOML syntax error keeps its position
  };
  for (const BadCase& c : cases) {
    const ConfigResult r = parse_daemon_config(edited(c.from, c.to), "georefd.toml");
    EXPECT_FALSE(r.config) << c.to;
    EXPECT_NE(r.error.find(c.expected_error), std::string::npos)
        << "edit '" << c.to << "' gave: " << r.error;
    EXPECT_EQ(r.error.find('\n'), std::string::npos) << "one line: " << r.error;
  }
}

TEST(DaemonConfig, ReadBatchDefaultRangeAndMarks) {
  // Default with host edges: batched; explicit values; 0 = prompt reads.
  const ConfigResult d = parse_daemon_config(kGood, "georefd.toml");
  ASSERT_TRUE(d.config) << d.error;
  EXPECT_EQ(d.config->read_batch_ns, kDefaultReadBatchNs);
  const ConfigResult b =
      parse_daemon_config(edited("baud = 460800", "baud = 460800\nread_batch_ms = 25.5"), "g.toml");
  ASSERT_TRUE(b.config) << b.error;
  EXPECT_EQ(b.config->read_batch_ns, 25'500'000);
  const ConfigResult z =
      parse_daemon_config(edited("baud = 460800", "baud = 460800\nread_batch_ms = 0"), "g.toml");
  ASSERT_TRUE(z.config) << z.error;
  EXPECT_EQ(z.config->read_batch_ns, 0);

  // Out of range, wrong type, more than the kernel buffers at this baud: file:line:column.
  const BadCase cases[] = {
      {"baud = 460800", "baud = 460800\nread_batch_ms = 250",
       "georefd.toml:5:17: receiver.read_batch_ms: expected a number in [0, 200], not 250"},
      {"baud = 460800", "baud = 460800\nread_batch_ms = \"fast\"",
       "georefd.toml:5:17: receiver.read_batch_ms: expected a number in [0, 200]"},
      {"baud = 460800", "baud = 4000000\nread_batch_ms = 100",
       "georefd.toml:5:17: receiver.read_batch_ms: expected at most 81 ms at baud 4000000"},
  };
  for (const BadCase& c : cases) {
    const ConfigResult r = parse_daemon_config(edited(c.from, c.to), "georefd.toml");
    EXPECT_FALSE(r.config) << c.to;
    EXPECT_NE(r.error.find(c.expected_error), std::string::npos)
        << "edit '" << c.to << "' gave: " << r.error;
  }
  // The default shrinks to what the buffer holds at a high baud instead of failing.
  const ConfigResult fast =
      parse_daemon_config(edited("baud = 460800", "baud = 4000000"), "g.toml");
  ASSERT_TRUE(fast.config) << fast.error;
  EXPECT_EQ(fast.config->read_batch_ns, 81'920'000);

  // Receiver marks: the events are in the stream, so the reads stay prompt; asking for batches
  // there is an error at the key.
  std::string marks = kGood;
  marks.replace(marks.find("source = \"gpio\""), std::string("source = \"gpio\"").size(),
                "source = \"marks\"");
  const ConfigResult m = parse_daemon_config(marks, "g.toml");
  ASSERT_TRUE(m.config) << m.error;
  EXPECT_EQ(m.config->read_batch_ns, 0);
  marks.replace(marks.find("baud = 460800"), 13, "baud = 460800\nread_batch_ms = 20");
  const ConfigResult mb = parse_daemon_config(marks, "g.toml");
  ASSERT_FALSE(mb.config);
  EXPECT_NE(mb.error.find("g.toml:5:17: receiver.read_batch_ms: expected 0 with camera.source = "
                          "\"marks\""),
            std::string::npos)
      << mb.error;
  marks.replace(marks.find("read_batch_ms = 20"), 18, "read_batch_ms = 0");
  EXPECT_TRUE(parse_daemon_config(marks, "g.toml").config);
}

// kind = "tcp" / "udp": the path is "host:port" / "[bind_address]:port", checked at the key;
// each kind's own key is refused with the other kinds.
TEST(DaemonConfig, NetworkReceivers) {
  const ConfigResult t = parse_daemon_config(
      edited("path = \"/dev/ttyS1\"", "path = \"192.168.2.3:3001\"\nkind = \"tcp\""), "g.toml");
  ASSERT_TRUE(t.config) << t.error;
  EXPECT_EQ(t.config->port_kind, PortKind::kTcp);
  EXPECT_EQ(t.config->port_path, "192.168.2.3:3001");
  EXPECT_EQ(t.config->silence_timeout_ns, kDefaultSilenceTimeoutNs);
  const ConfigResult t6 = parse_daemon_config(
      edited("path = \"/dev/ttyS1\"",
             "path = \"[fe80::1]:3001\"\nkind = \"tcp\"\nsilence_timeout_ms = 5000"),
      "g.toml");
  ASSERT_TRUE(t6.config) << t6.error;
  EXPECT_EQ(t6.config->silence_timeout_ns, 5'000'000'000);
  const ConfigResult off =
      parse_daemon_config(edited("path = \"/dev/ttyS1\"",
                                 "path = \"pos:5602\"\nkind = \"tcp\"\nsilence_timeout_ms = 0"),
                          "g.toml");
  ASSERT_TRUE(off.config) << off.error;
  EXPECT_EQ(off.config->silence_timeout_ns, 0);
  const ConfigResult u = parse_daemon_config(
      edited("path = \"/dev/ttyS1\"",
             "path = \":5600\"\nkind = \"udp\"\nudp_receive_buffer_bytes = 1048576"),
      "g.toml");
  ASSERT_TRUE(u.config) << u.error;
  EXPECT_EQ(u.config->port_kind, PortKind::kUdp);
  EXPECT_EQ(u.config->port_path, ":5600");
  EXPECT_EQ(u.config->udp_receive_buffer_bytes, 1'048'576);

  const BadCase cases[] = {
      {"path = \"/dev/ttyS1\"", "path = \"192.168.2.3\"\nkind = \"tcp\"",
       "georefd.toml:2:8: receiver.path: expected \"host:port\" (no ':port') for kind = \"tcp\", "
       "not \"192.168.2.3\""},
      {"path = \"/dev/ttyS1\"", "path = \":3001\"\nkind = \"tcp\"",
       "georefd.toml:2:8: receiver.path: expected \"host:port\" (the host is missing)"},
      {"path = \"/dev/ttyS1\"", "path = \"pos:99999\"\nkind = \"tcp\"",
       "georefd.toml:2:8: receiver.path: expected a port in [1, 65535] after the ':', not "
       "\"99999\""},
      {"path = \"/dev/ttyS1\"", "path = \"fe80::1:3001\"\nkind = \"tcp\"",
       "receiver.path: expected an IPv6 address in brackets"},
      {"path = \"/dev/ttyS1\"", "path = \"5600\"\nkind = \"udp\"",
       "georefd.toml:2:8: receiver.path: expected \"host:port\" (no ':port') for kind = \"udp\""},
      {"path = \"/dev/ttyS1\"", "path = \"/dev/ttyS1\"\nkind = \"ethernet\"",
       "georefd.toml:3:8: receiver.kind: expected one of serial, fd, tcp, udp, not \"ethernet\""},
      {"path = \"/dev/ttyS1\"", "path = \"pos:3001\"\nkind = \"tcp\"\nsilence_timeout_ms = 50",
       "georefd.toml:4:22: receiver.silence_timeout_ms: expected 0 (off) or a number in [100, "
       "600000]"},
      {"path = \"/dev/ttyS1\"", "path = \"pos:3001\"\nkind = \"tcp\"\nsilence_timeout_ms = \"2s\"",
       "georefd.toml:4:22: receiver.silence_timeout_ms: expected a number in [0, 600000]"},
      {"path = \"/dev/ttyS1\"", "path = \"/dev/ttyS1\"\nsilence_timeout_ms = 2000",
       "georefd.toml:3:22: receiver.silence_timeout_ms: expected kind = \"tcp\" (the key applies "
       "to "
       "TCP receivers only)"},
      {"path = \"/dev/ttyS1\"", "path = \"pos:3001\"\nkind = \"tcp\"\nudp_receive_buffer_bytes = 1",
       "georefd.toml:4:28: receiver.udp_receive_buffer_bytes: expected kind = \"udp\""},
      {"path = \"/dev/ttyS1\"", "path = \":5600\"\nkind = \"udp\"\nudp_receive_buffer_bytes = -1",
       "georefd.toml:4:28: receiver.udp_receive_buffer_bytes: expected an integer in [0, "
       "67108864], "
       "not -1"},
  };
  for (const BadCase& c : cases) {
    const ConfigResult r = parse_daemon_config(edited(c.from, c.to), "georefd.toml");
    EXPECT_FALSE(r.config) << c.to;
    EXPECT_NE(r.error.find(c.expected_error), std::string::npos)
        << "edit '" << c.to << "' gave: " << r.error;
    EXPECT_EQ(r.error.find('\n'), std::string::npos) << "one line: " << r.error;
  }
}

TEST(DaemonConfig, MissingSectionsAndFiles) {
  EXPECT_NE(parse_daemon_config("[camera]\nsource = \"marks\"\n", "a.toml")
                .error.find("a.toml: [receiver]: missing"),
            std::string::npos);
  const ConfigResult missing = load_daemon_config("/nonexistent/georefd.toml");
  EXPECT_EQ(missing.error, "/nonexistent/georefd.toml: cannot open for reading");
}

TEST(DaemonConfig, CalibrationFileIsReadAndItsErrorsNameIt) {
  const std::string dir = ::testing::TempDir();
  const std::string cal = dir + "/calibration_ok.json";
  {
    std::ofstream f(cal);
    f << R"({"format": "georef-calibration", "version": 1, "method": "two-step",
             "boresight_opk_deg": [180.5, -0.25, 179.75], "lever_arm_m": [0.1, -0.2, 0.3]})";
  }
  std::string text = kGood;
  text.replace(text.find("boresight_opk_deg"),
               text.find("[frame]") - text.find("boresight_opk_deg"), "file = \"" + cal + "\"\n\n");
  const ConfigResult r = parse_daemon_config(text, "g.toml");
  ASSERT_TRUE(r.config) << r.error;
  EXPECT_NEAR(r.config->pipeline.georeferencer.mount.boresight.phi_rad, core::deg_to_rad(-0.25),
              1e-15);
  EXPECT_NEAR(r.config->pipeline.georeferencer.mount.lever_b.y(), -0.2, 1e-15);
  EXPECT_NE(r.config->calibration_text.find("two-step"), std::string::npos);

  const std::string bad = dir + "/calibration_bad.json";
  {
    std::ofstream f(bad);
    f << R"({"boresight_opk_deg": [180.5, -0.25], "lever_arm_m": [0.1, -0.2, 0.3]})";
  }
  std::string bad_text = text;
  bad_text.replace(bad_text.find(cal), cal.size(), bad);
  const ConfigResult rb = parse_daemon_config(bad_text, "g.toml");
  ASSERT_FALSE(rb.config);
  EXPECT_NE(rb.error.find("g.toml:21:8: calibration.file: " + bad +
                          ": 'boresight_opk_deg': expected an array of 3"),
            std::string::npos)
      << rb.error;
}

TEST(DaemonConfig, ShippedExampleIsValid) {
  // As on the aircraft, with the calibration file the host wrote (here: supplied as text).
  std::ifstream in(std::string(GEOREF_SOURCE_DIR) + "/firmware/systemd/georefd.toml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(text.empty());
  auto loader = [](const std::string& path, void*) {
    CalibrationText t;
    t.ok = path == "/etc/georef/calibration.json";
    t.text = R"({"boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0, 0, 0]})";
    return t;
  };
  const ConfigResult r = parse_daemon_config(text, "georefd.toml", loader);
  ASSERT_TRUE(r.config) << r.error;
  EXPECT_EQ(r.config->calibration_path, "/etc/georef/calibration.json");
}

}  // namespace
}  // namespace georef::firmware
