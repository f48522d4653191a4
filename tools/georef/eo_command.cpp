#include "georef/eo_command.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "georef/cli_errors.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/calibration_file.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/firmware/pipeline.hpp"
#include "georef/firmware/recording_replay.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/host/trajectory/csv_trajectory.hpp"
#include "georef/host/trajectory/event_times.hpp"
#include "georef/host/trajectory/georeference.hpp"
#include "georef/host/trajectory/sbet.hpp"
#include "georef/host/trajectory/sbet_nav.hpp"
#include "georef/host/trajectory/smrmsg.hpp"
#include "georef/host/trajectory/trajectory_error.hpp"
#include "georef/recorded_setup.hpp"

namespace georef::tools {
namespace {

namespace ht = host::trajectory;

struct EoOptions {
  std::string trajectory;
  std::string events;
  std::string smrmsg;
  std::string calibration;
  std::vector<double> origin;  // lat, lon (deg)
  // Unset: a recording's configured values, else 0.
  std::optional<double> camera_delay_ms;
  std::optional<double> exposure_ms;
  std::string out = "eo.csv";
  std::optional<int> gps_week;
  std::string format = "auto";
  double max_gap_ms = 50.0;
  double max_extrapolation_ms = 10.0;
  bool grid = false;
};

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Rows into the atomic file as they come (the EO log never appears half written).
struct CsvSink : core::EoSink {
  explicit CsvSink(host::project::AtomicFile& f) : file(f) {}
  host::project::AtomicFile& file;
  // Events from a recording: its event numbers, index = this run's number - 1. The images keep
  // the numbers of the real-time EO log even where events without a GPS time were left out.
  const std::vector<std::uint32_t>* event_numbers = nullptr;
  std::uint64_t records = 0, posed = 0, flagged = 0;
  void on_eo(const core::EoRecord& r) override {
    char row[4096];
    std::size_t n = 0;
    if (event_numbers != nullptr && r.event_number >= 1 &&
        r.event_number <= event_numbers->size()) {
      core::EoRecord renumbered = r;
      renumbered.event_number = (*event_numbers)[r.event_number - 1];
      n = firmware::format_eo_csv_row(renumbered, row, sizeof row);
    } else {
      n = firmware::format_eo_csv_row(r, row, sizeof row);
    }
    std::fwrite(row, 1, n, file.file());
    std::fputc('\n', file.file());
    ++records;
    posed += r.has_pose() ? 1 : 0;
    flagged += r.flags != 0 ? 1 : 0;
  }
};

bool is_csv_name(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".csv" || ext == ".txt" || ext == ".asc" || ext == ".tsv";
}

std::string sow_text(core::GpsTime t) {
  char text[64];
  const core::GpsWeekTime wt = core::to_week_time(t);
  std::snprintf(text, sizeof text, "week %d %.3f s", static_cast<int>(wt.week),
                static_cast<double>(wt.ns_of_week) * 1e-9);
  return text;
}

// The events of a georefd recording, replayed through the on-board pipeline as `georef replay`
// does, with the camera delay and exposure the daemon was configured with.
struct RecordedEvents {
  std::vector<core::GpsTime> t_pulse;        // event order
  std::vector<std::uint32_t> event_numbers;  // the recording's numbers, beside t_pulse
  std::uint64_t without_time = 0;            // left out: no GPS time (kClockNone)
  std::uint32_t first_without_time = 0;      // the first of them (event number; 0: none)
  core::DurationNs camera_delay_ns = 0, exposure_ns = 0;
};

// Keeps each EO record's pulse time: the mapped host edge or the receiver mark, i.e. exactly the
// time the real-time EO log prints as pulse_time_s.
struct PulseTimeSink : core::EoSink {
  struct Event {
    std::uint32_t number;
    core::GpsTime t_pulse;
    bool has_time;
  };
  std::vector<Event> events;
  void on_eo(const core::EoRecord& r) override {
    events.push_back({r.event_number, r.t_pulse, (r.flags & core::eo_flag::kClockNone) == 0});
  }
};

// Every EO record of the recording, replayed with what the daemon ran with, in event order.
std::vector<PulseTimeSink::Event> replay_pulse_times(const std::string& path,
                                                     const firmware::DaemonConfig& recorded) {
  PulseTimeSink sink;
  // The pipeline holds its decoders and history inline: on the heap, as georef replay has it.
  auto pipeline = std::make_unique<firmware::Pipeline>();
  if (const core::ConfigCheck c = pipeline->configure(recorded.pipeline, sink); !c.ok()) {
    throw std::runtime_error(path + ": recorded configuration: " + c.field + ": expected " +
                             c.expected);
  }
  firmware::rec::RecordingReader reader;
  std::string error;
  if (!reader.open(path, &error)) throw std::runtime_error(path + ": " + error);
  firmware::RecordedLines lines;
  lines.timer_period_ns = recorded.timer_period_ns;
  firmware::replay_recording(reader, *pipeline, lines);
  std::stable_sort(sink.events.begin(), sink.events.end(),
                   [](const auto& a, const auto& b) { return a.number < b.number; });
  return std::move(sink.events);
}

RecordedEvents recorded_events(const std::string& path) {
  const std::optional<firmware::DaemonConfig> recorded = recorded_daemon_config(path);
  if (!recorded) {
    throw std::runtime_error(
        path +
        ": the recording holds no georefd configuration (camera source, clock, delays); "
        "`georef replay --origin LAT,LON` gives its EO log, which serves as --events");
  }
  RecordedEvents out;
  out.camera_delay_ns = recorded->pipeline.georeferencer.camera_delay_ns;
  out.exposure_ns = recorded->pipeline.georeferencer.exposure_ns;
  for (const PulseTimeSink::Event& e : replay_pulse_times(path, *recorded)) {
    if (!e.has_time) {  // a trajectory cannot place an event without a GPS time
      if (out.without_time++ == 0) out.first_without_time = e.number;
      continue;
    }
    // The georeferencer takes events in time order, as from a CSV.
    if (!out.t_pulse.empty() && e.t_pulse < out.t_pulse.back()) {
      throw std::runtime_error(path + ": event " + std::to_string(e.number) + ": its pulse time " +
                               sow_text(e.t_pulse) + " is before the previous event's");
    }
    out.t_pulse.push_back(e.t_pulse);
    out.event_numbers.push_back(e.number);
  }
  if (out.t_pulse.empty()) {
    throw std::runtime_error(
        path + ": the recording has no camera event with a GPS time" +
        (out.without_time > 0 ? " (" + std::to_string(out.without_time) + " without one)" : ""));
  }
  return out;
}

// Where the camera delay and exposure came from, and what was left out, for the summary.
std::string events_summary(const EoOptions& o, const RecordedEvents& r) {
  const double delay_ms = o.camera_delay_ms.value_or(static_cast<double>(r.camera_delay_ns) * 1e-6);
  const double exposure_ms = o.exposure_ms.value_or(static_cast<double>(r.exposure_ns) * 1e-6);
  char text[200];
  std::snprintf(text, sizeof text,
                "\n  events from the recording: camera delay %.6g ms (%s), exposure %.6g ms (%s)",
                delay_ms, o.camera_delay_ms ? "as given" : "recorded", exposure_ms,
                o.exposure_ms ? "as given" : "recorded");
  std::string out = text;
  if (r.without_time > 0) {
    out += "; " + std::to_string(r.without_time) +
           " without a GPS time left out (the first: event " +
           std::to_string(r.first_without_time) + ")";
  }
  return out;
}

std::vector<core::NavSample> read_trajectory(const EoOptions& o, bool sbet,
                                             std::optional<std::int32_t> week,
                                             std::string& summary) {
  if (!sbet) {
    ht::CsvTrajectoryInfo info;
    std::vector<core::NavSample> samples = ht::read_csv_trajectory(o.trajectory, week, &info);
    summary = std::string("CSV, velocity ") +
              (info.velocity_from_file ? "from the file" : "from the positions") +
              (info.sigmas_from_file ? ", sigmas from the file" : ", no sigmas");
    return samples;
  }
  std::vector<core::NavSample> samples =
      ht::nav_samples_from_sbet(ht::read_sbet(o.trajectory), *week, o.trajectory);
  summary = "SBET";
  if (!o.smrmsg.empty()) {
    const std::vector<ht::SmrmsgRecord> rms = ht::read_smrmsg(o.smrmsg);
    const std::size_t applied = ht::apply_smrmsg_sigmas(rms, *week, samples);
    if (applied == 0) {
      char text[200];
      std::snprintf(
          text, sizeof text, ": times %.3f..%.3f s do not overlap the trajectory's (%.3f..%.3f s)",
          rms.front().t_sow_s, rms.back().t_sow_s, core::seconds_of_week(samples.front().t_gps),
          core::seconds_of_week(samples.back().t_gps));
      throw ht::TrajectoryError(o.smrmsg + text);
    }
    summary += ", sigmas from " + o.smrmsg + " (" + std::to_string(applied) + " of " +
               std::to_string(samples.size()) + " samples)";
  }
  return samples;
}

int run_eo(const EoOptions& o) {
  const char* me = "georef eo";
  try {
    if (o.trajectory.empty()) throw UsageError("--trajectory FILE is required");
    if (o.events.empty()) throw UsageError("--events FILE is required");
    bool sbet = false;
    if (o.format == "auto") {
      sbet = !is_csv_name(o.trajectory);
    } else if (o.format == "sbet" || o.format == "csv") {
      sbet = o.format == "sbet";
    } else {
      throw UsageError("--format '" + o.format + "': expected sbet or csv");
    }
    if (sbet && !o.gps_week) {
      throw UsageError("--gps-week W is required for an SBET (its times are seconds of week)");
    }
    if (!sbet && !o.smrmsg.empty()) {
      throw UsageError("--smrmsg goes with an SBET; a CSV trajectory carries its own sigmas");
    }
    if (o.gps_week && (*o.gps_week < 0 || *o.gps_week > 9999)) {
      throw UsageError("--gps-week " + std::to_string(*o.gps_week) + ": expected a full week");
    }
    const std::optional<std::int32_t> week =
        o.gps_week ? std::optional<std::int32_t>(static_cast<std::int32_t>(*o.gps_week))
                   : std::nullopt;
    // The inputs after the usage (exit 2 first); a folder would fail deep in a reader unnamed.
    for (const std::string* input : {&o.trajectory, &o.events, &o.smrmsg, &o.calibration}) {
      if (!input->empty()) require_input_file(*input);
    }

    core::GeoreferencerConfig config;
    if (!o.calibration.empty()) {
      const firmware::CalibrationResult cal = firmware::read_calibration_file(o.calibration);
      if (!cal.mount) throw std::runtime_error(cal.error);
      config.mount = *cal.mount;
    }
    std::string summary;
    const std::vector<core::NavSample> samples = read_trajectory(o, sbet, week, summary);
    // A recording: its events and the camera timing the daemon had; a CSV: the times alone.
    std::optional<RecordedEvents> recorded;
    if (is_recording(o.events)) recorded = recorded_events(o.events);
    const std::vector<core::GpsTime> events =
        recorded ? recorded->t_pulse : ht::read_event_times(o.events, week);
    // L's origin: as given, else the trajectory's first point (said in the summary).
    if (o.origin.empty()) {
      config.origin_lat_rad = samples.front().position.lat_rad;
      config.origin_lon_rad = samples.front().position.lon_rad;
    } else {
      config.origin_lat_rad = core::deg_to_rad(o.origin[0]);
      config.origin_lon_rad = core::deg_to_rad(o.origin[1]);
    }
    config.camera_delay_ns = o.camera_delay_ms ? std::llround(*o.camera_delay_ms * 1e6)
                             : recorded        ? recorded->camera_delay_ns
                                               : 0;
    config.exposure_ns = o.exposure_ms ? std::llround(*o.exposure_ms * 1e6)
                         : recorded    ? recorded->exposure_ns
                                       : 0;
    config.grid_enabled = o.grid;
    config.interpolation.max_gap_ns = std::llround(o.max_gap_ms * 1e6);
    config.interpolation.max_extrapolation_ns = std::llround(o.max_extrapolation_ms * 1e6);

    host::project::AtomicFile file(o.out);
    std::fprintf(file.file(), "%s\n", firmware::eo_csv_header());
    CsvSink sink(file);
    if (recorded) sink.event_numbers = &recorded->event_numbers;
    ht::GeoreferenceCounters counters;
    try {
      counters = ht::georeference_trajectory(samples, events, config, sink);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());  // a configuration refused: an option out of range
    }
    if (sink.posed == 0) {
      throw std::runtime_error(o.events + ": no event has a pose: the events (" +
                               sow_text(events.front()) + " .. " + sow_text(events.back()) +
                               ") are outside the trajectory (" + sow_text(samples.front().t_gps) +
                               " .. " + sow_text(samples.back().t_gps) + ")");
    }
    file.commit();
    std::fprintf(stderr,
                 "%s: %s (%s): %llu navigation samples (%llu rejected), %llu events, L origin "
                 "%.9f, %.9f deg%s\n  -> %llu EO records, %llu with pose, %llu flagged -> %s\n",
                 me, o.trajectory.c_str(), summary.c_str(),
                 static_cast<unsigned long long>(counters.samples),
                 static_cast<unsigned long long>(counters.samples_rejected),
                 static_cast<unsigned long long>(counters.events),
                 core::rad_to_deg(config.origin_lat_rad), core::rad_to_deg(config.origin_lon_rad),
                 recorded ? events_summary(o, *recorded).c_str() : "",
                 static_cast<unsigned long long>(sink.records),
                 static_cast<unsigned long long>(sink.posed),
                 static_cast<unsigned long long>(sink.flagged), o.out.c_str());
    return 0;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 2;
  } catch (const ht::MissingWeekError& e) {  // the week is the user's to give
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 1;
  }
}

}  // namespace

void add_eo_command(CLI::App& app) {
  auto o = std::make_shared<EoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eo",
      "Georeferences camera events with a post-processed trajectory (Applanix SBET, optionally "
      "with its SMRMSG, or a CSV/ASCII export) through the same georeferencer as georefd and "
      "writes the same EO log, for `georef tag` and `georef export`. docs/trajectories.md. "
      "Exit 0 ok, 1 bad input, 2 usage.");
  cmd->add_option("--trajectory", o->trajectory,
                  "the trajectory: an SBET (17 float64 per record) or a CSV export (columns by "
                  "name, degrees, ellipsoidal heights, GPS seconds of week)");
  cmd->add_option("--events", o->events,
                  "the camera events: a CSV of pulse times (gps_week,time_s, or time_s with "
                  "--gps-week); a georefd EO log (its pulse_gps_week,pulse_time_s); or a georefd "
                  "recording (.grec: its camera edges or receiver marks replayed with the "
                  "configuration it recorded, which also gives the camera delay and exposure)");
  cmd->add_option("--smrmsg", o->smrmsg,
                  "the SBET's SMRMSG accuracy file: sigmas interpolated to each record");
  cmd->add_option("--calibration", o->calibration,
                  "calibration.json (boresight_opk_deg, lever_arm_m); default: (180,0,180), 0");
  cmd->add_option("--origin", o->origin,
                  "local frame L origin LAT,LON (deg); default: the trajectory's first point")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--camera-delay-ms", o->camera_delay_ms,
                  "pulse to exposure start, ms; default: a recording's configured delay, else 0");
  cmd->add_option("--exposure-ms", o->exposure_ms,
                  "exposure time, ms; default: a recording's configured exposure, else 0");
  cmd->add_option("--gps-week", o->gps_week,
                  "full GPS week of the times (required for an SBET, whose times are seconds of "
                  "week; for CSVs without a gps_week column)");
  cmd->add_option("--format", o->format,
                  "trajectory format: sbet, csv, or auto (by extension: "
                  ".csv .txt .asc .tsv are CSV, anything else SBET)")
      ->capture_default_str();
  cmd->add_option("--max-gap-ms", o->max_gap_ms,
                  "longest trajectory interval interpolated (a 10 Hz export needs > 100)")
      ->capture_default_str();
  cmd->add_option("--max-extrapolation-ms", o->max_extrapolation_ms,
                  "furthest extrapolation beyond the trajectory")
      ->capture_default_str();
  cmd->add_flag("--utm", o->grid, "also write UTM grid coordinates and attitude");
  cmd->add_option("--out,-o", o->out, "EO log to write (CSV, written atomically)")
      ->capture_default_str();
  cmd->callback([o]() { throw CLI::RuntimeError(run_eo(*o)); });
}

}  // namespace georef::tools
