// `georef montecarlo` (host/calibration/monte_carlo.hpp) on a simulated pavia block: the truth it
// builds from the block must be self-consistent (its navigation gives back the AT's poses), the
// two-step's sigmas must come out honest under white navigation errors, the same sigmas must be
// shown too small under errors correlated over 300 s (issue 17: 4-5 times), and two-step-corr
// with the matching model honest again. A ratio from N runs scatters by about 1 / sqrt(2 N):
// 0.11 for 40 runs, so [0.7, 1.35] is 3 of those around 1.
#include <gtest/gtest.h>

#include <cstdio>

#include "georef/host/calibration/monte_carlo.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;

namespace {

hp::Project block() {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = 11;
  c.nav_correlation_s = 0.001;
  return hc::testing::project_from_simulation(hp::simulate(c));
}

void print(const char* what, const hc::MonteCarloResult& r) {
  std::printf("  %s (%d runs, %d failed):", what, r.runs, r.failed);
  for (const auto& p : r.parameters) std::printf(" %s %.2f", p.name.c_str(), p.ratio);
  std::printf("\n");
}

TEST(ProjectMonteCarlo, TwoStepIsHonestUnderWhiteErrorsAndTheTruthIsConsistent) {
  hc::MonteCarloOptions o;
  o.method = "two-step";
  o.runs = 40;
  const hc::MonteCarloResult r = hc::monte_carlo(block(), o);
  print("two-step, white", r);
  EXPECT_EQ(r.failed, 0);
  EXPECT_LT(r.truth_misfit_m, 1e-6) << "the truth's navigation gives back the AT's poses";
  for (const auto& p : r.parameters) {
    EXPECT_GT(p.ratio, 0.7) << p.name;
    EXPECT_LT(p.ratio, 1.35) << p.name;
    EXPECT_LE(p.beyond_3_sigma, 0.05) << p.name;
  }
}

TEST(ProjectMonteCarlo, CorrelatedErrorsShowTheTwoStepTooOptimisticAndTwoStepCorrHonest) {
  const hp::Project p = block();
  hc::MonteCarloOptions o;
  o.method = "two-step";
  o.runs = 40;
  o.truth.correlation_time_s = 300.0;
  const hc::MonteCarloResult plain = hc::monte_carlo(p, o);
  print("two-step, T = 300 s", plain);
  int optimistic = 0;
  for (int k = 0; k < 3; ++k) optimistic += plain.parameters[k].ratio > 2.0 ? 1 : 0;
  EXPECT_GE(optimistic, 2) << "the boresight sigmas must show as too small";

  o.method = "two-step-corr";
  o.method_options.correlation_time_s = 300.0;
  const hc::MonteCarloResult corr = hc::monte_carlo(p, o);
  print("two-step-corr, T = 300 s", corr);
  EXPECT_EQ(corr.failed, 0);
  for (const auto& q : corr.parameters) {
    EXPECT_GT(q.ratio, 0.7) << q.name;
    EXPECT_LT(q.ratio, 1.35) << q.name;
  }
}

// The case: GNSS positions correlated over 100 s, IMU attitude over 300 s. One T for both
// is wrong either way (T = 100 s: the boresight sigmas about half the spread); the model with a
// T per group is honest, in two-step-corr and one-step-corr.
TEST(ProjectMonteCarlo, PositionAndAttitudeGroupsWithTheirOwnCorrelationTimes) {
  const hp::Project p = block();
  hc::MonteCarloOptions o;
  o.runs = 40;
  o.truth.correlation_time_s = 100.0;
  o.truth.attitude_correlation_time_s = 300.0;
  o.method = "two-step-corr";
  o.method_options.correlation_time_s = 100.0;
  const hc::MonteCarloResult one_t = hc::monte_carlo(p, o);
  print("two-step-corr, model T = 100 s, truth 100 / 300 s", one_t);
  int optimistic = 0;
  for (int k = 0; k < 3; ++k) optimistic += one_t.parameters[k].ratio > 1.5 ? 1 : 0;
  EXPECT_GE(optimistic, 2);
  o.method_options.attitude_correlation_time_s = 300.0;
  for (const char* method : {"two-step-corr", "one-step-corr"}) {
    o.method = method;
    const hc::MonteCarloResult matched = hc::monte_carlo(p, o);
    print((std::string(method) + ", model 100 / 300 s").c_str(), matched);
    EXPECT_EQ(matched.failed, 0) << method;
    for (const auto& q : matched.parameters) {
      EXPECT_GT(q.ratio, 0.7) << method << " " << q.name;
      EXPECT_LT(q.ratio, 1.35) << method << " " << q.name;
    }
  }
}

}  // namespace

// --noise-model estimate (noise_model_estimate.hpp): each run fits the model from its own data;
// the recovered model against the truth's (GNSS 100 s, IMU 300 s), and the method run with it.
// 8 runs (about 3 s each here); the 60-run figures are in docs/calibration.md. Bounds: the
// sigmas' mean within 3 standard errors of the mean (spread / sqrt(8)) and 5 %; T's median
// within a factor 2 (its 95 % interval spans about a factor 4 on this block).
TEST(ProjectMonteCarlo, EstimatedNoiseModelRecoversTheTruthAndKeepsTheMethodHonest) {
  const hp::Project p = block();
  hc::MonteCarloOptions o;
  o.runs = 8;
  o.seed = 5;
  o.truth.correlation_time_s = 100.0;
  o.truth.attitude_correlation_time_s = 300.0;
  o.method = "two-step-corr";
  o.method_options.estimate_navigation = true;
  const hc::MonteCarloResult r = hc::monte_carlo(p, o);
  print("two-step-corr, estimated model", r);
  EXPECT_EQ(r.failed, 0);
  ASSERT_TRUE(r.noise_recovery);
  const hc::MonteCarloNoiseRecovery& n = *r.noise_recovery;
  EXPECT_EQ(n.runs, 8);
  for (int c = 0; c < 6; ++c) {
    std::printf("  component %d: truth %.4g, mean %.4g, spread %.3g, mean reported sd %.3g\n", c,
                n.truth_sigma[c], n.mean_sigma[c], n.spread_sigma[c], n.mean_sigma_sd[c]);
    EXPECT_NEAR(n.mean_sigma[c], n.truth_sigma[c],
                3.0 * n.spread_sigma[c] / std::sqrt(8.0) + 0.05 * n.truth_sigma[c])
        << "component " << c;
    // The reported uncertainty of a sigma is its spread within a factor 2.
    EXPECT_GT(n.mean_sigma_sd[c], 0.5 * n.spread_sigma[c]) << "component " << c;
    EXPECT_LT(n.mean_sigma_sd[c], 2.0 * n.spread_sigma[c]) << "component " << c;
  }
  for (int g = 0; g < 2; ++g) {
    std::printf("  T %d: truth %.0f, median %.1f (%.1f-%.1f), interval coverage %.2f\n", g,
                n.truth_T_s[g], n.median_T_s[g], n.low_quartile_T_s[g], n.high_quartile_T_s[g],
                n.T_interval_coverage[g]);
    EXPECT_GT(n.median_T_s[g], 0.5 * n.truth_T_s[g]) << "group " << g;
    EXPECT_LT(n.median_T_s[g], 2.0 * n.truth_T_s[g]) << "group " << g;
    EXPECT_EQ(n.white_rejected[g], 1.0) << "group " << g;
    EXPECT_GE(n.T_interval_coverage[g], 0.5) << "group " << g;
  }
  // The calibration with the estimated model: RMS of error / reported sigma. 8 runs scatter an
  // honest 1 by about 1 / sqrt(16) = 0.25; with T = 100/300 the plain two-step's are 4-5.
  for (const auto& q : r.parameters) {
    std::printf("  %s: rms z %.2f\n", q.name.c_str(), q.rms_z);
    EXPECT_LT(q.rms_z, 1.8) << q.name;
    EXPECT_GT(q.rms_z, 0.4) << q.name;
  }
}

// White navigation errors: the estimate finds them white (the AT's own correlation between
// neighbouring images is modelled, and does not show as a navigation T), and the vertical and
// attitude sigmas within 10 % (their spread is 1-7 %; the horizontal ones are hidden behind
// the AT's ~30 cm there and not bounded here).
TEST(ProjectMonteCarlo, EstimatedNoiseModelFindsWhiteErrorsWhite) {
  hc::MonteCarloOptions o;
  o.runs = 6;
  o.seed = 9;
  o.method = "two-step";
  o.method_options.estimate_navigation = true;
  const hc::MonteCarloResult r = hc::monte_carlo(block(), o);
  print("two-step, estimated model, white truth", r);
  EXPECT_EQ(r.failed, 0);
  ASSERT_TRUE(r.noise_recovery);
  const hc::MonteCarloNoiseRecovery& n = *r.noise_recovery;
  for (int g = 0; g < 2; ++g) {
    EXPECT_EQ(n.median_T_s[g], 0.0) << "group " << g;
    EXPECT_LE(n.white_rejected[g], 1.0 / 6.0 + 1e-9) << "group " << g;
  }
  for (int c = 2; c < 6; ++c) {
    EXPECT_NEAR(n.mean_sigma[c], n.truth_sigma[c], 0.10 * n.truth_sigma[c]) << "component " << c;
  }
}

// The two-step with a correlation time: its covariance gains the cross-image terms of the
// navigation errors (two_step.hpp), and its sigmas become honest under correlated errors where
// the white model's are several times too small (the test above, T = 300 s).
TEST(ProjectMonteCarlo, TwoStepWithTheCorrelatedModelIsHonest) {
  const hp::Project p = block();
  hc::MonteCarloOptions o;
  o.runs = 40;
  o.truth.correlation_time_s = 100.0;
  o.truth.attitude_correlation_time_s = 300.0;
  o.method = "two-step";
  o.method_options.navigation.correlation_time_s = 100.0;
  o.method_options.navigation.attitude_correlation_time_s = 300.0;
  const hc::MonteCarloResult r = hc::monte_carlo(p, o);
  print("two-step, model T = 100/300 s", r);
  EXPECT_EQ(r.failed, 0);
  for (const auto& q : r.parameters) {
    EXPECT_GT(q.ratio, 0.7) << q.name;
    EXPECT_LT(q.ratio, 1.35) << q.name;
  }
}
