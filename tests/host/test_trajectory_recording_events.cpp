// `georef eo --events FLIGHT.grec` against `georef replay FLIGHT.grec`. A simulated flight
// (georef-simstream: NovAtel INSPVAX at 200 Hz, a camera edge every 2 s, PPS) is rewritten as
// georefd would have recorded it: its configuration (camera delay 1.25 ms, exposure 5 ms, origin,
// calibration file) and calibration blobs first, then one camera edge before any navigation (an
// event without a GPS time), then the simulator's records. The flight's own navigation, decoded
// from the recording's bytes, is the "post-processed" trajectory. The real-time EO log (replay)
// and the post-processed one (eo) then run the same core georeferencer with the same pulse
// times: every exposure has the same event and mid-exposure time; the same pose to the last
// digit with the navigation in full precision, and within its rounding when it is printed as an
// export prints it. Also: the options against the recorded timing, and the one-line refusals.
#include <gtest/gtest.h>
#include <unistd.h>

#include <GeographicLib/Geocentric.hpp>
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/recording_reader.hpp"
#include "georef/firmware/recording_writer.hpp"
#include "georef/host/project/csv_table.hpp"
#include "support/run_command.hpp"

namespace {

namespace fs = std::filesystem;
namespace rec = georef::firmware::rec;
namespace core = georef::core;
using georef::host::project::CsvTable;
using georef::test::run_command_merged;

// The daemon's camera timing, different from eo's defaults (0) and from each other.
constexpr double kDelayMs = 1.25, kExposureMs = 5.0;
constexpr const char* kCalibration =
    R"({"boresight_opk_deg": [179.5, 0.75, 179.25], "lever_arm_m": [1.25, -0.5, 0.8]})";

// georefd.toml as the daemon tests write it (tests/daemon/georefd_harness.hpp): camera and PPS
// from an edge FIFO on lines 0 and 1, the recorder's numbering of the simulator's edges.
std::string daemon_config(const fs::path& dir) {
  const std::string d = dir.string();
  return "[receiver]\npath = \"" + d + "/nav.pty\"\nkind = \"fd\"\nprotocol = \"novatel\"\n\n" +
         "[camera]\nsource = \"edge-fifo\"\nfifo = \"" + d +
         "/edges.fifo\"\nfifo_line = 0\ndelay_ms = 1.25\nexposure_ms = 5\n\n" +
         "[pps]\nsource = \"edge-fifo\"\nfifo = \"" + d + "/edges.fifo\"\nfifo_line = 1\n\n" +
         "[frame]\norigin_lat_deg = 45.2\norigin_lon_deg = 9.15\n\n" + "[calibration]\nfile = \"" +
         d + "/calibration.json\"\n\n" + "[output]\neo_log = \"" + d +
         "/eo.csv\"\nformat = \"csv\"\n\n" + "[recorder]\ndirectory = \"" + d + "/rec\"\n";
}

// Rewrites the simulator's recording as georefd records (docs/recording.md): configuration and
// calibration blobs and the start note, flushed; then a camera edge 1 s before anything else
// (no PPS and no navigation yet: no GPS time); then every record of `sim`. Returns the file's
// size after the start-up flush (the blobs alone), 0 on failure.
std::uint64_t write_daemon_recording(const fs::path& sim, const fs::path& out, const fs::path& dir,
                                     const std::string& config) {
  rec::RecordingReader reader;
  std::string error;
  if (!reader.open(sim.string(), &error)) return 0;
  std::vector<rec::Record> records;
  rec::Record r;
  while (reader.next(r)) records.push_back(r);
  if (records.empty()) return 0;
  const std::int64_t t_start = records.front().t_mono_ns - 2'000'000'000;
  rec::RecordingWriter w;
  rec::WriterOptions o;
  o.fsync = false;
  o.creator = "georefd 0.1.0";
  if (w.open(out.string(), o, 1'700'000'000'000'000'000, t_start) != rec::Status::kOk) return 0;
  w.append_blob(t_start, rec::BlobKind::kConfig, (dir / "georefd.toml").string(), config);
  w.append_blob(t_start, rec::BlobKind::kCalibration, (dir / "calibration.json").string(),
                kCalibration);
  w.append_note(t_start, 1, "georefd start");
  w.flush(t_start);
  const std::uint64_t setup_bytes = w.counters().file_bytes;
  rec::EdgeRecord early;
  early.line = 0;
  early.t_kernel_ns = early.t_read_ns = t_start + 1'000'000'000;
  w.append_edge(early);
  for (const rec::Record& x : records) {
    switch (x.kind) {
      case rec::RecordKind::kBytes:
        w.append_bytes(x.channel, x.t_mono_ns, x.bytes.data(), x.bytes.size());
        break;
      case rec::RecordKind::kEdge:
        w.append_edge(x.edge);
        break;
      case rec::RecordKind::kBlob:
        w.append_blob(x.t_mono_ns, static_cast<rec::BlobKind>(x.channel), x.name, x.text);
        break;
      case rec::RecordKind::kNote:
        w.append_note(x.t_mono_ns, x.channel, x.text);
        break;
    }
  }
  return w.close(records.back().t_mono_ns) == rec::Status::kOk ? setup_bytes : 0;
}

// The receiver's navigation as a trajectory CSV (docs/trajectories.md's column names), times to
// the ns. kFull: every value to %.17g, what the pipeline's history holds. kPrinted: as an export
// (and the EO log, and `georef decode`) prints it: 1e-10 deg, 0.1 mm, 0.1 mm/s, 1e-9 deg.
enum class Digits { kFull, kPrinted };

struct NavCsv : core::decode::RecordSink {
  std::FILE* file = nullptr;
  Digits digits = Digits::kFull;
  std::size_t rows = 0;
  void on_nav(const core::decode::NavRecord& n) override {
    namespace f = core::decode::nav_field;
    const std::uint32_t need = f::kPosition | f::kVelocity | f::kRoll | f::kPitch | f::kHeading |
                               f::kPositionSigma | f::kAttitudeSigma;
    if (!n.time_valid || (n.fields & need) != need) return;
    const core::GpsWeekTime wt = core::to_week_time(n.t_gps);
    const char* format =
        digits == Digits::kFull
            ? "%" PRId32 ",%" PRId64 ".%09" PRId64
              ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
              "%.17g,%.17g\n"
            : "%" PRId32 ",%" PRId64 ".%09" PRId64
              ",%.10f,%.10f,%.4f,%.4f,%.4f,%.4f,%.9f,%.9f,%.9f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f\n";
    std::fprintf(file, format, wt.week, wt.ns_of_week / core::kNsPerSecond,
                 wt.ns_of_week % core::kNsPerSecond, core::rad_to_deg(n.position.lat_rad),
                 core::rad_to_deg(n.position.lon_rad), n.position.h_ell_m, n.v_n_mps.x(),
                 n.v_n_mps.y(), n.v_n_mps.z(), core::rad_to_deg(n.attitude.roll_rad),
                 core::rad_to_deg(n.attitude.pitch_rad), core::rad_to_deg(n.attitude.heading_rad),
                 static_cast<double>(n.sigmas.north_m), static_cast<double>(n.sigmas.east_m),
                 static_cast<double>(n.sigmas.down_m), core::rad_to_mgon(n.sigmas.roll_rad),
                 core::rad_to_mgon(n.sigmas.pitch_rad), core::rad_to_mgon(n.sigmas.heading_rad));
    ++rows;
  }
};

std::size_t write_nav_csv(const fs::path& recording, const fs::path& out, Digits digits) {
  rec::RecordingReader reader;
  std::string error;
  if (!reader.open(recording.string(), &error)) return 0;
  NavCsv sink;
  sink.digits = digits;
  sink.file = std::fopen(out.c_str(), "w");
  if (sink.file == nullptr) return 0;
  std::fprintf(sink.file,
               "gps_week,time_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,"
               "heading_deg,sigma_north_m,sigma_east_m,sigma_down_m,sigma_roll_mgon,"
               "sigma_pitch_mgon,sigma_heading_mgon\n");
  auto decoders =
      std::make_unique<core::decode::DecoderSet>(core::decode::ProtocolSelection::kNovatel);
  rec::Record r;
  while (reader.next(r)) {
    if (r.kind == rec::RecordKind::kBytes) decoders->feed(r.bytes.data(), r.bytes.size(), sink);
  }
  std::fclose(sink.file);
  return sink.rows;
}

class RecordingEvents : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("georef_traj_recording_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    int rc = -1;
    const std::string out = run_command_merged(
        std::string(GEOREF_SIMSTREAM_EXE) + " --duration-s 20 --camera-delay-ms 1.25 " +
            "--exposure-ms 5 --out " + (dir_ / "sim").string(),
        &rc);
    ASSERT_EQ(rc, 0) << out;
    std::ofstream(dir_ / "calibration.json") << kCalibration;
    setup_bytes_ =
        write_daemon_recording(dir_ / "sim" / "flight.grec", flight(), dir_, daemon_config(dir_));
    ASSERT_GT(setup_bytes_, 0u);
    ASSERT_EQ(write_nav_csv(flight(), nav(), Digits::kFull), 4001u);  // 20 s at 200 Hz, both ends
    ASSERT_EQ(write_nav_csv(flight(), dir_ / "nav_printed.csv", Digits::kPrinted), 4001u);
    const std::string replayed =
        georef("replay " + flight().string() + " -o " + (dir_ / "rt.csv").string(), &rc);
    ASSERT_EQ(rc, 0) << replayed;
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path flight() const { return dir_ / "flight.grec"; }
  fs::path nav() const { return dir_ / "nav.csv"; }
  std::string georef(const std::string& args, int* rc) const {
    return run_command_merged(std::string(GEOREF_GEOREF_EXE) + " " + args, rc);
  }
  // The post-processed run: the flight's navigation as the trajectory, the recording as events.
  std::string eo(const fs::path& events, const std::string& extra, const fs::path& out, int* rc,
                 const fs::path& trajectory = {}) const {
    return georef("eo --trajectory " + (trajectory.empty() ? nav() : trajectory).string() +
                      " --events " + events.string() + " --calibration " +
                      (dir_ / "calibration.json").string() + " --origin 45.2,9.15 " + extra +
                      " -o " + out.string(),
                  rc);
  }

  fs::path dir_;
  std::uint64_t setup_bytes_ = 0;
};

double ecef_distance_m(const CsvTable& a, std::size_t ra, const CsvTable& b, std::size_t rb,
                       const char* lat, const char* lon, const char* h) {
  const GeographicLib::Geocentric& earth = GeographicLib::Geocentric::WGS84();
  double xa, ya, za, xb, yb, zb;
  earth.Forward(a.number(ra, a.column(lat)), a.number(ra, a.column(lon)), a.number(ra, a.column(h)),
                xa, ya, za);
  earth.Forward(b.number(rb, b.column(lat)), b.number(rb, b.column(lon)), b.number(rb, b.column(h)),
                xb, yb, zb);
  return std::hypot(xa - xb, ya - yb, za - zb);
}

// The worst differences of the printed poses, post-processed row r against real-time row r + 1
// (the real-time log's first row is the event eo leaves out).
struct PoseDifferences {
  double imu_m = 0, camera_m = 0, L_m = 0;  // ECEF distances; L: per-axis worst
  double rph_deg = 0, opk_deg = 0;          // per-angle worst
  double vn_mps = 0, ve_mps = 0, vd_mps = 0;
};

PoseDifferences pose_differences(const CsvTable& ppk, const CsvTable& rt) {
  PoseDifferences d;
  const auto worst = [&](double& w, std::size_t r, const char* c) {
    w = std::max(w, std::abs(ppk.number(r, ppk.column(c)) - rt.number(r + 1, rt.column(c))));
  };
  for (std::size_t r = 0; r < ppk.rows(); ++r) {
    d.imu_m = std::max(d.imu_m, ecef_distance_m(ppk, r, rt, r + 1, "lat_deg", "lon_deg", "h_m"));
    d.camera_m = std::max(
        d.camera_m, ecef_distance_m(ppk, r, rt, r + 1, "cam_lat_deg", "cam_lon_deg", "cam_h_m"));
    for (const char* c : {"x_L_m", "y_L_m", "z_L_m"}) worst(d.L_m, r, c);
    for (const char* c : {"roll_deg", "pitch_deg", "heading_deg"}) worst(d.rph_deg, r, c);
    for (const char* c : {"omega_deg", "phi_deg", "kappa_deg"}) worst(d.opk_deg, r, c);
    worst(d.vn_mps, r, "vn_mps");
    worst(d.ve_mps, r, "ve_mps");
    worst(d.vd_mps, r, "vd_mps");
  }
  return d;
}

// Event and mid-exposure times to the printed ns, and the recording's event numbers: the pulse is
// the replayed edge's own time whatever the trajectory.
void expect_same_events(const CsvTable& ppk, const CsvTable& rt) {
  ASSERT_EQ(rt.rows(), 11u);  // the early edge (image 1) and the simulator's 10 exposures
  EXPECT_EQ(rt.text(0, rt.column("pulse_time_s")), "");
  EXPECT_NE(rt.text(0, rt.column("flags")).find("clock-none"), std::string::npos);
  ASSERT_EQ(ppk.rows(), 10u);
  for (std::size_t r = 0; r < ppk.rows(); ++r) {
    for (const char* column : {"image", "pulse_gps_week", "pulse_time_s", "gps_week", "time_s"}) {
      EXPECT_EQ(ppk.text(r, ppk.column(column)), rt.text(r + 1, rt.column(column)))
          << column << ", image " << rt.text(r + 1, 0);
    }
    // Mid-exposure = pulse + the recorded delay + half the recorded exposure (times to 1 ns).
    const double dt_ms =
        (ppk.number(r, ppk.column("time_s")) - ppk.number(r, ppk.column("pulse_time_s"))) * 1e3;
    EXPECT_NEAR(dt_ms, kDelayMs + kExposureMs / 2, 2e-6);
    EXPECT_EQ(ppk.text(r, ppk.column("source")), "mark1");
    EXPECT_EQ(ppk.text(r, ppk.column("flags")), "");
  }
}

// The full-precision navigation is the pipeline's history itself: the same interpolation of the
// same samples at the same times, so every printed digit of the pose agrees.
TEST_F(RecordingEvents, SameEventsAndPoseAsTheRealTimeLog) {
  int rc = -1;
  const std::string out = eo(flight(), "", dir_ / "ppk.csv", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("\n  events from the recording: camera delay 1.25 ms (recorded), exposure 5 "
                     "ms (recorded); 1 without a GPS time left out (the first: event 1)\n"),
            std::string::npos)
      << out;
  const CsvTable rt = CsvTable::read((dir_ / "rt.csv").string());
  const CsvTable ppk = CsvTable::read((dir_ / "ppk.csv").string());
  expect_same_events(ppk, rt);
  ASSERT_EQ(ppk.rows(), 10u);
  for (std::size_t r = 0; r < ppk.rows(); ++r) {
    for (const char* column : {"lat_deg",
                               "lon_deg",
                               "h_m",
                               "roll_deg",
                               "pitch_deg",
                               "heading_deg",
                               "vn_mps",
                               "ve_mps",
                               "vd_mps",
                               "wx_dps",
                               "wy_dps",
                               "wz_dps",
                               "sigma_north_m",
                               "sigma_east_m",
                               "sigma_down_m",
                               "sigma_roll_mgon",
                               "sigma_pitch_mgon",
                               "sigma_heading_mgon",
                               "x_L_m",
                               "y_L_m",
                               "z_L_m",
                               "cam_lat_deg",
                               "cam_lon_deg",
                               "cam_h_m",
                               "omega_deg",
                               "phi_deg",
                               "kappa_deg"}) {
      EXPECT_EQ(ppk.text(r, ppk.column(column)), rt.text(r + 1, rt.column(column)))
          << column << ", image " << rt.text(r + 1, 0);
    }
  }
}

// The navigation as an export prints it (Digits::kPrinted): the samples differ from the history
// by their rounding, at most 0.5e-10 deg in latitude and longitude (5.6 and 3.9 um at 45 deg),
// 0.05 mm in height, 0.05 mm/s in velocity, 0.5e-9 deg per angle. The Hermite position weights
// are in [0, 1] and sum to 1, so the interpolated position is off by no more than a sample, per
// axis (the velocity terms add < 0.1 um over 5 ms); both EO logs then round again, adding up to
// one unit of each printed digit between them. Bounds: IMU and camera (lever arm 1.6 m: the
// attitude's 3e-11 rad moves it 5e-11 m) 0.5e-10 + 1e-10 deg and 0.05 + 0.1 mm: 0.152 mm; L per
// axis 0.05 + 0.1 mm; each angle 3 x 0.5e-9 + 1e-9 deg. The velocity is the interpolant's
// derivative: the position step's rounding (2 x 0.05 mm in height) over the 5 ms interval, times
// the derivative weight's peak 1.5, gives 30 mm/s down (3.3 north, 2.4 east), plus 0.1 mm/s from
// the velocities' weights (<= 1) and 0.1 mm/s printing.
TEST_F(RecordingEvents, PrintedTrajectoryWithinItsRounding) {
  int rc = -1;
  const std::string out = eo(flight(), "", dir_ / "ppk.csv", &rc, dir_ / "nav_printed.csv");
  ASSERT_EQ(rc, 0) << out;
  const CsvTable rt = CsvTable::read((dir_ / "rt.csv").string());
  const CsvTable ppk = CsvTable::read((dir_ / "ppk.csv").string());
  expect_same_events(ppk, rt);
  const PoseDifferences d = pose_differences(ppk, rt);
  std::printf(
      "worst differences: IMU %.3g m, camera %.3g m, L %.3g m, rph %.3g deg, opk %.3g deg, "
      "velocity NED %.3g %.3g %.3g m/s\n",
      d.imu_m, d.camera_m, d.L_m, d.rph_deg, d.opk_deg, d.vn_mps, d.ve_mps, d.vd_mps);
  EXPECT_LE(d.imu_m, 1.52e-4);
  EXPECT_LE(d.camera_m, 1.52e-4);
  EXPECT_LE(d.L_m, 1.5e-4 + 1e-9);
  EXPECT_LE(d.rph_deg, 2.5e-9 + 1e-12);
  EXPECT_LE(d.opk_deg, 2.5e-9 + 1e-12);
  EXPECT_LE(d.vn_mps, 3.3e-3 + 2e-4);
  EXPECT_LE(d.ve_mps, 2.4e-3 + 2e-4);
  EXPECT_LE(d.vd_mps, 30e-3 + 2e-4);
  // The rounding does show (else this test compared the full-precision trajectory again); this
  // flight gives one printed unit (0.1 mm, 1e-9 deg) and 16 mm/s down.
  EXPECT_GT(d.imu_m, 0.0);
  EXPECT_GT(d.vd_mps, 0.0);
}

// Options win over the recorded timing, each on its own: only the mid-exposure time moves.
TEST_F(RecordingEvents, OptionsOverrideTheRecordedTiming) {
  int rc = -1;
  std::string out = eo(flight(), "--camera-delay-ms 0 --exposure-ms 0", dir_ / "zero.csv", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("camera delay 0 ms (as given), exposure 0 ms (as given)"), std::string::npos)
      << out;
  const CsvTable zero = CsvTable::read((dir_ / "zero.csv").string());
  ASSERT_EQ(zero.rows(), 10u);
  for (std::size_t r = 0; r < zero.rows(); ++r) {
    EXPECT_EQ(zero.text(r, zero.column("time_s")), zero.text(r, zero.column("pulse_time_s")));
  }
  out = eo(flight(), "--exposure-ms 2", dir_ / "mixed.csv", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("camera delay 1.25 ms (recorded), exposure 2 ms (as given)"),
            std::string::npos)
      << out;
  const CsvTable mixed = CsvTable::read((dir_ / "mixed.csv").string());
  const CsvTable rt = CsvTable::read((dir_ / "rt.csv").string());
  ASSERT_EQ(mixed.rows(), 10u);
  for (std::size_t r = 0; r < mixed.rows(); ++r) {
    EXPECT_EQ(mixed.text(r, mixed.column("pulse_time_s")),
              rt.text(r + 1, rt.column("pulse_time_s")));
    const double dt_ms =
        (mixed.number(r, mixed.column("time_s")) - mixed.number(r, mixed.column("pulse_time_s"))) *
        1e3;
    EXPECT_NEAR(dt_ms, 1.25 + 1.0, 2e-6);
  }
}

// One line each, exit 1 (bad input), and no EO log left behind.
TEST_F(RecordingEvents, RecordingsWithoutWhatEoNeeds) {
  int rc = -1;
  // The simulator's own recording: no georefd configuration.
  const fs::path bare = dir_ / "sim" / "flight.grec";
  std::string out = eo(bare, "", dir_ / "x.csv", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_EQ(out, "georef eo: " + bare.string() +
                     ": the recording holds no georefd configuration (camera source, clock, "
                     "delays); `georef replay --origin LAT,LON` gives its EO log, which serves as "
                     "--events\n");
  // Cut right after its file header: no configuration either.
  const fs::path header_only = dir_ / "header_only.grec";
  fs::copy_file(flight(), header_only);
  fs::resize_file(header_only, 128);
  out = eo(header_only, "", dir_ / "x.csv", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find(header_only.string() + ": the recording holds no georefd configuration"),
            std::string::npos)
      << out;
  // Cut after the start-up blobs: the configuration, and no event at all.
  const fs::path setup_only = dir_ / "setup_only.grec";
  fs::copy_file(flight(), setup_only);
  fs::resize_file(setup_only, setup_bytes_);
  out = eo(setup_only, "", dir_ / "x.csv", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_EQ(out, "georef eo: " + setup_only.string() +
                     ": the recording has no camera event with a GPS time\n");
  // A recorded configuration the parser refuses: its own file:line message.
  const fs::path refused = dir_ / "refused.grec";
  ASSERT_GT(write_daemon_recording(dir_ / "sim" / "flight.grec", refused, dir_,
                                   daemon_config(dir_) + "[frame2]\nx = 1\n"),
            0u);
  out = eo(refused, "", dir_ / "x.csv", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_NE(out.find("georef eo: " + refused.string() + ": recorded "), std::string::npos) << out;
  // Neither a recording nor a CSV: the first 7 bytes of the magic are not a recording.
  const fs::path neither = dir_ / "neither.bin";
  fs::copy_file(flight(), neither);
  fs::resize_file(neither, 7);
  out = eo(neither, "", dir_ / "x.csv", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_EQ(out, "georef eo: " + neither.string() +
                     ": no time_s column (GPS seconds of week of each pulse)\n");
  EXPECT_FALSE(fs::exists(dir_ / "x.csv"));
}

}  // namespace
