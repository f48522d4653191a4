// The result writers (calibration.json, eo.csv, checkpoints.csv, summary.json), the reader of
// calibration.json, and atomic output (a file or a whole folder appears complete or not at all).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "georef/core/units.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/host/project/csv_table.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/results.hpp"
#ifdef GEOREF_HAVE_FIRMWARE_CALIBRATION_FILE
#include "georef/firmware/calibration_file.hpp"
#endif

namespace fs = std::filesystem;
using namespace georef::host::project;

namespace {

class TempFolder {
 public:
  TempFolder() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("georef-test-results-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempFolder() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

Calibration full_calibration() {
  Calibration c;
  c.method = "one-step";
  c.boresight_opk_deg = {180.6675, -0.1360, 179.9778};
  c.boresight_sigma_mgon = std::array<double, 3>{1.5, 1.25, 2.0};
  c.lever_arm_m = {-0.203, -0.069, 0.232};
  c.lever_arm_sigma_m = std::array<double, 3>{0.011, 0.012, 0.02};
  c.parameters = {{"sync_offset", 1.25, 0.5, "ms"}, {"drift_e_strip_3", 0.01, std::nullopt, "m/s"}};
  c.sigma0_um = 9.5;
  c.correlation_names = {"boresight_omega", "boresight_phi", "lever_x"};
  c.correlation = {1.0, 0.1, -0.3, 0.1, 1.0, 0.25, -0.3, 0.25, 1.0};
  c.images = {"1", "2", "3"};
  c.strips = {1, 4};
  c.control_points = {"A0001", "A0007"};
  c.iterations = 6;
  c.converged = true;
  c.origin_lat_lon_deg = std::array<double, 2>{45.19, 9.16};
  c.project = "/data/pavia";
  return c;
}

}  // namespace

TEST(CalibrationJson, RoundTrip) {
  TempFolder t;
  const Calibration c = full_calibration();
  const fs::path path = t.path() / "calibration.json";
  write_calibration_json(path, c);
  const Calibration r = read_calibration_json(path);
  EXPECT_EQ(r.method, c.method);
  EXPECT_EQ(r.boresight_opk_deg, c.boresight_opk_deg);
  EXPECT_EQ(r.boresight_sigma_mgon, c.boresight_sigma_mgon);
  EXPECT_EQ(r.lever_arm_m, c.lever_arm_m);
  EXPECT_EQ(r.lever_arm_sigma_m, c.lever_arm_sigma_m);
  ASSERT_EQ(r.parameters.size(), 2u);
  EXPECT_EQ(r.parameters[0].name, "sync_offset");
  EXPECT_EQ(r.parameters[0].value, 1.25);
  EXPECT_EQ(r.parameters[0].sigma, std::optional<double>(0.5));
  EXPECT_EQ(r.parameters[0].unit, "ms");
  EXPECT_FALSE(r.parameters[1].sigma.has_value());
  EXPECT_EQ(r.sigma0_um, c.sigma0_um);
  EXPECT_EQ(r.correlation_names, c.correlation_names);
  EXPECT_EQ(r.correlation, c.correlation);
  EXPECT_EQ(r.images, c.images);
  EXPECT_EQ(r.strips, c.strips);
  EXPECT_EQ(r.control_points, c.control_points);
  EXPECT_EQ(r.iterations, c.iterations);
  EXPECT_EQ(r.converged, c.converged);
  EXPECT_EQ(r.origin_lat_lon_deg, c.origin_lat_lon_deg);
  EXPECT_EQ(r.project, c.project);
  // Written again, byte-identical.
  EXPECT_EQ(format_calibration_json(r), slurp(path));
  // The file's keys, as docs/project-folder.md names them (checked on the raw JSON, not through our
  // reader).
  const nlohmann::json j = nlohmann::json::parse(slurp(path));
  EXPECT_EQ(j["format"], "georef-calibration");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["boresight_opk_deg"][0], 180.6675);
  EXPECT_EQ(j["lever_arm_sigma_m"][2], 0.02);
  EXPECT_EQ(j["correlation"]["matrix"][2][1], 0.25);
  EXPECT_EQ(j["used"]["control_points"][1], "A0007");
  // The mount for core, in radians.
  const georef::core::CameraMount m = r.mount();
  EXPECT_DOUBLE_EQ(m.boresight.omega_rad, georef::core::deg_to_rad(180.6675));
  EXPECT_DOUBLE_EQ(m.lever_b.z(), 0.232);
}

TEST(CalibrationJson, NavigationModelAndVarianceFactor) {
  Calibration c;
  c.method = "two-step-corr";
  c.sigma0_um = 5.03;
  c.variance_factor = 0.815;
  NavigationModelRecord m;
  m.position_sigma_m = std::array<double, 3>{0.06, 0.06, 0.1};
  m.attitude_sigma_mgon = std::array<double, 3>{8.0, 8.0, 10.0};
  m.row_sigmas = false;
  m.correlation_time_s = 300.0;
  m.attitude_correlation_time_s = 900.0;
  c.navigation_model = m;
  const std::string text = format_calibration_json(c);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["variance_factor"], 0.815);
  EXPECT_EQ(j["navigation_model"]["position_sigma_m"][2], 0.1);
  EXPECT_EQ(j["navigation_model"]["attitude_sigma_mgon"][2], 10.0);
  EXPECT_EQ(j["navigation_model"]["row_sigmas"], false);
  EXPECT_EQ(j["navigation_model"]["correlation_time_s"], 300.0);
  EXPECT_EQ(j["navigation_model"]["attitude_correlation_time_s"], 900.0);
  const Calibration r = parse_calibration_json(text, "c.json");
  ASSERT_TRUE(r.navigation_model.has_value());
  EXPECT_EQ(r.navigation_model->position_sigma_m, m.position_sigma_m);
  EXPECT_EQ(r.navigation_model->attitude_sigma_mgon, m.attitude_sigma_mgon);
  EXPECT_FALSE(r.navigation_model->row_sigmas);
  EXPECT_EQ(r.navigation_model->correlation_time_s, 300.0);
  EXPECT_EQ(r.navigation_model->attitude_correlation_time_s, 900.0);
  EXPECT_EQ(r.variance_factor, std::optional<double>(0.815));
  EXPECT_EQ(format_calibration_json(r), text);
  // A bad nested value is named with its path.
  try {
    parse_calibration_json(R"({"boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0, 0, 0],
                               "navigation_model": {"position_sigma_m": [0.1, 0.1]}})",
                           "c.json");
    FAIL();
  } catch (const ProjectError& e) {
    EXPECT_EQ(std::string(e.what()),
              "c.json: 'navigation_model.position_sigma_m': expected an array of 3 finite numbers "
              "(metres)");
  }
}

TEST(CalibrationJson, MinimalHandWrittenFile) {
  const Calibration c = parse_calibration_json(
      R"({"boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0.1, 0.2, 0.3]})", "cal.json");
  EXPECT_EQ(c.boresight_opk_deg, (std::array<double, 3>{180.0, 0.0, 180.0}));
  EXPECT_EQ(c.lever_arm_m, (std::array<double, 3>{0.1, 0.2, 0.3}));
  EXPECT_FALSE(c.sigma0_um.has_value());
  EXPECT_TRUE(c.parameters.empty());
}

TEST(CalibrationJson, ErrorsAreOneLineNamingTheKey) {
  const auto e = [](const std::string& text) {
    return error_of([&] { parse_calibration_json(text, "cal.json"); });
  };
  EXPECT_EQ(e(R"({"lever_arm_m": [0, 0, 0]})"),
            "cal.json: 'boresight_opk_deg': expected an array of 3 finite numbers (omega, phi, "
            "kappa, degrees)");
  EXPECT_EQ(e(R"({"boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0, 0]})"),
            "cal.json: 'lever_arm_m': expected an array of 3 finite numbers (metres)");
  EXPECT_EQ(
      e(R"({"format": "other", "boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0, 0, 0]})"),
      "cal.json: 'format': expected \"georef-calibration\"");
  EXPECT_EQ(e(R"({"version": 2, "boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0, 0, 0]})"),
            "cal.json: 'version': expected 1 (this georef reads calibration files of version 1)");
  EXPECT_EQ(
      e(R"({"boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0, 0, 0], "correlation": {"parameters": ["a", "b"], "matrix": [[1, 0]]}})"),
      "cal.json: 'correlation.matrix': expected 2 rows of 2 numbers (one per parameter)");
  EXPECT_EQ(
      e(R"({"boresight_opk_deg": [180, 0, 180], "lever_arm_m": [0, 0, 0], "used": {"strips": ["a"]}})"),
      "cal.json: 'used.strips': expected an array of integers");
  EXPECT_EQ(e(R"({"boresight_opk_deg": [180, 0, 180], "lever_arm_m": [500, 0, 0]})"),
            "cal.json: calibration.lever_arm_m: expected three finite values within +-100 m");
  const std::string bad = e("{");
  EXPECT_EQ(bad.rfind("cal.json: not valid JSON: ", 0), 0u) << bad;
  EXPECT_EQ(bad.find('\n'), std::string::npos);
  EXPECT_EQ(error_of([] { read_calibration_json("/nonexistent/cal.json"); }),
            "/nonexistent/cal.json: cannot open for reading");
}

#ifdef GEOREF_HAVE_FIRMWARE_CALIBRATION_FILE
// The daemon's reader accepts what the host writes.
TEST(CalibrationJson, TheDaemonReadsWhatTheHostWrites) {
  const georef::firmware::CalibrationResult r =
      georef::firmware::parse_calibration(format_calibration_json(full_calibration()), "cal.json");
  ASSERT_TRUE(r.mount.has_value()) << r.error;
  EXPECT_DOUBLE_EQ(r.mount->boresight.phi_rad, georef::core::deg_to_rad(-0.1360));
  EXPECT_DOUBLE_EQ(r.mount->lever_b.x(), -0.203);
  EXPECT_EQ(r.method, "one-step");
}
#endif

TEST(ResultFiles, EoAndCheckpointsCsv) {
  TempFolder t;
  EoRow a;
  a.image = "12";
  a.strip = 3;
  a.time_s = 201610.5;
  a.p_c_L_m = {100.25, -200.5, 2480.125};
  a.lat_deg = 45.1;
  a.lon_deg = 9.2;
  a.h_m = 2480.5;
  a.opk_deg = {0.5, -0.25, 91.0};
  a.sigma_p_m = std::array<double, 3>{0.05, 0.06, 0.07};
  EoRow b = a;
  b.image = "13";
  b.strip.reset();
  b.sigma_p_m.reset();
  b.sigma_opk_mgon = std::array<double, 3>{1.0, 2.0, 3.5};
  write_eo_csv(t.path() / "eo.csv", {a, b});
  const CsvTable eo = CsvTable::read((t.path() / "eo.csv").string());
  ASSERT_EQ(eo.rows(), 2u);
  EXPECT_EQ(eo.text(0, eo.column("image")), "12");
  EXPECT_EQ(eo.integer(0, eo.column("strip")), 3);
  EXPECT_EQ(eo.text(1, eo.column("strip")), "");
  EXPECT_DOUBLE_EQ(eo.number(0, eo.column("time_s")), 201610.5);
  EXPECT_DOUBLE_EQ(eo.number(0, eo.column("y_L_m")), -200.5);
  EXPECT_DOUBLE_EQ(eo.number(0, eo.column("cam_lat_deg")), 45.1);
  EXPECT_DOUBLE_EQ(eo.number(0, eo.column("kappa_deg")), 91.0);
  EXPECT_DOUBLE_EQ(eo.number(0, eo.column("sigma_z_m")), 0.07);
  EXPECT_EQ(eo.text(0, eo.column("sigma_omega_mgon")), "");
  EXPECT_EQ(eo.text(1, eo.column("sigma_x_m")), "");
  EXPECT_DOUBLE_EQ(eo.number(1, eo.column("sigma_kappa_mgon")), 3.5);

  CheckpointRow c;
  c.point = "A0001";
  c.kind = "AGCP";
  c.images = 4;
  c.reference_L_m = {10.0, 20.0, 80.0};
  c.estimated_L_m = {10.05, 19.9, 80.125};
  write_checkpoints_csv(t.path() / "checkpoints.csv", {c});
  const CsvTable ck = CsvTable::read((t.path() / "checkpoints.csv").string());
  ASSERT_EQ(ck.rows(), 1u);
  EXPECT_EQ(ck.text(0, ck.column("kind")), "AGCP");
  EXPECT_EQ(ck.integer(0, ck.column("images")), 4);
  EXPECT_DOUBLE_EQ(ck.number(0, ck.column("dx_m")), 0.05);
  EXPECT_DOUBLE_EQ(ck.number(0, ck.column("dy_m")), -0.1);
  EXPECT_DOUBLE_EQ(ck.number(0, ck.column("dz_m")), 0.125);
  EXPECT_DOUBLE_EQ(ck.number(0, ck.column("z_ref_m")), 80.0);
  EXPECT_EQ(names_in(t.path()), (std::vector<std::string>{"checkpoints.csv", "eo.csv"}));
}

TEST(ResultFiles, CheckpointStatistics) {
  // Differences in x: AGCP +1, +3 (mean 2, rms sqrt(5), std sqrt(2)); NGCP -2.
  const auto row = [](const char* kind, double dx) {
    CheckpointRow r;
    r.point = "p";
    r.kind = kind;
    r.estimated_L_m = {dx, 0.0, 0.5};
    return r;
  };
  const std::vector<AxisStatistics> s =
      checkpoint_statistics({row("NGCP", -2.0), row("AGCP", 1.0), row("AGCP", 3.0)});
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].kind, "AGCP");
  EXPECT_EQ(s[0].count, 2u);
  EXPECT_DOUBLE_EQ(s[0].mean_m[0], 2.0);
  EXPECT_DOUBLE_EQ(s[0].rms_m[0], std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(s[0].std_m[0], std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(s[0].rms_m[2], 0.5);
  EXPECT_DOUBLE_EQ(s[0].std_m[2], 0.0);
  EXPECT_EQ(s[1].kind, "NGCP");
  EXPECT_DOUBLE_EQ(s[1].std_m[0], 0.0);  // one point: no spread
  EXPECT_EQ(s[2].kind, "all");
  EXPECT_EQ(s[2].count, 3u);
  EXPECT_DOUBLE_EQ(s[2].mean_m[0], 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s[2].rms_m[0], std::sqrt(14.0 / 3.0));

  Summary sum;
  sum.method = "two-step";
  sum.sigma0_um = 9.4;
  sum.checkpoints = s;
  sum.images = 144;
  const nlohmann::json j = nlohmann::json::parse(format_summary_json(sum));
  EXPECT_EQ(j["sigma0_um"], 9.4);
  EXPECT_EQ(j["images"], 144);
  EXPECT_EQ(j["checkpoints"][0]["kind"], "AGCP");
  EXPECT_EQ(j["checkpoints"][0]["mean_m"][0], 2.0);
  EXPECT_EQ(j["checkpoints"][2]["count"], 3);
}

TEST(ResultFiles, ResultsFolderIsWrittenWhole) {
  TempFolder t;
  Results r;
  r.calibration = full_calibration();
  r.eo.resize(2);
  r.checkpoints.resize(1);
  const fs::path out = t.path() / "out";
  write_results_folder(out, r, false);
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"calibration.json", "checkpoints.csv",
                                                     "eo.csv", "summary.json"}));
  EXPECT_EQ(read_calibration_json(out / "calibration.json").method, "one-step");
  // Only `out` is left in its parent (no temporary folders).
  EXPECT_EQ(names_in(t.path()), (std::vector<std::string>{"out"}));
  // A second write to the non-empty folder needs force; without it nothing changes.
  r.calibration.method = "two-step";
  EXPECT_EQ(error_of([&] { write_results_folder(out, r, false); }),
            out.string() + ": folder exists and is not empty (use --force to replace it)");
  EXPECT_EQ(read_calibration_json(out / "calibration.json").method, "one-step");
  write_results_folder(out, r, true);
  EXPECT_EQ(read_calibration_json(out / "calibration.json").method, "two-step");
  EXPECT_EQ(names_in(t.path()), (std::vector<std::string>{"out"}));
  // An existing empty folder is fine without force.
  fs::create_directory(t.path() / "empty");
  write_results_folder(t.path() / "empty", r, false);
  EXPECT_EQ(names_in(t.path() / "empty").size(), 4u);
}

TEST(AtomicWrite, NothingIsLeftOnFailure) {
  TempFolder t;
  const fs::path out = t.path() / "out";
  // A failure half-way through filling the folder: no `out`, no temporary folder.
  EXPECT_EQ(error_of([&] {
              write_folder_atomically(out, false, [](const fs::path& tmp) {
                write_file_atomically(tmp / "a.txt", "first file");
                throw WriteError("disk full (simulated)");
              });
            }),
            "disk full (simulated)");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(names_in(t.path()).empty());
  // A failure while replacing a folder with force: the old folder stays as it was.
  fs::create_directory(out);
  std::ofstream(out / "old.txt") << "old";
  EXPECT_THROW(write_folder_atomically(out, true, [](const fs::path&) { throw WriteError("x"); }),
               WriteError);
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"old.txt"}));
  EXPECT_EQ(names_in(t.path()), (std::vector<std::string>{"out"}));
  // An AtomicFile not committed leaves nothing; the final name is untouched.
  std::ofstream(t.path() / "f.txt") << "before";
  {
    AtomicFile f(t.path() / "f.txt");
    f.write("after, but never committed");
  }
  EXPECT_EQ(slurp(t.path() / "f.txt"), "before");
  EXPECT_EQ(names_in(t.path()), (std::vector<std::string>{"f.txt", "out"}));
  write_file_atomically(t.path() / "f.txt", "after");
  EXPECT_EQ(slurp(t.path() / "f.txt"), "after");
  // Errors name the path.
  EXPECT_EQ(error_of([&] {
              write_file_atomically(t.path() / "nodir" / "x.json", "{}");
            }).rfind((t.path() / "nodir" / "x.json").string() + ": cannot create", 0),
            0u);
  EXPECT_EQ(
      error_of([&] { write_folder_atomically(t.path() / "f.txt", true, [](const fs::path&) {}); }),
      (t.path() / "f.txt").string() + ": exists and is not a folder");
  EXPECT_EQ(error_of([&] {
              write_folder_atomically(t.path() / "no" / "out", false, [](const fs::path&) {});
            }),
            (t.path() / "no" / "out").string() + ": parent folder '" + (t.path() / "no").string() +
                "' does not exist");
}
