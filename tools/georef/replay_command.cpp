#include "georef/replay_command.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/capture_file.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/calibration_file.hpp"
#include "georef/firmware/daemon_config.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/firmware/eo_jsonl.hpp"
#include "georef/firmware/pipeline.hpp"
#include "georef/firmware/recording_replay.hpp"
#include "georef/host/project/csv_table.hpp"
#include "georef/recorded_setup.hpp"

namespace georef::tools {
namespace {

using host::project::CsvTable;

struct ReplayOptions {
  std::string capture;
  std::string protocol = "auto";
  std::string calibration;
  std::string events;
  std::string out = "eo.csv";
  std::vector<double> origin;  // lat, lon (deg)
  double camera_delay_ms = 0.0;
  double exposure_ms = 0.0;
  bool grid = false;
  bool marks_only = false;
  int port = 0;
  double max_gap_ms = 50.0;
  double max_extrapolation_ms = 10.0;
};

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Writes rows as they come; the file is renamed into place at the end (never a half EO log under
// the final name).
struct CsvSink : core::EoSink {
  std::FILE* file = nullptr;
  bool json_lines = false;  // the recorded daemon wrote JSON lines: so does its replay
  std::uint64_t records = 0, posed = 0, flagged = 0;
  void on_eo(const core::EoRecord& r) override {
    char row[4096];
    const std::size_t n = json_lines ? firmware::format_eo_json_line(r, row, sizeof row)
                                     : firmware::format_eo_csv_row(r, row, sizeof row);
    std::fwrite(row, 1, n, file);
    std::fputc('\n', file);
    ++records;
    posed += r.has_pose() ? 1 : 0;
    flagged += r.flags != 0 ? 1 : 0;
  }
};

void read_calibration(const std::string& path, core::CameraMount& mount) {
  const firmware::CalibrationResult cal = firmware::read_calibration_file(path);
  if (!cal.mount) throw Failure(cal.error);
  mount = *cal.mount;
}

std::vector<core::GpsTime> read_events(const std::string& path) {
  const CsvTable t = CsvTable::read(path);
  const std::size_t week = t.column("gps_week"), tow = t.column("time_s");
  std::vector<core::GpsTime> out;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const auto time = core::gps_time_from_week_seconds(
        static_cast<std::int32_t>(t.integer(r, week)), t.number(r, tow));
    if (!time) throw Failure(t.where(r) + ": GPS week/time out of range");
    if (!out.empty() && *time < out.back())
      throw Failure(t.where(r) + ": events not in time order");
    out.push_back(*time);
  }
  return out;
}

int finish_replay(const ReplayOptions& o, CsvSink& sink, const std::filesystem::path& tmp,
                  const std::filesystem::path& out, const firmware::Pipeline& pipeline) {
  const bool write_ok = std::fflush(sink.file) == 0 && std::ferror(sink.file) == 0;
  std::fclose(sink.file);
  if (!write_ok) {
    std::filesystem::remove(tmp);
    throw Failure(tmp.string() + ": write failed");
  }
  std::filesystem::rename(tmp, out);
  const auto& c = pipeline.counters();
  std::fprintf(
      stderr,
      "replayed %s: %llu bytes, %llu navigation samples (%llu rejected), %llu marks\n"
      "  -> %llu EO records, %llu with pose, %llu flagged -> %s\n",
      o.capture.c_str(), static_cast<unsigned long long>(c.bytes),
      static_cast<unsigned long long>(c.nav_samples),
      static_cast<unsigned long long>(c.nav_rejected), static_cast<unsigned long long>(c.marks),
      static_cast<unsigned long long>(sink.records), static_cast<unsigned long long>(sink.posed),
      static_cast<unsigned long long>(sink.flagged), out.string().c_str());
  return sink.records == 0 ? 3 : 0;
}

int run_replay(const ReplayOptions& o) {
  firmware::PipelineConfig config;
  const bool recording = is_recording(o.capture);
  // Without --origin a recording is replayed with the configuration it recorded, if it has one.
  std::optional<firmware::DaemonConfig> recorded;
  if (recording && o.origin.empty()) recorded = recorded_daemon_config(o.capture);
  const bool use_recorded = recorded.has_value();
  if (!use_recorded && o.origin.empty()) {
    throw Failure("--origin LAT,LON is needed (" +
                  std::string(recording ? "the recording holds no georefd configuration"
                                        : "a capture holds no configuration") +
                  ")");
  }
  if (!core::decode::parse_protocol_selection(o.protocol, config.protocol)) {
    throw Failure("--protocol '" + o.protocol + "': expected one of " +
                  core::decode::protocol_selection_names());
  }
  if (!use_recorded) {
    if (o.origin.size() != 2) throw Failure("--origin: expected LAT,LON in degrees");
    config.georeferencer.origin_lat_rad = core::deg_to_rad(o.origin[0]);
    config.georeferencer.origin_lon_rad = core::deg_to_rad(o.origin[1]);
  }
  config.georeferencer.camera_delay_ns = std::llround(o.camera_delay_ms * 1e6);
  config.georeferencer.exposure_ns = std::llround(o.exposure_ms * 1e6);
  config.georeferencer.grid_enabled = o.grid;
  config.georeferencer.interpolation.max_gap_ns = std::llround(o.max_gap_ms * 1e6);
  config.georeferencer.interpolation.max_extrapolation_ns =
      std::llround(o.max_extrapolation_ms * 1e6);
  if (!o.calibration.empty()) read_calibration(o.calibration, config.georeferencer.mount);
  const std::vector<core::GpsTime> events =
      o.events.empty() ? std::vector<core::GpsTime>{} : read_events(o.events);
  config.events_from_marks = recording ? o.marks_only : events.empty();
  firmware::RecordedLines lines;
  if (use_recorded) {
    config = recorded->pipeline;
    lines.timer_period_ns = recorded->timer_period_ns;
  }
  const bool json_lines = use_recorded && recorded->eo_format == firmware::EoFormat::kJsonLines;

  Capture capture;
  if (!recording) {
    capture = read_capture(o.capture, static_cast<std::uint16_t>(o.port));
    // A plain file has no arrival times; a pcap's are the packets' capture times.
    config.arrival_times_known = capture.kind != Capture::Kind::kRaw;
  }

  const std::filesystem::path out = o.out;
  const std::filesystem::path tmp = out.string() + ".tmp";
  CsvSink sink;
  sink.file = std::fopen(tmp.c_str(), "wb");
  if (sink.file == nullptr) throw Failure(tmp.string() + ": cannot open for writing");
  sink.json_lines = json_lines;
  if (!json_lines) std::fprintf(sink.file, "%s\n", firmware::eo_csv_header());

  auto pipeline = std::make_unique<firmware::Pipeline>();
  if (const core::ConfigCheck c = pipeline->configure(config, sink); !c.ok()) {
    std::fclose(sink.file);
    std::filesystem::remove(tmp);
    throw Failure(std::string(c.field) + ": expected " + c.expected);
  }
  if (recording) {
    // A georefd recording: bytes and edges with their host times, camera line 0 and PPS line 1.
    firmware::rec::RecordingReader reader;
    std::string error;
    if (!reader.open(o.capture, &error)) {
      std::fclose(sink.file);
      std::filesystem::remove(tmp);
      throw Failure(o.capture + ": " + error);
    }
    firmware::replay_recording(reader, *pipeline, lines);
    return finish_replay(o, sink, tmp, out, *pipeline);
  }
  std::size_t next_event = 0;
  // A capture has no host times: events from the CSV (GPS time) go in as receiver marks once the
  // navigation has reached them, so that the queue never holds more than a few.
  auto push_due_events = [&](bool all) {
    const auto& history = pipeline->georeferencer().history();
    while (next_event < events.size() &&
           (all || (!history.empty() && events[next_event] <= history.newest_time()))) {
      pipeline->on_event_gps(events[next_event]);
      ++next_event;
    }
  };
  for (const CaptureChunk& chunk : capture.chunks) {
    for (std::size_t at = 0; at < chunk.bytes.size(); at += 4096) {
      const std::size_t n = std::min<std::size_t>(4096, chunk.bytes.size() - at);
      pipeline->on_bytes(chunk.t_capture_ns, chunk.bytes.data() + at, n);
      push_due_events(false);
    }
  }
  push_due_events(true);
  pipeline->finish();
  return finish_replay(o, sink, tmp, out, *pipeline);
}

}  // namespace

void add_replay_command(CLI::App& app) {
  auto options = std::make_shared<ReplayOptions>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "Run a georefd recording (.grec: bytes, camera and PPS edges with host times) or a receiver "
      "capture (raw bytes or pcap/pcapng) through the on-board pipeline and write "
      "the EO log. Events: the stream's event marks, or --events CSV (gps_week,time_s of each "
      "pulse). Exit 3 if no EO record was produced.");
  cmd->add_option("capture", options->capture, "capture file")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--origin", options->origin,
                  "local frame origin LAT,LON (deg); a georefd recording without it is replayed "
                  "with the configuration and calibration it recorded")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--calibration", options->calibration,
                  "calibration.json (boresight_opk_deg, lever_arm_m); default: (180,0,180), 0")
      ->check(CLI::ExistingFile);
  cmd->add_option("--events", options->events, "CSV of event times (gps_week, time_s)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--protocol,-p", options->protocol,
                  std::string("protocol: ") + core::decode::protocol_selection_names())
      ->capture_default_str();
  cmd->add_option("--camera-delay-ms", options->camera_delay_ms, "pulse to exposure start, ms");
  cmd->add_option("--exposure-ms", options->exposure_ms, "exposure time, ms");
  cmd->add_option("--max-gap-ms", options->max_gap_ms,
                  "longest navigation interval interpolated (a 1 Hz log needs > 1000)")
      ->capture_default_str();
  cmd->add_option("--max-extrapolation-ms", options->max_extrapolation_ms,
                  "furthest extrapolation beyond the navigation")
      ->capture_default_str();
  cmd->add_flag("--marks", options->marks_only,
                "recordings: events from the receiver's marks instead of the camera edges");
  cmd->add_flag("--utm", options->grid, "also write UTM grid coordinates and attitude");
  cmd->add_option("--port", options->port, "pcap/pcapng: only this UDP/TCP port");
  cmd->add_option("--out,-o", options->out, "EO log to write (CSV, written atomically)")
      ->capture_default_str();
  cmd->callback([options]() {
    int code = 0;
    try {
      code = run_replay(*options);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "georef replay: %s\n", e.what());
      code = 1;
    }
    throw CLI::RuntimeError(code);
  });
}

}  // namespace georef::tools
