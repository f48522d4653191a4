// The one-step and one-step-corr calibrations on simulated pavia blocks, against the simulator's
// true mount and camera EO (independent of the adjustment), and the seed's finding that the
// one-step keeps the heights with a single ground control point.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/evaluate.hpp"
#include "georef/host/calibration/methods.hpp"
#include "georef/host/calibration/one_step.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace gb = georef::host::bundle;
namespace core = georef::core;
using hc::testing::mount_error;
using hc::testing::project_from_simulation;

namespace {

hp::Simulation pavia(bool noise_free, std::uint64_t seed, double correlation_s) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = seed;
  c.nav_correlation_s = correlation_s;
  if (noise_free) c.make_noise_free();
  return hp::simulate(c);
}

gb::Options quiet_solver() {
  gb::Options o;
  o.compute_point_covariance = false;
  return o;
}

// The largest |error| / sigma over the six parameters (the covariance's own marginal sigmas).
double worst_normalised(const gb::Vector6d& d, const gb::Matrix6d& cov) {
  double worst = 0.0;
  for (int k = 0; k < 6; ++k) worst = std::max(worst, std::abs(d(k)) / std::sqrt(cov(k, k)));
  return worst;
}

// The largest check-point error (m, any axis) of `estimate` applied to the navigation of `p`.
double worst_checkpoint_error(const hp::Project& p, const hc::MountEstimate& estimate) {
  const hp::Calibration cal = hc::to_calibration(p, estimate, {}, {});
  const hc::Evaluation e = hc::evaluate(p, cal, cal.method);
  EXPECT_FALSE(e.checkpoints.empty());
  double worst = 0.0;
  for (const hp::CheckpointRow& row : e.checkpoints) {
    for (std::size_t k = 0; k < 3; ++k) {
      worst = std::max(worst, std::abs(row.estimated_L_m[k] - row.reference_L_m[k]));
    }
  }
  return worst;
}

// The evaluation applies the estimate's further parameters (`what`): noise-free, every check
// point within `applied_m` with them, and off by more than `without_m` with the mount alone.
void expect_evaluation_applies(const hp::Project& p, const hc::MountEstimate& estimate,
                               const char* what, double applied_m, double without_m) {
  const double worst = worst_checkpoint_error(p, estimate);
  hc::MountEstimate mount_only = estimate;
  mount_only.parameters.clear();
  const double worst_plain = worst_checkpoint_error(p, mount_only);
  std::printf("check points: worst error %.2e m with the %s applied, %.3f m without\n", worst, what,
              worst_plain);
  EXPECT_LT(worst, applied_m) << what;
  EXPECT_GT(worst_plain, without_m) << what;
}

core::CameraMount perturbed(core::CameraMount m) {
  m.boresight.omega_rad += core::mgon_to_rad(20.0);
  m.boresight.phi_rad -= core::mgon_to_rad(15.0);
  m.boresight.kappa_rad += core::mgon_to_rad(30.0);
  m.lever_b += Eigen::Vector3d(0.3, -0.2, 0.25);
  return m;
}

}  // namespace

// Noise-free navigation, image points and control: the one-step lands on the true mount and the
// true camera EO to 1e-6 (m, rad) from a start 20-30 mgon and 30 cm off.
TEST(OneStep, NoiseFreeReproducesTruth) {
  const hp::Simulation sim = pavia(true, 1, 600.0);
  const hp::Project p = project_from_simulation(sim);
  hc::OneStepOptions o;
  o.solver = quiet_solver();
  const hc::OneStepResult r = hc::one_step(p, perturbed(sim.config.mount), o);
  EXPECT_EQ(r.estimate.method, "one-step");
  EXPECT_TRUE(r.estimate.converged) << r.estimate.message;
  const gb::Vector6d d = mount_error(r.estimate.mount, sim.config.mount);
  std::printf("noise-free one-step: |d lever| %.3g m, |d boresight| %.3g rad, %d iterations\n",
              d.head<3>().norm(), d.tail<3>().norm(), r.estimate.iterations);
  EXPECT_LT(d.head<3>().cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(d.tail<3>().cwiseAbs().maxCoeff(), 1e-6);
  double dp = 0.0;
  for (std::size_t i = 0; i < r.at.solution.poses.size(); ++i) {
    const std::size_t k = r.at.at.project_image[i];
    dp = std::max(dp, (r.at.solution.poses[i].p_c_L - sim.images[k].camera.p_c_L).norm());
  }
  EXPECT_LT(dp, 1e-6);
  EXPECT_LT(r.estimate.sigma0, 1e-3);
}

// White navigation errors (the one-step's own stochastic model): the estimate is within 3 sigma
// of the truth in every parameter, for two seeds; sigma0 near 1.
TEST(OneStep, NoisyWithinThreeSigma) {
  for (std::uint64_t seed : {11u, 12u}) {
    const hp::Simulation sim = pavia(false, seed, 1e-3);
    const hp::Project p = project_from_simulation(sim);
    const hc::AtResult at = hc::run_at(p, {}, quiet_solver());
    const hc::TwoStepResult ts = hc::two_step(p, at);
    const core::CameraMount start = hc::to_calibration(p, at, ts).mount();
    hc::OneStepOptions o;
    o.solver = quiet_solver();
    const hc::OneStepResult r = hc::one_step(p, start, o);
    const gb::Vector6d d = mount_error(r.estimate.mount, sim.config.mount);
    const double w = worst_normalised(d, r.estimate.cov);
    std::printf(
        "seed %llu: one-step sigma0 %.3f, lever error (%.1f %.1f %.1f) cm, sigma (%.1f %.1f "
        "%.1f) cm, worst |error|/sigma %.2f\n",
        static_cast<unsigned long long>(seed), r.estimate.sigma0, 100 * d(0), 100 * d(1),
        100 * d(2), 100 * r.estimate.sigma[3], 100 * r.estimate.sigma[4], 100 * r.estimate.sigma[5],
        w);
    EXPECT_LT(w, 3.0);
    EXPECT_NEAR(r.estimate.sigma0, 1.0, 0.1);
  }
}

// Navigation errors correlated in time (T = 600 s, as simulated): one-step-corr, with the same
// model, is within 3 sigma; the plain one-step, which ignores the correlation, reports sigmas
// smaller than the one-step-corr's (too optimistic: the seed's concern).
TEST(OneStep, CorrelatedNavigation) {
  const hp::Simulation sim = pavia(false, 21, 600.0);
  const hp::Project p = project_from_simulation(sim);
  const hc::AtResult at = hc::run_at(p, {}, quiet_solver());
  const hc::TwoStepResult ts = hc::two_step(p, at);
  const core::CameraMount start = hc::to_calibration(p, at, ts).mount();
  hc::OneStepOptions white;
  white.solver = quiet_solver();
  hc::OneStepOptions corr = white;
  corr.navigation.correlation_time_s = 600.0;
  const hc::OneStepResult a = hc::one_step(p, start, white);
  const hc::OneStepResult b = hc::one_step(p, start, corr);
  EXPECT_EQ(b.estimate.method, "one-step-corr");
  const gb::Vector6d db = mount_error(b.estimate.mount, sim.config.mount);
  const double w = worst_normalised(db, b.estimate.cov);
  std::printf("one-step-corr: worst |error|/sigma %.2f, sigma0 %.3f\n", w, b.estimate.sigma0);
  for (int k = 0; k < 6; ++k) {
    std::printf("  parameter %d: sigma one-step %.4g, one-step-corr %.4g (ratio %.2f)\n", k,
                a.estimate.sigma[static_cast<std::size_t>(k)],
                b.estimate.sigma[static_cast<std::size_t>(k)],
                b.estimate.sigma[static_cast<std::size_t>(k)] /
                    a.estimate.sigma[static_cast<std::size_t>(k)]);
  }
  EXPECT_LT(w, 3.0);
  // The attitude errors of consecutive images (5-60 s apart, T = 600 s) are nearly the same, so
  // the 144 images give far fewer than 144 independent observations of the boresight (measured
  // ratio ~5), and the GNSS heights of a strip move together for the lever's z (~3.6). The
  // lever's x and y come from the difference of opposite headings flown minutes apart, which the
  // correlation hurts least (~1.15).
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(b.estimate.sigma[static_cast<std::size_t>(k)],
              3.0 * a.estimate.sigma[static_cast<std::size_t>(k)]);
  }
  EXPECT_GT(b.estimate.sigma[5], 2.0 * a.estimate.sigma[5]);
  EXPECT_GT(b.estimate.sigma[3], a.estimate.sigma[3]);
  EXPECT_GT(b.estimate.sigma[4], a.estimate.sigma[4]);
}

// A single ground control point (seed Table 10), navigation errors correlated in time: the AT
// alone is rank deficient, the one-step-corr converges to within 3 sigma of the truth, and its
// check-point heights are close to those of the calibration with all 35 control points (seed:
// 10.4 vs 8.4 cm).
TEST(OneStep, SingleControlPoint) {
  const hp::Simulation sim = pavia(false, 31, 600.0);
  hp::Project full = project_from_simulation(sim);
  std::string one;
  for (const hp::GroundPoint& g : full.ground_points) {
    if (g.role == hp::Role::control) {
      one = g.id;
      break;
    }
  }
  ASSERT_FALSE(one.empty());
  const hp::Project p = hp::select_control(full, {one});
  EXPECT_THROW(hc::run_at(p, {}, quiet_solver()), hc::CalibrationError);
  hc::OneStepOptions o;
  o.solver = quiet_solver();
  o.navigation.correlation_time_s = 600.0;
  const auto rms_z = [&](const hp::Project& project, const hc::OneStepResult& r) {
    const hp::Calibration cal =
        hc::to_calibration(project, r.estimate, {}, {}, core::CameraMount{}.boresight);
    const hc::Evaluation ev = hc::evaluate(full, cal, cal.method);
    for (const auto& s : ev.summary.checkpoints) {
      if (s.kind == "AGCP") return s.rms_m[2];
    }
    return -1.0;
  };
  // Start from the mount 20-30 mgon and 30 cm off (no two-step is possible with one point).
  const hc::OneStepResult r = hc::one_step(p, perturbed(sim.config.mount), o);
  EXPECT_TRUE(r.estimate.converged) << r.estimate.message;
  const gb::Vector6d d = mount_error(r.estimate.mount, sim.config.mount);
  EXPECT_LT(worst_normalised(d, r.estimate.cov), 3.0);
  const hc::OneStepResult all = hc::one_step(full, perturbed(sim.config.mount), o);
  const double z1 = rms_z(p, r), z35 = rms_z(full, all);
  std::printf(
      "one-step-corr AGCP RMS Z: 1 GCP %.3f m, 35 GCP %.3f m; lever z sigma %.1f vs %.1f "
      "cm; poorly determined with 1 GCP:\n",
      z1, z35, 100 * r.estimate.sigma[5], 100 * all.estimate.sigma[5]);
  for (const std::string& line : r.poorly_determined) std::printf("  %s\n", line.c_str());
  ASSERT_GT(z35, 0.0);
  EXPECT_LT(z1, 1.5 * z35 + 0.02);
}

TEST(OneStep, BadModelIsOneLineError) {
  const hp::Simulation sim = pavia(true, 1, 600.0);
  const hp::Project p = project_from_simulation(sim);
  hc::OneStepOptions o;
  o.navigation.sigma[2] = -1.0;
  try {
    hc::one_step(p, sim.config.mount, o);
    FAIL() << "no error";
  } catch (const hc::CalibrationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("one-step"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

// The synchronisation offset: the simulator's nav rows are the IMU state 5 ms after the exposure.
// Noise-free, with the lever arm measured (prior at the truth, 1 mm): the offset is recovered to
// 0.01 ms (the model's linearisation, acceleration x dt^2 / 2, is ~1e-6 m) and the mount to
// 1e-4. Without the prior the offset and the lever's x (both move the camera along track) are
// nearly inseparable; the one-step must then still converge and report their correlation.
TEST(OneStep, SyncOffset) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = 41;
  c.make_noise_free();
  c.sync_offset_ms = 5.0;
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  hc::OneStepOptions o;
  o.solver = quiet_solver();
  o.sync_offset = true;
  o.lever_prior_b_m = sim.config.mount.lever_b;
  o.lever_prior_sigma_m = 1e-3;
  const hc::OneStepResult r = hc::one_step(p, perturbed(sim.config.mount), o);
  ASSERT_EQ(r.estimate.parameters.size(), 1u);
  EXPECT_EQ(r.estimate.parameters[0].name, "sync_offset");
  EXPECT_EQ(r.estimate.parameters[0].unit, "ms");
  std::printf("sync offset %.6f ms (sigma %.3g ms)\n", r.estimate.parameters[0].value,
              r.estimate.parameters[0].sigma.value_or(-1.0));
  EXPECT_NEAR(r.estimate.parameters[0].value, 5.0, 0.01);
  const gb::Vector6d d = mount_error(r.estimate.mount, sim.config.mount);
  EXPECT_LT(d.cwiseAbs().maxCoeff(), 1e-4);
  // The evaluation applies the offset: the check points land on their coordinates (noise-free;
  // 1 mm), where the navigation taken as it is leaves the 35 cm along track.
  expect_evaluation_applies(p, r.estimate, "sync offset", 1e-3, 0.1);

  // Without the offset in the model the 5 ms (35 cm along track) goes into the lever's x.
  hc::OneStepOptions plain;
  plain.solver = quiet_solver();
  const hc::OneStepResult q = hc::one_step(p, perturbed(sim.config.mount), plain);
  const gb::Vector6d dq = mount_error(q.estimate.mount, sim.config.mount);
  std::printf("without the offset: lever x error %.3f m\n", dq(0));
  EXPECT_GT(std::abs(dq(0)), 0.2);
}

// Strip-wise GNSS errors: a constant GNSS bias (10, -5, 20 cm), every strip given a shift, the
// lever arm measured (prior at the truth, 1 mm): noise-free, each strip's shift is the bias to
// 1 mm and the mount is the truth. Without the strip model the vertical bias goes into the lever's
// z (it is vertical in every strip).
TEST(OneStep, StripShift) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = 42;
  c.make_noise_free();
  c.gnss_bias_m = {0.10, -0.05, 0.20};
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  hc::OneStepOptions o;
  o.solver = quiet_solver();
  o.strip_drift = hc::StripDrift::shift_and_drift;
  o.lever_prior_b_m = sim.config.mount.lever_b;
  o.lever_prior_sigma_m = 1e-3;
  const hc::OneStepResult r = hc::one_step(p, perturbed(sim.config.mount), o);
  EXPECT_TRUE(r.estimate.converged) << r.estimate.message;
  ASSERT_EQ(r.estimate.parameters.size(), 6u * p.strips().size());
  double worst_shift = 0.0, worst_drift = 0.0;
  for (const hp::EstimatedParameter& e : r.estimate.parameters) {
    if (e.name.rfind("shift_", 0) == 0) {
      const double truth = e.name[6] == 'e' ? 0.10 : e.name[6] == 'n' ? -0.05 : 0.20;
      worst_shift = std::max(worst_shift, std::abs(e.value - truth));
    } else {
      worst_drift = std::max(worst_drift, std::abs(e.value));
    }
  }
  std::printf("strip shifts: worst error %.3g m; drifts: worst %.3g m/s\n", worst_shift,
              worst_drift);
  EXPECT_LT(worst_shift, 1e-3);
  EXPECT_LT(worst_drift, 1e-5);  // 1e-5 m/s x 60 s = 0.6 mm
  const gb::Vector6d d = mount_error(r.estimate.mount, sim.config.mount);
  EXPECT_LT(d.cwiseAbs().maxCoeff(), 1e-4);

  hc::OneStepOptions plain;
  plain.solver = quiet_solver();
  const hc::OneStepResult q = hc::one_step(p, perturbed(sim.config.mount), plain);
  const gb::Vector6d dq = mount_error(q.estimate.mount, sim.config.mount);
  std::printf("without strip shifts: lever error (%.3f %.3f %.3f) m\n", dq(0), dq(1), dq(2));
  // Body z points down: navigation 20 cm too high puts the camera 20 cm further "down" the lever.
  EXPECT_NEAR(dq(2), 0.20, 0.02);
}

// Self-calibration: camera.json's focal length 20 um and principal point 10 um off the camera
// the images were taken with (noise-free). With the lever arm measured (prior at the truth,
// 1 mm) the one-step recovers them to 1e-6 mm and the mount to 1e-4; it reports the focal length
// / lever-arm-z correlation, which without the prior is near 1 (both scale the heights).
TEST(OneStep, SelfCalibration) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = 43;
  c.make_noise_free();
  const hp::Simulation sim = hp::simulate(c);
  hp::Project p = project_from_simulation(sim);
  const georef::host::InteriorOrientation truth = p.camera.io;
  p.camera.io.focal_mm += 0.020;
  p.camera.io.x0_mm += 0.010;
  p.camera.io.y0_mm -= 0.010;
  hc::OneStepOptions o;
  o.solver = quiet_solver();
  o.self_calibration = {true, true, true, false, false, false, false, false};
  o.lever_prior_b_m = sim.config.mount.lever_b;
  o.lever_prior_sigma_m = 1e-3;
  const hc::OneStepResult r = hc::one_step(p, perturbed(sim.config.mount), o);
  EXPECT_TRUE(r.estimate.converged) << r.estimate.message;
  double focal = 0.0, x0 = 0.0, y0 = 0.0, corr = 0.0;
  for (const hp::EstimatedParameter& e : r.estimate.parameters) {
    if (e.name == "focal") focal = e.value;
    if (e.name == "x0") x0 = e.value;
    if (e.name == "y0") y0 = e.value;
    if (e.name == "correlation_focal_lever_z") corr = e.value;
  }
  std::printf(
      "self-calibration: focal %.7f (true %.7f) mm, x0 %.7f, y0 %.7f, corr(f, lever z) "
      "%.3f with the lever prior\n",
      focal, truth.focal_mm, x0, y0, corr);
  EXPECT_NEAR(focal, truth.focal_mm, 1e-6);
  EXPECT_NEAR(x0, truth.x0_mm, 1e-6);
  EXPECT_NEAR(y0, truth.y0_mm, 1e-6);
  const gb::Vector6d d = mount_error(r.estimate.mount, sim.config.mount);
  EXPECT_LT(d.cwiseAbs().maxCoeff(), 1e-4);
  // The evaluation intersects with the self-calibrated camera, not camera.json's: noise-free,
  // the check points land on their coordinates (1 mm); with camera.json's 20 um focal error the
  // heights are off by ~H * 20 um / 300 mm = 16 cm.
  expect_evaluation_applies(p, r.estimate, "self-calibrated interior", 1e-3, 0.05);

  hc::OneStepOptions free = o;
  free.lever_prior_b_m.reset();
  const hc::OneStepResult q = hc::one_step(p, perturbed(sim.config.mount), free);
  double corr_free = 0.0;
  for (const hp::EstimatedParameter& e : q.estimate.parameters) {
    if (e.name == "correlation_focal_lever_z") corr_free = e.value;
  }
  std::printf("without the lever prior: corr(f, lever z) %.3f\n", corr_free);
  EXPECT_GT(std::abs(corr_free), 0.9);
  EXPECT_GT(std::abs(corr_free), std::abs(corr));
}

// The seed's finding (Tables 3, 4: "differences are better than 2 mgon"): on pavia with the
// simulator's correlated navigation errors, the boresight angles of the four methods agree within
// a few mgon. Measured (seed 51): 5.9 mgon in kappa between the methods that ignore the
// correlation and those that model it -- about 1.3 of the correlated methods' own kappa sigma
// (4.4-4.7 mgon), since with T = 600 s the flight holds only a few independent attitude errors
// (the seed's navigation was better than the simulator's default 8-10 mgon). Bound 8 mgon.
TEST(OneStep, MethodsAgreeOnBoresight) {
  const hp::Simulation sim = pavia(false, 51, 600.0);
  const hp::Project p = project_from_simulation(sim);
  hc::MethodOptions o;
  o.solver = quiet_solver();
  hc::MethodCache cache;
  std::vector<std::array<double, 3>> opk;
  for (const char* m : {"two-step", "one-step", "one-step-corr", "two-step-corr"}) {
    const hc::MethodRun run = hc::run_method(m, p, o, &cache);
    ASSERT_TRUE(run.calibration.has_value()) << m;
    opk.push_back(run.calibration->boresight_opk_deg);
    std::printf("%-14s boresight %.5f %.5f %.5f deg\n", m, opk.back()[0], opk.back()[1],
                opk.back()[2]);
  }
  double worst = 0.0;
  for (const auto& a : opk) {
    for (const auto& b : opk) {
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
    }
  }
  const double worst_mgon = worst / 0.9e-3;  // 1 mgon = 0.9e-3 deg
  std::printf("largest difference between methods: %.2f mgon\n", worst_mgon);
  EXPECT_LT(worst_mgon, 8.0);
}

// The calibration's covariances without the EO covariances (Options::compute_pose_covariance
// false: solves with the factor for the global unknowns instead of the selected inversion) equal
// those of the selected inversion: mount, sync offset, strip shifts and drifts and the interior
// orientation, on a noisy block that has all of them. Both are exact; agreement to 1e-8 relative.
TEST(OneStep, CalibrationCovarianceWithoutEoCovariances) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = 45;
  const hp::Simulation sim = hp::simulate(c);
  const hp::Project p = project_from_simulation(sim);
  hc::OneStepOptions o;
  o.solver = quiet_solver();
  o.sync_offset = true;
  o.strip_drift = hc::StripDrift::shift_and_drift;
  o.self_calibration = {true, true, true, true, false, false, false, false};
  o.lever_prior_b_m = sim.config.mount.lever_b;
  o.lever_prior_sigma_m = 0.01;
  const hc::OneStepResult full = hc::one_step(p, sim.config.mount, o);
  o.solver.compute_pose_covariance = false;
  const hc::OneStepResult light = hc::one_step(p, sim.config.mount, o);
  ASSERT_TRUE(full.estimate.converged) << full.estimate.message;
  // The interior parameters not chosen stay camera.json's exactly (noisy image points would move
  // them if they were free).
  ASSERT_TRUE(full.at.solution.interior.has_value());
  const georef::host::Distortion& dist = full.at.solution.interior->distortion;
  EXPECT_EQ(dist.k2, p.camera.io.distortion.k2);
  EXPECT_EQ(dist.k3, p.camera.io.distortion.k3);
  EXPECT_EQ(dist.p1, p.camera.io.distortion.p1);
  EXPECT_EQ(dist.p2, p.camera.io.distortion.p2);
  EXPECT_NE(dist.k1, p.camera.io.distortion.k1);  // chosen: estimated from the noisy points
  EXPECT_FALSE(full.at.solution.cov_pose.empty());
  EXPECT_TRUE(light.at.solution.cov_pose.empty());
  EXPECT_LT((light.estimate.cov - full.estimate.cov).norm(), 1e-8 * full.estimate.cov.norm());
  ASSERT_EQ(light.estimate.parameters.size(), full.estimate.parameters.size());
  ASSERT_GT(full.estimate.parameters.size(), 6u * p.strips().size());
  for (std::size_t k = 0; k < full.estimate.parameters.size(); ++k) {
    const hp::EstimatedParameter& a = full.estimate.parameters[k];
    const hp::EstimatedParameter& b = light.estimate.parameters[k];
    EXPECT_EQ(a.name, b.name);
    EXPECT_NEAR(b.value, a.value, 1e-9 * std::max(1.0, std::abs(a.value))) << a.name;
    ASSERT_EQ(a.sigma.has_value(), b.sigma.has_value()) << a.name;
    if (a.sigma) {
      EXPECT_NEAR(*b.sigma, *a.sigma, 1e-8 * *a.sigma) << a.name;
    }
  }
}
