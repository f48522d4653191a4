#include "player/simstream.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/recording_writer.hpp"

namespace georef::tools::player {
namespace {

namespace rec = firmware::rec;
using core::GpsTime;
using core::kNsPerSecond;

// GPS epoch (1980-01-06) in Unix time, and GPS - UTC since 2017.
constexpr std::int64_t kGpsEpochUnixS = 315'964'800;
constexpr std::int64_t kGpsMinusUtcS = 18;

std::string week_seconds(GpsTime t) {
  const core::GpsWeekTime wt = core::to_week_time(t);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%" PRId32 ",%" PRId64 ".%09" PRId64, wt.week,
                wt.ns_of_week / kNsPerSecond, wt.ns_of_week % kNsPerSecond);
  return buf;
}

// A text file created with O_EXCL (never overwritten).
std::FILE* create_exclusive(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path.string() + ": " + std::strerror(errno));
  std::FILE* f = ::fdopen(fd, "w");
  if (f == nullptr) {
    ::close(fd);
    throw std::runtime_error(path.string() + ": " + std::strerror(errno));
  }
  return f;
}

void close_checked(std::FILE* f, const std::filesystem::path& path) {
  const bool ok = std::fflush(f) == 0 && std::ferror(f) == 0 && ::fsync(::fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace

sim::FlightPlan simstream_flight_plan(const SimstreamOptions& o) {
  sim::FlightPlan plan;
  // 2022-11-27 is the start of GPS week 2238; by default the flight starts on its Monday morning
  // (as the bundled sample). The default pattern: 6 strips of 6 km, about 10 minutes.
  if (o.start_week < 0 || !(o.start_tow_s >= 0.0 && o.start_tow_s < 604'800.0)) {
    throw std::invalid_argument("--start-week/--start-tow-s: week >= 0 and 0 <= seconds < 604800");
  }
  plan.start = core::gps_time_from_week(o.start_week, std::llround(o.start_tow_s * 1e9));
  return plan;
}

sim::StreamPlan simstream_stream_plan(const SimstreamOptions& o) {
  sim::StreamPlan plan;
  if (o.protocol == "novatel") {
    plan.protocol = sim::StreamProtocol::kNovatel;
  } else if (o.protocol == "applanix") {
    plan.protocol = sim::StreamProtocol::kApplanix;
  } else {
    throw std::invalid_argument("--protocol '" + o.protocol + "': expected novatel or applanix");
  }
  if (o.nav_rate_hz <= 0 || 1000 % o.nav_rate_hz != 0)
    throw std::invalid_argument("--nav-rate-hz: must divide 1000 (e.g. 50, 100, 200)");
  if (!(o.duration_s > 0.0)) throw std::invalid_argument("--duration-s: must be > 0");
  if (!(o.begin_s >= 0.0)) throw std::invalid_argument("--begin-s: must be >= 0");
  if (!(o.pulse_interval_s > 0.0)) throw std::invalid_argument("--pulse-interval-s: must be > 0");
  if (!(o.camera_delay_ms >= 0.0) || !(o.exposure_ms >= 0.0))
    throw std::invalid_argument("--camera-delay-ms, --exposure-ms: must be >= 0");
  if (o.baud < 9600 || o.baud > 4'000'000)
    throw std::invalid_argument("--baud " + std::to_string(o.baud) + ": expected 9600..4000000");
  plan.nav_rate_hz = o.nav_rate_hz;
  plan.baud = o.baud;
  plan.begin_s = o.begin_s;
  plan.end_s = o.begin_s + o.duration_s;
  plan.pulse_interval_ns = std::llround(o.pulse_interval_s * 1e9);
  plan.camera_delay_ns = std::llround(o.camera_delay_ms * 1e6);
  plan.exposure_ns = std::llround(o.exposure_ms * 1e6);
  plan.receiver_marks = o.marks;
  plan.pps = o.pps;
  plan.host_clock.seed = o.seed;
  return plan;
}

SimstreamResult run_simstream(const SimstreamOptions& o) {
  const sim::FlightPlan flight_plan = simstream_flight_plan(o);
  const sim::Flight flight(flight_plan);
  const sim::StreamPlan plan = simstream_stream_plan(o);
  if (plan.end_s > flight.duration_s()) {
    char msg[160];
    std::snprintf(msg, sizeof msg, "--begin-s + --duration-s: the flight lasts %.1f s",
                  flight.duration_s());
    throw std::invalid_argument(msg);
  }

  const std::filesystem::path dir = o.out_dir;
  const std::filesystem::path rec_path = dir / kSimRecordingName;
  const std::filesystem::path truth_path = dir / kSimTruthName;
  const std::filesystem::path plan_path = dir / kSimPlanName;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": " + ec.message());
  for (const auto& p : {rec_path, truth_path, plan_path}) {
    if (std::filesystem::exists(std::filesystem::symlink_status(p)))
      throw std::runtime_error(p.string() + ": exists (never overwritten)");
  }

  const sim::SimulatedStreams streams = sim::simulate_streams(flight, plan);

  SimstreamResult result;
  result.recording = rec_path.string();
  result.chunks = streams.chunks.size();
  for (const auto& c : streams.chunks) result.bytes += c.bytes.size();
  for (const auto& e : streams.edges)
    (e.kind == sim::EdgeKind::kCamera ? result.camera_edges : result.pps_edges) += 1;
  result.exposures = streams.pulses.size();
  result.line_load = streams.line_load;

  const GpsTime begin = flight_plan.start + std::llround(plan.begin_s * 1e9);
  const sim::HostClock host_clock(plan.host_clock, flight_plan.start);
  nlohmann::json j = {{"tool", "georef-simstream"},
                      {"protocol", o.protocol},
                      {"nav_rate_hz", plan.nav_rate_hz},
                      {"begin_s", plan.begin_s},
                      {"duration_s", o.duration_s},
                      {"pulse_interval_s", o.pulse_interval_s},
                      {"first_pulse_s", static_cast<double>(plan.first_pulse_ns) * 1e-9},
                      {"camera_delay_ms", o.camera_delay_ms},
                      {"exposure_ms", o.exposure_ms},
                      {"receiver_marks", plan.receiver_marks},
                      {"pps", plan.pps},
                      {"seed", plan.host_clock.seed},
                      {"baud", plan.baud},
                      {"origin_lat_deg", flight_plan.origin_lat_deg},
                      {"origin_lon_deg", flight_plan.origin_lon_deg},
                      {"origin", std::to_string(flight_plan.origin_lat_deg) + "," +
                                     std::to_string(flight_plan.origin_lon_deg)},
                      {"flight_start_gps", week_seconds(flight_plan.start)},
                      {"span_begin_gps", week_seconds(begin)},
                      {"host_clock",
                       {{"offset_ns", plan.host_clock.offset_ns},
                        {"drift_ppm", plan.host_clock.drift_ppm},
                        {"edge_jitter_ns", plan.host_clock.edge_jitter_ns},
                        {"host_ns_at_span_begin", host_clock.at(begin)}}},
                      {"recording", kSimRecordingName},
                      {"port", kReceiverPort},
                      {"camera_line", kCameraLine},
                      {"pps_line", kPpsLine},
                      {"chunks", result.chunks},
                      {"bytes", result.bytes},
                      {"camera_edges", result.camera_edges},
                      {"pps_edges", result.pps_edges},
                      {"exposures", result.exposures},
                      {"line_load", streams.line_load}};
  const std::string plan_text = j.dump(2) + "\n";

  // The recording: bytes and edges merged in host-time order (an edge first on a tie).
  rec::RecordingWriter writer;
  rec::WriterOptions wo;
  wo.creator = "georef-simstream 0.1.0";
  const std::int64_t first_host =
      streams.chunks.empty() ? host_clock.at(begin) : streams.chunks.front().t_host_ns;
  const std::int64_t realtime_ns = (begin.ns + (kGpsEpochUnixS - kGpsMinusUtcS) * kNsPerSecond);
  if (const rec::Status s = writer.open(rec_path.string(), wo, realtime_ns, first_host);
      s != rec::Status::kOk) {
    throw std::runtime_error(rec_path.string() + ": " + rec::status_name(s) + " (" +
                             std::strerror(writer.counters().last_errno) + ")");
  }
  writer.append_blob(first_host, rec::BlobKind::kOther, kSimPlanName, plan_text);
  std::size_t c = 0, e = 0;
  std::uint64_t pps_sequence = 0;
  while (c < streams.chunks.size() || e < streams.edges.size()) {
    const bool edge_first =
        c == streams.chunks.size() ||
        (e < streams.edges.size() && streams.edges[e].t_host_ns <= streams.chunks[c].t_host_ns);
    rec::Status s;
    if (edge_first) {
      const sim::HostEdge& h = streams.edges[e++];
      rec::EdgeRecord r;
      const bool camera = h.kind == sim::EdgeKind::kCamera;
      r.line = camera ? kCameraLine : kPpsLine;
      r.edge = rec::EdgeKind::kRising;
      r.source = camera ? rec::EdgeSource::kGpio : rec::EdgeSource::kPpsGpio;
      r.sequence = camera ? h.number : ++pps_sequence;
      r.t_kernel_ns = h.t_host_ns;
      r.t_source_ns = h.t_host_ns;
      r.t_read_ns = h.t_host_ns;
      s = writer.append_edge(r);
    } else {
      const sim::StreamChunk& chunk = streams.chunks[c++];
      s = writer.append_bytes(kReceiverPort, chunk.t_host_ns, chunk.bytes.data(),
                              chunk.bytes.size());
    }
    if (s != rec::Status::kOk)
      throw std::runtime_error(rec_path.string() + ": " + rec::status_name(s));
  }
  const std::int64_t last_host =
      streams.chunks.empty() ? first_host : streams.chunks.back().t_host_ns;
  if (const rec::Status s = writer.close(last_host); s != rec::Status::kOk)
    throw std::runtime_error(rec_path.string() + ": " + rec::status_name(s));

  // Truth of every exposure: the IMU reference point at mid-exposure.
  std::FILE* truth = create_exclusive(truth_path);
  std::fprintf(truth,
               "# true IMU state at mid-exposure (pulse + camera delay + exposure / 2)\n"
               "# h_m: ellipsoidal height; v*_mps: velocity over ground, NED; attitude: INS "
               "roll, pitch, heading\n"
               "number,pulse_gps_week,pulse_time_s,mid_gps_week,mid_time_s,lat_deg,lon_deg,h_m,"
               "roll_deg,pitch_deg,heading_deg,vn_mps,ve_mps,vd_mps\n");
  for (const sim::PulseTruth& p : streams.pulses) {
    const sim::TruthState s = flight.at(p.t_mid);
    std::fprintf(truth, "%" PRIu32 ",%s,%s,%.11f,%.11f,%.5f,%.10f,%.10f,%.10f,%.6f,%.6f,%.6f\n",
                 p.number, week_seconds(p.t_pulse).c_str(), week_seconds(p.t_mid).c_str(),
                 core::rad_to_deg(s.geo.lat_rad), core::rad_to_deg(s.geo.lon_rad), s.geo.h_ell_m,
                 core::rad_to_deg(s.rph.roll_rad), core::rad_to_deg(s.rph.pitch_rad),
                 core::rad_to_deg(s.rph.heading_rad), s.v_n.x(), s.v_n.y(), s.v_n.z());
  }
  close_checked(truth, truth_path);

  std::FILE* plan_file = create_exclusive(plan_path);
  std::fputs(plan_text.c_str(), plan_file);
  close_checked(plan_file, plan_path);
  return result;
}

}  // namespace georef::tools::player
