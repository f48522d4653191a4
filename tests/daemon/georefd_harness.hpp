// The real georefd binary against simulated streams: georef-simstream writes a flight as a
// recording with its truth, georef-play plays it into a pty and an edge FIFO at the original
// timing, georefd reads them, and the EO log is compared with the truth.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/process.hpp"
#include "georef/core/geodetic.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"

namespace georef::test {

inline const std::string kGeorefd = GEOREFD_PATH;
inline const std::string kSimstream = GEOREF_SIMSTREAM_PATH;
inline const std::string kPlayer = GEOREF_PLAY_PATH;
inline const std::string kGeoref = GEOREF_CLI_PATH;
inline const std::string kGeorefdAllocCount = GEOREFD_ALLOC_COUNT_PATH;

/// A CSV with a header (lines starting with '#' skipped); values by column name.
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> rows;

  static Table read(const std::string& path) {
    Table t;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> cells;
      std::string cell;
      std::istringstream s(line);
      while (std::getline(s, cell, ',')) cells.push_back(cell);
      if (!line.empty() && line.back() == ',') cells.emplace_back();
      if (t.names.empty()) {
        t.names = cells;
      } else {
        t.rows.push_back(cells);
      }
    }
    return t;
  }
  [[nodiscard]] std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  [[nodiscard]] const std::string& at(std::size_t row, const std::string& name) const {
    return rows[row][column(name)];
  }
  [[nodiscard]] double number(std::size_t row, const std::string& name) const {
    return std::stod(at(row, name));
  }
};

/// CLOCK_MONOTONIC in ns (the daemon's host time base).
inline std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// A fresh working directory for one test.
inline std::string fresh_dir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(GEOREF_BINARY_DIR) / "tests-tmp" / "daemon" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "rec");
  return dir.string();
}

struct DaemonSetup {
  std::string dir;
  std::string protocol = "novatel";
  std::string camera_source = "edge-fifo";  // or "marks"
  std::string pps_source = "edge-fifo";     // or "none"
  std::string format = "csv";
  double delay_ms = 2.0;
  double exposure_ms = 3.0;
  double origin_lat_deg = 45.2;
  double origin_lon_deg = 9.15;
  double flush_interval_ms = 100.0;
  bool feed = false;
  double status_interval_s = 0.0;
  std::string binary = kGeorefd;
  std::string extra;           // appended TOML
  std::string receiver_extra;  // TOML lines for [receiver] (e.g. "read_batch_ms = 0\n")

  [[nodiscard]] std::string eo_path() const {
    return dir + (format == "csv" ? "/eo.csv" : "/eo.jsonl");
  }
  [[nodiscard]] std::string config_path() const { return dir + "/georefd.toml"; }
  [[nodiscard]] std::string pty() const { return dir + "/nav.pty"; }
  [[nodiscard]] std::string edges() const { return dir + "/edges.fifo"; }
  [[nodiscard]] std::string socket() const { return dir + "/eo.sock"; }

  void write_config() const {
    std::ofstream f(config_path());
    f << "[receiver]\npath = \"" << pty() << "\"\nkind = \"fd\"\nprotocol = \"" << protocol
      << "\"\n"
      << receiver_extra << "\n[camera]\nsource = \"" << camera_source << "\"\n";
    if (camera_source == "edge-fifo") f << "fifo = \"" << edges() << "\"\nfifo_line = 0\n";
    f << "delay_ms = " << delay_ms << "\nexposure_ms = " << exposure_ms << "\n\n[pps]\nsource = \""
      << pps_source << "\"\n";
    if (pps_source == "edge-fifo") f << "fifo = \"" << edges() << "\"\nfifo_line = 1\n";
    f.precision(12);
    f << "\n[frame]\norigin_lat_deg = " << origin_lat_deg << "\norigin_lon_deg = " << origin_lon_deg
      << "\n\n[output]\neo_log = \"" << eo_path() << "\"\nformat = \"" << format
      << "\"\nstatus_interval_s = " << status_interval_s << "\n";
    if (feed) f << "feed_socket = \"" << socket() << "\"\n";
    f << "\n[recorder]\ndirectory = \"" << dir
      << "/rec\"\nflush_interval_ms = " << flush_interval_ms << "\n"
      << extra;
  }

  /// The one recording the daemon wrote.
  [[nodiscard]] std::string recording() const {
    for (const auto& e : std::filesystem::directory_iterator(dir + "/rec")) {
      return e.path().string();
    }
    return {};
  }
};

/// Simulates `duration_s` of flight into dir/sim (flight.grec, truth.csv); true on success.
inline bool simulate(const std::string& dir, double duration_s,
                     const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {kSimstream, "--duration-s", std::to_string(duration_s), "--out",
                                   dir + "/sim"};
  args.insert(args.end(), extra.begin(), extra.end());
  return run(args, dir + "/simstream.log") == 0;
}

/// Position (m) and attitude (mgon) differences of the EO log's IMU solution from the truth at
/// the same exposure, matched by number.
struct TruthComparison {
  std::size_t compared = 0;
  std::size_t missing = 0;  // truth exposures without an EO record
  std::size_t without_pose = 0;
  double worst_position_m = 0.0;
  double worst_attitude_mgon = 0.0;
  double worst_mid_time_ns = 0.0;
};

inline TruthComparison compare_with_truth(const Table& eo, const Table& truth) {
  TruthComparison out;
  std::map<long, std::size_t> by_number;
  for (std::size_t r = 0; r < eo.rows.size(); ++r) by_number[std::stol(eo.at(r, "image"))] = r;
  for (std::size_t t = 0; t < truth.rows.size(); ++t) {
    const long number = std::stol(truth.at(t, "number"));
    const auto it = by_number.find(number);
    if (it == by_number.end()) {
      ++out.missing;
      continue;
    }
    const std::size_t r = it->second;
    if (eo.at(r, "lat_deg").empty()) {
      ++out.without_pose;
      continue;
    }
    ++out.compared;
    const auto geodetic = [](const Table& tab, std::size_t row) {
      return core::Geodetic{core::deg_to_rad(tab.number(row, "lat_deg")),
                            core::deg_to_rad(tab.number(row, "lon_deg")), tab.number(row, "h_m")};
    };
    const auto attitude = [](const Table& tab, std::size_t row) {
      return core::R_n_b_from_rph(
          core::RollPitchHeading{core::deg_to_rad(tab.number(row, "roll_deg")),
                                 core::deg_to_rad(tab.number(row, "pitch_deg")),
                                 core::deg_to_rad(tab.number(row, "heading_deg"))});
    };
    const double dp =
        (core::ecef_from_geodetic(geodetic(eo, r)) - core::ecef_from_geodetic(geodetic(truth, t)))
            .norm();
    const double da =
        core::rad_to_mgon(core::rotation_angle_between(attitude(eo, r), attitude(truth, t)));
    const double dt_ns = std::abs(eo.number(r, "time_s") - truth.number(t, "mid_time_s")) * 1e9;
    out.worst_position_m = std::max(out.worst_position_m, dp);
    out.worst_attitude_mgon = std::max(out.worst_attitude_mgon, da);
    out.worst_mid_time_ns = std::max(out.worst_mid_time_ns, dt_ns);
  }
  return out;
}

/// Counts the EO records whose flags contain `flag`.
inline std::size_t count_flag(const Table& eo, const std::string& flag) {
  std::size_t n = 0;
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    n += eo.at(r, "flags").find(flag) != std::string::npos ? 1 : 0;
  }
  return n;
}

/// The number just before `key` in the daemon's last status line ("0 reopens" -> 0), or -1.
inline long status_number(const std::string& log, const std::string& key) {
  const std::size_t line = log.rfind("georefd: up ");
  if (line == std::string::npos) return -1;
  const std::size_t at = log.find(" " + key, line);
  if (at == std::string::npos) return -1;
  std::size_t begin = at;
  while (begin > line && std::isdigit(static_cast<unsigned char>(log[begin - 1]))) --begin;
  if (begin == at) return -1;
  return std::strtol(log.c_str() + begin, nullptr, 10);
}

}  // namespace georef::test
