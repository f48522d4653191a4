// The quick-start job until the daemon exists: replays a recorded flight folder (nav.csv with
// host arrival times, pps.csv, edges.csv, sample.json, calibration.json) through the on-board core
// in host-time order -- clock model, navigation history, georeferencer -- writes the EO log, and,
// when the folder has truth_eo.csv, reports the error of every exposure against it.
// Usage: georef-replay-sample DIR [--out OUT_DIR] [--max-mm MM] [--max-mgon MGON]
// Exit 1 if an exposure of truth_eo.csv has no pose, or the worst error exceeds a given bound.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "georef/core/georeferencer.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/host/project/csv_table.hpp"

namespace {

using namespace georef;
using core::GpsTime;
using host::project::CsvTable;

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Failure(path.string() + ": cannot open for reading");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Failure(path.string() + ": " + e.what());
  }
}

double json_number(const nlohmann::json& j, const std::string& key, const std::string& file) {
  if (!j.contains(key) || !j[key].is_number())
    throw Failure(file + ": '" + key + "' must be a number");
  return j[key].get<double>();
}

std::vector<double> json_triple(const nlohmann::json& j, const std::string& key,
                                const std::string& file) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3) {
    throw Failure(file + ": '" + key + "' must be an array of 3 numbers");
  }
  std::vector<double> out;
  for (const auto& v : j[key]) {
    if (!v.is_number()) throw Failure(file + ": '" + key + "' must be an array of 3 numbers");
    out.push_back(v.get<double>());
  }
  return out;
}

GpsTime week_time(const CsvTable& t, std::size_t row, std::size_t week_col, std::size_t tow_col) {
  const long long week = t.integer(row, week_col);
  const auto time =
      core::gps_time_from_week_seconds(static_cast<std::int32_t>(week), t.number(row, tow_col));
  if (!time) throw Failure(t.where(row) + ": GPS week/time out of range");
  return *time;
}

core::NavStatus parse_status(const CsvTable& t, std::size_t row, std::size_t col) {
  const std::string s(t.text(row, col));
  for (auto status : {core::NavStatus::kInvalid, core::NavStatus::kAligning,
                      core::NavStatus::kDegraded, core::NavStatus::kGood}) {
    if (s == core::to_string(status)) return status;
  }
  throw Failure(t.where(row) + ": column 'status': '" + s +
                "' is not one of invalid, aligning, degraded, good");
}

// Writes the CSV rows of every record and keeps the records for the comparison.
struct FileSink : core::EoSink {
  std::string text;
  std::vector<core::EoRecord> records;
  void on_eo(const core::EoRecord& record) override {
    char row[1024];
    const std::size_t n = firmware::format_eo_csv_row(record, row, sizeof row);
    text.append(row, n);
    text.push_back('\n');
    records.push_back(record);
  }
};

void write_atomically(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) throw Failure(tmp.string() + ": write failed");
  }
  std::filesystem::rename(tmp, path);
}

// Bounds on the worst error against truth_eo.csv (infinite: report only).
struct Bounds {
  double max_mm = std::numeric_limits<double>::infinity();
  double max_mgon = std::numeric_limits<double>::infinity();
  bool given() const { return std::isfinite(max_mm) || std::isfinite(max_mgon); }
};

int run(const std::filesystem::path& dir, const std::filesystem::path& out_dir,
        const Bounds& bounds) {
  const nlohmann::json sample = read_json(dir / "sample.json");
  const nlohmann::json calibration = read_json(dir / "calibration.json");
  const std::string sample_file = (dir / "sample.json").string();
  const std::string calibration_file = (dir / "calibration.json").string();

  core::GeoreferencerConfig config;
  config.origin_lat_rad = core::deg_to_rad(json_number(sample, "origin_lat_deg", sample_file));
  config.origin_lon_rad = core::deg_to_rad(json_number(sample, "origin_lon_deg", sample_file));
  config.camera_delay_ns = std::llround(json_number(sample, "camera_delay_ms", sample_file) * 1e6);
  config.exposure_ns = std::llround(json_number(sample, "exposure_ms", sample_file) * 1e6);
  config.grid_enabled = sample.value("grid", "") == "utm";
  const auto opk = json_triple(calibration, "boresight_opk_deg", calibration_file);
  const auto lever = json_triple(calibration, "lever_arm_m", calibration_file);
  config.mount.boresight = core::OmegaPhiKappa{core::deg_to_rad(opk[0]), core::deg_to_rad(opk[1]),
                                               core::deg_to_rad(opk[2])};
  config.mount.lever_b = Eigen::Vector3d(lever[0], lever[1], lever[2]);

  FileSink sink;
  auto georef = std::make_unique<core::Georeferencer>();
  if (const core::ConfigCheck c = georef->configure(config, sink); !c.ok()) {
    throw Failure(sample_file + ": " + c.field + ": expected " + c.expected);
  }

  const CsvTable nav = CsvTable::read((dir / "nav.csv").string());
  const CsvTable pps = CsvTable::read((dir / "pps.csv").string());
  const CsvTable edges = CsvTable::read((dir / "edges.csv").string());

  // Everything in the order the host saw it (ties: PPS, then navigation, then edges).
  struct Input {
    std::int64_t t_mono_ns;
    int kind;  // 0 pps, 1 nav, 2 edge
    std::size_t row;
  };
  std::vector<Input> inputs;
  const std::size_t nav_arrival = nav.column("arrival_mono_ns");
  for (std::size_t r = 0; r < nav.rows(); ++r)
    inputs.push_back({nav.integer(r, nav_arrival), 1, r});
  const std::size_t pps_mono = pps.column("t_mono_ns");
  for (std::size_t r = 0; r < pps.rows(); ++r) inputs.push_back({pps.integer(r, pps_mono), 0, r});
  const std::size_t edge_mono = edges.column("t_mono_ns");
  for (std::size_t r = 0; r < edges.rows(); ++r) {
    inputs.push_back({edges.integer(r, edge_mono), 2, r});
  }
  std::stable_sort(inputs.begin(), inputs.end(), [](const Input& a, const Input& b) {
    return a.t_mono_ns != b.t_mono_ns ? a.t_mono_ns < b.t_mono_ns : a.kind < b.kind;
  });

  const std::size_t c_week = nav.column("gps_week"), c_tow = nav.column("time_s");
  const std::size_t c_lat = nav.column("lat_deg"), c_lon = nav.column("lon_deg"),
                    c_h = nav.column("h_m");
  const std::size_t c_vn = nav.column("vn_mps"), c_ve = nav.column("ve_mps"),
                    c_vd = nav.column("vd_mps");
  const std::size_t c_roll = nav.column("roll_deg"), c_pitch = nav.column("pitch_deg"),
                    c_heading = nav.column("heading_deg"), c_status = nav.column("status");
  const std::size_t p_week = pps.column("gps_week"), p_tow = pps.column("time_s");
  std::size_t rejected_nav = 0;
  for (const Input& in : inputs) {
    if (in.kind == 0) {
      georef->push_pps(in.t_mono_ns, week_time(pps, in.row, p_week, p_tow));
    } else if (in.kind == 2) {
      georef->push_edge(in.t_mono_ns);
    } else {
      core::NavSample s;
      s.t_gps = week_time(nav, in.row, c_week, c_tow);
      s.position =
          core::Geodetic{core::deg_to_rad(nav.number(in.row, c_lat)),
                         core::deg_to_rad(nav.number(in.row, c_lon)), nav.number(in.row, c_h)};
      s.v_n_mps = Eigen::Vector3d(nav.number(in.row, c_vn), nav.number(in.row, c_ve),
                                  nav.number(in.row, c_vd));
      s.attitude = core::RollPitchHeading{core::deg_to_rad(nav.number(in.row, c_roll)),
                                          core::deg_to_rad(nav.number(in.row, c_pitch)),
                                          core::deg_to_rad(nav.number(in.row, c_heading))};
      s.status = parse_status(nav, in.row, c_status);
      if (georef->push_nav(s) != core::NavPushResult::kAccepted) ++rejected_nav;
      // The daemon's timer: release events the navigation will never bracket.
      georef->advance_to(s.t_gps);
    }
  }
  georef->flush();

  std::filesystem::create_directories(out_dir);
  const std::filesystem::path eo_path = out_dir / "eo.csv";
  write_atomically(eo_path, std::string(firmware::eo_csv_header()) + "\n" + sink.text);

  std::size_t posed = 0, flagged = 0;
  for (const auto& r : sink.records) {
    posed += r.has_pose() ? 1 : 0;
    flagged += r.flags != 0 ? 1 : 0;
  }
  const auto& clock = georef->clock();
  std::printf("replayed %s: %zu navigation solutions (%zu rejected), %zu PPS, %zu camera pulses\n",
              dir.string().c_str(), nav.rows(), rejected_nav, pps.rows(), edges.rows());
  std::printf(
      "  -> %zu EO records, %zu with pose, %zu flagged; clock drift %.3f ppm, "
      "residual %.0f ns over %zu PPS\n",
      sink.records.size(), posed, flagged, clock.drift_ppm(), clock.residual_sigma_ns(),
      clock.fit_pairs());
  std::printf("  -> wrote %s\n", eo_path.string().c_str());

  if (!std::filesystem::exists(dir / "truth_eo.csv")) {
    if (bounds.given())
      throw Failure((dir / "truth_eo.csv").string() + ": needed by --max-mm/--max-mgon");
    return 0;
  }
  const CsvTable truth = CsvTable::read((dir / "truth_eo.csv").string());
  const std::size_t t_image = truth.column("image");
  const std::size_t tx = truth.column("x_L_m"), ty = truth.column("y_L_m"),
                    tz = truth.column("z_L_m");
  const std::size_t tw = truth.column("omega_deg"), tp = truth.column("phi_deg"),
                    tk = truth.column("kappa_deg");
  double worst_position_m = 0.0, worst_attitude_rad = 0.0;
  std::size_t compared = 0;
  for (std::size_t r = 0; r < truth.rows(); ++r) {
    const auto image = static_cast<std::size_t>(truth.integer(r, t_image));
    if (image == 0 || image > sink.records.size())
      throw Failure(truth.where(r) + ": no such image in the EO log");
    const core::EoRecord& eo = sink.records[image - 1];
    if (!eo.has_pose()) continue;
    const Eigen::Vector3d p(truth.number(r, tx), truth.number(r, ty), truth.number(r, tz));
    const core::OmegaPhiKappa opk_true{core::deg_to_rad(truth.number(r, tw)),
                                       core::deg_to_rad(truth.number(r, tp)),
                                       core::deg_to_rad(truth.number(r, tk))};
    worst_position_m = std::max(worst_position_m, (eo.p_c_L - p).norm());
    worst_attitude_rad = std::max(
        worst_attitude_rad, core::rotation_angle_between(eo.R_L_c, core::R_from_opk(opk_true)));
    ++compared;
  }
  std::printf(
      "  -> against truth_eo.csv (%zu exposures): worst projection centre %.3f mm, "
      "worst attitude %.4f mgon\n",
      compared, worst_position_m * 1e3, core::rad_to_mgon(worst_attitude_rad));
  const bool within = worst_position_m * 1e3 <= bounds.max_mm &&
                      core::rad_to_mgon(worst_attitude_rad) <= bounds.max_mgon;
  if (!within) {
    std::printf("  -> FAILED: beyond the bounds (%g mm, %g mgon)\n", bounds.max_mm,
                bounds.max_mgon);
  }
  if (compared != truth.rows()) {
    std::printf("  -> FAILED: %zu of %zu exposures of truth_eo.csv have no pose\n",
                truth.rows() - compared, truth.rows());
  }
  return compared == truth.rows() && within ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::cout << "usage: georef-replay-sample DIR [--out OUT_DIR] [--max-mm MM] [--max-mgon MGON]\n"
                 "Replays a flight folder (nav.csv, pps.csv, edges.csv, sample.json,\n"
                 "calibration.json) through the on-board core and writes OUT_DIR/eo.csv\n"
                 "(default OUT_DIR: out/<name of DIR>). With truth_eo.csv in DIR, reports the\n"
                 "error of every exposure against it; exit 1 if one has no pose or the worst\n"
                 "error exceeds --max-mm (projection centre) or --max-mgon (attitude).\n";
    return args.empty() ? 2 : 0;
  }
  const std::filesystem::path dir = args[0];
  std::filesystem::path out_dir = std::filesystem::path("out") / dir.filename();
  Bounds bounds;
  // A bound: a number >= 0, or nothing (usage error).
  const auto bound = [](const std::string& text, double& out) {
    char* end = nullptr;
    out = std::strtod(text.c_str(), &end);
    return !text.empty() && *end == '\0' && out >= 0.0;
  };
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--out" && i + 1 < args.size()) {
      out_dir = args[++i];
    } else if (args[i] == "--max-mm" && i + 1 < args.size() && bound(args[i + 1], bounds.max_mm)) {
      ++i;
    } else if (args[i] == "--max-mgon" && i + 1 < args.size() &&
               bound(args[i + 1], bounds.max_mgon)) {
      ++i;
    } else {
      std::cerr << "georef-replay-sample: unknown argument or bad value at '" << args[i]
                << "' (see --help)\n";
      return 2;
    }
  }
  try {
    return run(dir, out_dir, bounds);
  } catch (const std::exception& e) {
    std::cerr << "georef-replay-sample: " << e.what() << "\n";
    return 1;
  }
}
