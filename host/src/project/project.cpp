#include "georef/host/project/project.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "georef/core/units.hpp"
#include "georef/host/interchange/crs.hpp"
#include "georef/host/project/camera_json.hpp"
#include "georef/host/project/csv_table.hpp"

namespace georef::host::project {
namespace fs = std::filesystem;
using core::deg_to_rad;
using core::mgon_to_rad;
using core::rad_to_deg;

namespace {

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

// ---------------------------------------------------------------------------------------------
// JSON helpers: every message is "file: 'key': expected ...".

nlohmann::json read_json_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ProjectError(path.string() + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    throw ProjectError(path.string() + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw ProjectError(path.string() + ": expected a JSON object");
  return j;
}

double json_number(const nlohmann::json& j, const fs::path& path, const std::string& key,
                   const char* expected) {
  if (!j.contains(key) || !j[key].is_number() || !std::isfinite(j[key].get<double>())) {
    throw ProjectError(path.string() + ": '" + key + "': expected " + expected);
  }
  return j[key].get<double>();
}

std::array<double, 2> json_pair(const nlohmann::json& j, const fs::path& path,
                                const std::string& key, const char* expected) {
  const auto fail = [&]() {
    throw ProjectError(path.string() + ": '" + key + "': expected " + expected);
  };
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 2) fail();
  std::array<double, 2> out{};
  for (std::size_t i = 0; i < 2; ++i) {
    if (!j[key][i].is_number()) fail();
    out[i] = j[key][i].get<double>();
    if (!std::isfinite(out[i])) fail();
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// CSV helpers.

std::string column_error(const CsvTable& t, std::size_t row, std::size_t col,
                         const std::string& what) {
  return t.where(row) + ": column '" + t.header().at(col) + "': " + what;
}

// A required text field that must not be empty.
std::string required_text(const CsvTable& t, std::size_t row, std::size_t col) {
  std::string s(t.text(row, col));
  if (s.empty()) throw ProjectError(column_error(t, row, col, "empty"));
  return s;
}

double required_number(const CsvTable& t, std::size_t row, std::size_t col) {
  if (t.text(row, col).empty()) throw ProjectError(column_error(t, row, col, "empty"));
  try {
    return t.number(row, col);
  } catch (const CsvError& e) {
    throw ProjectError(e.what());
  }
}

double number_in(const CsvTable& t, std::size_t row, std::size_t col, double lo, double hi) {
  const double v = required_number(t, row, col);
  if (v < lo || v > hi) {
    throw ProjectError(column_error(
        t, row, col,
        number_text(v) + " is out of range [" + number_text(lo) + ", " + number_text(hi) + "]"));
  }
  return v;
}

// An optional column (npos) or an empty field gives nullopt.
std::optional<double> optional_number(const CsvTable& t, std::size_t row, std::size_t col) {
  if (col == CsvTable::npos || t.text(row, col).empty()) return std::nullopt;
  return required_number(t, row, col);
}

std::optional<double> optional_positive(const CsvTable& t, std::size_t row, std::size_t col) {
  const std::optional<double> v = optional_number(t, row, col);
  if (v && !(*v > 0.0)) {
    throw ProjectError(column_error(t, row, col, number_text(*v) + " must be > 0"));
  }
  return v;
}

CsvTable read_table(const fs::path& path) {
  try {
    return CsvTable::read(path.string());
  } catch (const CsvError& e) {
    throw ProjectError(e.what());
  }
}

std::size_t required_column(const CsvTable& t, const std::string& name) {
  try {
    return t.column(name);
  } catch (const CsvError& e) {
    throw ProjectError(e.what());
  }
}

// A group of optional columns given all together or not at all, per row.
template <std::size_t N>
std::optional<std::array<double, N>> optional_group(const CsvTable& t, std::size_t row,
                                                    const std::array<std::size_t, N>& cols,
                                                    const char* group, bool positive) {
  std::array<std::optional<double>, N> values{};
  std::size_t given = 0;
  for (std::size_t i = 0; i < N; ++i) {
    values[i] = positive ? optional_positive(t, row, cols[i]) : optional_number(t, row, cols[i]);
    given += values[i] ? 1 : 0;
  }
  if (given == 0) return std::nullopt;
  if (given != N) {
    throw ProjectError(t.where(row) + ": " + group + ": give all " + std::to_string(N) +
                       " columns or none (" + std::to_string(given) + " given)");
  }
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = *values[i];
  return out;
}

}  // namespace

const char* to_string(Role role) {
  return role == Role::control ? "control" : "check";
}

const char* to_string(OriginSource source) {
  switch (source) {
    case OriginSource::project_json:
      return "project.json";
    case OriginSource::ground_points_mean:
      return "mean of the ground points";
    case OriginSource::nav_mean:
      return "mean of the nav.csv positions";
  }
  return "?";
}

// -----------------------------------------------------------------------------------------------

Camera read_camera_json(const fs::path& path) {
  const nlohmann::json j = read_json_file(path);
  Camera c;
  c.io.focal_mm = json_number(j, path, "focal_mm", "a number > 0 (mm)");
  if (!(c.io.focal_mm > 0.0)) throw ProjectError(path.string() + ": 'focal_mm': expected > 0");
  const auto pp = json_pair(j, path, "principal_point_mm", "an array [x0, y0] of 2 numbers (mm)");
  c.io.x0_mm = pp[0];
  c.io.y0_mm = pp[1];
  const auto format = json_pair(j, path, "format_mm", "an array [w, h] of 2 numbers > 0 (mm)");
  if (!(format[0] > 0.0) || !(format[1] > 0.0)) {
    throw ProjectError(path.string() + ": 'format_mm': expected an array [w, h] of 2 numbers > 0");
  }
  c.io.format_w_mm = format[0];
  c.io.format_h_mm = format[1];
  c.io.pixel_um = json_number(j, path, "pixel_um", "a number > 0 (um)");
  if (!(c.io.pixel_um > 0.0)) throw ProjectError(path.string() + ": 'pixel_um': expected > 0");
  if (j.contains("sigma_image_um")) {
    c.sigma_image_um = json_number(j, path, "sigma_image_um", "a number > 0 (um)");
    if (!(c.sigma_image_um > 0.0)) {
      throw ProjectError(path.string() + ": 'sigma_image_um': expected > 0");
    }
  }
  if (j.contains("distortion")) {
    const nlohmann::json& d = j["distortion"];
    if (!d.is_object()) {
      throw ProjectError(path.string() +
                         ": 'distortion': expected an object with k1, k2, k3, k4, p1, p2");
    }
    for (const auto& [key, value] : d.items()) {
      if (key != "k1" && key != "k2" && key != "k3" && key != "k4" && key != "p1" && key != "p2") {
        throw ProjectError(path.string() + ": 'distortion." + key +
                           "': unknown coefficient (expected k1, k2, k3, k4, p1, p2)");
      }
      if (!value.is_number() || !std::isfinite(value.get<double>())) {
        throw ProjectError(path.string() + ": 'distortion." + key + "': expected a number");
      }
    }
    const auto get = [&](const char* key) { return d.contains(key) ? d[key].get<double>() : 0.0; };
    c.io.distortion = Distortion{get("k1"), get("k2"), get("k3"), get("p1"), get("p2"), get("k4")};
  }
  return c;
}

nlohmann::ordered_json camera_json(const InteriorOrientation& io, double sigma_image_um) {
  nlohmann::ordered_json j;
  j["focal_mm"] = io.focal_mm;
  j["principal_point_mm"] = {io.x0_mm, io.y0_mm};
  j["format_mm"] = {io.format_w_mm, io.format_h_mm};
  j["pixel_um"] = io.pixel_um;
  if (sigma_image_um > 0.0) j["sigma_image_um"] = sigma_image_um;
  if (!io.distortion.none()) {
    const Distortion& d = io.distortion;
    j["distortion"] = {{"k1", d.k1}, {"k2", d.k2}, {"k3", d.k3}, {"p1", d.p1}, {"p2", d.p2}};
    if (d.k4 != 0.0) j["distortion"]["k4"] = d.k4;
  }
  return j;
}

std::vector<Image> read_nav_csv(const fs::path& path) {
  const CsvTable t = read_table(path);
  const std::size_t c_image = required_column(t, "image");
  const std::size_t c_time = required_column(t, "time_s");
  const std::size_t c_lat = required_column(t, "lat_deg");
  const std::size_t c_lon = required_column(t, "lon_deg");
  const std::size_t c_h = required_column(t, "h_m");
  const std::size_t c_roll = required_column(t, "roll_deg");
  const std::size_t c_pitch = required_column(t, "pitch_deg");
  const std::size_t c_heading = required_column(t, "heading_deg");
  const std::size_t c_strip = t.find_column("strip");
  const std::array<std::size_t, 6> c_sigma{
      t.find_column("sigma_north_m"),    t.find_column("sigma_east_m"),
      t.find_column("sigma_down_m"),     t.find_column("sigma_roll_mgon"),
      t.find_column("sigma_pitch_mgon"), t.find_column("sigma_heading_mgon")};
  const std::array<std::size_t, 3> c_v{t.find_column("vn_mps"), t.find_column("ve_mps"),
                                       t.find_column("vd_mps")};
  const std::array<std::size_t, 3> c_w{t.find_column("wx_dps"), t.find_column("wy_dps"),
                                       t.find_column("wz_dps")};

  std::vector<Image> images;
  images.reserve(t.rows());
  std::unordered_map<std::string, std::size_t> seen;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    Image im;
    im.line = t.line(r);
    im.id = required_text(t, r, c_image);
    if (const auto [it, fresh] = seen.emplace(im.id, im.line); !fresh) {
      throw ProjectError(t.where(r) + ": image '" + im.id + "' appears twice (first at line " +
                         std::to_string(it->second) + ")");
    }
    if (t.text(r, c_lat).empty()) {
      throw ProjectError(t.where(r) + ": image '" + im.id +
                         "' has no IMU pose (column 'lat_deg' is empty; an EO-log event without "
                         "navigation: remove the row)");
    }
    im.time_s = number_in(t, r, c_time, 0.0, 604800.0);
    im.imu.lat_rad = deg_to_rad(number_in(t, r, c_lat, -90.0, 90.0));
    im.imu.lon_rad = deg_to_rad(number_in(t, r, c_lon, -360.0, 360.0));
    im.imu.h_ell_m = number_in(t, r, c_h, -1.0e4, 1.0e5);
    im.rph.roll_rad = deg_to_rad(number_in(t, r, c_roll, -360.0, 360.0));
    im.rph.pitch_rad = deg_to_rad(number_in(t, r, c_pitch, -90.0, 90.0));
    im.rph.heading_rad = deg_to_rad(number_in(t, r, c_heading, -360.0, 720.0));
    if (c_strip != CsvTable::npos) {
      const std::string s = required_text(t, r, c_strip);
      long long strip = 0;
      try {
        strip = t.integer(r, c_strip);
      } catch (const CsvError& e) {
        throw ProjectError(e.what());
      }
      if (strip < 1 || strip > 1000000) {
        throw ProjectError(column_error(t, r, c_strip, "'" + s + "' must be an integer >= 1"));
      }
      im.strip = static_cast<int>(strip);
    }
    if (const auto s = optional_group(t, r, c_sigma, "sigma_*_m/sigma_*_mgon", true)) {
      im.sigmas = NavSigmas{(*s)[0],
                            (*s)[1],
                            (*s)[2],
                            mgon_to_rad((*s)[3]),
                            mgon_to_rad((*s)[4]),
                            mgon_to_rad((*s)[5])};
    }
    if (const auto v = optional_group(t, r, c_v, "vn_mps/ve_mps/vd_mps", false)) {
      im.v_n_mps = Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
    }
    if (const auto w = optional_group(t, r, c_w, "wx_dps/wy_dps/wz_dps", false)) {
      im.omega_b_radps =
          Eigen::Vector3d(deg_to_rad((*w)[0]), deg_to_rad((*w)[1]), deg_to_rad((*w)[2]));
    }
    images.push_back(std::move(im));
  }
  if (images.empty()) throw ProjectError(path.string() + ": no images");
  return images;
}

std::vector<GroundPoint> read_ground_points_csv(const fs::path& path) {
  return read_ground_points_csv(path, std::nullopt);
}

std::vector<GroundPoint> read_ground_points_csv(const fs::path& path,
                                                const std::optional<ProjectCrs>& crs) {
  const CsvTable t = read_table(path);
  const std::size_t c_point = required_column(t, "point");
  // Coordinates: WGS84 lat/lon/h, or x/y/z in project.json's CRS (one of the two sets).
  const bool in_crs =
      !t.has_column("lat_deg") && t.has_column("x") && t.has_column("y") && t.has_column("z");
  if (!in_crs && !t.has_column("lat_deg")) {
    try {
      (void)t.column("lat_deg");
    } catch (const CsvError& e) {
      throw ProjectError(std::string(e.what()) +
                         " (WGS84 lat_deg, lon_deg, h_m; or x, y, z in project.json's 'crs')");
    }
  }
  std::optional<interchange::Crs> projection;
  if (in_crs) {
    if (!crs) {
      throw ProjectError(path.string() +
                         ": columns x, y, z need the CRS they are in: name it in project.json "
                         "('crs': e.g. \"EPSG:32632\" or \"EPSG:32632+5773\")");
    }
    try {
      projection.emplace(crs->definition, crs->geoid_grid);
    } catch (const interchange::CrsError& e) {
      throw ProjectError(path.string() + ": " + e.what());
    }
  }
  const std::size_t c_lat = in_crs ? CsvTable::npos : required_column(t, "lat_deg");
  const std::size_t c_lon = in_crs ? CsvTable::npos : required_column(t, "lon_deg");
  const std::size_t c_h = in_crs ? CsvTable::npos : required_column(t, "h_m");
  const std::size_t c_x = in_crs ? required_column(t, "x") : CsvTable::npos;
  const std::size_t c_y = in_crs ? required_column(t, "y") : CsvTable::npos;
  const std::size_t c_z = in_crs ? required_column(t, "z") : CsvTable::npos;
  const std::size_t c_kind = required_column(t, "kind");
  const std::size_t c_role = required_column(t, "role");
  const std::size_t c_sen = t.find_column("sigma_en_m");
  const std::size_t c_su = t.find_column("sigma_u_m");
  std::vector<GroundPoint> points;
  points.reserve(t.rows());
  std::unordered_map<std::string, std::size_t> seen;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    GroundPoint g;
    g.line = t.line(r);
    g.id = required_text(t, r, c_point);
    if (const auto [it, fresh] = seen.emplace(g.id, g.line); !fresh) {
      throw ProjectError(t.where(r) + ": point '" + g.id + "' appears twice (first at line " +
                         std::to_string(it->second) + ")");
    }
    if (in_crs) {
      const Eigen::Vector3d xyz(required_number(t, r, c_x), required_number(t, r, c_y),
                                required_number(t, r, c_z));
      if (!projection->to_geodetic(xyz, g.position)) {
        throw ProjectError(t.where(r) + ": x, y, z (" + number_text(xyz.x()) + ", " +
                           number_text(xyz.y()) + ", " + number_text(xyz.z()) +
                           ") cannot be transformed from " + crs->definition +
                           " (outside the CRS's domain or its geoid grid?)");
      }
      if (std::abs(g.position.lat_rad) > deg_to_rad(90.0) || g.position.h_ell_m < -1.0e4 ||
          g.position.h_ell_m > 1.0e5) {
        throw ProjectError(t.where(r) + ": x, y, z: ellipsoidal height " +
                           number_text(g.position.h_ell_m) + " m is out of range [-10000, 100000]");
      }
    } else {
      g.position.lat_rad = deg_to_rad(number_in(t, r, c_lat, -90.0, 90.0));
      g.position.lon_rad = deg_to_rad(number_in(t, r, c_lon, -360.0, 360.0));
      g.position.h_ell_m = number_in(t, r, c_h, -1.0e4, 1.0e5);
    }
    g.kind = required_text(t, r, c_kind);
    const std::string role(t.text(r, c_role));
    if (role == "control") {
      g.role = Role::control;
    } else if (role == "check") {
      g.role = Role::check;
    } else {
      throw ProjectError(column_error(t, r, c_role, "'" + role + "', expected control or check"));
    }
    g.sigma_en_m = optional_positive(t, r, c_sen);
    g.sigma_u_m = optional_positive(t, r, c_su);
    points.push_back(std::move(g));
  }
  return points;
}

std::optional<Origin> read_project_json(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  const nlohmann::json j = read_json_file(path);
  if (!j.contains("origin")) return std::nullopt;
  const nlohmann::json& o = j["origin"];
  if (!o.is_object()) {
    throw ProjectError(path.string() + ": 'origin': expected an object {lat_deg, lon_deg}");
  }
  Origin origin;
  origin.source = OriginSource::project_json;
  origin.lat_deg = json_number(o, path, "lat_deg", "a number in [-90, 90] (origin.lat_deg)");
  origin.lon_deg = json_number(o, path, "lon_deg", "a number in [-180, 180] (origin.lon_deg)");
  if (std::abs(origin.lat_deg) > 90.0) {
    throw ProjectError(path.string() + ": 'origin.lat_deg': expected a number in [-90, 90]");
  }
  if (std::abs(origin.lon_deg) > 360.0) {
    throw ProjectError(path.string() + ": 'origin.lon_deg': expected a number in [-180, 180]");
  }
  if (o.contains("h_m") && (!o["h_m"].is_number() || o["h_m"].get<double>() != 0.0)) {
    throw ProjectError(path.string() +
                       ": 'origin.h_m': the frame's origin is on the ellipsoid (0 or absent)");
  }
  return origin;
}

std::optional<ProjectCrs> read_project_crs(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  const nlohmann::json j = read_json_file(path);
  if (!j.contains("crs")) {
    if (j.contains("geoid_grid")) {
      throw ProjectError(path.string() +
                         ": 'geoid_grid': needs 'crs' (the CRS its heights are in)");
    }
    return std::nullopt;
  }
  if (!j["crs"].is_string() || j["crs"].get<std::string>().empty()) {
    throw ProjectError(path.string() +
                       ": 'crs': expected a CRS as text (EPSG:32632, EPSG:32632+5773, WKT, a "
                       "PROJ string)");
  }
  ProjectCrs crs;
  crs.definition = j["crs"].get<std::string>();
  if (j.contains("geoid_grid")) {
    if (!j["geoid_grid"].is_string() || j["geoid_grid"].get<std::string>().empty()) {
      throw ProjectError(path.string() + ": 'geoid_grid': expected a file path (GTX or GeoTIFF)");
    }
    fs::path grid = j["geoid_grid"].get<std::string>();
    if (grid.is_relative()) grid = path.parent_path() / grid;
    crs.geoid_grid = grid;
  }
  try {
    crs.description = interchange::Crs(crs.definition, crs.geoid_grid).describe();
  } catch (const interchange::CrsError& e) {
    throw ProjectError(path.string() + ": 'crs': " + e.what());
  }
  return crs;
}

std::optional<NavigationSettings> read_project_navigation(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  const nlohmann::json j = read_json_file(path);
  if (!j.contains("navigation")) return std::nullopt;
  const nlohmann::json& n = j["navigation"];
  const auto fail = [&](const std::string& key, const std::string& expected) {
    throw ProjectError(path.string() + ": 'navigation." + key + "': expected " + expected);
  };
  if (!n.is_object()) fail("", "an object");
  static const char* const kKeys[] = {
      "position_sigma_m",       "attitude_sigma_mgon", "row_sigmas", "position_correlation_s",
      "attitude_correlation_s", "max_gap_s",           "noise_model"};
  for (const auto& [key, value] : n.items()) {
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys)) {
      throw ProjectError(path.string() + ": 'navigation." + key +
                         "': unknown key (known: position_sigma_m, attitude_sigma_mgon, "
                         "row_sigmas, position_correlation_s, attitude_correlation_s, "
                         "max_gap_s, noise_model)");
    }
  }
  NavigationSettings s;
  const auto triple = [&](const char* key,
                          const char* unit) -> std::optional<std::array<double, 3>> {
    if (!n.contains(key)) return std::nullopt;
    const nlohmann::json& a = n[key];
    const std::string expected = std::string("an array of 3 numbers > 0 (") + unit + ")";
    if (!a.is_array() || a.size() != 3) fail(key, expected);
    std::array<double, 3> out{};
    for (std::size_t k = 0; k < 3; ++k) {
      if (!a[k].is_number() || !(a[k].get<double>() > 0.0) || !std::isfinite(a[k].get<double>())) {
        fail(key, expected);
      }
      out[k] = a[k].get<double>();
    }
    return out;
  };
  const auto seconds = [&](const char* key, bool zero_ok) -> std::optional<double> {
    if (!n.contains(key)) return std::nullopt;
    const nlohmann::json& v = n[key];
    const double x = v.is_number() ? v.get<double>() : -1.0;
    if (!v.is_number() || !std::isfinite(x) || x < 0.0 || (!zero_ok && x == 0.0)) {
      fail(key, zero_ok ? "a number >= 0 (seconds; 0: white)" : "a number > 0 (seconds)");
    }
    return x;
  };
  s.position_sigma_m = triple("position_sigma_m", "metres: east, north, up");
  s.attitude_sigma_mgon = triple("attitude_sigma_mgon", "mgon: roll, pitch, heading");
  if (n.contains("row_sigmas")) {
    if (!n["row_sigmas"].is_boolean()) fail("row_sigmas", "true or false");
    s.row_sigmas = n["row_sigmas"].get<bool>();
  }
  s.position_correlation_s = seconds("position_correlation_s", true);
  s.attitude_correlation_s = seconds("attitude_correlation_s", true);
  s.max_gap_s = seconds("max_gap_s", false);
  if (n.contains("noise_model")) {
    const nlohmann::json& v = n["noise_model"];
    if (!v.is_string() || (v.get<std::string>() != "given" && v.get<std::string>() != "estimate")) {
      fail("noise_model", "\"given\" or \"estimate\"");
    }
    s.noise_model = v.get<std::string>();
  }
  return s;
}

std::string frame_note(const Project& project) {
  std::string note =
      "frame: x_L_m y_L_m z_L_m in the local tangent frame L (x east, y north, z up, "
      "m; origin lat " +
      number_text(project.origin.lat_deg) + " lon " + number_text(project.origin.lon_deg) +
      " deg on the WGS 84 ellipsoid); *lat_deg *lon_deg *h_m WGS 84 (EPSG:4979), "
      "ellipsoidal heights";
  if (project.crs) note += "; project CRS " + project.crs->definition;
  return note;
}

Origin choose_origin(const std::optional<Origin>& from_project_json,
                     const std::vector<GroundPoint>& ground_points,
                     const std::vector<Image>& images) {
  if (from_project_json) return *from_project_json;
  // Mean latitude and longitude; longitudes relative to the first one, wrapped, so that a block
  // across the antimeridian gets a sensible mean.
  const auto mean = [](auto begin, auto end, auto geodetic, OriginSource source) {
    double lat = 0.0, dlon = 0.0;
    std::size_t n = 0;
    double lon0 = 0.0;
    for (auto it = begin; it != end; ++it, ++n) {
      const core::Geodetic& g = geodetic(*it);
      if (n == 0) lon0 = g.lon_rad;
      lat += g.lat_rad;
      dlon += core::wrap_pi(g.lon_rad - lon0);
    }
    Origin o;
    o.source = source;
    o.lat_deg = rad_to_deg(lat / static_cast<double>(n));
    o.lon_deg = rad_to_deg(core::wrap_pi(lon0 + dlon / static_cast<double>(n)));
    return o;
  };
  if (!ground_points.empty()) {
    return mean(
        ground_points.begin(), ground_points.end(),
        [](const GroundPoint& g) -> const core::Geodetic& { return g.position; },
        OriginSource::ground_points_mean);
  }
  return mean(
      images.begin(), images.end(), [](const Image& i) -> const core::Geodetic& { return i.imu; },
      OriginSource::nav_mean);
}

// -----------------------------------------------------------------------------------------------

std::size_t Project::tie_point_count() const {
  return static_cast<std::size_t>(
      std::count_if(points.begin(), points.end(), [](const Point& p) { return p.is_tie(); }));
}

std::size_t Project::control_point_count() const {
  return static_cast<std::size_t>(
      std::count_if(ground_points.begin(), ground_points.end(),
                    [](const GroundPoint& g) { return g.role == Role::control; }));
}

std::size_t Project::check_point_count() const {
  return ground_points.size() - control_point_count();
}

std::vector<int> Project::strips() const {
  std::set<int> s;
  for (const Image& im : images) {
    if (im.strip != 0) s.insert(im.strip);
  }
  return {s.begin(), s.end()};
}

Eigen::Vector3d Project::imu_L(std::size_t image) const {
  return frame.local_from_geodetic(images.at(image).imu);
}

void reindex(Project& p) {
  // Drop tie points without observations; ground points always stay, first, in order.
  std::vector<std::size_t> count(p.points.size(), 0);
  for (const ImagePoint& ip : p.image_points) ++count.at(ip.point);
  std::vector<std::size_t> remap(p.points.size(), Point::npos);
  std::vector<Point> points;
  points.reserve(p.points.size());
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    if (p.points[i].is_tie() && count[i] == 0) continue;
    remap[i] = points.size();
    Point pt = p.points[i];
    pt.observations = count[i];
    points.push_back(std::move(pt));
  }
  for (ImagePoint& ip : p.image_points) ip.point = remap[ip.point];
  p.points = std::move(points);
  p.image_index.clear();
  p.image_index.reserve(p.images.size());
  for (std::size_t i = 0; i < p.images.size(); ++i) p.image_index.emplace(p.images[i].id, i);
  p.point_index.clear();
  p.point_index.reserve(p.points.size());
  for (std::size_t i = 0; i < p.points.size(); ++i) p.point_index.emplace(p.points[i].id, i);

  p.warnings.clear();
  std::vector<std::size_t> per_image(p.images.size(), 0);
  for (const ImagePoint& ip : p.image_points) ++per_image.at(ip.image);
  for (std::size_t i = 0; i < p.images.size(); ++i) {
    if (per_image[i] == 0)
      p.warnings.push_back("image '" + p.images[i].id + "' has no image points");
  }
  for (const Point& pt : p.points) {
    if (pt.is_tie() && pt.observations < 2) {
      p.warnings.push_back("tie point '" + pt.id + "' is in " + std::to_string(pt.observations) +
                           " image (a tie point needs two)");
    } else if (!pt.is_tie() && pt.observations == 0) {
      p.warnings.push_back("ground point '" + pt.id + "' is in no image");
    }
  }
}

Project read_project(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw ProjectError(folder.string() + ": not a project folder (no such folder)");
  }
  Project p;
  p.folder = folder;
  p.camera = read_camera_json(folder / "camera.json");
  p.images = read_nav_csv(folder / "nav.csv");
  p.crs = read_project_crs(folder / "project.json");
  p.ground_points = read_ground_points_csv(folder / "ground_points.csv", p.crs);
  p.origin = choose_origin(read_project_json(folder / "project.json"), p.ground_points, p.images);
  if (const core::ConfigCheck c =
          p.frame.configure(deg_to_rad(p.origin.lat_deg), deg_to_rad(p.origin.lon_deg));
      !c.ok()) {
    throw ProjectError(folder.string() + ": local frame origin: " + c.field + ": expected " +
                       c.expected);
  }
  for (GroundPoint& g : p.ground_points) g.p_L = p.frame.local_from_geodetic(g.position);

  for (std::size_t i = 0; i < p.images.size(); ++i) p.image_index.emplace(p.images[i].id, i);
  p.points.reserve(p.ground_points.size());
  for (std::size_t i = 0; i < p.ground_points.size(); ++i) {
    Point pt;
    pt.id = p.ground_points[i].id;
    pt.ground = i;
    p.point_index.emplace(pt.id, p.points.size());
    p.points.push_back(std::move(pt));
  }

  const fs::path ip_path = folder / "image_points.csv";
  const CsvTable t = read_table(ip_path);
  const std::size_t c_image = required_column(t, "image");
  const std::size_t c_point = required_column(t, "point");
  // Photo coordinates in mm, or pixels (x_px, y_px: origin at the top-left corner of the image,
  // x right, y down; the centre of the top-left pixel is (0.5, 0.5)), converted with the
  // camera's pixel size and the image of format_mm centred on the fiducial centre.
  const bool in_pixels = !t.has_column("x_mm") && t.has_column("x_px") && t.has_column("y_px");
  std::size_t c_x = 0, c_y = 0;
  if (in_pixels) {
    c_x = required_column(t, "x_px");
    c_y = required_column(t, "y_px");
  } else {
    try {
      c_x = t.column("x_mm");
    } catch (const CsvError& e) {
      throw ProjectError(std::string(e.what()) +
                         " (photo coordinates x_mm, y_mm; or pixels x_px, y_px)");
    }
    c_y = required_column(t, "y_mm");
  }
  const double pixel_mm = p.camera.io.pixel_um * 1e-3;
  const double half_w_px = 0.5 * p.camera.io.format_w_mm / pixel_mm;
  const double half_h_px = 0.5 * p.camera.io.format_h_mm / pixel_mm;
  const double half_w_mm = 0.5 * p.camera.io.format_w_mm;
  const double half_h_mm = 0.5 * p.camera.io.format_h_mm;
  constexpr double kFormatMargin_mm = 1.0;
  p.image_points.reserve(t.rows());
  // (image, point) -> line of the first measurement, to name duplicates.
  std::unordered_map<std::uint64_t, std::size_t> measured;
  measured.reserve(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::string image = required_text(t, r, c_image);
    const std::string point = required_text(t, r, c_point);
    const auto im = p.image_index.find(image);
    if (im == p.image_index.end()) {
      throw ProjectError(t.where(r) + ": image '" + image + "' is not in nav.csv");
    }
    auto pt = p.point_index.find(point);
    if (pt == p.point_index.end()) {
      Point tie;
      tie.id = point;
      pt = p.point_index.emplace(point, p.points.size()).first;
      p.points.push_back(std::move(tie));
    }
    const std::uint64_t key = (static_cast<std::uint64_t>(im->second) << 32) ^ pt->second;
    if (const auto [it, fresh] = measured.emplace(key, t.line(r)); !fresh) {
      throw ProjectError(t.where(r) + ": point '" + point + "' measured twice in image '" + image +
                         "' (first at line " + std::to_string(it->second) + ")");
    }
    ImagePoint ip;
    ip.image = im->second;
    ip.point = pt->second;
    ip.x_mm = required_number(t, r, c_x);
    ip.y_mm = required_number(t, r, c_y);
    if (in_pixels) {
      ip.x_mm = (ip.x_mm - half_w_px) * pixel_mm;
      ip.y_mm = (half_h_px - ip.y_mm) * pixel_mm;
    }
    // A point outside the image cannot have been measured in it: a typing error, a wrong unit
    // or a wrong camera. Left in, one such point ruins the adjustment (a 512 mm coordinate on a
    // 230 mm format: an AT stopped at its iteration limit, a lever arm of 30 m); it is named and
    // left out, before any adjustment. The margin of 1 mm (70 pixels of 14 um) leaves
    // measurements at the very edge alone.
    if (std::fabs(ip.x_mm) > half_w_mm + kFormatMargin_mm ||
        std::fabs(ip.y_mm) > half_h_mm + kFormatMargin_mm) {
      char what[240];
      std::snprintf(what, sizeof what,
                    "point '%s' in image '%s' at (%.3f, %.3f) mm lies outside the %.1f x %.1f mm "
                    "format of camera.json: left out",
                    point.c_str(), image.c_str(), ip.x_mm, ip.y_mm, p.camera.io.format_w_mm,
                    p.camera.io.format_h_mm);
      p.left_out.push_back({image, point, ip.x_mm, ip.y_mm, t.where(r) + ": " + what});
      continue;
    }
    p.image_points.push_back(ip);
  }
  reindex(p);
  return p;
}

// -----------------------------------------------------------------------------------------------

namespace {

Project keep_images(const Project& project, const std::vector<bool>& keep) {
  Project out;
  out.folder = project.folder;
  out.camera = project.camera;
  out.origin = project.origin;
  out.frame = project.frame;
  out.crs = project.crs;
  out.left_out = project.left_out;
  out.ground_points = project.ground_points;
  out.points = project.points;
  std::vector<std::size_t> remap(project.images.size(), Point::npos);
  for (std::size_t i = 0; i < project.images.size(); ++i) {
    if (!keep[i]) continue;
    remap[i] = out.images.size();
    out.images.push_back(project.images[i]);
  }
  for (const ImagePoint& ip : project.image_points) {
    if (remap[ip.image] == Point::npos) continue;
    ImagePoint kept = ip;
    kept.image = remap[ip.image];
    out.image_points.push_back(kept);
  }
  reindex(out);
  return out;
}

}  // namespace

Project select_strips(const Project& project, const std::vector<int>& strips) {
  const std::vector<int> present = project.strips();
  if (present.empty()) {
    throw ProjectError("--strips: nav.csv has no 'strip' column");
  }
  for (int s : strips) {
    if (!std::binary_search(present.begin(), present.end(), s)) {
      throw ProjectError("--strips: strip " + std::to_string(s) + " is not in nav.csv");
    }
  }
  std::vector<bool> keep(project.images.size(), false);
  for (std::size_t i = 0; i < project.images.size(); ++i) {
    keep[i] = std::find(strips.begin(), strips.end(), project.images[i].strip) != strips.end();
  }
  return keep_images(project, keep);
}

Project select_images(const Project& project, const std::vector<std::string>& images) {
  std::vector<bool> keep(project.images.size(), false);
  for (const std::string& id : images) {
    const auto it = project.image_index.find(id);
    if (it == project.image_index.end()) {
      throw ProjectError("--images: image '" + id + "' is not in nav.csv");
    }
    keep[it->second] = true;
  }
  return keep_images(project, keep);
}

Project select_control(const Project& project, const std::vector<std::string>& control) {
  Project out = project;
  for (GroundPoint& g : out.ground_points) g.role = Role::check;
  for (const std::string& id : control) {
    const auto it = out.point_index.find(id);
    if (it == out.point_index.end() || out.points[it->second].is_tie()) {
      throw ProjectError("--control: point '" + id + "' is not in ground_points.csv");
    }
    out.ground_points[out.points[it->second].ground].role = Role::control;
  }
  return out;
}

std::vector<int> parse_strip_list(const std::string& text, const std::string& option) {
  std::vector<int> out;
  std::stringstream in(text);
  std::string item;
  const auto fail = [&]() {
    throw ProjectError(option + " '" + text + "': expected strip numbers like 1,2,5-7");
  };
  const auto to_int = [&](const std::string& s) {
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 7) fail();
    return std::stoi(s);
  };
  while (std::getline(in, item, ',')) {
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      out.push_back(to_int(item));
    } else {
      const int a = to_int(item.substr(0, dash));
      const int b = to_int(item.substr(dash + 1));
      if (b < a) fail();
      for (int s = a; s <= b; ++s) out.push_back(s);
    }
  }
  if (out.empty()) fail();
  return out;
}

std::vector<std::string> parse_id_list(const std::string& text, const std::string& option) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto first = item.find_first_not_of(" \t");
    const auto last = item.find_last_not_of(" \t");
    if (first == std::string::npos) {
      throw ProjectError(option + " '" + text + "': empty id in the list");
    }
    out.push_back(item.substr(first, last - first + 1));
  }
  if (out.empty()) throw ProjectError(option + ": empty list");
  return out;
}

}  // namespace georef::host::project
