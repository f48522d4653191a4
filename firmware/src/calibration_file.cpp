#include "georef/firmware/calibration_file.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace georef::firmware {
namespace {

CalibrationResult fail(const std::string& name, const std::string& what) {
  CalibrationResult r;
  r.error = name + ": " + what;
  return r;
}

bool triple(const nlohmann::json& j, const char* key, std::array<double, 3>& out) {
  if (!j.contains(key)) return false;
  const nlohmann::json& v = j[key];
  if (!v.is_array() || v.size() != 3) return false;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!v[i].is_number()) return false;
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) return false;
  }
  return true;
}

}  // namespace

CalibrationResult parse_calibration(const std::string& text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return fail(name, std::string("not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object()) return fail(name, "expected a JSON object");
  if (j.contains("format") && (!j["format"].is_string() || j["format"] != "georef-calibration")) {
    return fail(name, "'format': expected \"georef-calibration\"");
  }
  if (j.contains("version") && (!j["version"].is_number_integer() || j["version"] != 1)) {
    return fail(name, "'version': expected 1 (this georef reads calibration files of version 1)");
  }
  std::array<double, 3> opk{}, lever{};
  if (!triple(j, "boresight_opk_deg", opk)) {
    return fail(name, "'boresight_opk_deg': expected an array of 3 finite numbers (degrees)");
  }
  if (!triple(j, "lever_arm_m", lever)) {
    return fail(name, "'lever_arm_m': expected an array of 3 finite numbers (metres)");
  }
  core::CameraMount mount;
  mount.boresight = core::OmegaPhiKappa{core::deg_to_rad(opk[0]), core::deg_to_rad(opk[1]),
                                        core::deg_to_rad(opk[2])};
  mount.lever_b = Eigen::Vector3d(lever[0], lever[1], lever[2]);
  core::CameraMountModel check;
  if (const core::ConfigCheck c = check.configure(mount); !c.ok()) {
    return fail(name, std::string(c.field) + ": expected " + c.expected);
  }
  CalibrationResult r;
  r.mount = mount;
  if (j.contains("method") && j["method"].is_string()) r.method = j["method"].get<std::string>();
  return r;
}

CalibrationResult read_calibration_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_calibration(text.str(), path);
}

}  // namespace georef::firmware
