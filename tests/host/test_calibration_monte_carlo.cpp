// Monte Carlo of the calibration methods: the reported sigmas must agree with the spread of the
// estimates (ratio 0.7-1.4). The two-step over 60 seeds (the ratio's relative sigma ~9 %) with
// the navigation errors uncorrelated in time (correlation time 1 ms): its weighted mean treats the
// navigation of the images as independent, which it is not when the INS errors are correlated
// over minutes (seed eq. 4; T = 600 s leaves only a few independent error samples per flight --
// the correlated methods below model that). Its covariance is propagated with the AT's joint EO
// covariance (cross-image terms). A smaller block than pavia (4 east-west lines of 10, 2 cross
// lines of 10; ~90 images) keeps the tests below a minute in Debug.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/one_step.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/calibration/two_step_corr.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace gb = georef::host::bundle;
namespace core = georef::core;

namespace {

// The small block of these Monte Carlo runs (see the file comment).
hp::SimulationConfig small_block(std::uint64_t seed, double correlation_s) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = seed;
  c.nav_correlation_s = correlation_s;
  c.design.ew_lines = 4;
  c.design.ew_images = 10;
  c.design.cross_images = 10;
  c.design.field_w_m = 4000.0;
  c.design.field_h_m = 3000.0;
  c.design.tie_points = 300;
  c.design.agcp = 80;
  c.design.ngcp = 20;
  c.design.control = 20;
  return c;
}

// Spread of the estimates and RMS of the reported sigmas over the runs, per parameter
// (calibration.json order).
struct Spread {
  double sum[6] = {}, sum2[6] = {}, sigma2[6] = {};
  int runs = 0;
  void add(const std::array<double, 6>& value, const std::array<double, 6>& sigma,
           const core::CameraMount& truth) {
    const double t[6] = {truth.boresight.omega_rad, truth.boresight.phi_rad,
                         truth.boresight.kappa_rad, truth.lever_b.x(),
                         truth.lever_b.y(),         truth.lever_b.z()};
    for (std::size_t k = 0; k < 6; ++k) {
      double d = value[k] - t[k];
      if (k < 3) d = std::remainder(d, 2.0 * core::kPi);
      sum[k] += d;
      sum2[k] += d * d;
      sigma2[k] += sigma[k] * sigma[k];
    }
    ++runs;
  }
  double ratio(std::size_t k) const {
    const double mean = sum[k] / runs;
    const double spread = std::sqrt((sum2[k] - runs * mean * mean) / (runs - 1));
    return std::sqrt(sigma2[k] / runs) / spread;
  }
};

}  // namespace

// The correlated methods on navigation errors correlated as simulated (T = 600 s, the model's
// T): over 40 seeds (ratio's relative sigma ~11 %) the reported sigmas of one-step-corr and
// two-step-corr agree with the spread of their estimates (0.7-1.4), every parameter; the plain
// one-step on the same data reports sigmas far below its spread (printed: the seed's "too
// optimistic accuracy").
TEST(CalibrationMonteCarlo, CorrelatedMethodsSigmasMatchSpread) {
  const int runs = 40;
  Spread one, one_corr, two_corr;
  core::CameraMount truth;
  for (int run = 0; run < runs; ++run) {
    const hp::Simulation sim =
        hp::simulate(small_block(200 + static_cast<std::uint64_t>(run), 600.0));
    truth = sim.config.mount;
    const hp::Project p = hc::testing::project_from_simulation(sim);
    gb::Options o;
    o.compute_point_covariance = false;
    const hc::AtResult at = hc::run_at(p, {}, o);
    const hc::TwoStepResult ts = hc::two_step(p, at);
    const core::CameraMount start = hc::to_calibration(p, at, ts).mount();
    hc::TwoStepCorrOptions tc;
    tc.solver = o;
    const hc::TwoStepCorrResult t = hc::two_step_corr(p, at, start, tc);
    two_corr.add(t.estimate.value, t.estimate.sigma, truth);
    hc::OneStepOptions os;
    os.solver = o;
    const hc::OneStepResult a = hc::one_step(p, start, os);
    one.add(a.estimate.value, a.estimate.sigma, truth);
    os.navigation.correlation_time_s = 600.0;
    const hc::OneStepResult b = hc::one_step(p, start, os);
    one_corr.add(b.estimate.value, b.estimate.sigma, truth);
  }
  for (std::size_t k = 0; k < 6; ++k) {
    std::printf("%-16s sigma/spread: one-step %.2f, one-step-corr %.2f, two-step-corr %.2f\n",
                hc::calibration_parameter_names()[k].c_str(), one.ratio(k), one_corr.ratio(k),
                two_corr.ratio(k));
    EXPECT_GE(one_corr.ratio(k), 0.7) << hc::calibration_parameter_names()[k];
    EXPECT_LE(one_corr.ratio(k), 1.4) << hc::calibration_parameter_names()[k];
    EXPECT_GE(two_corr.ratio(k), 0.7) << hc::calibration_parameter_names()[k];
    EXPECT_LE(two_corr.ratio(k), 1.4) << hc::calibration_parameter_names()[k];
  }
  // Ignoring the correlation: the boresight sigmas are several times too small.
  for (std::size_t k = 0; k < 3; ++k) EXPECT_LT(one.ratio(k), 0.5);
}

TEST(CalibrationMonteCarlo, TwoStepSigmasMatchSpread) {
  const int runs = 60;
  const double truth[6] = {core::deg_to_rad(180.6665),
                           core::deg_to_rad(-0.1365),
                           core::deg_to_rad(179.9778),
                           -0.187,
                           -0.050,
                           0.275};
  double sum[6] = {}, sum2[6] = {}, sigma2[6] = {}, sigma2_independent[6] = {};
  for (int run = 0; run < runs; ++run) {
    const hp::Simulation sim =
        hp::simulate(small_block(100 + static_cast<std::uint64_t>(run), 1e-3));
    const hp::Project p = hc::testing::project_from_simulation(sim);
    gb::Options o;
    o.compute_point_covariance = false;
    o.keep_factor = true;  // the propagated covariance: the AT's cross-image terms
    const hc::AtResult at = hc::run_at(p, {}, o);
    const hc::TwoStepResult ts = hc::two_step(p, at);
    ASSERT_EQ(ts.covariance, hc::TwoStepCovariance::propagated);
    hc::TwoStepOptions independent;
    independent.propagate_covariance = false;
    const hc::TwoStepResult ti = hc::two_step(p, at, independent);
    for (std::size_t k = 0; k < 6; ++k) {
      sigma2_independent[k] += ti.sigma[k] * ti.sigma[k];
      double d = ts.value[k] - truth[k];
      if (k < 3) d = std::remainder(d, 2.0 * core::kPi);
      sum[k] += d;
      sum2[k] += d * d;
      sigma2[k] += ts.sigma[k] * ts.sigma[k];
    }
    if (run == 0) std::printf("block: %zu images\n", at.solution.poses.size());
  }
  for (std::size_t k = 0; k < 6; ++k) {
    const double mean = sum[k] / runs;
    const double spread = std::sqrt((sum2[k] - runs * mean * mean) / (runs - 1));
    const double reported = std::sqrt(sigma2[k] / runs);
    const double ratio = reported / spread;
    const double independent = std::sqrt(sigma2_independent[k] / runs) / spread;
    std::printf(
        "%-16s spread %.3g, reported sigma (rms) %.3g, ratio %.2f (independent images %.2f), "
        "mean error %.3g\n",
        hc::calibration_parameter_names()[k].c_str(), spread, reported, ratio, independent, mean);
    // The propagated covariance (cross-image AT terms included) matches the spread. The
    // independent-images model mis-states the lever arm: the AT's camera positions share datum
    // and height errors between neighbouring images (printed, not asserted).
    EXPECT_GE(ratio, 0.7) << hc::calibration_parameter_names()[k];
    EXPECT_LE(ratio, 1.4) << hc::calibration_parameter_names()[k];
  }
}
