// The calibration-flight simulator: the pavia preset's counts and geometry, image points that
// project from the truth, nav.csv that recomposes to the truth camera EO (both checked with the
// chain and the collinearity written out by hand, not with the functions the simulator uses),
// the navigation errors' sigma and time correlation, blunders, bias, synchronisation offset, and
// the written folder read back through the project reader.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <vector>

#include <GeographicLib/LocalCartesian.hpp>
#include <nlohmann/json.hpp>

#include "georef/core/camera_mount.hpp"
#include "georef/core/geodetic.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/camera_model.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/simulate.hpp"

namespace fs = std::filesystem;
using namespace georef::host::project;
using georef::host::InteriorOrientation;
using georef::host::project_mm;
namespace core = georef::core;
using core::deg_to_rad;
using core::mgon_to_rad;
using core::rad_to_deg;

namespace {

class TempFolder {
 public:
  TempFolder() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("georef-test-sim-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempFolder() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

SimulationConfig pavia(bool noise_free = false) {
  SimulationConfig c = preset_config("pavia");
  if (noise_free) c.make_noise_free();
  return c;
}

// East, north, up difference a - b at b (metres), independent of the simulator's own shift.
Eigen::Vector3d enu_difference(const core::Geodetic& a, const core::Geodetic& b) {
  return core::R_G_enu(b.lat_rad, b.lon_rad).transpose() *
         (core::ecef_from_geodetic(a) - core::ecef_from_geodetic(b));
}

const Simulation& noisy_pavia() {
  static const Simulation sim = simulate(pavia());
  return sim;
}
const Simulation& clean_pavia() {
  static const Simulation sim = simulate(pavia(true));
  return sim;
}

}  // namespace

TEST(SimulatePavia, CountsAsTheSeedsBlock) {
  const Simulation& s = noisy_pavia();
  EXPECT_EQ(s.images.size(), 144u);
  EXPECT_EQ(s.strips.size(), 11u);
  EXPECT_EQ(s.count(PointKind::tie), 466u);
  EXPECT_EQ(s.count(PointKind::agcp), 154u);
  EXPECT_EQ(s.count(PointKind::ngcp), 45u);
  EXPECT_EQ(s.control_count(), 35u);
  // Only AGCP are control.
  for (const SimPoint& p : s.points) {
    if (p.control) {
      EXPECT_EQ(p.kind, PointKind::agcp);
    }
  }
  // 7 east-west strips on 6 lines (the first flown back and forth), 4 cross strips on 2 lines
  // each flown in both directions.
  std::map<int, std::string> ew, cross;
  for (const SimStrip& st : s.strips) (st.cross ? cross : ew)[st.line] += st.direction;
  EXPECT_EQ(ew.size(), 6u);
  EXPECT_EQ(ew[0], "EW");
  EXPECT_EQ(cross.size(), 2u);
  EXPECT_EQ(std::set<char>(cross[0].begin(), cross[0].end()), (std::set<char>{'N', 'S'}));
  EXPECT_EQ(std::set<char>(cross[1].begin(), cross[1].end()), (std::set<char>{'N', 'S'}));
  std::size_t n = 0;
  for (const SimStrip& st : s.strips) n += st.images;
  EXPECT_EQ(n, 144u);
  // Every image sees points; every point is in at least two images.
  std::vector<std::size_t> per_image(s.images.size(), 0), per_point(s.points.size(), 0);
  for (const SimObservation& o : s.observations) {
    ++per_image[o.image];
    ++per_point[o.point];
  }
  EXPECT_GT(*std::min_element(per_image.begin(), per_image.end()), 5u);
  EXPECT_GE(*std::min_element(per_point.begin(), per_point.end()), 2u);
}

TEST(SimulatePavia, ExposureTimesAndGaps) {
  const Simulation& s = noisy_pavia();
  const double dt = 736.0 / 70.0;
  for (const SimStrip& st : s.strips) {
    for (std::size_t i = st.first_image + 1; i < st.first_image + st.images; ++i) {
      EXPECT_NEAR(s.images[i].time_s - s.images[i - 1].time_s, dt, 1e-9);
      EXPECT_EQ(s.images[i].strip, st.number);
    }
    if (st.first_image > 0) {
      const double gap = s.images[st.first_image].time_s - s.images[st.first_image - 1].time_s;
      EXPECT_GE(gap, 150.0);
      EXPECT_LE(gap, 210.0);
    }
  }
  EXPECT_GE(s.images.front().time_s, 0.0);
  EXPECT_LT(s.images.back().time_s, 604800.0);
  // Ground speed ~70 m/s, level flight with small attitude variations.
  for (const SimImage& im : s.images) {
    EXPECT_NEAR(std::hypot(im.v_n_mps.x(), im.v_n_mps.y()), 70.0, 1.0);
    EXPECT_LT(std::abs(rad_to_deg(im.rph.roll_rad)), 1.2);
    EXPECT_LT(std::abs(rad_to_deg(im.rph.pitch_rad)), 2.0);
  }
}

TEST(SimulatePavia, ScaleAndOverlaps) {
  const Simulation& s = noisy_pavia();
  double ground_z = 0.0;
  std::size_t ng = 0;
  for (const SimPoint& p : s.points) {
    if (p.kind == PointKind::tie) continue;
    ground_z += p.p_L.z();
    ++ng;
  }
  ground_z /= static_cast<double>(ng);
  // L heights drop by d^2 / 2R away from the origin (< 2 m here): compare camera and ground in L.
  double camera_z = 0.0;
  for (const SimImage& im : s.images) camera_z += im.camera.p_c_L.z();
  camera_z /= static_cast<double>(s.images.size());
  const double scale = (camera_z - ground_z) / 0.300;
  EXPECT_NEAR(scale, 8000.0, 80.0);  // 1:8000 within 1 %
  // Forward overlap: 1 - base / footprint, footprint = 230 mm at that scale.
  double sum = 0.0;
  std::size_t pairs = 0;
  for (const SimStrip& st : s.strips) {
    for (std::size_t i = st.first_image + 1; i < st.first_image + st.images; ++i) {
      const Eigen::Vector3d d = s.images[i].camera.p_c_L - s.images[i - 1].camera.p_c_L;
      const double footprint = 0.230 * (s.images[i].camera.p_c_L.z() - ground_z) / 0.300;
      sum += 1.0 - d.head<2>().norm() / footprint;
      ++pairs;
    }
  }
  EXPECT_NEAR(sum / static_cast<double>(pairs), 0.60, 0.01);
  // Side overlap between neighbouring east-west lines.
  std::map<int, double> line_y;
  for (const SimStrip& st : s.strips) {
    if (!st.cross) line_y[st.line] = s.images[st.first_image + st.images / 2].camera.p_c_L.y();
  }
  for (int l = 1; l < 6; ++l) {
    EXPECT_NEAR(1.0 - (line_y[l] - line_y[l - 1]) / (0.230 * (camera_z - ground_z) / 0.3), 0.60,
                0.02);
  }
  // The field: ~6 x 4.5 km of ground points around the origin (lat 45.19, lon 9.16).
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (const SimPoint& p : s.points) {
    if (p.kind == PointKind::tie) continue;
    xmin = std::min(xmin, p.p_L.x());
    xmax = std::max(xmax, p.p_L.x());
    ymin = std::min(ymin, p.p_L.y());
    ymax = std::max(ymax, p.p_L.y());
    EXPECT_NEAR(p.geodetic.h_ell_m, 80.0, 10.0);
  }
  EXPECT_NEAR(xmax - xmin, 6000.0, 300.0);
  EXPECT_NEAR(ymax - ymin, 4500.0, 300.0);
  EXPECT_DOUBLE_EQ(s.origin.lat_deg, 45.19);
  EXPECT_DOUBLE_EQ(s.origin.lon_deg, 9.16);
}

TEST(SimulatePavia, ControlIsSpreadOverTheBlock) {
  const Simulation& s = noisy_pavia();
  int quadrant[4] = {0, 0, 0, 0};
  double xmin = 1e9, xmax = -1e9;
  for (const SimPoint& p : s.points) {
    if (!p.control) continue;
    ++quadrant[(p.p_L.x() > 0 ? 1 : 0) + (p.p_L.y() > 0 ? 2 : 0)];
    xmin = std::min(xmin, p.p_L.x());
    xmax = std::max(xmax, p.p_L.x());
  }
  for (int q : quadrant) EXPECT_GE(q, 6);
  EXPECT_LT(xmin, -2000.0);
  EXPECT_GT(xmax, 2000.0);
}

namespace {

// Independent of core's rotations and frames, and of the simulator's projection, for the two
// tests below: the products of docs/frames.md multiplied out by hand, GeographicLib's
// LocalCartesian for L (origin on the ellipsoid, x east, y north, z up), and the collinearity
// equations in their classical elementwise form.

// R = Rx(omega) Ry(phi) Rz(kappa) (docs/frames.md), multiplied out.
Eigen::Matrix3d hand_R_from_opk(const core::OmegaPhiKappa& opk) {
  const double co = std::cos(opk.omega_rad), so = std::sin(opk.omega_rad);
  const double cp = std::cos(opk.phi_rad), sp = std::sin(opk.phi_rad);
  const double ck = std::cos(opk.kappa_rad), sk = std::sin(opk.kappa_rad);
  Eigen::Matrix3d R;
  R << cp * ck, -cp * sk, sp,                                    //
      co * sk + so * sp * ck, co * ck - so * sp * sk, -so * cp,  //
      so * sk - co * sp * ck, so * ck + co * sp * sk, co * cp;
  return R;
}

// R_n_b = Rz(heading) Ry(pitch) Rx(roll) (docs/frames.md), multiplied out.
Eigen::Matrix3d hand_R_n_b(const core::RollPitchHeading& rph) {
  const double cr = std::cos(rph.roll_rad), sr = std::sin(rph.roll_rad);
  const double cp = std::cos(rph.pitch_rad), sp = std::sin(rph.pitch_rad);
  const double ch = std::cos(rph.heading_rad), sh = std::sin(rph.heading_rad);
  Eigen::Matrix3d R;
  R << ch * cp, ch * sp * sr - sh * cr, ch * sp * cr + sh * sr,  //
      sh * cp, sh * sp * sr + ch * cr, sh * sp * cr - ch * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

// Photo coordinates (mm) of p_L seen from a camera at p_c_L with attitude R = R_L_c, undistorted.
// From p_L = p_c_L + s R (x - x0, y - y0, -f): with d = p_L - p_c_L, R^T d = s (x - x0, y - y0,
// -f), so s = -(R^T d)_3 / f and
//   x = x0 - f (r11 dX + r21 dY + r31 dZ) / (r13 dX + r23 dY + r33 dZ)
//   y = y0 - f (r12 dX + r22 dY + r32 dZ) / (r13 dX + r23 dY + r33 dZ).
Eigen::Vector2d hand_collinearity_mm(const InteriorOrientation& io, const Eigen::Matrix3d& R,
                                     const Eigen::Vector3d& p_c_L, const Eigen::Vector3d& p_L) {
  const double dX = p_L.x() - p_c_L.x(), dY = p_L.y() - p_c_L.y(), dZ = p_L.z() - p_c_L.z();
  const double den = R(0, 2) * dX + R(1, 2) * dY + R(2, 2) * dZ;
  return {io.x0_mm - io.focal_mm * (R(0, 0) * dX + R(1, 0) * dY + R(2, 0) * dZ) / den,
          io.y0_mm - io.focal_mm * (R(0, 1) * dX + R(1, 1) * dY + R(2, 1) * dZ) / den};
}

}  // namespace

TEST(SimulatePavia, ImagePointsProjectFromTheTruth) {
  // Re-project each true point with the true EO, R_L_c rebuilt from the written omega, phi,
  // kappa by hand and projected with the hand collinearity equations (not the simulator's
  // project_camera_point_mm, nor core's R_from_opk): the residual is the injected noise,
  // sigma 5 um (10492 coordinates: the sample sigma is within 3 % at > 4 standard errors of
  // 0.7 %), mean ~0.
  for (const bool clean : {false, true}) {
    const Simulation& s = clean ? clean_pavia() : noisy_pavia();
    const InteriorOrientation& io = s.config.camera.io;
    ASSERT_TRUE(io.distortion.none());  // the hand equations have none
    double sum2 = 0.0, sum = 0.0, worst = 0.0;
    for (const SimObservation& o : s.observations) {
      const SimImage& im = s.images[o.image];
      const Eigen::Vector2d xy = hand_collinearity_mm(io, hand_R_from_opk(im.camera_opk),
                                                      im.camera.p_c_L, s.points[o.point].p_L);
      const double dx = o.x_mm - xy.x(), dy = o.y_mm - xy.y();
      sum += dx + dy;
      sum2 += dx * dx + dy * dy;
      worst = std::max({worst, std::abs(dx), std::abs(dy)});
      EXPECT_LE(std::abs(xy.x()), 115.0 + 1e-9);
      EXPECT_LE(std::abs(xy.y()), 115.0 + 1e-9);
    }
    const double n = 2.0 * static_cast<double>(s.observations.size());
    std::printf("%s: worst residual %.3g mm\n", clean ? "clean" : "noisy", worst);
    if (clean) {
      // Rounding only: opk written from R_L_c and rebuilt (1e-15 rad, x 300 mm) and the
      // division (1e-16 relative of 115 mm): < 1e-12 mm; 1e-9 mm leaves room.
      EXPECT_LT(worst, 1e-9);
    } else {
      EXPECT_NEAR(std::sqrt(sum2 / n) * 1e3, 5.0, 0.15);
      EXPECT_NEAR(sum / n * 1e3, 0.0, 0.2);  // 4 standard errors of 0.05 um
    }
  }
}

TEST(SimulatePavia, NavRecomposesToTheTruthCameraEo) {
  // Noise-free: nav.csv's IMU pose with the true mount gives the truth camera EO, the chain
  // R_L_c = R_L_n(IMU) R_n_b R_b_c, p_c_L = p_imu_L + R_L_b lever_b written out with
  // GeographicLib's LocalCartesian for L and R_L_n (its M maps ENU at a point to L) and the hand
  // rotations, where the simulator uses core::camera_pose_local.
  const Simulation& s = clean_pavia();
  const core::CameraMount& mount = pavia().mount;
  const GeographicLib::LocalCartesian local(s.origin.lat_deg, s.origin.lon_deg, 0.0);
  Eigen::Matrix3d R_enu_n;  // NED -> ENU
  R_enu_n << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  double worst_p_m = 0.0, worst_imu_m = 0.0, worst_a_rad = 0.0;
  for (const SimImage& im : s.images) {
    Eigen::Vector3d p_imu_L;
    std::vector<double> M(9);
    local.Forward(rad_to_deg(im.nav.imu.lat_rad), rad_to_deg(im.nav.imu.lon_rad),
                  im.nav.imu.h_ell_m, p_imu_L.x(), p_imu_L.y(), p_imu_L.z(), M);
    const Eigen::Matrix3d R_L_enu =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(M.data());
    const Eigen::Matrix3d R_L_b = R_L_enu * R_enu_n * hand_R_n_b(im.nav.rph);
    const Eigen::Vector3d p_c_L = p_imu_L + R_L_b * mount.lever_b;
    const Eigen::Matrix3d R_L_c = R_L_b * hand_R_from_opk(mount.boresight);
    worst_imu_m = std::max(worst_imu_m, (p_imu_L - im.imu_L).norm());
    worst_p_m = std::max(worst_p_m, (p_c_L - im.camera.p_c_L).norm());
    worst_a_rad = std::max(worst_a_rad, core::rotation_angle_between(R_L_c, im.camera.R_L_c));
    // The camera looks down: its z axis (toward the projection centre) is within roll + pitch +
    // the boresight's 0.7 deg (< 4 deg) of L up.
    EXPECT_GT(R_L_c(2, 2), std::cos(deg_to_rad(4.0)));
  }
  // L coordinates from two implementations of geocentric differences: each ECEF coordinate of
  // 6.4e6 m carries 1e-9 m, so a few nm apart; 1e-8 m is rounding, not a frame error (a wrong
  // Euler order or frame moves the 0.33 m lever arm by millimetres).
  std::printf("hand chain vs the simulator's: IMU %.3g m, camera %.3g m, attitude %.3g rad\n",
              worst_imu_m, worst_p_m, worst_a_rad);
  EXPECT_LT(worst_imu_m, 1e-8);
  EXPECT_LT(worst_p_m, 1e-8);
  // Products of a few rotations, each entry rounded to ~1e-16: 1e-12 rad is rounding.
  EXPECT_LT(worst_a_rad, 1e-12);
  // The true mount is the seed's.
  EXPECT_NEAR(rad_to_deg(s.config.mount.boresight.omega_rad), 180.6665, 1e-12);
  EXPECT_NEAR(s.config.mount.lever_b.x(), -0.187, 1e-15);
}

TEST(SimulatePavia, WrittenFolderReadsBackAndMatchesTheTruth) {
  TempFolder t;
  const Simulation& s = clean_pavia();
  const fs::path out = t.path() / "pavia";
  const auto sizes = write_simulation(s, out, false);
  ASSERT_EQ(sizes.size(), 6u);
  for (const auto& [name, bytes] : sizes) EXPECT_GT(bytes, 100u) << name;
  const Project p = read_project(out);
  EXPECT_TRUE(p.warnings.empty()) << p.warnings.front();
  EXPECT_EQ(p.images.size(), 144u);
  EXPECT_EQ(p.strips().size(), 11u);
  EXPECT_EQ(p.tie_point_count(), 466u);
  EXPECT_EQ(p.ground_points.size(), 199u);
  EXPECT_EQ(p.control_point_count(), 35u);
  EXPECT_EQ(p.image_points.size(), s.observations.size());
  EXPECT_EQ(p.origin.source, OriginSource::project_json);
  EXPECT_DOUBLE_EQ(p.origin.lat_deg, 45.19);
  EXPECT_FALSE(p.images[0].sigmas.has_value());  // noise-free: no sigmas written
  ASSERT_TRUE(p.images[0].v_n_mps.has_value());

  // truth.json, parsed independently of the simulator's structs.
  std::ifstream in(out / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(in);
  EXPECT_EQ(truth["format"], "georef-simulation-truth");
  EXPECT_EQ(truth["counts"]["images"], 144);
  EXPECT_EQ(truth["counts"]["tie_points"], 466);
  EXPECT_EQ(truth["origin"]["lat_deg"], 45.19);
  EXPECT_EQ(truth["calibration"]["boresight_opk_deg"][0], 180.6665);
  EXPECT_EQ(truth["calibration"]["lever_arm_m"][2], 0.275);
  std::map<std::string, Eigen::Vector3d> point_L;
  for (const auto& pt : truth["points"]) {
    point_L[pt["point"]] = Eigen::Vector3d(pt["x_L_m"], pt["y_L_m"], pt["z_L_m"]);
  }
  ASSERT_EQ(point_L.size(), 665u);
  core::CameraMountModel mount;
  const auto& cal = truth["calibration"];
  ASSERT_TRUE(
      mount
          .configure(core::CameraMount{
              core::OmegaPhiKappa{deg_to_rad(cal["boresight_opk_deg"][0].get<double>()),
                                  deg_to_rad(cal["boresight_opk_deg"][1].get<double>()),
                                  deg_to_rad(cal["boresight_opk_deg"][2].get<double>())},
              Eigen::Vector3d(cal["lever_arm_m"][0], cal["lever_arm_m"][1], cal["lever_arm_m"][2])})
          .ok());
  std::vector<core::CameraPoseLocal> truth_eo;
  for (std::size_t i = 0; i < p.images.size(); ++i) {
    const auto& ti = truth["images"][i];
    ASSERT_EQ(ti["image"], p.images[i].id);
    const auto& c = ti["camera"];
    core::CameraPoseLocal eo;
    eo.p_c_L = Eigen::Vector3d(c["x_L_m"], c["y_L_m"], c["z_L_m"]);
    eo.R_L_c = core::R_from_opk({deg_to_rad(c["omega_deg"].get<double>()),
                                 deg_to_rad(c["phi_deg"].get<double>()),
                                 deg_to_rad(c["kappa_deg"].get<double>())});
    truth_eo.push_back(eo);
    // nav.csv (as read) + true mount -> truth EO. The file holds lat/lon to 1e-11 deg (1.1 um),
    // h to 1e-5 m and angles to 1e-10 deg (0.5 um at the 0.3 m lever arm): 50 um and 1e-8 deg
    // leave room for rounding.
    const core::CameraPoseLocal mine = core::camera_pose_local(
        p.frame, p.images[i].imu, core::R_n_b_from_rph(p.images[i].rph), mount);
    EXPECT_LT((mine.p_c_L - eo.p_c_L).norm(), 5e-5);
    EXPECT_LT(rad_to_deg(core::rotation_angle_between(mine.R_L_c, eo.R_L_c)), 1e-8);
  }
  // image_points.csv re-projects from the truth: coordinates are written to 1e-6 mm, and the
  // truth's opk to shortest round-trip digits, so 1e-6 mm bounds the residual.
  for (const ImagePoint& ip : p.image_points) {
    const core::CameraPoseLocal& eo = truth_eo[ip.image];
    const Eigen::Vector2d xy =
        project_mm(p.camera.io, eo.R_L_c, eo.p_c_L, point_L.at(p.points[ip.point].id));
    EXPECT_LT(std::abs(ip.x_mm - xy.x()), 1e-6);
    EXPECT_LT(std::abs(ip.y_mm - xy.y()), 1e-6);
  }
  // Ground points as surveyed (noise-free: the truth) in L within the file's rounding.
  for (const GroundPoint& g : p.ground_points) {
    EXPECT_LT((g.p_L - point_L.at(g.id)).norm(), 5e-5);
  }
  // A second write into the non-empty folder is refused.
  EXPECT_THROW(write_simulation(s, out, false), std::runtime_error);
}

TEST(SimulateNav, ErrorsHaveTheirSigmaAndTimeCorrelation) {
  // block2000 (2025 images) with T = 30 s: at the 10.51 s exposure interval rho = exp(-dt/T)
  // = 0.704. The lag-1 estimate over ~1980 in-strip pairs has a standard error of
  // sqrt((1 - rho^2) / N) = 0.016: tolerance 0.06. The sample sigma of an AR(1) series has
  // about N (1 - rho^2) / (1 + rho^2) = 670 independent samples: standard error 2.7 %,
  // tolerance 12 %.
  SimulationConfig c = preset_config("block2000");
  c.nav_correlation_s = 30.0;
  c.design.tie_points = 2000;  // the points do not matter here
  const Simulation s = simulate(c);
  ASSERT_GT(s.images.size(), 2000u);
  const std::array<double, 6> sigma{
      0.06, 0.06, 0.10, mgon_to_rad(8.0), mgon_to_rad(8.0), mgon_to_rad(10.0)};
  // The errors, measured as nav - truth (no offset, no bias here).
  std::vector<std::array<double, 6>> e;
  for (const SimImage& im : s.images) {
    const Eigen::Vector3d d = enu_difference(im.nav.imu, im.imu);
    e.push_back({d.x(), d.y(), d.z(), core::wrap_pi(im.nav.rph.roll_rad - im.rph.roll_rad),
                 im.nav.rph.pitch_rad - im.rph.pitch_rad,
                 core::wrap_pi(im.nav.rph.heading_rad - im.rph.heading_rad)});
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(e.back()[k], im.nav_error[k], 1e-6);
    for (std::size_t k = 3; k < 6; ++k) EXPECT_NEAR(e.back()[k], im.nav_error[k], 1e-12);
  }
  const double dt = 736.0 / 70.0;
  const double rho = std::exp(-dt / 30.0);
  for (std::size_t k = 0; k < 6; ++k) {
    double s2 = 0.0;
    for (const auto& v : e) s2 += v[k] * v[k];
    const double sample_sigma = std::sqrt(s2 / static_cast<double>(e.size()));
    EXPECT_NEAR(sample_sigma / sigma[k], 1.0, 0.12) << "component " << k;
    double num = 0.0, den = 0.0;
    for (std::size_t i = 1; i < e.size(); ++i) {
      if (s.images[i].strip != s.images[i - 1].strip) continue;
      num += e[i][k] * e[i - 1][k];
      den += 0.5 * (e[i][k] * e[i][k] + e[i - 1][k] * e[i - 1][k]);
    }
    EXPECT_NEAR(num / den, rho, 0.06) << "component " << k;
  }
  // Across a strip gap (150..210 s) the errors stay correlated, by exp(-gap / T) (~0.003 here:
  // tested on the default T = 600 s below).
}

TEST(SimulateNav, ErrorsAreContinuousAcrossStrips) {
  // Default T = 600 s: across the ~180 s turn the correlation is ~0.74, so the first error of a
  // strip is close to the last of the previous one; over the 44 gaps of block2000 and its six
  // components the mean normalised product estimates it (loose tolerance: few samples).
  SimulationConfig c = preset_config("block2000");
  c.design.tie_points = 2000;
  const Simulation s = simulate(c);
  double num = 0.0, den = 0.0, expected = 0.0;
  int gaps = 0;
  for (std::size_t i = 1; i < s.images.size(); ++i) {
    if (s.images[i].strip == s.images[i - 1].strip) continue;
    for (std::size_t k = 0; k < 6; ++k) {
      num +=
          s.images[i].nav_error[k] * s.images[i - 1].nav_error[k] /
          std::pow(
              k < 3 ? c.nav_position_sigma_m[k] : mgon_to_rad(c.nav_attitude_sigma_mgon[k - 3]), 2);
      den += 1.0;
    }
    expected += std::exp(-(s.images[i].time_s - s.images[i - 1].time_s) / 600.0);
    ++gaps;
  }
  ASSERT_GT(gaps, 40);
  EXPECT_NEAR(num / den, expected / gaps, 0.2);
}

TEST(SimulateNav, BiasAndSynchronisationOffset) {
  SimulationConfig c = pavia(true);
  c.gnss_bias_m = {0.5, -0.25, 1.0};
  const Simulation b = simulate(c);
  for (const SimImage& im : b.images) {
    const Eigen::Vector3d d = enu_difference(im.nav.imu, im.imu);
    EXPECT_NEAR(d.x(), 0.5, 1e-6);
    EXPECT_NEAR(d.y(), -0.25, 1e-6);
    EXPECT_NEAR(d.z(), 1.0, 1e-6);
  }
  // Offset: the nav row at t is the IMU at t + 20 ms, ~1.4 m ahead along the velocity.
  c = pavia(true);
  c.sync_offset_ms = 20.0;
  const Simulation o = simulate(c);
  const Simulation& clean = clean_pavia();
  for (std::size_t i = 0; i < o.images.size(); ++i) {
    const SimImage& im = o.images[i];
    // The truth does not move with the offset.
    EXPECT_LT((im.camera.p_c_L - clean.images[i].camera.p_c_L).norm(), 1e-9);
    const Eigen::Vector3d d = enu_difference(im.nav.imu, im.imu);
    const Eigen::Vector3d v_enu(im.v_n_mps.y(), im.v_n_mps.x(), -im.v_n_mps.z());
    EXPECT_LT((d - 0.020 * v_enu).norm(), 2e-3);  // second order: acceleration * dt^2 / 2
    // Attitude follows the body rates: R_n_b(t + dt) ~ R_n_b(t) exp(omega dt), to the Earth and
    // transport rates' 1e-4 rad/s x 20 ms and second order.
    const Eigen::Matrix3d R0 = core::R_n_b_from_rph(im.rph);
    const Eigen::Vector3d w = im.omega_b_radps * 0.020;
    Eigen::Matrix3d skew;
    skew << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
    const Eigen::Matrix3d predicted = R0 * (Eigen::Matrix3d::Identity() + skew);
    EXPECT_LT(core::rotation_angle_between(predicted, core::R_n_b_from_rph(im.nav.rph)), 1e-5);
  }
}

TEST(SimulateImage, BlundersAreListedAndSized) {
  SimulationConfig c = pavia(true);
  c.blunder_fraction = 0.01;
  c.blunder_um = {30.0, 60.0};
  const Simulation s = simulate(c);
  const auto expected =
      static_cast<std::size_t>(std::llround(0.01 * static_cast<double>(s.observations.size())));
  ASSERT_EQ(s.blunders.size(), expected);
  std::size_t flagged = 0;
  for (const SimObservation& o : s.observations) {
    const double size = std::hypot(o.x_mm - o.x_true_mm, o.y_mm - o.y_true_mm) * 1e3;
    if (o.blunder) {
      ++flagged;
      EXPECT_GE(size, 30.0 - 1e-6);
      EXPECT_LE(size, 60.0 + 1e-6);
    } else {
      EXPECT_LT(size, 1e-9);
    }
  }
  EXPECT_EQ(flagged, expected);
  for (const SimBlunder& b : s.blunders) {
    const auto it = std::find_if(
        s.observations.begin(), s.observations.end(),
        [&](const SimObservation& o) { return o.image == b.image && o.point == b.point; });
    ASSERT_NE(it, s.observations.end());
    EXPECT_NEAR((it->x_mm - it->x_true_mm) * 1e3, b.dx_um, 1e-6);
  }
}

TEST(SimulateConfig, DeterministicAndNoiseDoesNotMoveTheBlock) {
  const Simulation a = simulate(pavia());
  const Simulation& b = noisy_pavia();
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    EXPECT_EQ(a.observations[i].x_mm, b.observations[i].x_mm);
  }
  // The noise-free run has the same geometry (separate random streams).
  const Simulation& c = clean_pavia();
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_EQ(a.images[i].camera.p_c_L, c.images[i].camera.p_c_L);
  }
  SimulationConfig other = pavia();
  other.seed = 2;
  EXPECT_NE(simulate(other).images[0].camera.p_c_L, a.images[0].camera.p_c_L);
}

TEST(SimulateConfig, RejectsBadSettingsAndPresets) {
  EXPECT_THROW(preset_config("pavia2"), ProjectError);
  SimulationConfig c = pavia();
  c.blunder_fraction = 1.5;
  EXPECT_EQ(check_config(c), "--blunders: expected a fraction in [0, 1]");
  c = pavia();
  c.nav_correlation_s = 0.0;
  EXPECT_EQ(check_config(c), "--nav-correlation-s: expected a number > 0 (seconds)");
  c = pavia();
  c.image_sigma_um = -1.0;
  EXPECT_THROW(simulate(c), ProjectError);
}

TEST(SimulatePresets, LargerBlocksFollowTheSameRules) {
  SimulationConfig c = preset_config("block2000");
  const Simulation s = simulate(c);
  EXPECT_NEAR(static_cast<double>(s.images.size()), 2000.0, 100.0);
  EXPECT_EQ(s.count(PointKind::tie), 32000u);
  EXPECT_EQ(s.control_count(), 100u);
  // Scale stays 1:8000 (the flight follows the ellipsoid, not the plane of L).
  for (const SimImage& im : s.images) {
    EXPECT_NEAR(im.camera_geodetic.h_ell_m - 80.0, 2400.0, 15.0);
  }
}
