// The warning that the navigation errors are correlated in time (correlation_check.hpp), scored
// on simulated pavia blocks of 60 seeds each: white navigation errors (the simulator's
// correlation time 1 ms), and errors correlated with T = 100 s and T = 300 s (every component).
// The target: the warning in >= 95 % of the correlated runs, in <= 5 % of the white.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "georef/host/calibration/correlation_check.hpp"
#include "georef/host/calibration/methods.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;

namespace {

struct Rate {
  int warned = 0;
  int runs = 0;
  double median_p = 1.0;
};

Rate warn_rate(double correlation_s, int seeds) {
  Rate r;
  std::vector<double> p;
  for (int seed = 1; seed <= seeds; ++seed) {
    hp::SimulationConfig c = hp::preset_config("pavia");
    c.seed = static_cast<std::uint64_t>(seed);
    c.nav_correlation_s = correlation_s;
    const hp::Project project = hc::testing::project_from_simulation(hp::simulate(c));
    hc::MethodCache cache;
    const hc::MethodRun run = hc::run_method("two-step", project, hc::MethodOptions{}, &cache);
    const hc::CorrelationCheck check =
        hc::check_navigation_correlation(project, *run.two_step, "two-step");
    EXPECT_TRUE(check.tested) << seed;
    r.warned += check.correlated ? 1 : 0;
    ++r.runs;
    p.push_back(check.p_value);
  }
  std::sort(p.begin(), p.end());
  r.median_p = p[p.size() / 2];
  return r;
}

TEST(CorrelationCheck, ChiSquareSurvivalOfEvenDof) {
  // Against the tables: chi2(2) survival exp(-x/2); chi2(12) at its 0.1 % point 32.909.
  EXPECT_NEAR(hc::chi2_survival_even(4.0, 2), std::exp(-2.0), 1e-15);
  EXPECT_NEAR(hc::chi2_survival_even(32.909, 12), 1e-3, 2e-6);
  EXPECT_NEAR(hc::chi2_survival_even(11.340, 12), 0.5, 2e-4);  // the median of chi2(12)
  EXPECT_DOUBLE_EQ(hc::chi2_survival_even(0.0, 12), 1.0);
}

TEST(CorrelationCheck, WarnsOnCorrelatedNavigationAndNotOnWhite) {
  const int seeds = 60;
  const Rate white = warn_rate(0.001, seeds);
  const Rate t100 = warn_rate(100.0, seeds);
  const Rate t300 = warn_rate(300.0, seeds);
  std::printf(
      "  warned: white %d of %d (median p %.2g), T = 100 s %d of %d (median p %.2g), "
      "T = 300 s %d of %d (median p %.2g)\n",
      white.warned, white.runs, white.median_p, t100.warned, t100.runs, t100.median_p, t300.warned,
      t300.runs, t300.median_p);
  EXPECT_LE(white.warned, seeds * 5 / 100);
  EXPECT_GE(t100.warned, seeds * 95 / 100);
  EXPECT_GE(t300.warned, seeds * 95 / 100);
}

}  // namespace
