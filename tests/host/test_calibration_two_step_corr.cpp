// two-step-corr (calibration/two_step_corr.hpp) on simulated blocks, against expectations that do
// not come from the code under test: the simulator's true mount, and the dense Gauss-Helmert
// solution of the seed's model (dense_gauss_helmert.hpp: the full 12n x 12n covariance, no
// bundle code).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "dense_gauss_helmert.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/calibration/two_step_corr.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace gb = georef::host::bundle;
namespace core = georef::core;
using hc::testing::mount_error;
using hc::testing::project_from_simulation;

namespace {

const char* const kNames[6] = {"lever x", "lever y", "lever z", "dphi x", "dphi y", "dphi z"};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

hp::SimulationConfig pavia_config(bool noise_free, std::uint64_t seed, double correlation_s) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = seed;
  c.nav_correlation_s = correlation_s;
  if (noise_free) c.make_noise_free();
  return c;
}

// A small block for the dense reference: 3 east-west lines of 8 (none repeated) and 2 cross lines
// of 6 flown one way: 36 images, ~12 min of flight (T = 600 s: strongly correlated).
hp::SimulationConfig small_block_config(std::uint64_t seed, double correlation_s) {
  hp::SimulationConfig c = pavia_config(false, seed, correlation_s);
  hp::BlockDesign& d = c.design;
  d.ew_lines = 3;
  d.ew_repeated = 0;
  d.ew_images = 8;
  d.cross_lines = 2;
  d.cross_both_directions = false;
  d.cross_images = 6;
  d.field_w_m = 4000.0;
  d.field_h_m = 2500.0;
  d.tie_points = 200;
  d.agcp = 40;
  d.ngcp = 10;
  d.control = 12;
  return c;
}

gb::Options at_solver() {
  gb::Options o;
  o.compute_point_covariance = false;
  return o;
}

core::CameraMount two_step_start(const hp::Project& p, const hc::AtResult& at) {
  const hc::TwoStepResult ts = hc::two_step(p, at);
  core::CameraMount m;
  m.boresight = core::opk_from_R(ts.R_b_c);
  m.lever_b = ts.lever_b_m;
  return m;
}

// The dense reference's input from the project and the AT, with the simulator's sigmas (not the
// library's navigation_sigma).
std::vector<hc::testing::GhImage> gh_images(const hp::Project& p, const hc::AtResult& at,
                                            const hp::SimulationConfig& c) {
  std::vector<hc::testing::GhImage> out;
  for (std::size_t i = 0; i < at.solution.poses.size(); ++i) {
    const std::size_t k = at.at.project_image[i];
    const hp::Image& im = p.images[k];
    hc::testing::GhImage g;
    g.p_c_L = at.solution.poses[i].p_c_L;
    g.R_L_c = at.solution.poses[i].R_L_c;
    g.cov_pose = at.solution.cov_pose[i];
    g.p_imu_L = p.imu_L(k);
    g.rph = im.rph;
    g.R_L_n = p.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad);
    g.sigma = {c.nav_position_sigma_m[0],
               c.nav_position_sigma_m[1],
               c.nav_position_sigma_m[2],
               core::mgon_to_rad(c.nav_attitude_sigma_mgon[0]),
               core::mgon_to_rad(c.nav_attitude_sigma_mgon[1]),
               core::mgon_to_rad(c.nav_attitude_sigma_mgon[2])};
    g.time_s = im.time_s;
    out.push_back(g);
  }
  return out;
}

// Solver tolerances far below the default (0.1 mm, 1e-7 rad) so that two adjustments of the same
// model can be compared to 1e-9: Gauss-Newton's steps shrink ~1e3-fold per iteration here, so
// the last one is at rounding level.
gb::Options tight_solver() {
  gb::Options o;
  o.position_tol_m = 1e-11;
  o.angle_tol_rad = 1e-13;
  o.cost_rel_tol = 1e-13;
  return o;
}

}  // namespace

// (1) Noise-free pavia: the AT gives the true camera EO and the navigation is exact, so the mount
// that joins them is the true one, from a start 20-30 mgon and 0.3 m off.
TEST(TwoStepCorr, NoiseFreeReproducesTruth) {
  const hp::SimulationConfig c = pavia_config(true, 1, 600.0);
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  const hc::AtResult at = hc::run_at(p, {}, at_solver());
  ASSERT_TRUE(at.solution.ok()) << at.solution.message;
  core::CameraMount start = c.mount;
  start.boresight.omega_rad += core::mgon_to_rad(20.0);
  start.boresight.phi_rad -= core::mgon_to_rad(15.0);
  start.boresight.kappa_rad += core::mgon_to_rad(30.0);
  start.lever_b += Eigen::Vector3d(0.3, -0.2, 0.25);
  const auto t0 = std::chrono::steady_clock::now();
  const hc::TwoStepCorrResult r = hc::two_step_corr(p, at, start);
  const double s = seconds_since(t0);
  const gb::Vector6d d = mount_error(r.estimate.mount, c.mount);
  std::printf(
      "noise-free two-step-corr (%.3f s, %d iterations, %zu chain(s)): max |d lever| %.3g m, "
      "max |d boresight| %.3g rad\n",
      s, r.estimate.iterations, r.chains, d.head<3>().cwiseAbs().maxCoeff(),
      d.tail<3>().cwiseAbs().maxCoeff());
  EXPECT_LT(d.head<3>().cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(d.tail<3>().cwiseAbs().maxCoeff(), 1e-6);
  // The reported values (calibration.json order) against the configured mount.
  const double truth[6] = {c.mount.boresight.omega_rad, c.mount.boresight.phi_rad,
                           c.mount.boresight.kappa_rad, c.mount.lever_b.x(),
                           c.mount.lever_b.y(),         c.mount.lever_b.z()};
  for (std::size_t k = 0; k < 6; ++k) {
    double e = r.estimate.value[k] - truth[k];
    if (k < 3) e = std::remainder(e, 2.0 * core::kPi);
    EXPECT_LT(std::abs(e), 1e-6) << k;
  }
  EXPECT_EQ(r.estimate.method, "two-step-corr");
  EXPECT_EQ(r.chains, 1u);  // one recording, no max_gap_s
  EXPECT_EQ(r.poses.size(), at.solution.poses.size());
  EXPECT_EQ(r.estimate.redundancy, static_cast<long>(6 * at.solution.poses.size() - 6));
}

// (2) A 36-image block with navigation errors correlated over T = 600 s: two-step-corr (the
// Gauss-Markov form, whitened, sparse) and the dense Gauss-Helmert model with the full covariance
// are the same least-squares problem, so their solutions agree to the convergence level (1e-9)
// and their covariances to the Jacobians' differencing error (1e-6 relative).
TEST(TwoStepCorr, AgreesWithDenseGaussHelmert) {
  const hp::SimulationConfig c = small_block_config(7, 600.0);
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  const hc::AtResult at = hc::run_at(p, {}, at_solver());
  ASSERT_TRUE(at.solution.ok()) << at.solution.message;
  const std::size_t n = at.solution.poses.size();
  ASSERT_GE(n, 30u);
  ASSERT_LE(n, 40u);
  const core::CameraMount start = two_step_start(p, at);

  hc::TwoStepCorrOptions o;
  o.navigation.correlation_time_s = 600.0;
  o.navigation.row_sigmas = true;  // the simulator writes its sigmas into every row
  o.solver = tight_solver();
  auto t0 = std::chrono::steady_clock::now();
  const hc::TwoStepCorrResult r = hc::two_step_corr(p, at, start, o);
  const double s_corr = seconds_since(t0);

  hc::testing::GhOptions go;
  go.correlation_time_s = 600.0;
  t0 = std::chrono::steady_clock::now();
  const hc::testing::GhResult gh = hc::testing::dense_gauss_helmert(
      gh_images(p, at, c), start.lever_b, core::R_from_opk(start.boresight), go);
  const double s_gh = seconds_since(t0);
  ASSERT_TRUE(gh.converged);

  gb::Mount gm;
  gm.lever_b = gh.lever_b;
  gm.R_b_c = gh.R_b_c;
  gb::Vector6d d;
  d.head<3>() = r.estimate.mount.lever_b - gm.lever_b;
  d.tail<3>() = gb::rotation_log(gm.R_b_c.transpose() * r.estimate.mount.R_b_c);
  double dc = 0.0;
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      dc = std::max(dc, std::abs(r.estimate.cov(a, b) - gh.cov(a, b)) /
                            std::sqrt(gh.cov(a, a) * gh.cov(b, b)));
    }
  }
  std::printf("%zu images: two-step-corr %.3f s (%d it.), dense GH %.3f s (%d it.)\n", n, s_corr,
              r.estimate.iterations, s_gh, gh.iterations);
  std::printf("  |d| lever %.2e %.2e %.2e m, boresight %.2e %.2e %.2e rad\n", d[0], d[1], d[2],
              d[3], d[4], d[5]);
  std::printf("  max |C - C_gh| / (sigma sigma) %.2e; sigma0 %.6f vs %.6f; redundancy %ld/%ld\n",
              dc, r.estimate.sigma0, gh.sigma0, r.estimate.redundancy, gh.redundancy);
  for (int k = 0; k < 6; ++k) {
    std::printf("  %-8s sigma %.4g vs %.4g\n", kNames[k], std::sqrt(r.estimate.cov(k, k)),
                std::sqrt(gh.cov(k, k)));
  }
  EXPECT_LT(d.cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(dc, 1e-6);
  EXPECT_NEAR(r.estimate.sigma0, gh.sigma0, 1e-6 * gh.sigma0);
  EXPECT_EQ(r.estimate.redundancy, gh.redundancy);

  // The library's residuals at the solution are the Gauss-Helmert corrections of the
  // navigation, with the opposite sign (eps = observed - implied, v = corrected - observed).
  double dv = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const gb::Vector6d v = gh.v.segment<6>(static_cast<Eigen::Index>(6 * n + 6 * i));
    dv = std::max(dv, (r.navigation_residuals[i] + v).cwiseAbs().maxCoeff());
  }
  std::printf("  max |eps + v_nav| %.2e\n", dv);
  EXPECT_LT(dv, 1e-8);
  // The adjusted poses are the Gauss-Helmert's corrected AT EO.
  double dp = 0.0, da = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const gb::Vector6d v = gh.v.segment<6>(static_cast<Eigen::Index>(6 * i));
    const gb::Pose corrected = gb::apply_increment(at.solution.poses[i], v);
    dp = std::max(dp, (r.poses[i].p_c_L - corrected.p_c_L).cwiseAbs().maxCoeff());
    da = std::max(da, core::rotation_angle_between(r.poses[i].R_L_c, corrected.R_L_c));
  }
  std::printf("  poses vs corrected AT EO: max |dp| %.2e m, angle %.2e rad\n", dp, da);
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(da, 1e-9);
}

// (3) Noisy pavia (the seed's block, navigation errors with T = 600 s): every parameter within 3
// sigma of the truth.
TEST(TwoStepCorr, NoisyPaviaWithinThreeSigma) {
  const hp::SimulationConfig c = pavia_config(false, 3, 600.0);
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  const hc::AtResult at = hc::run_at(p, {}, at_solver());
  ASSERT_TRUE(at.solution.ok()) << at.solution.message;
  const hc::TwoStepCorrResult r = hc::two_step_corr(p, at, two_step_start(p, at));
  const gb::Vector6d d = mount_error(r.estimate.mount, c.mount);
  std::printf("pavia, %zu images, sigma0 %.3f\n", r.poses.size(), r.estimate.sigma0);
  for (int k = 0; k < 6; ++k) {
    const double s = std::sqrt(r.estimate.cov(k, k));
    std::printf("  %-8s error %+.3g, sigma %.3g (%.2f sigma)\n", kNames[k], d[k], s, d[k] / s);
    EXPECT_LE(std::abs(d[k]), 3.0 * s) << kNames[k];
  }
  // The same in calibration.json's order (omega, phi, kappa of R_b_c; lever).
  const double truth[6] = {c.mount.boresight.omega_rad, c.mount.boresight.phi_rad,
                           c.mount.boresight.kappa_rad, c.mount.lever_b.x(),
                           c.mount.lever_b.y(),         c.mount.lever_b.z()};
  for (std::size_t k = 0; k < 6; ++k) {
    double e = r.estimate.value[k] - truth[k];
    if (k < 3) e = std::remainder(e, 2.0 * core::kPi);
    EXPECT_LE(std::abs(e), 3.0 * r.estimate.sigma[k]) << hc::calibration_parameter_names()[k];
  }
}

// (4) Ignoring the correlation: the same block and data with correlation_time_s = 0 weigh all
// 144 navigation fixes as independent, where with T = 600 s over a ~1 h flight only a few are;
// the sigmas come out too small.
TEST(TwoStepCorr, IgnoringCorrelationIsOptimistic) {
  const hp::SimulationConfig c = pavia_config(false, 3, 600.0);
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  const hc::AtResult at = hc::run_at(p, {}, at_solver());
  ASSERT_TRUE(at.solution.ok()) << at.solution.message;
  const core::CameraMount start = two_step_start(p, at);
  hc::TwoStepCorrOptions corr;
  corr.navigation.correlation_time_s = 600.0;
  hc::TwoStepCorrOptions white = corr;
  white.navigation.correlation_time_s = 0.0;
  const hc::TwoStepCorrResult rc = hc::two_step_corr(p, at, start, corr);
  const hc::TwoStepCorrResult rw = hc::two_step_corr(p, at, start, white);
  std::printf("sigma0: T = 600 s %.3f, T = 0 %.3f\n", rc.estimate.sigma0, rw.estimate.sigma0);
  const gb::Vector6d dc = mount_error(rc.estimate.mount, c.mount);
  const gb::Vector6d dw = mount_error(rw.estimate.mount, c.mount);
  for (int k = 0; k < 6; ++k) {
    const double sc = std::sqrt(rc.estimate.cov(k, k));
    const double sw = std::sqrt(rw.estimate.cov(k, k));
    // A priori (sigma0 = 1) ratio too: the model's own statement, free of sigma0's noise.
    const double ac = sc / rc.estimate.sigma0, aw = sw / rw.estimate.sigma0;
    std::printf(
        "  %-8s T=600: sigma %.3g (error %.2f sigma); T=0: sigma %.3g (error %.2f sigma); "
        "ratio %.2f (a priori %.2f)\n",
        kNames[k], sc, dc[k] / sc, sw, dw[k] / sw, sc / sw, ac / aw);
    // The boresight and the vertical lever arm take the navigation's attitude and height errors
    // one to one, and those stay nearly constant over T = 600 s: the white model counts 144
    // independent fixes where the ~1 h flight has only a few, so its sigmas shrink by up to
    // sqrt(144 / a few) (measured 5.5-5.9). The horizontal lever arm is separated from the
    // (slowly varying) position errors by strips flown in opposite directions, which turn
    // lever_b in L while the error stays: the correlation changes it little (measured 1.14-1.17).
    const double ratio = sc / sw;
    if (k == 0 || k == 1) {
      EXPECT_GT(ratio, 0.8) << kNames[k];
      EXPECT_LT(ratio, 1.5) << kNames[k];
    } else {
      EXPECT_GT(ratio, 4.0) << kNames[k];
    }
  }
}

// (5) What the white model's sigmas should have been: on the 36-image block, the dense model
// gives the actual covariance of each estimator when the navigation errors really have T = 600 s
// (K B Q_600 B^T K^T). two-step-corr with T = 0 reports (a priori) its own cofactor, far below
// its actual spread; with T = 600 s it reports exactly its actual covariance, which is also the
// smaller one (Gauss-Markov: the correctly weighted estimator has the least variance).
TEST(TwoStepCorr, WhiteModelUnderstatesActualSpread) {
  const hp::SimulationConfig c = small_block_config(7, 600.0);
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  const hc::AtResult at = hc::run_at(p, {}, at_solver());
  ASSERT_TRUE(at.solution.ok()) << at.solution.message;
  const core::CameraMount start = two_step_start(p, at);
  const std::vector<hc::testing::GhImage> images = gh_images(p, at, c);
  hc::testing::GhOptions white, corr;
  white.correlation_time_s = 0.0;
  white.actual_correlation_time_s = 600.0;
  corr.correlation_time_s = 600.0;
  corr.actual_correlation_time_s = 600.0;
  const Eigen::Matrix3d R0 = core::R_from_opk(start.boresight);
  const hc::testing::GhResult gw =
      hc::testing::dense_gauss_helmert(images, start.lever_b, R0, white);
  const hc::testing::GhResult gc =
      hc::testing::dense_gauss_helmert(images, start.lever_b, R0, corr);
  ASSERT_TRUE(gw.converged);
  ASSERT_TRUE(gc.converged);
  hc::TwoStepCorrOptions o;
  o.navigation.correlation_time_s = 0.0;
  const hc::TwoStepCorrResult rw = hc::two_step_corr(p, at, start, o);
  const double s2 = rw.estimate.sigma0 * rw.estimate.sigma0;
  for (int k = 0; k < 6; ++k) {
    const double claimed = std::sqrt(rw.estimate.cov(k, k) / s2);  // a priori, sigma0 = 1
    const double actual = std::sqrt(gw.actual_cov(k, k));
    const double best = std::sqrt(gc.actual_cov(k, k));
    std::printf("  %-8s T=0 claims %.3g, actually %.3g (x %.2f); T=600 s: %.3g\n", kNames[k],
                claimed, actual, actual / claimed, best);
    // The library's white sigmas are the dense model's white cofactor (1e-6: differencing).
    EXPECT_NEAR(claimed, std::sqrt(gw.cofactor(k, k)), 1e-6 * claimed) << kNames[k];
    // The correct model states its actual covariance.
    EXPECT_NEAR(std::sqrt(gc.cofactor(k, k)), best, 1e-9 * best) << kNames[k];
    // Gauss-Markov: no linear unbiased estimator does better than the correctly weighted one.
    EXPECT_LE(best, actual * (1.0 + 1e-9)) << kNames[k];
    // The white model's understatement (measured 3.8-4.5 for the boresight and lever z, ~1.04
    // for the horizontal lever: see IgnoringCorrelationIsOptimistic; the 36 fixes span 12 min,
    // about one correlation time, so the factor stays below sqrt(36) = 6).
    if (k == 0 || k == 1) {
      EXPECT_GT(actual / claimed, 0.9) << kNames[k];
      EXPECT_LT(actual / claimed, 1.3) << kNames[k];
    } else {
      EXPECT_GT(actual / claimed, 3.0) << kNames[k];
      EXPECT_LT(actual / claimed, 6.0) << kNames[k];
    }
  }
}

// mount_estimate.hpp: at the nominal boresight (180, 0, 180) deg the right increment dphi moves
// omega, phi, kappa by (-dphi_x, -dphi_y, +dphi_z) (R_from_opk = Rx(pi) Rz(pi), and
// Rz(pi) exp([d]x) = exp([Rz(pi) d]x) Rz(pi)), so the sigmas are the increment's and the
// correlations of omega and phi change sign. calibration.json's omega and kappa near 180 deg.
TEST(MountEstimate, ParametersAndCalibration) {
  hc::MountEstimate e;
  e.method = "two-step-corr";
  core::CameraMount nominal;  // (180, 0, 180) deg
  nominal.lever_b = Eigen::Vector3d(-0.2, 0.05, 0.3);
  e.mount = hc::to_bundle_mount(nominal);
  const double a[6] = {0.01, 0.02, 0.03, 1e-4, 2e-4, 3e-4};  // lever m, dphi rad
  for (int k = 0; k < 6; ++k) e.cov(k, k) = a[k] * a[k];
  e.cov(0, 3) = e.cov(3, 0) = 0.5 * a[0] * a[3];   // lever x with dphi x: +0.5
  e.cov(2, 5) = e.cov(5, 2) = -0.4 * a[2] * a[5];  // lever z with dphi z: -0.4
  hc::fill_parameters(e);
  const double expected_sigma[6] = {a[3], a[4], a[5], a[0], a[1], a[2]};
  for (std::size_t k = 0; k < 6; ++k) {
    // opk_jacobian is a central difference (step 1e-6 rad): ~1e-10 relative.
    EXPECT_NEAR(e.sigma[k], expected_sigma[k], 1e-8 * expected_sigma[k]) << k;
  }
  EXPECT_NEAR(e.correlation(0, 3), -0.5, 1e-8);  // omega = pi - dphi_x
  EXPECT_NEAR(e.correlation(3, 0), -0.5, 1e-8);
  EXPECT_NEAR(e.correlation(2, 5), -0.4, 1e-8);  // kappa = pi + dphi_z
  EXPECT_NEAR(e.correlation(1, 4), 0.0, 1e-12);
  EXPECT_NEAR(std::remainder(e.value[0] - core::kPi, 2 * core::kPi), 0.0, 1e-12);
  EXPECT_NEAR(e.value[1], 0.0, 1e-12);
  EXPECT_NEAR(e.value[4], 0.05, 0.0);

  // The seed's boresight: core's extraction gives omega = -179.33 deg; calibration.json 180.67.
  core::CameraMount seed = nominal;
  seed.boresight = {core::deg_to_rad(180.6665), core::deg_to_rad(-0.1365),
                    core::deg_to_rad(179.9778)};
  e.mount = hc::to_bundle_mount(seed);
  const core::CameraMount back = hc::to_camera_mount(e.mount);
  EXPECT_LT(core::rotation_angle_between(core::R_from_opk(back.boresight),
                                         core::R_from_opk(seed.boresight)),
            1e-15);
  EXPECT_EQ(back.lever_b, seed.lever_b);
  hc::fill_parameters(e);
  e.iterations = 4;
  e.converged = true;
  hp::Project p;
  p.folder = "flight";
  p.origin = hp::Origin{45.19, 9.16, hp::OriginSource::project_json};
  for (int i = 0; i < 3; ++i) {
    hp::Image im;
    im.id = "img" + std::to_string(i);
    im.strip = i == 2 ? 7 : 3;
    p.image_index[im.id] = p.images.size();
    p.images.push_back(im);
  }
  const hp::Calibration cal = hc::to_calibration(p, e, {"img0", "img2"}, {"A1", "A2"});
  EXPECT_EQ(cal.method, "two-step-corr");
  EXPECT_NEAR(cal.boresight_opk_deg[0], 180.6665, 1e-10);
  EXPECT_NEAR(cal.boresight_opk_deg[1], -0.1365, 1e-10);
  EXPECT_NEAR(cal.boresight_opk_deg[2], 179.9778, 1e-10);
  EXPECT_NEAR((*cal.boresight_sigma_mgon)[0], core::rad_to_mgon(e.sigma[0]), 1e-12);
  EXPECT_EQ((*cal.lever_arm_sigma_m)[2], e.sigma[5]);
  EXPECT_EQ(cal.lever_arm_m[0], -0.2);
  EXPECT_FALSE(cal.sigma0_um.has_value());  // no image observations in two-step-corr
  EXPECT_EQ(cal.strips, (std::vector<int>{3, 7}));
  EXPECT_EQ(cal.images, (std::vector<std::string>{"img0", "img2"}));
  EXPECT_EQ(cal.control_points, (std::vector<std::string>{"A1", "A2"}));
  ASSERT_EQ(cal.correlation.size(), 36u);
  EXPECT_EQ(cal.correlation_names, hc::calibration_parameter_names());
  EXPECT_EQ(cal.correlation[6 * 0 + 3], e.correlation(0, 3));
  EXPECT_EQ(cal.iterations, 4);
  EXPECT_THROW(hc::to_calibration(p, e, {"nope"}, {}), hc::CalibrationError);
}
