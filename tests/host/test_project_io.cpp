// The project folder reader and validator (docs/project-folder.md): the good case of each file,
// each malformed case with its one-line error naming file:line and column, the local frame
// origin rule, a flight's EO log read as nav.csv, and the selections.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "georef/core/units.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/host/project/csv_table.hpp"
#include "georef/host/project/project.hpp"

namespace fs = std::filesystem;
using namespace georef::host::project;
using georef::core::deg_to_rad;
using georef::core::mgon_to_rad;

namespace {

const fs::path kSmall = fs::path(GEOREF_PROJECT_TEST_DATA) / "small";

class TempFolder {
 public:
  TempFolder() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ =
        fs::temp_directory_path() / ("georef-test-project-" + std::string(info->test_suite_name()) +
                                     "-" + info->name() + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempFolder() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }
  // A copy of the small project with one file replaced.
  [[nodiscard]] fs::path small_with(const std::string& name, const std::string& text) const {
    for (const auto& e : fs::directory_iterator(kSmall))
      fs::copy_file(e.path(), path_ / e.path().filename());
    write(name, text);
    return path_;
  }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name, std::ios::binary | std::ios::trunc) << text;
  }

 private:
  fs::path path_;
};

// The message of the ProjectError that f throws.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ProjectError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(ProjectRead, SmallProjectGoodCase) {
  const Project p = read_project(kSmall);
  // camera.json
  EXPECT_DOUBLE_EQ(p.camera.io.focal_mm, 153.0);
  EXPECT_DOUBLE_EQ(p.camera.io.x0_mm, 0.01);
  EXPECT_DOUBLE_EQ(p.camera.io.y0_mm, -0.02);
  EXPECT_DOUBLE_EQ(p.camera.io.format_w_mm, 230.0);
  EXPECT_DOUBLE_EQ(p.camera.io.pixel_um, 12.0);
  EXPECT_DOUBLE_EQ(p.camera.sigma_image_um, kDefaultSigmaImageUm);
  EXPECT_DOUBLE_EQ(p.camera.io.distortion.k1, -1.5e-8);
  EXPECT_DOUBLE_EQ(p.camera.io.distortion.k2, 0.0);
  EXPECT_DOUBLE_EQ(p.camera.io.distortion.p2, 2e-7);
  // nav.csv: columns in any order, an extra column, a comment line.
  ASSERT_EQ(p.images.size(), 3u);
  EXPECT_EQ(p.images[0].id, "101");
  EXPECT_DOUBLE_EQ(p.images[0].time_s, 345600.25);
  EXPECT_DOUBLE_EQ(p.images[0].imu.lat_rad, deg_to_rad(45.19));
  EXPECT_DOUBLE_EQ(p.images[0].imu.lon_rad, deg_to_rad(9.15));
  EXPECT_DOUBLE_EQ(p.images[0].imu.h_ell_m, 1300.0);
  EXPECT_DOUBLE_EQ(p.images[0].rph.roll_rad, deg_to_rad(0.5));
  EXPECT_DOUBLE_EQ(p.images[0].rph.pitch_rad, deg_to_rad(-0.25));
  EXPECT_DOUBLE_EQ(p.images[0].rph.heading_rad, deg_to_rad(90.5));
  EXPECT_EQ(p.images[0].strip, 1);
  EXPECT_EQ(p.images[2].strip, 2);
  EXPECT_EQ(p.images[0].line, 3u);
  EXPECT_FALSE(p.images[0].sigmas.has_value());
  EXPECT_FALSE(p.images[0].v_n_mps.has_value());
  // ground points
  ASSERT_EQ(p.ground_points.size(), 2u);
  EXPECT_EQ(p.ground_points[0].id, "G1");
  EXPECT_EQ(p.ground_points[0].kind, "AGCP");
  EXPECT_EQ(p.ground_points[0].role, Role::control);
  EXPECT_DOUBLE_EQ(*p.ground_points[0].sigma_en_m, 0.02);
  EXPECT_DOUBLE_EQ(*p.ground_points[0].sigma_u_m, 0.03);
  EXPECT_EQ(p.ground_points[1].role, Role::check);
  EXPECT_FALSE(p.ground_points[1].sigma_en_m.has_value());
  EXPECT_EQ(p.control_point_count(), 1u);
  EXPECT_EQ(p.check_point_count(), 1u);
  // image points: G1, G2 ground, t1 a tie point in three images.
  ASSERT_EQ(p.image_points.size(), 6u);
  ASSERT_EQ(p.points.size(), 3u);
  EXPECT_EQ(p.tie_point_count(), 1u);
  const Point& t1 = p.points.at(p.point_index.at("t1"));
  EXPECT_TRUE(t1.is_tie());
  EXPECT_EQ(t1.observations, 3u);
  EXPECT_EQ(p.points.at(p.point_index.at("G1")).observations, 2u);
  EXPECT_EQ(p.image_points[0].image, p.image_index.at("101"));
  EXPECT_EQ(p.image_points[0].point, p.point_index.at("G1"));
  EXPECT_DOUBLE_EQ(p.image_points[0].x_mm, -10.5);
  EXPECT_DOUBLE_EQ(p.image_points[0].y_mm, 20.25);
  EXPECT_TRUE(p.warnings.empty()) << p.warnings.front();
  // Origin: no project.json, so the mean of the ground points, on the ellipsoid.
  EXPECT_EQ(p.origin.source, OriginSource::ground_points_mean);
  EXPECT_NEAR(p.origin.lat_deg, 45.194, 1e-12);
  EXPECT_NEAR(p.origin.lon_deg, 9.155, 1e-12);
  // A ground point's L coordinates: the origin at h = 0 is (0, 0, 0); G1 is 0.003 deg south and
  // east, 80 m up (a degree of latitude is ~111.1 km here, of longitude ~78.6 km).
  EXPECT_NEAR(p.ground_points[0].p_L.x(), -0.003 * 78.6e3, 30.0);
  EXPECT_NEAR(p.ground_points[0].p_L.y(), -0.003 * 111.1e3, 30.0);
  EXPECT_NEAR(p.ground_points[0].p_L.z(), 80.0, 0.1);
  EXPECT_EQ(p.strips(), (std::vector<int>{1, 2}));
}

TEST(ProjectRead, OriginFromProjectJson) {
  TempFolder t;
  const fs::path dir =
      t.small_with("project.json", R"({"origin": {"lat_deg": 45.2, "lon_deg": 9.1}})");
  const Project p = read_project(dir);
  EXPECT_EQ(p.origin.source, OriginSource::project_json);
  EXPECT_DOUBLE_EQ(p.origin.lat_deg, 45.2);
  EXPECT_DOUBLE_EQ(p.origin.lon_deg, 9.1);
  EXPECT_DOUBLE_EQ(p.frame.origin_lat_rad(), deg_to_rad(45.2));
}

TEST(ProjectRead, OriginWithoutGroundPointsIsTheNavMean) {
  const std::vector<Image> images = read_nav_csv(kSmall / "nav.csv");
  const Origin o = choose_origin(std::nullopt, {}, images);
  EXPECT_EQ(o.source, OriginSource::nav_mean);
  EXPECT_NEAR(o.lat_deg, (45.19 + 45.19 + 45.199) / 3.0, 1e-12);
  EXPECT_NEAR(o.lon_deg, 9.155, 1e-12);
}

TEST(ProjectRead, OriginMeanAcrossTheAntimeridian) {
  std::vector<GroundPoint> g(2);
  g[0].position = {deg_to_rad(10.0), deg_to_rad(179.0), 0.0};
  g[1].position = {deg_to_rad(12.0), deg_to_rad(-179.0), 0.0};
  const Origin o = choose_origin(std::nullopt, g, {});
  EXPECT_NEAR(o.lat_deg, 11.0, 1e-12);
  EXPECT_NEAR(std::abs(o.lon_deg), 180.0, 1e-9);
}

TEST(ProjectRead, NavOptionalColumns) {
  TempFolder t;
  t.write("nav.csv",
          "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,vn_mps,ve_mps,vd_mps,"
          "wx_dps,wy_dps,wz_dps,sigma_north_m,sigma_east_m,sigma_down_m,sigma_roll_mgon,"
          "sigma_pitch_mgon,sigma_heading_mgon\n"
          "a,1,45,9,100,0,0,0,70,-1,0.5,0.1,-0.2,0.3,0.06,0.05,0.1,8,9,10\n"
          "b,2,45,9,100,0,0,0,,,,,,,,,,,,\n");
  const std::vector<Image> im = read_nav_csv(t.path() / "nav.csv");
  ASSERT_EQ(im.size(), 2u);
  ASSERT_TRUE(im[0].v_n_mps && im[0].omega_b_radps && im[0].sigmas);
  EXPECT_DOUBLE_EQ(im[0].v_n_mps->x(), 70.0);
  EXPECT_DOUBLE_EQ(im[0].v_n_mps->z(), 0.5);
  EXPECT_DOUBLE_EQ(im[0].omega_b_radps->y(), deg_to_rad(-0.2));
  EXPECT_DOUBLE_EQ(im[0].sigmas->north_m, 0.06);
  EXPECT_DOUBLE_EQ(im[0].sigmas->east_m, 0.05);
  EXPECT_DOUBLE_EQ(im[0].sigmas->down_m, 0.1);
  EXPECT_DOUBLE_EQ(im[0].sigmas->roll_rad, mgon_to_rad(8.0));
  EXPECT_DOUBLE_EQ(im[0].sigmas->heading_rad, mgon_to_rad(10.0));
  EXPECT_FALSE(im[1].v_n_mps.has_value());
  EXPECT_FALSE(im[1].sigmas.has_value());
  EXPECT_EQ(im[0].strip, 0);
}

// docs/project-folder.md: "A flight's EO file is a valid nav.csv": rows formatted by georefd's own
// writer.
TEST(ProjectRead, GeorefdEoLogIsAValidNavCsv) {
  georef::core::EoRecord r;
  r.event_number = 7;
  r.source = georef::core::EventSource::kMark1;
  r.t_mid = georef::core::GpsTime{(1216LL * 604800LL + 201600LL) * 1'000'000'000LL + 250'000'000LL};
  r.t_pulse = r.t_mid;
  r.imu = {deg_to_rad(45.19), deg_to_rad(9.16), 2480.5};
  r.imu_attitude = {deg_to_rad(0.5), deg_to_rad(1.25), deg_to_rad(91.0)};
  r.v_n_mps = Eigen::Vector3d(1.0, 70.0, -0.25);
  r.omega_b_radps = Eigen::Vector3d(0.001, -0.002, 0.003);
  r.has_sigmas = true;
  r.sigmas.north_m = 0.05f;
  r.sigmas.east_m = 0.06f;
  r.sigmas.down_m = 0.1f;
  r.sigmas.roll_rad = static_cast<float>(mgon_to_rad(8.0));
  r.sigmas.pitch_rad = static_cast<float>(mgon_to_rad(8.0));
  r.sigmas.heading_rad = static_cast<float>(mgon_to_rad(10.0));
  r.nav_status = georef::core::NavStatus::kGood;
  char row[1024];
  const std::size_t n = georef::firmware::format_eo_csv_row(r, row, sizeof row);
  ASSERT_GT(n, 0u);
  TempFolder t;
  t.write("nav.csv",
          std::string(georef::firmware::eo_csv_header()) + "\n" + std::string(row, n) + "\n");
  const std::vector<Image> im = read_nav_csv(t.path() / "nav.csv");
  ASSERT_EQ(im.size(), 1u);
  EXPECT_EQ(im[0].id, "7");
  EXPECT_NEAR(im[0].time_s, 201600.25, 1e-9);
  EXPECT_NEAR(im[0].imu.lat_rad, deg_to_rad(45.19), 1e-11);
  EXPECT_NEAR(im[0].imu.h_ell_m, 2480.5, 1e-4);
  EXPECT_NEAR(im[0].rph.heading_rad, deg_to_rad(91.0), 1e-10);
  ASSERT_TRUE(im[0].sigmas && im[0].v_n_mps && im[0].omega_b_radps);
  EXPECT_NEAR(im[0].sigmas->north_m, 0.05, 1e-9);
  EXPECT_NEAR(im[0].sigmas->east_m, 0.06, 1e-9);
  EXPECT_NEAR(im[0].sigmas->heading_rad, mgon_to_rad(10.0), mgon_to_rad(1e-3));
  EXPECT_NEAR(im[0].v_n_mps->y(), 70.0, 1e-4);
  EXPECT_NEAR(im[0].omega_b_radps->z(), 0.003, 1e-7);

  // An event without navigation (the log leaves its pose empty) is a clear error.
  georef::core::EoRecord none = r;
  none.event_number = 8;
  none.flags = georef::core::eo_flag::kNoPose;
  const std::size_t m = georef::firmware::format_eo_csv_row(none, row, sizeof row);
  t.write("nav.csv",
          std::string(georef::firmware::eo_csv_header()) + "\n" + std::string(row, m) + "\n");
  EXPECT_EQ(error_of([&] { read_nav_csv(t.path() / "nav.csv"); }),
            (t.path() / "nav.csv").string() +
                ":2: image '8' has no IMU pose (column 'lat_deg' is empty; an EO-log event without "
                "navigation: remove the row)");
}

// --- malformed files: one line each, naming file:line and column --------------------------------

struct Malformed {
  const char* file;
  const char* text;
  const char* expected;  // after "<folder>/"
};

class ProjectMalformed : public ::testing::TestWithParam<Malformed> {};

TEST_P(ProjectMalformed, GivesItsOneLineError) {
  TempFolder t;
  const Malformed& m = GetParam();
  const fs::path dir = t.small_with(m.file, m.text);
  const std::string e = error_of([&] { read_project(dir); });
  EXPECT_EQ(e, (dir / m.expected).string());
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(
    Files, ProjectMalformed,
    ::testing::Values(
        // nav.csv
        Malformed{"nav.csv",
                  "image,time_s,lat_deg,lon_deg,h_m,roll_deg,heading_deg\n1,2,3,4,5,6,7\n",
                  "nav.csv:1: missing required column 'pitch_deg'"},
        Malformed{"nav.csv",
                  "# "
                  "comment\nimage,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg\n101,1,"
                  "45.1x,9,1,0,0,0\n",
                  "nav.csv:3: column 'lat_deg': '45.1x' is not a number"},
        Malformed{
            "nav.csv",
            "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg\n101,1,95,9,1,0,0,0\n",
            "nav.csv:2: column 'lat_deg': 95 is out of range [-90, 90]"},
        Malformed{"nav.csv",
                  "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg\n101,1,45,9,1,0,"
                  "0,0\n102,2,45,9,1,0,0,0\n101,3,45,9,1,0,0,0\n",
                  "nav.csv:4: image '101' appears twice (first at line 2)"},
        Malformed{
            "nav.csv",
            "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg\n101,1,45,9,1,0,0\n",
            "nav.csv:2: 7 fields, the header has 8"},
        Malformed{
            "nav.csv",
            "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg\n,1,45,9,1,0,0,0\n",
            "nav.csv:2: column 'image': empty"},
        Malformed{
            "nav.csv",
            "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg\n101,,45,9,1,0,0,0\n",
            "nav.csv:2: column 'time_s': empty"},
        Malformed{"nav.csv",
                  "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,strip\n101,1,45,"
                  "9,1,0,0,0,0\n",
                  "nav.csv:2: column 'strip': '0' must be an integer >= 1"},
        Malformed{"nav.csv",
                  "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,strip\n101,1,45,"
                  "9,1,0,0,0,two\n",
                  "nav.csv:2: column 'strip': 'two' is not an integer"},
        Malformed{"nav.csv",
                  "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,sigma_north_m,"
                  "sigma_east_m,sigma_down_m\n101,1,45,9,1,0,0,0,0.1,0.1,0.1\n",
                  "nav.csv:2: sigma_*_m/sigma_*_mgon: give all 6 columns or none (3 given)"},
        Malformed{"nav.csv",
                  "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,vn_mps,ve_mps,"
                  "vd_mps\n101,1,45,9,1,0,0,0,70,0,-0\n102,1,45,9,1,0,0,0,70,,\n",
                  "nav.csv:3: vn_mps/ve_mps/vd_mps: give all 3 columns or none (1 given)"},
        Malformed{"nav.csv",
                  "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,sigma_north_m,"
                  "sigma_east_m,sigma_down_m,sigma_roll_mgon,sigma_pitch_mgon,sigma_heading_"
                  "mgon\n101,1,45,9,1,0,0,0,0.1,0.1,0.1,8,-8,10\n",
                  "nav.csv:2: column 'sigma_pitch_mgon': -8 must be > 0"},
        Malformed{"nav.csv", "image,image,time_s\n",
                  "nav.csv:1: column 'image' appears twice in the header"},
        Malformed{"nav.csv", "# only a comment\n", "nav.csv: no header row"},
        Malformed{"nav.csv", "image,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg\n",
                  "nav.csv: no images"},
        // image_points.csv
        Malformed{"image_points.csv", "image,point,x_mm\n101,G1,1\n",
                  "image_points.csv:1: missing required column 'y_mm'"},
        Malformed{"image_points.csv", "image,point,x_mm,y_mm\n101,G1,1,2\n999,G1,1,2\n",
                  "image_points.csv:3: image '999' is not in nav.csv"},
        Malformed{"image_points.csv", "image,point,x_mm,y_mm\n101,G1,1,2\n101,G1,3,4\n",
                  "image_points.csv:3: point 'G1' measured twice in image '101' (first at line 2)"},
        Malformed{"image_points.csv", "image,point,x_mm,y_mm\n101,G1,1,nan\n",
                  "image_points.csv:2: column 'y_mm': 'nan' is not a number"},
        // (Outside the format: left out, not refused: OutsideFormatIsLeftOutAndNamed.)
        Malformed{"image_points.csv", "image,point,x_mm,y_mm\n101,,1,2\n",
                  "image_points.csv:2: column 'point': empty"},
        // ground_points.csv
        Malformed{"ground_points.csv",
                  "point,kind,role,lat_deg,lon_deg,h_m\nG1,AGCP,reference,45,9,80\n",
                  "ground_points.csv:2: column 'role': 'reference', expected control or check"},
        Malformed{
            "ground_points.csv",
            "point,kind,role,lat_deg,lon_deg,h_m\nG1,AGCP,control,45,9,80\nG1,NGCP,check,45,9,80\n",
            "ground_points.csv:3: point 'G1' appears twice (first at line 2)"},
        Malformed{"ground_points.csv", "point,kind,lat_deg,lon_deg,h_m\nG1,AGCP,45,9,80\n",
                  "ground_points.csv:1: missing required column 'role'"},
        Malformed{"ground_points.csv",
                  "point,kind,role,lat_deg,lon_deg,h_m,sigma_en_m\nG1,AGCP,control,45,9,80,0\n",
                  "ground_points.csv:2: column 'sigma_en_m': 0 must be > 0"},
        Malformed{"ground_points.csv", "point,kind,role,lat_deg,lon_deg,h_m\nG1,,control,45,9,80\n",
                  "ground_points.csv:2: column 'kind': empty"},
        Malformed{"ground_points.csv",
                  "point,kind,role,lat_deg,lon_deg,h_m\nG1,AGCP,control,45,200000,80\n",
                  "ground_points.csv:2: column 'lon_deg': 200000 is out of range [-360, 360]"},
        // camera.json
        Malformed{"camera.json",
                  R"({"principal_point_mm": [0, 0], "format_mm": [230, 230], "pixel_um": 12})",
                  "camera.json: 'focal_mm': expected a number > 0 (mm)"},
        Malformed{
            "camera.json",
            R"({"focal_mm": -1, "principal_point_mm": [0, 0], "format_mm": [230, 230], "pixel_um": 12})",
            "camera.json: 'focal_mm': expected > 0"},
        Malformed{
            "camera.json",
            R"({"focal_mm": 153, "principal_point_mm": [0], "format_mm": [230, 230], "pixel_um": 12})",
            "camera.json: 'principal_point_mm': expected an array [x0, y0] of 2 numbers (mm)"},
        Malformed{
            "camera.json",
            R"({"focal_mm": 153, "principal_point_mm": [0, 0], "format_mm": [230, 230], "pixel_um": 12, "distortion": {"k5": 1}})",
            "camera.json: 'distortion.k5': unknown coefficient (expected k1, k2, k3, k4, p1, p2)"},
        Malformed{
            "camera.json",
            R"({"focal_mm": 153, "principal_point_mm": [0, 0], "format_mm": [230, 230], "pixel_um": 12, "sigma_image_um": 0})",
            "camera.json: 'sigma_image_um': expected > 0"},
        Malformed{"camera.json", "[1, 2]", "camera.json: expected a JSON object"},
        // project.json
        Malformed{"project.json", R"({"origin": {"lat_deg": 95, "lon_deg": 9}})",
                  "project.json: 'origin.lat_deg': expected a number in [-90, 90]"},
        Malformed{
            "project.json", R"({"origin": {"lat_deg": 45, "lon_deg": 9, "h_m": 100}})",
            "project.json: 'origin.h_m': the frame's origin is on the ellipsoid (0 or absent)"}));

TEST(ProjectRead, OutsideFormatIsLeftOutAndNamed) {
  // Outside the 230 x 230 mm format by more than its 1 mm margin: the 512 mm typing error, and
  // 116.5 mm (1.5 mm beyond the edge). Named with file:line, left out, the rest read.
  TempFolder t;
  const fs::path dir = t.small_with(
      "image_points.csv", "image,point,x_mm,y_mm\n101,G1,1,2\n102,G1,512.0,21\n101,G2,1,-116.5\n");
  const Project p = read_project(dir);
  ASSERT_EQ(p.image_points.size(), 1u);
  EXPECT_DOUBLE_EQ(p.image_points[0].x_mm, 1.0);
  ASSERT_EQ(p.left_out.size(), 2u);
  EXPECT_EQ(p.left_out[0].image, "102");
  EXPECT_EQ(p.left_out[0].point, "G1");
  EXPECT_DOUBLE_EQ(p.left_out[0].x_mm, 512.0);
  EXPECT_EQ(p.left_out[0].message,
            (dir / "image_points.csv").string() +
                ":3: point 'G1' in image '102' at (512.000, 21.000) mm lies outside "
                "the 230.0 x 230.0 mm format of camera.json: left out");
  EXPECT_EQ(p.left_out[1].message,
            (dir / "image_points.csv").string() +
                ":4: point 'G2' in image '101' at (1.000, -116.500) mm lies outside "
                "the 230.0 x 230.0 mm format of camera.json: left out");
}

TEST(ProjectRead, OutsideFormatMargin) {
  // 115.9 mm from the centre of a 230 mm format: 0.9 mm beyond the edge, inside the margin.
  TempFolder t;
  const fs::path dir = t.small_with("image_points.csv",
                                    "image,point,x_mm,y_mm\n101,G1,115.9,-115.9\n102,G1,-90,21\n");
  EXPECT_EQ(read_project(dir).image_points.size(), 2u);
}

TEST(ProjectRead, InvalidJsonNamesTheFile) {
  TempFolder t;
  const fs::path dir = t.small_with("camera.json", "{\"focal_mm\": 153,,}");
  const std::string e = error_of([&] { read_project(dir); });
  EXPECT_EQ(e.rfind((dir / "camera.json").string() + ": not valid JSON: ", 0), 0u) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST(ProjectRead, MissingFileAndFolder) {
  TempFolder t;
  const fs::path dir = t.small_with("camera.json", "{}");
  fs::remove(dir / "ground_points.csv");
  // camera.json is read first: its error comes first.
  EXPECT_EQ(error_of([&] { read_project(dir); }),
            (dir / "camera.json").string() + ": 'focal_mm': expected a number > 0 (mm)");
  fs::copy_file(kSmall / "camera.json", dir / "camera.json", fs::copy_options::overwrite_existing);
  EXPECT_EQ(error_of([&] { read_project(dir); }),
            (dir / "ground_points.csv").string() + ": cannot open for reading");
  EXPECT_EQ(error_of([&] { read_project(dir / "nope"); }),
            (dir / "nope").string() + ": not a project folder (no such folder)");
}

TEST(ProjectRead, Warnings) {
  TempFolder t;
  const fs::path dir = t.small_with(
      "image_points.csv", "image,point,x_mm,y_mm\n101,G1,1,2\n102,G1,1,2\n101,lonely,0,0\n");
  const Project p = read_project(dir);
  EXPECT_EQ(p.warnings, (std::vector<std::string>{
                            "image '201' has no image points", "ground point 'G2' is in no image",
                            "tie point 'lonely' is in 1 image (a tie point needs two)"}));
}

// --- selections ----------------------------------------------------------------------------------

TEST(ProjectSelect, ByStrips) {
  const Project p = read_project(kSmall);
  const Project s = select_strips(p, {2});
  ASSERT_EQ(s.images.size(), 1u);
  EXPECT_EQ(s.images[0].id, "201");
  // Image 201 sees t1 and G2; G1 stays as a ground point (no observations), t1 stays (1 image).
  EXPECT_EQ(s.image_points.size(), 2u);
  EXPECT_EQ(s.ground_points.size(), 2u);
  EXPECT_EQ(s.tie_point_count(), 1u);
  EXPECT_EQ(s.points.at(s.point_index.at("G1")).observations, 0u);
  for (const ImagePoint& ip : s.image_points) EXPECT_EQ(ip.image, 0u);
  EXPECT_EQ(s.points[s.image_points[1].point].id, "G2");
  // The frame does not move.
  EXPECT_EQ(s.origin.lat_deg, p.origin.lat_deg);
  EXPECT_EQ(s.ground_points[0].p_L, p.ground_points[0].p_L);
  EXPECT_EQ(error_of([&] { select_strips(p, {3}); }), "--strips: strip 3 is not in nav.csv");
  // The input is untouched.
  EXPECT_EQ(p.images.size(), 3u);
}

TEST(ProjectSelect, ByImagesDropsUnseenTiePoints) {
  const Project p = read_project(kSmall);
  const Project s = select_images(p, {"101"});
  ASSERT_EQ(s.images.size(), 1u);
  EXPECT_EQ(s.image_points.size(), 2u);  // G1 and t1
  const Project none = select_images(p, {"201"});
  EXPECT_EQ(none.image_points.size(), 2u);
  EXPECT_EQ(error_of([&] {
              select_images(p, {"101", "xyz"});
            }),
            "--images: image 'xyz' is not in nav.csv");
  const Project without_tie = select_images(select_images(p, {"101", "102"}), {"102"});
  EXPECT_EQ(without_tie.tie_point_count(), 1u);
}

TEST(ProjectSelect, ByControlList) {
  const Project p = read_project(kSmall);
  const Project s = select_control(p, {"G2"});
  EXPECT_EQ(s.ground_points[0].role, Role::check);
  EXPECT_EQ(s.ground_points[1].role, Role::control);
  EXPECT_EQ(error_of([&] { select_control(p, {"t1"}); }),
            "--control: point 't1' is not in ground_points.csv");
  EXPECT_EQ(error_of([&] { select_control(p, {"Q"}); }),
            "--control: point 'Q' is not in ground_points.csv");
}

TEST(ProjectSelect, ParseLists) {
  EXPECT_EQ(parse_strip_list("1,3-5,9", "--strips"), (std::vector<int>{1, 3, 4, 5, 9}));
  EXPECT_EQ(error_of([] { parse_strip_list("1,x", "--strips"); }),
            "--strips '1,x': expected strip numbers like 1,2,5-7");
  EXPECT_EQ(error_of([] { parse_strip_list("5-3", "--strips"); }),
            "--strips '5-3': expected strip numbers like 1,2,5-7");
  EXPECT_EQ(parse_id_list("A1, A2 ,B", "--control"), (std::vector<std::string>{"A1", "A2", "B"}));
  EXPECT_EQ(error_of([] { parse_id_list("A1,,B", "--control"); }),
            "--control 'A1,,B': empty id in the list");
}

TEST(CsvTable, ReadsFormatsMdTables) {
  TempFolder t;
  t.write("t.csv", "# comment\n b , a \r\n\n2, x y \r\n# more\n3,z\n");
  const CsvTable table = CsvTable::read((t.path() / "t.csv").string());
  ASSERT_EQ(table.rows(), 2u);
  EXPECT_EQ(table.column("a"), 1u);
  EXPECT_EQ(table.find_column("c"), CsvTable::npos);
  EXPECT_EQ(table.text(0, 1), "x y");
  EXPECT_EQ(table.integer(1, 0), 3);
  EXPECT_EQ(table.line(1), 6u);
  EXPECT_EQ(table.where(0), (t.path() / "t.csv").string() + ":4");
}
