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
