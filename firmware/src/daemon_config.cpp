// Reading georefd.toml. Each section is walked with the list of keys it may hold, so that a typo
// ("buad") is an error at its own line instead of a silently ignored key.
#include "georef/firmware/daemon_config.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string_view>

#include <toml++/toml.h>

#include "georef/firmware/calibration_file.hpp"
#include "georef/hal/tcp_stream.hpp"

namespace georef::firmware {
namespace {

struct Failure {
  std::string text;
};

class Reader {
 public:
  Reader(const toml::table& root, std::string file) : root_(root), file_(std::move(file)) {}

  [[nodiscard]] std::string where(const toml::source_region& src) const {
    return file_ + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column);
  }
  [[nodiscard]] std::string where(const toml::node& node) const { return where(node.source()); }

  [[noreturn]] void fail(const toml::node& node, const std::string& key,
                         const std::string& expected) const {
    throw Failure{where(node) + ": " + key + ": expected " + expected};
  }

  [[noreturn]] void fail_missing(const std::string& section, const std::string& key,
                                 const std::string& expected) const {
    throw Failure{file_ + ": [" + section + "] " + key + ": missing; expected " + expected};
  }

  /// Top-level sections: only these may appear, each a table.
  void check_sections(std::initializer_list<std::string_view> allowed) const {
    for (auto&& [key, node] : root_) {
      bool known = false;
      for (auto a : allowed) known = known || key.str() == a;
      if (!known) {
        throw Failure{where(key.source()) + ": [" + std::string(key.str()) +
                      "]: unknown section; expected one of " + join(allowed)};
      }
      if (!node.is_table()) {
        throw Failure{where(node) + ": " + std::string(key.str()) + ": expected a [section]"};
      }
    }
  }

  /// The section's table or nullptr; its keys must be in `allowed`.
  const toml::table* section(std::string_view name,
                             std::initializer_list<std::string_view> allowed) const {
    const toml::node* node = root_.get(name);
    if (node == nullptr) return nullptr;
    const toml::table* table = node->as_table();
    for (auto&& [key, value] : *table) {
      bool known = false;
      for (auto a : allowed) known = known || key.str() == a;
      if (!known) {
        throw Failure{where(key.source()) + ": " + std::string(name) + "." +
                      std::string(key.str()) + ": unknown key; expected one of " + join(allowed)};
      }
    }
    return table;
  }

  static std::string join(std::initializer_list<std::string_view> items) {
    std::string out;
    for (auto i : items) {
      if (!out.empty()) out += ", ";
      out += i;
    }
    return out;
  }

  // Typed getters: absent -> fallback; present with the wrong type or range -> failure.
  std::string text(const toml::table* t, std::string_view section, std::string_view key,
                   const std::string& fallback) const {
    const toml::node* n = t == nullptr ? nullptr : t->get(key);
    if (n == nullptr) return fallback;
    if (!n->is_string()) fail(*n, dotted(section, key), "a string");
    return n->as_string()->get();
  }

  std::string required_text(const toml::table* t, std::string_view section, std::string_view key,
                            const std::string& expected) const {
    const toml::node* n = t == nullptr ? nullptr : t->get(key);
    if (n == nullptr) fail_missing(std::string(section), std::string(key), expected);
    if (!n->is_string() || n->as_string()->get().empty()) {
      fail(*n, dotted(section, key), expected);
    }
    return n->as_string()->get();
  }

  bool flag(const toml::table* t, std::string_view section, std::string_view key,
            bool fallback) const {
    const toml::node* n = t == nullptr ? nullptr : t->get(key);
    if (n == nullptr) return fallback;
    if (!n->is_boolean()) fail(*n, dotted(section, key), "true or false");
    return n->as_boolean()->get();
  }

  std::int64_t integer(const toml::table* t, std::string_view section, std::string_view key,
                       std::int64_t fallback, std::int64_t lo, std::int64_t hi) const {
    const toml::node* n = t == nullptr ? nullptr : t->get(key);
    if (n == nullptr) return fallback;
    const std::string range =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!n->is_integer()) fail(*n, dotted(section, key), range);
    const std::int64_t v = n->as_integer()->get();
    if (v < lo || v > hi) fail(*n, dotted(section, key), range + ", not " + std::to_string(v));
    return v;
  }

  double number(const toml::table* t, std::string_view section, std::string_view key,
                double fallback, double lo, double hi) const {
    const toml::node* n = t == nullptr ? nullptr : t->get(key);
    if (n == nullptr) return fallback;
    std::ostringstream range;
    range << "a number in [" << lo << ", " << hi << "]";
    double v = 0.0;
    if (n->is_integer()) {
      v = static_cast<double>(n->as_integer()->get());
    } else if (n->is_floating_point()) {
      v = n->as_floating_point()->get();
    } else {
      fail(*n, dotted(section, key), range.str());
    }
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream got;
      got << range.str() << ", not " << v;
      fail(*n, dotted(section, key), got.str());
    }
    return v;
  }

  double required_number(const toml::table* t, std::string_view section, std::string_view key,
                         double lo, double hi) const {
    const toml::node* n = t == nullptr ? nullptr : t->get(key);
    if (n == nullptr) {
      std::ostringstream range;
      range << "a number in [" << lo << ", " << hi << "]";
      fail_missing(std::string(section), std::string(key), range.str());
    }
    return number(t, section, key, 0.0, lo, hi);
  }

  /// One of `names`; returns its index.
  std::size_t choice(const toml::table* t, std::string_view section, std::string_view key,
                     std::initializer_list<std::string_view> names, std::size_t fallback) const {
    const toml::node* n = t == nullptr ? nullptr : t->get(key);
    if (n == nullptr) return fallback;
    const std::string expected = "one of " + join(names);
    if (!n->is_string()) fail(*n, dotted(section, key), expected);
    const std::string& v = n->as_string()->get();
    std::size_t i = 0;
    for (auto name : names) {
      if (v == name) return i;
      ++i;
    }
    fail(*n, dotted(section, key), expected + ", not \"" + v + "\"");
  }

  bool has(const toml::table* t, std::string_view key) const {
    return t != nullptr && t->get(key) != nullptr;
  }
  const toml::node& node(const toml::table* t, std::string_view key) const { return *t->get(key); }

  std::array<double, 3> triple(const toml::table* t, std::string_view section,
                               std::string_view key) const {
    const toml::node* n = t->get(key);
    const toml::array* a = n->as_array();
    std::array<double, 3> out{};
    if (a == nullptr || a->size() != 3) fail(*n, dotted(section, key), "an array of 3 numbers");
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      if (e.is_integer()) {
        out[i] = static_cast<double>(e.as_integer()->get());
      } else if (e.is_floating_point() && std::isfinite(e.as_floating_point()->get())) {
        out[i] = e.as_floating_point()->get();
      } else {
        fail(e, dotted(section, key), "an array of 3 finite numbers");
      }
    }
    return out;
  }

  static std::string dotted(std::string_view section, std::string_view key) {
    return std::string(section) + "." + std::string(key);
  }

 private:
  const toml::table& root_;
  std::string file_;
};

std::int64_t ms_to_ns(double ms) {
  return std::llround(ms * 1e6);
}

// The path, and the keys of the network kinds, which are errors with any other kind (a key
// that would be ignored is never silently accepted).
void read_receiver_path(const Reader& r, const toml::table* t, DaemonConfig& c) {
  const bool tcp = c.port_kind == PortKind::kTcp;
  const bool udp = c.port_kind == PortKind::kUdp;
  const char* expected = tcp   ? "\"host:port\" (e.g. \"192.168.2.3:3001\" or \"[fe80::1]:3001\")"
                         : udp ? "\"[bind_address]:port\" (e.g. \":5600\" for every interface)"
                               : "the receiver's device (e.g. \"/dev/ttyUSB0\") or a pty/FIFO path";
  c.port_path = r.required_text(t, "receiver", "path", expected);
  if (tcp || udp) {
    hal::HostPort where;
    std::string why;
    if (!hal::split_host_port(c.port_path, udp, where, why)) {
      r.fail(r.node(t, "path"), "receiver.path",
             why + " for kind = \"" + (tcp ? "tcp" : "udp") + "\", not \"" + c.port_path + "\"");
    }
  }
  if (r.has(t, "silence_timeout_ms") && !tcp) {
    r.fail(r.node(t, "silence_timeout_ms"), "receiver.silence_timeout_ms",
           "kind = \"tcp\" (the key applies to TCP receivers only)");
  }
  if (r.has(t, "udp_receive_buffer_bytes") && !udp) {
    r.fail(r.node(t, "udp_receive_buffer_bytes"), "receiver.udp_receive_buffer_bytes",
           "kind = \"udp\" (the key applies to UDP receivers only)");
  }
  const double silence_ms =
      r.number(t, "receiver", "silence_timeout_ms",
               static_cast<double>(kDefaultSilenceTimeoutNs) / 1e6, 0.0, 600000.0);
  if (silence_ms > 0.0 && silence_ms < 100.0) {
    r.fail(r.node(t, "silence_timeout_ms"), "receiver.silence_timeout_ms",
           "0 (off) or a number in [100, 600000]");
  }
  c.silence_timeout_ns = ms_to_ns(silence_ms);
  c.udp_receive_buffer_bytes = static_cast<int>(
      r.integer(t, "receiver", "udp_receive_buffer_bytes", 0, 0, 64 * 1024 * 1024));
}

const toml::table* read_receiver(const Reader& r, DaemonConfig& c) {
  const toml::table* t =
      r.section("receiver", {"path", "kind", "protocol", "baud", "data_bits", "parity", "stop_bits",
                             "flow_control", "read_batch_ms", "silence_timeout_ms",
                             "udp_receive_buffer_bytes"});
  if (t == nullptr) throw Failure{c.source_path + ": [receiver]: missing; expected the section"};
  c.port_kind =
      static_cast<PortKind>(r.choice(t, "receiver", "kind", {"serial", "fd", "tcp", "udp"}, 0));
  read_receiver_path(r, t, c);
  const std::string protocol = r.text(t, "receiver", "protocol", "auto");
  if (!core::decode::parse_protocol_selection(protocol, c.pipeline.protocol)) {
    r.fail(r.node(t, "protocol"), "receiver.protocol",
           std::string("one of ") + core::decode::protocol_selection_names() + ", not \"" +
               protocol + "\"");
  }
  c.serial.baud = static_cast<int>(r.integer(t, "receiver", "baud", 115200, 50, 4'000'000));
  c.serial.data_bits = static_cast<int>(r.integer(t, "receiver", "data_bits", 8, 5, 8));
  c.serial.parity = static_cast<hal::Parity>(
      r.choice(t, "receiver", "parity", {"none", "odd", "even", "mark", "space"}, 0));
  c.serial.stop_bits = static_cast<int>(r.integer(t, "receiver", "stop_bits", 1, 1, 2));
  c.serial.flow = static_cast<hal::FlowControl>(
      r.choice(t, "receiver", "flow_control", {"none", "xonxoff", "rtscts", "dtrdsr"}, 0));
  c.read_batch_ns = ms_to_ns(r.number(t, "receiver", "read_batch_ms",
                                      static_cast<double>(kDefaultReadBatchNs) / 1e6, 0.0, 200.0));
  // What a batch holds must fit the kernel's buffer of the port (64 KiB of tty flip buffers
  // behind the line discipline's 4 KiB): at most half of it, at 10 bits per byte.
  const double batch_bytes = static_cast<double>(c.read_batch_ns) * 1e-9 * c.serial.baud / 10.0;
  if (batch_bytes > 32768.0 && !r.has(t, "read_batch_ms")) {
    c.read_batch_ns =
        static_cast<std::int64_t>(32768.0 * 10.0 * 1e9 / c.serial.baud);  // the default
  } else if (batch_bytes > 32768.0) {
    r.fail(r.node(t, "read_batch_ms"), "receiver.read_batch_ms",
           "at most " + std::to_string(static_cast<int>(32768.0 * 10.0 * 1e3 / c.serial.baud)) +
               " ms at baud " + std::to_string(c.serial.baud) +
               " (a batch must fit in 32 KiB, half the kernel's buffer of the port)");
  }
  return t;
}

// Batched reads need a host edge to say when to read promptly. With receiver marks the event is
// only known once its bytes are read, and the bracketing solution often comes in the same batch:
// batching would delay the EO by up to the batch. So marks read promptly; asking otherwise is an
// error at the key (the default just does not apply).
void check_read_batch(const Reader& r, const toml::table* receiver, DaemonConfig& c) {
  if (c.camera.kind != EdgeInputKind::kMarks) return;
  if (r.has(receiver, "read_batch_ms") && c.read_batch_ns > 0) {
    r.fail(r.node(receiver, "read_batch_ms"), "receiver.read_batch_ms",
           "0 with camera.source = \"marks\" (the events are in the stream: their EO would wait "
           "for the batch)");
  }
  c.read_batch_ns = 0;
}

void read_gpio_line(const Reader& r, const toml::table* t, std::string_view section,
                    hal::GpioLineConfig& gpio) {
  gpio.chip = r.required_text(t, section, "chip", "a GPIO chip (\"gpiochip0\" or a /dev path)");
  if (!r.has(t, "line"))
    r.fail_missing(std::string(section), "line", "the line offset on the chip");
  gpio.offset = static_cast<unsigned int>(r.integer(t, section, "line", 0, 0, 1023));
  gpio.active_low = r.flag(t, section, "active_low", false);
  gpio.bias = static_cast<hal::Bias>(
      r.choice(t, section, "bias", {"as-is", "disable", "pull-up", "pull-down"}, 0));
  gpio.debounce_ns = ms_to_ns(r.number(t, section, "debounce_ms", 0.0, 0.0, 1000.0));
  gpio.consumer = "georefd";
}

void read_camera(const Reader& r, DaemonConfig& c) {
  const toml::table* t =
      r.section("camera", {"source", "chip", "line", "edge", "active_low", "bias", "debounce_ms",
                           "fifo", "fifo_line", "delay_ms", "exposure_ms"});
  if (t == nullptr) throw Failure{c.source_path + ": [camera]: missing; expected the section"};
  if (!r.has(t, "source")) {
    r.fail_missing("camera", "source", "one of marks, gpio, edge-fifo");
  }
  const std::size_t source = r.choice(t, "camera", "source", {"marks", "gpio", "edge-fifo"}, 0);
  c.camera.kind = source == 0   ? EdgeInputKind::kMarks
                  : source == 1 ? EdgeInputKind::kGpio
                                : EdgeInputKind::kEdgeFifo;
  c.pipeline.events_from_marks = c.camera.kind == EdgeInputKind::kMarks;
  if (c.camera.kind == EdgeInputKind::kGpio) {
    read_gpio_line(r, t, "camera", c.camera.gpio);
    c.camera.gpio.edges = r.choice(t, "camera", "edge", {"rising", "falling"}, 0) == 0
                              ? hal::EdgeSelect::kRising
                              : hal::EdgeSelect::kFalling;
  }
  if (c.camera.kind == EdgeInputKind::kEdgeFifo) {
    c.camera.fifo_path = r.required_text(t, "camera", "fifo", "the path of the edge FIFO");
    c.camera.fifo_line = static_cast<unsigned int>(r.integer(t, "camera", "fifo_line", 0, 0, 1023));
  }
  c.pipeline.georeferencer.camera_delay_ns =
      ms_to_ns(r.number(t, "camera", "delay_ms", 0.0, -1000.0, 1000.0));
  c.pipeline.georeferencer.exposure_ns =
      ms_to_ns(r.number(t, "camera", "exposure_ms", 0.0, 0.0, 1000.0));
}

void read_pps(const Reader& r, DaemonConfig& c) {
  const toml::table* t = r.section(
      "pps", {"source", "chip", "line", "active_low", "bias", "device", "fifo", "fifo_line"});
  const std::size_t source =
      r.choice(t, "pps", "source", {"none", "gpio", "kernel", "edge-fifo"}, 0);
  c.pps.kind = source == 0   ? EdgeInputKind::kNone
               : source == 1 ? EdgeInputKind::kGpio
               : source == 2 ? EdgeInputKind::kKernelPps
                             : EdgeInputKind::kEdgeFifo;
  if (c.pps.kind == EdgeInputKind::kGpio) read_gpio_line(r, t, "pps", c.pps.gpio);
  if (c.pps.kind == EdgeInputKind::kKernelPps) {
    c.pps.device = r.required_text(t, "pps", "device", "the PPS device (e.g. \"/dev/pps0\")");
  }
  if (c.pps.kind == EdgeInputKind::kEdgeFifo) {
    c.pps.fifo_path = r.required_text(t, "pps", "fifo", "the path of the edge FIFO");
    c.pps.fifo_line = static_cast<unsigned int>(r.integer(t, "pps", "fifo_line", 1, 0, 1023));
  }
  if (c.camera.kind == EdgeInputKind::kGpio && c.pps.kind == EdgeInputKind::kNone) {
    // Legal (the clock model reports "none" and every EO is flagged), but worth saying: see
    // the status line. Nothing to do here.
  }
  if (c.camera.kind == EdgeInputKind::kEdgeFifo && c.pps.kind == EdgeInputKind::kEdgeFifo &&
      c.camera.fifo_path == c.pps.fifo_path && c.camera.fifo_line == c.pps.fifo_line) {
    r.fail(r.node(t, "fifo_line"), "pps.fifo_line",
           "a line other than camera.fifo_line on a shared FIFO");
  }
}

CalibrationText read_file_text(const std::string& path, void*) {
  CalibrationText out;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    out.error = path + ": cannot open for reading";
    return out;
  }
  std::ostringstream text;
  text << in.rdbuf();
  out.ok = true;
  out.text = text.str();
  return out;
}

void read_calibration(const Reader& r, DaemonConfig& c, CalibrationLoader loader, void* context) {
  const toml::table* t = r.section("calibration", {"file", "boresight_opk_deg", "lever_arm_m"});
  if (t == nullptr) return;  // the default mount (180, 0, 180) deg, 0 m
  if (r.has(t, "file")) {
    if (r.has(t, "boresight_opk_deg") || r.has(t, "lever_arm_m")) {
      r.fail(r.node(t, "file"), "calibration.file",
             "either a file or inline boresight_opk_deg/lever_arm_m, not both");
    }
    c.calibration_path = r.required_text(t, "calibration", "file", "a calibration.json path");
    const CalibrationText text = loader(c.calibration_path, context);
    if (!text.ok) throw Failure{r.where(r.node(t, "file")) + ": calibration.file: " + text.error};
    const CalibrationResult cal = parse_calibration(text.text, c.calibration_path);
    if (!cal.mount) throw Failure{r.where(r.node(t, "file")) + ": calibration.file: " + cal.error};
    c.calibration_text = text.text;
    c.pipeline.georeferencer.mount = *cal.mount;
    return;
  }
  core::CameraMount mount;
  if (r.has(t, "boresight_opk_deg")) {
    const auto opk = r.triple(t, "calibration", "boresight_opk_deg");
    mount.boresight = core::OmegaPhiKappa{core::deg_to_rad(opk[0]), core::deg_to_rad(opk[1]),
                                          core::deg_to_rad(opk[2])};
  }
  if (r.has(t, "lever_arm_m")) {
    const auto lever = r.triple(t, "calibration", "lever_arm_m");
    mount.lever_b = Eigen::Vector3d(lever[0], lever[1], lever[2]);
  }
  core::CameraMountModel check;
  if (const core::ConfigCheck k = check.configure(mount); !k.ok()) {
    throw Failure{c.source_path + ": [calibration]: " + k.field + ": expected " + k.expected};
  }
  c.pipeline.georeferencer.mount = mount;
}

void read_frame(const Reader& r, DaemonConfig& c) {
  const toml::table* t =
      r.section("frame", {"origin_lat_deg", "origin_lon_deg", "grid", "utm_zone", "utm_hemisphere",
                          "tm_central_meridian_deg", "tm_origin_lat_deg", "tm_scale_factor",
                          "tm_false_easting_m", "tm_false_northing_m"});
  if (t == nullptr) throw Failure{c.source_path + ": [frame]: missing; expected the section"};
  auto& g = c.pipeline.georeferencer;
  g.origin_lat_rad = core::deg_to_rad(r.required_number(t, "frame", "origin_lat_deg", -90, 90));
  g.origin_lon_rad = core::deg_to_rad(r.required_number(t, "frame", "origin_lon_deg", -180, 180));
  const std::size_t grid = r.choice(t, "frame", "grid", {"none", "utm", "tm"}, 0);
  g.grid_enabled = grid != 0;
  if (grid == 1) {
    g.grid.kind = core::MapGridConfig::Kind::kUtm;
    g.grid.utm_zone = static_cast<int>(r.integer(t, "frame", "utm_zone", 0, 0, 60));
    g.grid.utm_north = r.choice(t, "frame", "utm_hemisphere", {"north", "south"},
                                g.origin_lat_rad >= 0 ? 0 : 1) == 0;
  } else if (grid == 2) {
    g.grid.kind = core::MapGridConfig::Kind::kTransverseMercator;
    if (!r.has(t, "tm_central_meridian_deg")) {
      r.fail_missing("frame", "tm_central_meridian_deg", "a number in [-180, 180]");
    }
    g.grid.central_meridian_rad =
        core::deg_to_rad(r.number(t, "frame", "tm_central_meridian_deg", 0, -180, 180));
    g.grid.origin_lat_rad =
        core::deg_to_rad(r.number(t, "frame", "tm_origin_lat_deg", 0, -89.999, 89.999));
    g.grid.scale_factor = r.number(t, "frame", "tm_scale_factor", 1.0, 0.9, 1.1);
    g.grid.false_easting_m = r.number(t, "frame", "tm_false_easting_m", 0, -1e8, 1e8);
    g.grid.false_northing_m = r.number(t, "frame", "tm_false_northing_m", 0, -1e8, 1e8);
  }
}

void read_navigation(const Reader& r, DaemonConfig& c) {
  const toml::table* t =
      r.section("navigation", {"max_gap_ms", "max_extrapolation_ms", "max_wait_ms",
                               "max_latency_ms", "queue_full_policy", "min_good_status"});
  auto& g = c.pipeline.georeferencer;
  g.interpolation.max_gap_ns =
      ms_to_ns(r.number(t, "navigation", "max_gap_ms", 50.0, 0.001, 10000));
  g.interpolation.max_extrapolation_ns =
      ms_to_ns(r.number(t, "navigation", "max_extrapolation_ms", 10.0, 0.0, 10000));
  g.max_wait_ns = ms_to_ns(r.number(t, "navigation", "max_wait_ms", 2000.0, 0.0, 60000));
  c.pipeline.max_nav_latency_ns =
      ms_to_ns(r.number(t, "navigation", "max_latency_ms", 400.0, 0.001, 499.999));
  g.queue_full_policy =
      r.choice(t, "navigation", "queue_full_policy", {"resolve-oldest", "reject-newest"}, 0) == 0
          ? core::QueueFullPolicy::kResolveOldest
          : core::QueueFullPolicy::kRejectNewest;
  g.min_good_status = static_cast<core::NavStatus>(
      r.choice(t, "navigation", "min_good_status", {"invalid", "aligning", "degraded", "good"}, 3));
}

void read_plausibility(const Reader& r, DaemonConfig& c) {
  const toml::table* t =
      r.section("plausibility", {"enabled", "max_speed_mps", "max_accel_mps2", "max_rate_dps",
                                 "max_angular_accel_dps2", "position_margin_m",
                                 "velocity_margin_mps", "attitude_margin_deg"});
  core::PlausibilityLimits& p = c.pipeline.plausibility;
  const core::PlausibilityLimits d;
  p.enabled = r.flag(t, "plausibility", "enabled", d.enabled);
  p.max_speed_mps = r.number(t, "plausibility", "max_speed_mps", d.max_speed_mps, 1e-3, 3000);
  p.max_accel_mps2 = r.number(t, "plausibility", "max_accel_mps2", d.max_accel_mps2, 1e-3, 1000);
  p.max_rate_dps = r.number(t, "plausibility", "max_rate_dps", d.max_rate_dps, 1e-3, 3600);
  p.max_angular_accel_dps2 =
      r.number(t, "plausibility", "max_angular_accel_dps2", d.max_angular_accel_dps2, 1e-3, 1e5);
  p.position_margin_m =
      r.number(t, "plausibility", "position_margin_m", d.position_margin_m, 0.0, 1e5);
  p.velocity_margin_mps =
      r.number(t, "plausibility", "velocity_margin_mps", d.velocity_margin_mps, 0.0, 1000);
  p.attitude_margin_deg =
      r.number(t, "plausibility", "attitude_margin_deg", d.attitude_margin_deg, 0.0, 180);
}

void read_output(const Reader& r, DaemonConfig& c) {
  const toml::table* t = r.section(
      "output", {"eo_log", "format", "feed_socket", "feed_socket_mode", "status_interval_s"});
  if (t == nullptr) throw Failure{c.source_path + ": [output]: missing; expected the section"};
  c.eo_log_path =
      r.required_text(t, "output", "eo_log", "the EO log's path (strftime patterns allowed, UTC)");
  c.eo_format = r.choice(t, "output", "format", {"csv", "jsonl"}, 0) == 0 ? EoFormat::kCsv
                                                                          : EoFormat::kJsonLines;
  c.feed_socket_path = r.text(t, "output", "feed_socket", "");
  if (c.feed_socket_path.size() > 100) {
    r.fail(r.node(t, "feed_socket"), "output.feed_socket",
           "a path of at most 100 bytes (sun_path limit)");
  }
  const std::string mode = r.text(t, "output", "feed_socket_mode", "0660");
  char* end = nullptr;
  const unsigned long m = std::strtoul(mode.c_str(), &end, 8);
  if (mode.empty() || *end != '\0' || m > 0777) {
    r.fail(r.node(t, "feed_socket_mode"), "output.feed_socket_mode",
           "an octal file mode such as \"0660\", not \"" + mode + "\"");
  }
  c.feed_socket_mode = static_cast<unsigned int>(m);
  c.status_interval_s = r.number(t, "output", "status_interval_s", 60.0, 0.0, 86400.0);
}

void read_recorder(const Reader& r, DaemonConfig& c) {
  const toml::table* t =
      r.section("recorder", {"enabled", "directory", "prefix", "flush_interval_ms", "fsync"});
  c.recorder_enabled = r.flag(t, "recorder", "enabled", t != nullptr);
  if (!c.recorder_enabled) return;
  c.recording_dir =
      r.required_text(t, "recorder", "directory", "the directory where recordings are created");
  c.recording_prefix = r.text(t, "recorder", "prefix", "flight");
  if (c.recording_prefix.empty() || c.recording_prefix.find('/') != std::string::npos) {
    r.fail(r.node(t, "prefix"), "recorder.prefix", "a non-empty file-name prefix without '/'");
  }
  c.recorder_flush_interval_ns =
      ms_to_ns(r.number(t, "recorder", "flush_interval_ms", 1000.0, 10.0, 10000.0));
  c.recorder_fsync = r.flag(t, "recorder", "fsync", true);
}

void read_realtime(const Reader& r, DaemonConfig& c) {
  const toml::table* t = r.section("realtime", {"lock_memory", "sched_fifo_priority"});
  c.lock_memory = r.flag(t, "realtime", "lock_memory", false);
  c.sched_fifo_priority =
      static_cast<int>(r.integer(t, "realtime", "sched_fifo_priority", 0, 0, 99));
}

void read_images(const Reader& r, DaemonConfig& c) {
  const toml::table* t = r.section(
      "images", {"enabled", "directory", "recursive", "match", "tolerance_s", "embed",
                 "altitude_crs", "geoid_grid", "extensions", "queue", "window", "report"});
  ImagesConfig& im = c.images;
  im.enabled = r.flag(t, "images", "enabled", t != nullptr);
  if (!im.enabled) return;
  im.directory =
      r.required_text(t, "images", "directory", "the folder where the camera writes its images");
  im.recursive = r.flag(t, "images", "recursive", false);
  im.match =
      static_cast<ImagesMatch>(r.choice(t, "images", "match", {"auto", "sequence", "time"}, 0));
  im.tolerance_s = r.number(t, "images", "tolerance_s", 0.0, 0.0, 60.0);
  im.embed = r.flag(t, "images", "embed", false);
  im.altitude_crs = r.text(t, "images", "altitude_crs", "");
  im.geoid_grid = r.text(t, "images", "geoid_grid", "");
  if (const toml::node* n = t->get("extensions"); n != nullptr) {
    const toml::array* a = n->as_array();
    const char* expected = "an array of file name extensions such as [\"jpg\", \"tif\"]";
    if (a == nullptr || a->empty()) r.fail(*n, "images.extensions", expected);
    im.extensions.clear();
    for (const toml::node& e : *a) {
      if (!e.is_string() || e.as_string()->get().empty()) r.fail(e, "images.extensions", expected);
      std::string ext = e.as_string()->get();
      if (ext[0] == '.') ext.erase(0, 1);
      for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      if (ext.empty() || ext.find('/') != std::string::npos)
        r.fail(e, "images.extensions", expected);
      im.extensions.push_back(ext);
    }
  }
  im.queue = static_cast<std::size_t>(r.integer(t, "images", "queue", 1024, 16, 65536));
  im.window = static_cast<std::size_t>(r.integer(t, "images", "window", 300, 16, 100000));
  im.report = r.text(t, "images", "report", "");
}

void read_daemon(const Reader& r, DaemonConfig& c) {
  const toml::table* t = r.section("daemon", {"timer_period_ms"});
  c.timer_period_ns = r.integer(t, "daemon", "timer_period_ms", 10, 1, 1000) * 1'000'000;
}

}  // namespace

ConfigResult parse_daemon_config(const std::string& text, const std::string& name,
                                 CalibrationLoader loader, void* context) {
  ConfigResult result;
  if (loader == nullptr) loader = &read_file_text;
  try {
    toml::table root;
    try {
      root = toml::parse(text, name);
    } catch (const toml::parse_error& e) {
      const auto& src = e.source();
      result.error = name + ":" + std::to_string(src.begin.line) + ":" +
                     std::to_string(src.begin.column) + ": " + std::string(e.description());
      return result;
    }
    const Reader r(root, name);
    r.check_sections({"receiver", "camera", "pps", "calibration", "frame", "navigation",
                      "plausibility", "output", "recorder", "realtime", "daemon", "images"});
    DaemonConfig c;
    c.source_path = name;
    c.source_text = text;
    const toml::table* receiver = read_receiver(r, c);
    read_camera(r, c);
    check_read_batch(r, receiver, c);
    read_pps(r, c);
    read_calibration(r, c, loader, context);
    read_frame(r, c);
    read_navigation(r, c);
    read_plausibility(r, c);
    read_output(r, c);
    read_recorder(r, c);
    read_realtime(r, c);
    read_daemon(r, c);
    read_images(r, c);
    // What only the whole configuration can tell (ranges across keys): the pipeline's own check.
    // A trial configuration of the pipeline (its own checks, with core's field names).
    struct NullSink final : core::EoSink {
      void on_eo(const core::EoRecord&) override {}
    } null_sink;
    Pipeline trial;
    if (const core::ConfigCheck k = trial.configure(c.pipeline, null_sink); !k.ok()) {
      result.error = name + ": " + k.field + ": expected " + k.expected +
                     " (see [navigation], [camera] and [frame] in docs/georefd.md)";
      return result;
    }
    result.config = std::move(c);
  } catch (const Failure& f) {
    result.error = f.text;
  }
  return result;
}

ConfigResult load_daemon_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ConfigResult r;
    r.error = path + ": cannot open for reading";
    return r;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_daemon_config(text.str(), path);
}

}  // namespace georef::firmware
