// georefd's configuration: one TOML file (docs/georefd.md documents every key). Read and
// validated once at start; a wrong key, type or value is rejected with "file:line:column: key:
// expected ...". After that the daemon only reads these plain values.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "georef/core/decode/decoder_set.hpp"
#include "georef/firmware/pipeline.hpp"
#include "georef/hal/gpio_edge.hpp"
#include "georef/hal/serial_settings.hpp"

namespace georef::firmware {

/// How the receiver's port is opened.
enum class PortKind : std::uint8_t {
  kSerial,  ///< a UART or USB serial adapter, through libserialport
  kFd,      ///< a pty, FIFO or file (tests, socat, stream players): plain reads, reopened by path
  kTcp,     ///< a TCP client connection to "host:port" (NovAtel ICOM, Applanix real-time port)
  kUdp,     ///< a UDP listener on "[bind_address]:port" (Applanix display port broadcast)
};

/// Where an edge input comes from.
enum class EdgeInputKind : std::uint8_t {
  kNone,
  kMarks,      ///< camera events: the receiver's event marks in the stream (no host edge)
  kGpio,       ///< a GPIO line through libgpiod (kernel-stamped, CLOCK_MONOTONIC)
  kKernelPps,  ///< PPS: /dev/ppsN (RFC 2783)
  kEdgeFifo,   ///< replay twin: "edge <line> <rise|fall> <t_mono_ns>" lines from a FIFO
};

struct EdgeInputConfig {
  EdgeInputKind kind = EdgeInputKind::kNone;
  hal::GpioLineConfig gpio;    ///< kGpio
  std::string device;          ///< kKernelPps: /dev/ppsN
  std::string fifo_path;       ///< kEdgeFifo
  unsigned int fifo_line = 0;  ///< kEdgeFifo: the line number to take from the FIFO
};

enum class EoFormat : std::uint8_t { kCsv, kJsonLines };

/// How [images] pairs files with exposures (docs/tagging.md, "Pairing").
enum class ImagesMatch : std::uint8_t { kAuto, kSequence, kTime };

/// [images]: tagging in flight (docs/tagging.md, "In flight"). Read here, used by the image
/// tagger (image_tagger.hpp); the folder and the CRS are checked when the daemon starts (a replay
/// on the ground parses the same configuration and tags nothing).
struct ImagesConfig {
  bool enabled = false;
  std::string directory;   ///< watched for new image files (inotify)
  bool recursive = false;  ///< also the folders below it, and those created later
  ImagesMatch match = ImagesMatch::kAuto;
  double tolerance_s = 0.0;  ///< time pairing's largest residual (s); 0: automatic
  bool embed = false;        ///< into the image (atomically) instead of an XMP sidecar
  std::string altitude_crs;  ///< EXIF altitude's vertical reference (empty: ellipsoidal)
  std::string geoid_grid;    ///< or a geoid grid file
  /// File name extensions taken as images (lower case, without the dot).
  std::vector<std::string> extensions = {"jpg", "jpeg", "tif", "tiff", "dng", "png"};
  std::size_t queue = 1024;  ///< EO records waiting for the tagger (fixed at start)
  std::size_t window = 300;  ///< exposures re-paired at each arrival
  std::string report;        ///< a CSV of every file and exposure, written at stop (optional)
};

/// The default of [receiver] read_batch_ms (docs/performance.md, "georefd": what it saves; 200 ms
/// rather than 100 since a drain reads on past a full tty line buffer).
inline constexpr std::int64_t kDefaultReadBatchNs = 200'000'000;
/// The default of [receiver] silence_timeout_ms (kind = "tcp"): 2 s, ten 5 Hz epochs.
inline constexpr std::int64_t kDefaultSilenceTimeoutNs = 2'000'000'000;

struct DaemonConfig {
  std::string source_path;       ///< the configuration file (for messages and the recording)
  std::string source_text;       ///< its content (recorded at start, so that replay uses the same)
  std::string calibration_text;  ///< the calibration file's content (recorded too), if any

  // [receiver]
  /// A device or file path; "host:port" for kTcp, "[bind_address]:port" for kUdp.
  std::string port_path;
  PortKind port_kind = PortKind::kSerial;
  hal::SerialSettings serial;
  /// read_batch_ms: while no camera edge waits for the navigation that brackets it, the port is
  /// not polled at every byte but drained every this often; an edge drains it at once and the
  /// reads stay prompt until its EO is written (docs/georefd.md). 0: always prompt. Always 0
  /// with camera.source = "marks" (the events are in the stream itself).
  std::int64_t read_batch_ns = kDefaultReadBatchNs;
  /// kind = "tcp": silence_timeout_ms. No byte on an open connection for this long drops it and
  /// reconnects (also the connect timeout). ns, [100 ms, 600 s]; 0: no check (keepalive only).
  std::int64_t silence_timeout_ns = kDefaultSilenceTimeoutNs;
  /// kind = "udp": udp_receive_buffer_bytes, the SO_RCVBUF asked for. Bytes, [0, 64 MiB]; 0: the
  /// kernel's default (net.core.rmem_default).
  int udp_receive_buffer_bytes = 0;

  // [camera], [pps], [navigation], [frame], [calibration]: everything the pipeline needs.
  PipelineConfig pipeline;
  EdgeInputConfig camera;
  EdgeInputConfig pps;
  std::string calibration_path;  ///< empty: the mount given inline (or the default)

  // [output]
  std::string eo_log_path;  ///< strftime patterns (UTC) expanded at start
  EoFormat eo_format = EoFormat::kCsv;
  std::string feed_socket_path;  ///< empty: no live feed
  unsigned int feed_socket_mode = 0660;
  double status_interval_s = 60.0;  ///< 0: only on SIGUSR1

  // [images]
  ImagesConfig images;

  // [recorder]
  bool recorder_enabled = true;
  std::string recording_dir;
  std::string recording_prefix = "flight";
  std::int64_t recorder_flush_interval_ns = 1'000'000'000;
  bool recorder_fsync = true;

  // [realtime]
  bool lock_memory = false;
  int sched_fifo_priority = 0;  ///< 0: off, else 1..99

  // [daemon]
  std::int64_t timer_period_ns = 10'000'000;  ///< the event loop's timer (what replay re-creates)
};

struct ConfigResult {
  std::optional<DaemonConfig> config;
  std::string error;  ///< one line: "file:line:column: key: expected ..."
};

/// Reads the calibration file a configuration names: its text, or an error.
struct CalibrationText {
  bool ok = false;
  std::string text;   ///< the file's content
  std::string error;  ///< one line
};
using CalibrationLoader = CalibrationText (*)(const std::string& path, void* context);

/// Parses and validates `path`. The calibration file it names is read too (its errors carry its
/// own path). Never throws.
ConfigResult load_daemon_config(const std::string& path);
/// The same from text; `name` stands for the file name in messages. `loader` (with `context`)
/// supplies the calibration file: by default it is read from disk; a replay supplies the text
/// recorded beside the configuration instead.
ConfigResult parse_daemon_config(const std::string& text, const std::string& name,
                                 CalibrationLoader loader = nullptr, void* context = nullptr);

}  // namespace georef::firmware
