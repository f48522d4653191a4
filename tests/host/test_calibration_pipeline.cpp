// The AT glue, the two-step method and the evaluation on simulated pavia blocks (truth.json's
// values from georef::host::project::simulate), with expectations independent of the code under
// test: the simulator's true camera EO, true mount and true points.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/forward_intersection.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/evaluate.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace gb = georef::host::bundle;
namespace core = georef::core;
using hc::testing::project_from_simulation;

namespace {

hp::Simulation pavia(bool noise_free, std::uint64_t seed, double correlation_s) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = seed;
  c.nav_correlation_s = correlation_s;
  if (noise_free) c.make_noise_free();
  return hp::simulate(c);
}

gb::Options quiet_solver(bool point_covariance) {
  gb::Options o;
  o.compute_point_covariance = point_covariance;
  return o;
}

// The true camera pose of image i (truth.json's camera).
gb::Pose truth_pose(const hp::Simulation& sim, std::size_t i) {
  return gb::Pose{sim.images[i].camera.p_c_L, sim.images[i].camera.R_L_c};
}

}  // namespace

// Noise-free: the AT reproduces the true camera EO, the two-step the true mount, the evaluation
// of the true mount the surveyed check points, all to 1e-6 (m, and deg / rad).
TEST(CalibrationPipeline, NoiseFreeReproducesTruth) {
  const hp::Simulation sim = pavia(true, 1, 600.0);
  const hp::Project p = project_from_simulation(sim);
  const hc::AtResult at = hc::run_at(p, {}, quiet_solver(false));
  ASSERT_TRUE(at.solution.ok()) << at.solution.message;
  ASSERT_EQ(at.at.project_image.size(), sim.images.size());
  double dp = 0.0, da = 0.0;
  for (std::size_t i = 0; i < at.solution.poses.size(); ++i) {
    const std::size_t k = at.at.project_image[i];
    const gb::Pose t = truth_pose(sim, k);
    dp = std::max(dp, (at.solution.poses[i].p_c_L - t.p_c_L).cwiseAbs().maxCoeff());
    da = std::max(da, core::rotation_angle_between(at.solution.poses[i].R_L_c, t.R_L_c));
  }
  std::printf("noise-free AT: max |dp| %.3g m, max angle %.3g rad, sigma0 %.3g um\n", dp, da,
              at.solution.sigma0_um);
  EXPECT_LT(dp, 1e-6);
  EXPECT_LT(da, 1e-6);

  for (const auto w : {hc::TwoStepWeights::diagonal, hc::TwoStepWeights::full}) {
    hc::TwoStepOptions o;
    o.weights = w;
    const hc::TwoStepResult ts = hc::two_step(p, at, o);
    const hp::Calibration cal = hc::to_calibration(p, at, ts);
    const auto& tb = sim.config.mount.boresight;
    const double t_opk[3] = {core::rad_to_deg(tb.omega_rad), core::rad_to_deg(tb.phi_rad),
                             core::rad_to_deg(tb.kappa_rad)};
    double db = 0.0, dl = 0.0;
    for (std::size_t k = 0; k < 3; ++k) {
      db = std::max(db, std::abs(cal.boresight_opk_deg[k] - t_opk[k]));
      dl = std::max(dl,
                    std::abs(cal.lever_arm_m[k] - sim.config.mount.lever_b[static_cast<int>(k)]));
    }
    std::printf("noise-free two-step (%s): max |d boresight| %.3g deg, max |d lever| %.3g m\n",
                hc::to_string(w), db, dl);
    EXPECT_LT(db, 1e-6);
    EXPECT_LT(dl, 1e-6);
    EXPECT_TRUE(ts.converged);
  }

  // Evaluating the true mount: every check point back at its surveyed (= true) place.
  hp::Calibration truth_cal;
  truth_cal.boresight_opk_deg = {180.6665, -0.1365, 179.9778};
  truth_cal.lever_arm_m = {-0.187, -0.050, 0.275};
  const hc::Evaluation ev = hc::evaluate(p, truth_cal, "truth");
  ASSERT_EQ(ev.checkpoints.size(), p.check_point_count());
  double dc = 0.0;
  for (const hp::CheckpointRow& r : ev.checkpoints) {
    for (const double d : r.difference()) dc = std::max(dc, std::abs(d));
  }
  std::printf("evaluation of the true mount: max |d| %.3g m, sigma0 %.3g um\n", dc, ev.sigma0_um);
  EXPECT_LT(dc, 1e-6);
  EXPECT_LT(ev.sigma0_um, 1e-3);
}

// Forward intersection of a check point from the truth EO equals the true point.
TEST(CalibrationPipeline, ForwardIntersectionFromTruthEo) {
  const hp::Simulation sim = pavia(true, 2, 600.0);
  int tested = 0;
  for (std::size_t j = 0; j < sim.points.size() && tested < 20; ++j) {
    const hp::SimPoint& pt = sim.points[j];
    if (pt.kind == hp::PointKind::tie || pt.control) continue;
    std::vector<gb::RayObservation> rays;
    for (const hp::SimObservation& o : sim.observations) {
      if (o.point != j) continue;
      rays.push_back(gb::RayObservation{sim.images[o.image].id, truth_pose(sim, o.image), o.x_mm,
                                        o.y_mm, 5.0});
    }
    if (rays.size() < 2) continue;
    const gb::Intersection x = gb::intersect_point(sim.config.camera.io, pt.id, rays);
    ASSERT_TRUE(x.ok()) << x.message;
    EXPECT_LT((x.p_L - pt.p_L).norm(), 1e-6) << pt.id;
    ++tested;
  }
  EXPECT_EQ(tested, 20);
}

// With the default noise (navigation errors uncorrelated in time, see the Monte Carlo below):
// AT EO within 3 sigma of the truth, sigma0 within 5 % of the simulated 5 um, the two-step
// estimates within 3 sigma of the true mount; the evaluation's statistics against a direct
// computation.
TEST(CalibrationPipeline, NoisyBlock) {
  const hp::Simulation sim = pavia(false, 3, 1e-3);
  const hp::Project p = project_from_simulation(sim);
  const auto t0 = std::chrono::steady_clock::now();
  const hc::AtResult at = hc::run_at(p, {}, quiet_solver(false));
  const double at_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(at.solution.ok());
  std::size_t within = 0, images_within = 0;
  for (std::size_t i = 0; i < at.solution.poses.size(); ++i) {
    const gb::Pose& est = at.solution.poses[i];
    const gb::Vector6d e = gb::pose_difference(truth_pose(sim, at.at.project_image[i]), est);
    const gb::Matrix6d& C = at.solution.cov_pose[i];
    int ok = 0;
    for (int k = 0; k < 6; ++k) ok += std::abs(e[k]) <= 3.0 * std::sqrt(C(k, k)) ? 1 : 0;
    within += static_cast<std::size_t>(ok);
    images_within += ok == 6 ? 1u : 0u;
  }
  const double n = static_cast<double>(at.solution.poses.size());
  const double frac = static_cast<double>(within) / (6.0 * n);
  std::printf(
      "noisy AT (%.2f s): %.1f %% of EO elements and %.1f %% of images (all 6) within 3 "
      "sigma; sigma0 %.3f um\n",
      at_s, 100.0 * frac, 100.0 * static_cast<double>(images_within) / n, at.solution.sigma0_um);
  EXPECT_GE(frac, 0.99);
  EXPECT_GE(static_cast<double>(images_within) / n, 0.97);
  EXPECT_NEAR(at.solution.sigma0_um, 5.0, 0.25);

  const double truth[6] = {core::deg_to_rad(180.6665),
                           core::deg_to_rad(-0.1365),
                           core::deg_to_rad(179.9778),
                           -0.187,
                           -0.050,
                           0.275};
  for (const auto w : {hc::TwoStepWeights::diagonal, hc::TwoStepWeights::full}) {
    hc::TwoStepOptions o;
    o.weights = w;
    const hc::TwoStepResult ts = hc::two_step(p, at, o);
    for (std::size_t k = 0; k < 6; ++k) {
      double d = ts.value[k] - truth[k];
      if (k < 3) d = std::remainder(d, 2.0 * core::kPi);
      std::printf("two-step (%s) parameter %zu: error %.3g, sigma %.3g (%.2f sigma)\n",
                  hc::to_string(w), k, d, ts.sigma[k], d / ts.sigma[k]);
      EXPECT_LE(std::abs(d), 3.0 * ts.sigma[k]) << hc::calibration_parameter_names()[k];
    }
    // Correlation matrix: symmetric, unit diagonal, |r| <= 1.
    for (int a = 0; a < 6; ++a) {
      EXPECT_DOUBLE_EQ(ts.correlation(a, a), 1.0);
      for (int b = 0; b < 6; ++b) {
        EXPECT_NEAR(ts.correlation(a, b), ts.correlation(b, a), 1e-12);
        EXPECT_LE(std::abs(ts.correlation(a, b)), 1.0 + 1e-12);
      }
    }
  }

  // Evaluation: the summary's statistics recomputed directly from the rows.
  const hc::TwoStepResult ts = hc::two_step(p, at);
  const hp::Calibration cal = hc::to_calibration(p, at, ts);
  const hc::Evaluation ev = hc::evaluate(p, cal, cal.method);
  ASSERT_GT(ev.checkpoints.size(), 100u);
  for (const hp::AxisStatistics& s : ev.summary.checkpoints) {
    std::vector<std::array<double, 3>> d;
    for (const hp::CheckpointRow& r : ev.checkpoints) {
      if (s.kind == "all" || r.kind == s.kind) d.push_back(r.difference());
    }
    ASSERT_EQ(d.size(), s.count) << s.kind;
    for (std::size_t a = 0; a < 3; ++a) {
      double sum = 0, sq = 0;
      for (const auto& v : d) {
        sum += v[a];
        sq += v[a] * v[a];
      }
      const double m = sum / static_cast<double>(d.size());
      double dev = 0;
      for (const auto& v : d) dev += (v[a] - m) * (v[a] - m);
      EXPECT_NEAR(s.rms_m[a], std::sqrt(sq / static_cast<double>(d.size())), 1e-12);
      EXPECT_NEAR(s.mean_m[a], m, 1e-12);
      EXPECT_NEAR(s.std_m[a], std::sqrt(dev / static_cast<double>(d.size() - 1)), 1e-12);
    }
  }
}
