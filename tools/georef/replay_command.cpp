#include "georef/replay_command.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/capture_file.hpp"
#include "georef/cli_errors.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/calibration_file.hpp"
#include "georef/firmware/daemon_config.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/firmware/eo_jsonl.hpp"
#include "georef/firmware/pipeline.hpp"
#include "georef/firmware/recording_replay.hpp"
#include "georef/host/project/atomic_write.hpp"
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

// A bad option (exit 2), as opposed to bad input (exit 1).
struct UsageError : Failure {
  using Failure::Failure;
};

// Rows into the atomic file as they come: the EO log appears under its name complete, and only
// when the replay succeeded (an earlier log there is kept otherwise).
struct CsvSink : core::EoSink {
  explicit CsvSink(host::project::AtomicFile& f) : file(f) {}
  host::project::AtomicFile& file;
  bool json_lines = false;  // the recorded daemon wrote JSON lines: so does its replay
  std::uint64_t records = 0, posed = 0, flagged = 0;
  void on_eo(const core::EoRecord& r) override {
    char row[4096];
    const std::size_t n = json_lines ? firmware::format_eo_json_line(r, row, sizeof row)
                                     : firmware::format_eo_csv_row(r, row, sizeof row);
    std::fwrite(row, 1, n, file.file());
    std::fputc('\n', file.file());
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

// A replay with no EO record has nothing to hand on: exit 3 with one line, and the file under
// --out (an earlier EO log) is left as it was. Otherwise the log is committed and summarised.
int finish_replay(const ReplayOptions& o, CsvSink& sink, const firmware::Pipeline& pipeline) {
  const auto& c = pipeline.counters();
  const auto n = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  if (sink.records == 0) {
    std::fprintf(stderr,
                 "georef replay: %s: no EO record (%llu bytes, %llu navigation samples, %llu "
                 "marks); %s not written\n",
                 o.capture.c_str(), n(c.bytes), n(c.nav_samples), n(c.marks), o.out.c_str());
    return 3;
  }
  sink.file.commit();
  std::fprintf(stderr,
               "replayed %s: %llu bytes, %llu navigation samples (%llu rejected, %llu "
               "implausible, %llu records off the time line), %llu marks\n"
               "  -> %llu EO records, %llu with pose, %llu flagged -> %s\n",
               o.capture.c_str(), n(c.bytes), n(c.nav_samples), n(c.nav_rejected),
               n(c.nav_implausible), n(c.nav_records_off_time_line), n(c.marks),
               n(sink.records), n(sink.posed), n(sink.flagged), o.out.c_str());
  return 0;
}

// What a damaged recording lost, in one line (the replay goes on with what is valid).
void warn_if_damaged(const std::string& path, const firmware::rec::ReadReport& r) {
  if (r.clean()) return;
  const auto n = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fprintf(
      stderr,
      "georef replay: warning: %s: damaged%s: %llu damaged regions (%llu bytes), torn "
      "tail %llu bytes, %llu incomplete records; the %llu valid records replayed\n",
      path.c_str(),
      r.regions.empty() ? "" : (" from byte " + std::to_string(r.regions.front().offset)).c_str(),
      n(r.damaged_regions), n(r.damaged_bytes), n(r.tail_torn ? r.tail_bytes : 0),
      n(r.incomplete_records), n(r.records));
}

int run_replay(const ReplayOptions& o) {
  firmware::PipelineConfig config;
  const bool recording = is_recording(o.capture);
  // Without --origin a recording is replayed with the configuration it recorded, if it has one.
  std::optional<firmware::DaemonConfig> recorded;
  if (recording && o.origin.empty()) recorded = recorded_daemon_config(o.capture);
  const bool use_recorded = recorded.has_value();
  if (!use_recorded && o.origin.empty()) {
    throw UsageError("--origin LAT,LON is needed (" +
                     std::string(recording ? "the recording holds no georefd configuration"
                                           : "a capture holds no configuration") +
                     ")");
  }
  if (o.port < 0 || o.port > 65535) {
    throw UsageError("--port " + std::to_string(o.port) + ": expected 0..65535");
  }
  if (!core::decode::parse_protocol_selection(o.protocol, config.protocol)) {
    throw UsageError("--protocol '" + o.protocol + "': expected one of " +
                     core::decode::protocol_selection_names());
  }
  if (!use_recorded) {
    if (o.origin.size() != 2) throw UsageError("--origin: expected LAT,LON in degrees");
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
    // A damaged capture is replayed up to the damage, as a damaged recording is.
    if (capture.damage) {
      std::fprintf(stderr, "georef replay: warning: %s: %s\n", o.capture.c_str(),
                   describe_damage(*capture.damage).c_str());
    }
    // A plain file has no arrival times; a pcap's are the packets' capture times.
    config.arrival_times_known = capture.kind != Capture::Kind::kRaw;
  }

  host::project::AtomicFile file(o.out);
  CsvSink sink(file);
  sink.json_lines = json_lines;
  if (!json_lines) std::fprintf(file.file(), "%s\n", firmware::eo_csv_header());

  auto pipeline = std::make_unique<firmware::Pipeline>();
  if (const core::ConfigCheck c = pipeline->configure(config, sink); !c.ok()) {
    const std::string what = std::string(c.field) + ": expected " + c.expected;
    // The options are the user's to fix; a recorded configuration is the input's.
    if (use_recorded) throw Failure(o.capture + ": recorded configuration: " + what);
    throw UsageError(what);
  }
  if (recording) {
    // A georefd recording: bytes and edges with their host times, camera line 0 and PPS line 1.
    firmware::rec::RecordingReader reader;
    std::string error;
    if (!reader.open(o.capture, &error)) throw Failure(o.capture + ": " + error);
    firmware::replay_recording(reader, *pipeline, lines);
    warn_if_damaged(o.capture, reader.report());
    return finish_replay(o, sink, *pipeline);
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
  return finish_replay(o, sink, *pipeline);
}

}  // namespace

void add_replay_command(CLI::App& app) {
  auto options = std::make_shared<ReplayOptions>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "Run a georefd recording (.grec: bytes, camera and PPS edges with host times) or a receiver "
      "capture (raw bytes or pcap/pcapng) through the on-board pipeline and write "
      "the EO log. Events: the stream's event marks, or --events CSV (gps_week,time_s of each "
      "pulse). Exit 0 ok, 1 bad input or write error, 2 usage, 3 no EO record (nothing written).");
  cmd->add_option("capture", options->capture, "capture file")->required()->check(input_file());
  cmd->add_option("--origin", options->origin,
                  "local frame origin LAT,LON (deg); a georefd recording without it is replayed "
                  "with the configuration and calibration it recorded")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--calibration", options->calibration,
                  "calibration.json (boresight_opk_deg, lever_arm_m); default: (180,0,180), 0")
      ->check(input_file());
  cmd->add_option("--events", options->events, "CSV of event times (gps_week, time_s)")
      ->check(input_file());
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
    } catch (const UsageError& e) {
      std::fprintf(stderr, "georef replay: %s\n", e.what());
      code = 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "georef replay: %s\n", e.what());
      code = 1;
    }
    throw CLI::RuntimeError(code);
  });
}

}  // namespace georef::tools
