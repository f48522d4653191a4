#include "georef/host/project/results.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "georef/core/units.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::project {
namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

namespace {

ojson triple(const std::array<double, 3>& a) {
  return ojson::array({a[0], a[1], a[2]});
}

// --- reading helpers: "name: 'key': expected ..." ----------------------------------------------

[[noreturn]] void fail(const std::string& name, const std::string& key, const std::string& what) {
  throw ProjectError(name + ": '" + key + "': expected " + what);
}

std::array<double, 3> read_triple(const nlohmann::json& j, const std::string& name,
                                  const std::string& key, const char* what) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3) fail(name, key, what);
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) fail(name, key, what);
    out[i] = j[key][i].get<double>();
    if (!std::isfinite(out[i])) fail(name, key, what);
  }
  return out;
}

std::optional<std::array<double, 3>> optional_triple(const nlohmann::json& j,
                                                     const std::string& name,
                                                     const std::string& key, const char* what) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  return read_triple(j, name, key, what);
}

std::optional<double> optional_number(const nlohmann::json& j, const std::string& name,
                                      const std::string& key) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  if (!j[key].is_number() || !std::isfinite(j[key].get<double>())) {
    fail(name, key, "a finite number");
  }
  return j[key].get<double>();
}

std::vector<std::string> string_list(const nlohmann::json& j, const std::string& name,
                                     const std::string& key) {
  std::vector<std::string> out;
  if (!j.contains(key)) return out;
  if (!j[key].is_array()) fail(name, key, "an array of strings");
  for (const auto& v : j[key]) {
    if (!v.is_string()) fail(name, key, "an array of strings");
    out.push_back(v.get<std::string>());
  }
  return out;
}

// --- CSV number formatting: unknown is empty (docs/project-folder.md)
// ------------------------------------

void put_optional(AtomicFile& f, const std::optional<std::array<double, 3>>& v,
                  const char* format) {
  if (!v) {
    f.printf(",,,");
    return;
  }
  for (double x : *v) {
    f.printf(",");
    f.printf(format, x);
  }
}

}  // namespace

core::CameraMount Calibration::mount() const {
  core::CameraMount m;
  m.boresight = core::OmegaPhiKappa{core::deg_to_rad(boresight_opk_deg[0]),
                                    core::deg_to_rad(boresight_opk_deg[1]),
                                    core::deg_to_rad(boresight_opk_deg[2])};
  m.lever_b = Eigen::Vector3d(lever_arm_m[0], lever_arm_m[1], lever_arm_m[2]);
  return m;
}

std::string format_calibration_json(const Calibration& c) {
  ojson j;
  j["format"] = kCalibrationFormat;
  j["version"] = kCalibrationVersion;
  j["method"] = c.method;
  j["boresight_opk_deg"] = triple(c.boresight_opk_deg);
  if (c.boresight_sigma_mgon) j["boresight_sigma_mgon"] = triple(*c.boresight_sigma_mgon);
  j["lever_arm_m"] = triple(c.lever_arm_m);
  if (c.lever_arm_sigma_m) j["lever_arm_sigma_m"] = triple(*c.lever_arm_sigma_m);
  ojson params = ojson::array();
  for (const EstimatedParameter& p : c.parameters) {
    ojson e;
    e["name"] = p.name;
    e["value"] = p.value;
    if (p.sigma) e["sigma"] = *p.sigma;
    e["unit"] = p.unit;
    params.push_back(e);
  }
  j["parameters"] = params;
  if (c.sigma0_um) j["sigma0_um"] = *c.sigma0_um;
  if (c.variance_factor) j["variance_factor"] = *c.variance_factor;
  if (c.navigation_model) {
    const NavigationModelRecord& m = *c.navigation_model;
    ojson n;
    if (m.position_sigma_m) n["position_sigma_m"] = triple(*m.position_sigma_m);
    if (m.attitude_sigma_mgon) n["attitude_sigma_mgon"] = triple(*m.attitude_sigma_mgon);
    n["row_sigmas"] = m.row_sigmas;
    n["correlation_time_s"] = m.correlation_time_s;
    n["attitude_correlation_time_s"] = m.attitude_correlation_time_s;
    n["source"] = m.source;
    j["navigation_model"] = n;
  }
  if (!c.correlation_names.empty()) {
    const std::size_t n = c.correlation_names.size();
    ojson matrix = ojson::array();
    for (std::size_t r = 0; r < n; ++r) {
      ojson row = ojson::array();
      for (std::size_t k = 0; k < n; ++k) row.push_back(c.correlation.at(r * n + k));
      matrix.push_back(row);
    }
    j["correlation"] = {{"parameters", c.correlation_names}, {"matrix", matrix}};
  }
  j["used"] = {{"images", c.images}, {"strips", c.strips}, {"control_points", c.control_points}};
  if (c.iterations) j["iterations"] = *c.iterations;
  if (c.converged) j["converged"] = *c.converged;
  if (c.origin_lat_lon_deg) {
    j["origin"] = {{"lat_deg", (*c.origin_lat_lon_deg)[0]},
                   {"lon_deg", (*c.origin_lat_lon_deg)[1]}};
  }
  if (!c.project.empty()) j["project"] = c.project;
  j["created_by"] = c.created_by;
  return j.dump(2) + "\n";
}

void write_calibration_json(const fs::path& path, const Calibration& c) {
  write_file_atomically(path, format_calibration_json(c));
}

Calibration parse_calibration_json(const std::string& text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ProjectError(name + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw ProjectError(name + ": expected a JSON object");
  if (j.contains("format") && (!j["format"].is_string() || j["format"] != kCalibrationFormat)) {
    fail(name, "format", "\"georef-calibration\"");
  }
  if (j.contains("version") &&
      (!j["version"].is_number_integer() || j["version"].get<int>() != kCalibrationVersion)) {
    fail(name, "version", "1 (this georef reads calibration files of version 1)");
  }
  Calibration c;
  if (j.contains("method")) {
    if (!j["method"].is_string()) fail(name, "method", "a string");
    c.method = j["method"].get<std::string>();
  }
  c.boresight_opk_deg = read_triple(j, name, "boresight_opk_deg",
                                    "an array of 3 finite numbers (omega, phi, kappa, degrees)");
  c.boresight_sigma_mgon =
      optional_triple(j, name, "boresight_sigma_mgon", "an array of 3 finite numbers (mgon)");
  c.lever_arm_m = read_triple(j, name, "lever_arm_m", "an array of 3 finite numbers (metres)");
  c.lever_arm_sigma_m =
      optional_triple(j, name, "lever_arm_sigma_m", "an array of 3 finite numbers (metres)");
  {
    core::CameraMountModel check;
    if (const core::ConfigCheck cc = check.configure(c.mount()); !cc.ok()) {
      throw ProjectError(name + ": " + cc.field + ": expected " + cc.expected);
    }
  }
  if (j.contains("parameters")) {
    if (!j["parameters"].is_array()) fail(name, "parameters", "an array of objects");
    std::size_t i = 0;
    for (const auto& e : j["parameters"]) {
      const std::string key = "parameters[" + std::to_string(i++) + "]";
      if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || !e.contains("value") ||
          !e["value"].is_number()) {
        fail(name, key, "an object with \"name\" (string) and \"value\" (number)");
      }
      EstimatedParameter p;
      p.name = e["name"].get<std::string>();
      p.value = e["value"].get<double>();
      if (e.contains("sigma") && !e["sigma"].is_null()) {
        if (!e["sigma"].is_number()) fail(name, key + ".sigma", "a number");
        p.sigma = e["sigma"].get<double>();
      }
      if (e.contains("unit")) {
        if (!e["unit"].is_string()) fail(name, key + ".unit", "a string");
        p.unit = e["unit"].get<std::string>();
      }
      c.parameters.push_back(std::move(p));
    }
  }
  c.sigma0_um = optional_number(j, name, "sigma0_um");
  c.variance_factor = optional_number(j, name, "variance_factor");
  if (j.contains("navigation_model")) {
    const auto& n = j["navigation_model"];
    if (!n.is_object()) fail(name, "navigation_model", "an object");
    NavigationModelRecord m;
    // The nested keys, named in errors with their path.
    const auto nested_triple = [&](const char* key, const char* what) {
      std::optional<std::array<double, 3>> out;
      if (n.contains(key) && !n[key].is_null()) {
        const std::string path = std::string("navigation_model.") + key;
        out = read_triple(nlohmann::json{{path, n[key]}}, name, path, what);
      }
      return out;
    };
    m.position_sigma_m = nested_triple("position_sigma_m", "an array of 3 finite numbers (metres)");
    m.attitude_sigma_mgon =
        nested_triple("attitude_sigma_mgon", "an array of 3 finite numbers (mgon)");
    if (n.contains("row_sigmas")) {
      if (!n["row_sigmas"].is_boolean()) fail(name, "navigation_model.row_sigmas", "true or false");
      m.row_sigmas = n["row_sigmas"].get<bool>();
    }
    if (n.contains("correlation_time_s")) {
      if (!n["correlation_time_s"].is_number() || !(n["correlation_time_s"].get<double>() >= 0.0)) {
        fail(name, "navigation_model.correlation_time_s", "a number >= 0 (seconds)");
      }
      m.correlation_time_s = n["correlation_time_s"].get<double>();
    }
    // Files before the attitude group had its own T: the same as the position's.
    m.attitude_correlation_time_s = m.correlation_time_s;
    if (n.contains("attitude_correlation_time_s")) {
      const auto& a = n["attitude_correlation_time_s"];
      if (!a.is_number() || !(a.get<double>() >= 0.0)) {
        fail(name, "navigation_model.attitude_correlation_time_s", "a number >= 0 (seconds)");
      }
      m.attitude_correlation_time_s = a.get<double>();
    }
    if (n.contains("source")) {
      if (!n["source"].is_string() || (n["source"].get<std::string>() != "given" &&
                                       n["source"].get<std::string>() != "estimated")) {
        fail(name, "navigation_model.source", "\"given\" or \"estimated\"");
      }
      m.source = n["source"].get<std::string>();
    }
    c.navigation_model = m;
  }
  if (j.contains("correlation")) {
    const auto& k = j["correlation"];
    if (!k.is_object()) fail(name, "correlation", "an object {parameters, matrix}");
    c.correlation_names = string_list(k, name, "parameters");
    const std::size_t n = c.correlation_names.size();
    if (!k.contains("matrix") || !k["matrix"].is_array() || k["matrix"].size() != n) {
      fail(name, "correlation.matrix",
           std::to_string(n) + " rows of " + std::to_string(n) + " numbers (one per parameter)");
    }
    for (const auto& row : k["matrix"]) {
      if (!row.is_array() || row.size() != n) {
        fail(name, "correlation.matrix",
             std::to_string(n) + " rows of " + std::to_string(n) + " numbers (one per parameter)");
      }
      for (const auto& v : row) {
        if (!v.is_number()) fail(name, "correlation.matrix", "numbers");
        c.correlation.push_back(v.get<double>());
      }
    }
  }
  if (j.contains("used")) {
    const auto& u = j["used"];
    if (!u.is_object()) fail(name, "used", "an object {images, strips, control_points}");
    c.images = string_list(u, name, "images");
    c.control_points = string_list(u, name, "control_points");
    if (u.contains("strips")) {
      if (!u["strips"].is_array()) fail(name, "used.strips", "an array of integers");
      for (const auto& v : u["strips"]) {
        if (!v.is_number_integer()) fail(name, "used.strips", "an array of integers");
        c.strips.push_back(v.get<int>());
      }
    }
  }
  if (j.contains("iterations")) {
    if (!j["iterations"].is_number_integer()) fail(name, "iterations", "an integer");
    c.iterations = j["iterations"].get<int>();
  }
  if (j.contains("converged")) {
    if (!j["converged"].is_boolean()) fail(name, "converged", "true or false");
    c.converged = j["converged"].get<bool>();
  }
  if (j.contains("origin")) {
    const auto& o = j["origin"];
    if (!o.is_object() || !o.contains("lat_deg") || !o["lat_deg"].is_number() ||
        !o.contains("lon_deg") || !o["lon_deg"].is_number()) {
      fail(name, "origin", "an object {lat_deg, lon_deg}");
    }
    c.origin_lat_lon_deg =
        std::array<double, 2>{o["lat_deg"].get<double>(), o["lon_deg"].get<double>()};
  }
  if (j.contains("project") && j["project"].is_string()) c.project = j["project"];
  if (j.contains("created_by") && j["created_by"].is_string()) c.created_by = j["created_by"];
  return c;
}

Calibration read_calibration_json(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ProjectError(path.string() + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_calibration_json(text.str(), path.string());
}

// --- eo.csv ----------------------------------------------------------------------------------

const char* eo_csv_header() {
  return "image,strip,time_s,x_L_m,y_L_m,z_L_m,cam_lat_deg,cam_lon_deg,cam_h_m,omega_deg,phi_deg,"
         "kappa_deg,sigma_x_m,sigma_y_m,sigma_z_m,sigma_omega_mgon,sigma_phi_mgon,"
         "sigma_kappa_mgon";
}

void write_eo_csv(const fs::path& path, const std::vector<EoRow>& rows,
                  const std::string& frame_note) {
  AtomicFile f(path);
  if (!frame_note.empty()) f.printf("# %s\n", frame_note.c_str());
  f.printf("%s\n", eo_csv_header());
  for (const EoRow& r : rows) {
    f.printf("%s,", r.image.c_str());
    if (r.strip) f.printf("%d", *r.strip);
    f.printf(",%.6f,%.4f,%.4f,%.4f,%.10f,%.10f,%.4f,%.9f,%.9f,%.9f", r.time_s, r.p_c_L_m[0],
             r.p_c_L_m[1], r.p_c_L_m[2], r.lat_deg, r.lon_deg, r.h_m, r.opk_deg[0], r.opk_deg[1],
             r.opk_deg[2]);
    put_optional(f, r.sigma_p_m, "%.4f");
    put_optional(f, r.sigma_opk_mgon, "%.3f");
    f.printf("\n");
  }
  f.commit();
}

// --- checkpoints.csv ---------------------------------------------------------------------------

std::array<double, 3> CheckpointRow::difference() const {
  return {estimated_L_m[0] - reference_L_m[0], estimated_L_m[1] - reference_L_m[1],
          estimated_L_m[2] - reference_L_m[2]};
}

const char* checkpoints_csv_header() {
  return "point,kind,images,x_ref_m,y_ref_m,z_ref_m,x_m,y_m,z_m,dx_m,dy_m,dz_m";
}

void write_checkpoints_csv(const fs::path& path, const std::vector<CheckpointRow>& rows,
                           const std::string& frame_note) {
  AtomicFile f(path);
  if (!frame_note.empty()) f.printf("# %s\n", frame_note.c_str());
  f.printf("%s\n", checkpoints_csv_header());
  for (const CheckpointRow& r : rows) {
    const auto d = r.difference();
    f.printf("%s,%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", r.point.c_str(),
             r.kind.c_str(), r.images, r.reference_L_m[0], r.reference_L_m[1], r.reference_L_m[2],
             r.estimated_L_m[0], r.estimated_L_m[1], r.estimated_L_m[2], d[0], d[1], d[2]);
  }
  f.commit();
}

std::vector<AxisStatistics> checkpoint_statistics(const std::vector<CheckpointRow>& rows) {
  std::map<std::string, std::vector<const CheckpointRow*>> by_kind;
  for (const CheckpointRow& r : rows) by_kind[r.kind].push_back(&r);
  std::vector<const CheckpointRow*> all;
  for (const CheckpointRow& r : rows) all.push_back(&r);
  const auto stats = [](const std::string& kind, const std::vector<const CheckpointRow*>& v) {
    AxisStatistics s;
    s.kind = kind;
    s.count = v.size();
    if (v.empty()) return s;
    const double n = static_cast<double>(v.size());
    for (int a = 0; a < 3; ++a) {
      double sum = 0.0, sum2 = 0.0;
      for (const CheckpointRow* r : v) {
        const double d = r->difference()[static_cast<std::size_t>(a)];
        sum += d;
        sum2 += d * d;
      }
      const double mean = sum / n;
      double dev2 = 0.0;
      for (const CheckpointRow* r : v) {
        const double d = r->difference()[static_cast<std::size_t>(a)] - mean;
        dev2 += d * d;
      }
      s.rms_m[static_cast<std::size_t>(a)] = std::sqrt(sum2 / n);
      s.mean_m[static_cast<std::size_t>(a)] = mean;
      s.std_m[static_cast<std::size_t>(a)] = v.size() > 1 ? std::sqrt(dev2 / (n - 1.0)) : 0.0;
    }
    return s;
  };
  std::vector<AxisStatistics> out;
  for (const auto& [kind, v] : by_kind) out.push_back(stats(kind, v));
  out.push_back(stats("all", all));
  return out;
}

// --- summary.json ------------------------------------------------------------------------------

std::string format_summary_json(const Summary& s) {
  ojson j;
  j["format"] = "georef-summary";
  j["version"] = 1;
  j["method"] = s.method;
  if (s.sigma0_um) j["sigma0_um"] = *s.sigma0_um;
  j["images"] = s.images;
  j["image_points"] = s.image_points;
  j["control_points"] = s.control_points;
  // The check point differences are along the axes of the project's local tangent frame.
  j["frame"] = "L (local tangent frame: x east, y north, z up; metres)";
  ojson kinds = ojson::array();
  for (const AxisStatistics& a : s.checkpoints) {
    ojson k;
    k["kind"] = a.kind;
    k["count"] = a.count;
    k["rms_m"] = triple(a.rms_m);
    k["mean_m"] = triple(a.mean_m);
    k["std_m"] = triple(a.std_m);
    kinds.push_back(k);
  }
  j["checkpoints"] = kinds;
  return j.dump(2) + "\n";
}

void write_summary_json(const fs::path& path, const Summary& s) {
  write_file_atomically(path, format_summary_json(s));
}

void write_results_folder(const fs::path& out, const Results& results, bool force) {
  write_folder_atomically(out, force, [&](const fs::path& tmp) {
    write_calibration_json(tmp / "calibration.json", results.calibration);
    write_eo_csv(tmp / "eo.csv", results.eo);
    write_checkpoints_csv(tmp / "checkpoints.csv", results.checkpoints);
    write_summary_json(tmp / "summary.json", results.summary);
  });
}

}  // namespace georef::host::project
