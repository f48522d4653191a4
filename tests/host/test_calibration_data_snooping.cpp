// Data snooping on simulated pavia blocks, scored against the simulator's own list of blunders
// (SimObservation::blunder, SimBlunder's dx/dy), which the snooping never sees.
//
// The expectations are those of the tests' own statistics (docs/data-snooping.md). Joint test
// (the default): under H0 an observation's T = v_w^T R^+ v_w exceeds the chi2(dof) critical value
// of alpha = erfc(W / sqrt 2) (W = 3.35: 0.0008) with probability alpha, whatever its dof; a
// blunder b (whitened b_w = b / sigma) makes T noncentral with lambda = b_w^T R b_w (over the
// tested eigen-directions of the redundancy block R), which gives each simulated blunder a
// detection probability (its power). Per-component w-test: each tested coordinate exceeds W with
// alpha, so an image point is falsely rejected with ~2 alpha; a blunder shifts w by sqrt(r) b /
// sigma. Sums of these give the expected counts; the bounds are those plus 3 standard deviations
// (binomial / Poisson).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "georef/host/calibration/data_snooping.hpp"
#include "georef/host/project/csv_table.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace gb = georef::host::bundle;
using hc::testing::project_from_simulation;

namespace {

hp::Simulation pavia(std::uint64_t seed, double blunder_fraction) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = seed;
  c.blunder_fraction = blunder_fraction;
  return hp::simulate(c);
}

double normal_cdf(double x) {
  return 0.5 * std::erfc(-x / std::sqrt(2.0));
}

using Key = std::pair<std::string, std::string>;  // image id, point id

struct Score {
  std::size_t blunders = 0;        // simulated
  std::size_t blunders_in_at = 0;  // of which in the first AT's observations
  std::size_t found = 0;           // blunders rejected
  // Blunders not rejected but gone from the final AT: the rejection of another ray of the same
  // point left it in one image (a 2-ray point's residuals are perfectly correlated: which ray is
  // wrong cannot be told).
  std::size_t eliminated = 0;
  double expected_found = 0.0;  // sum of the blunders' powers (single-blunder theory)
  double var_found = 0.0;
  std::size_t good = 0;  // good image points and control points in the first AT
  std::size_t false_rejections = 0;
  double expected_false = 0.0;  // sum over the good ones of 1 - (1 - alpha)^(testable components)
  double seconds = 0.0;
  std::size_t inseparable = 0;  // rejections of a ray inseparable from another
};

Score score(const hp::Simulation& sim, const hc::AtResult& first, const hc::SnoopingResult& r,
            const hc::SnoopingOptions& o) {
  std::map<Key, Eigen::Vector2d> blunders;
  for (const hp::SimBlunder& b : sim.blunders) {
    blunders[{sim.images[b.image].id, sim.points[b.point].id}] = {b.dx_um, b.dy_um};
  }
  std::set<Key> rejected, final_obs;
  for (const hc::Rejection& x : r.rejections) {
    if (x.kind == hc::SnoopedKind::image_point) rejected.insert({x.image, x.point});
  }
  const gb::Problem& fp = r.at.at.problem;
  for (const gb::ImageObservation& ob : fp.image_observations()) {
    final_obs.insert({fp.image_name(ob.image), fp.point_name(ob.point)});
  }
  Score s;
  s.blunders = blunders.size();
  const double alpha = 2.0 * (1.0 - normal_cdf(o.critical_w));  // per test
  const gb::Problem& pr = first.at.problem;
  const auto& obs = pr.image_observations();
  const bool verbose = std::getenv("GEOREF_SNOOP_VERBOSE") != nullptr;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Key key{pr.image_name(obs[k].image), pr.point_name(obs[k].point)};
    const Eigen::Vector2d& red = first.solution.image_redundancy[k];
    const Eigen::Matrix2d& R = first.solution.image_redundancy_matrix[k];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(R);
    int dof = 0;
    for (int c = 0; c < 2; ++c) dof += eig.eigenvalues()[c] >= o.min_redundancy ? 1 : 0;
    const double sigma_um = obs[k].sigma_mm * 1000.0;
    const auto b = blunders.find(key);
    if (b == blunders.end()) {
      ++s.good;
      if (o.joint) {
        s.expected_false += dof > 0 ? alpha : 0.0;
        continue;
      }
      int testable = 0;
      for (int c = 0; c < 2; ++c) testable += red[c] >= o.min_redundancy ? 1 : 0;
      s.expected_false += 1.0 - std::pow(1.0 - alpha, testable);
      continue;
    }
    ++s.blunders_in_at;
    double p_miss = 1.0;
    if (o.joint) {
      // T's noncentrality over the tested eigen-directions: sum lambda_i (u_i^T b_w)^2.
      const Eigen::Vector2d bw = b->second / sigma_um;
      double lambda = 0.0;
      for (int c = 0; c < 2; ++c) {
        const double l = eig.eigenvalues()[c];
        if (l >= o.min_redundancy) lambda += l * std::pow(eig.eigenvectors().col(c).dot(bw), 2);
      }
      if (dof > 0) {
        p_miss = 1.0 - hc::noncentral_chi2_survival(hc::chi2_critical(alpha, dof), dof, lambda);
      }
    } else {
      for (int c = 0; c < 2; ++c) {
        if (red[c] < o.min_redundancy) continue;
        const double mu = std::sqrt(red[c]) * std::abs(b->second[c]) / sigma_um;
        p_miss *= normal_cdf(o.critical_w - mu) - normal_cdf(-o.critical_w - mu);
      }
    }
    s.expected_found += 1.0 - p_miss;
    s.var_found += p_miss * (1.0 - p_miss);
    if (rejected.count(key) != 0) {
      ++s.found;
    } else if (final_obs.count(key) == 0) {
      ++s.eliminated;
    } else if (verbose) {
      std::printf("  missed %s/%s: blunder (%.1f, %.1f) um, r (%.3f, %.3f, %.3f), power %.2f\n",
                  key.first.c_str(), key.second.c_str(), b->second.x(), b->second.y(), red.x(),
                  red.y(), R(0, 1), 1.0 - p_miss);
    }
  }
  for (const hc::Rejection& x : r.rejections) {
    if (x.kind != hc::SnoopedKind::image_point || blunders.count({x.image, x.point}) != 0) continue;
    ++s.false_rejections;
    if (verbose) {
      std::printf("  false %s/%s: round %d, w_eq %.2f, dof %d%s%s\n", x.image.c_str(),
                  x.point.c_str(), x.iteration, x.w_equivalent, x.dof,
                  x.inseparable_from.empty() ? "" : ", inseparable from ",
                  x.inseparable_from.c_str());
    }
  }
  // The control points are good too (the simulator blunders only image points).
  for (std::size_t k = 0; k < pr.control_points().size(); ++k) {
    ++s.good;
    int testable = 0;
    for (int c = 0; c < 3; ++c) {
      testable += first.solution.control_redundancy[k][c] >= o.min_redundancy ? 1 : 0;
    }
    if (o.joint) testable = std::min(testable, 1);  // one test of probability alpha per point
    s.expected_false += 1.0 - std::pow(1.0 - alpha, testable);
  }
  for (const hc::Rejection& x : r.rejections) {
    if (x.kind == hc::SnoopedKind::control_point) ++s.false_rejections;
    if (x.inseparable_from.empty()) continue;
    ++s.inseparable;
    if (verbose) {
      const bool primary_blunder = blunders.count({x.inseparable_from, x.point}) != 0;
      const bool this_blunder = blunders.count({x.image, x.point}) != 0;
      std::printf("  inseparable %s/%s from %s: rho %.4f, blunder in %s\n", x.image.c_str(),
                  x.point.c_str(), x.inseparable_from.c_str(), x.correlation,
                  this_blunder ? "this ray" : (primary_blunder ? "the other" : "neither"));
    }
  }
  return s;
}

struct Snooped {
  Score score;
  hc::SnoopingResult result;
};

double percent(std::size_t a, std::size_t b) {
  return b == 0 ? 0.0 : 100.0 * static_cast<double>(a) / static_cast<double>(b);
}

Snooped snoop_and_score(const hp::Simulation& sim, const hc::SnoopingOptions& o) {
  const hp::Project p = project_from_simulation(sim);
  const auto t0 = std::chrono::steady_clock::now();
  hc::SnoopingResult r = hc::snoop(p, {}, {}, o);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The first AT again, outside the snooping: the denominators and the redundancy numbers of the
  // blunders' observations.
  const hc::AtResult first = hc::run_at(p, {}, {});
  Score s = score(sim, first, r, o);
  s.seconds = seconds;
  std::printf(
      "seed %llu, %s, critical %.2f: %zu blunders (%zu in the AT), found %zu = %.1f %% (expected "
      "%.1f), eliminated %zu; %zu of %zu good rejected = %.3f %% (expected %.1f); %d "
      "iterations, %zu untestable, final max w %.2f, sigma0 %.3f um, %.2f s\n",
      static_cast<unsigned long long>(sim.config.seed), o.joint ? "joint" : "per component",
      o.critical_w, s.blunders, s.blunders_in_at, s.found, percent(s.found, s.blunders_in_at),
      s.expected_found, s.eliminated, s.false_rejections, s.good,
      percent(s.false_rejections, s.good), s.expected_false, r.iterations, r.untestable.size(),
      r.max_abs_w, r.at.solution.sigma0_um, seconds);
  return {s, std::move(r)};
}

}  // namespace

// The distributions behind the tests against closed forms and table values.
TEST(DataSnooping, ChiSquareStatistics) {
  // alpha <-> critical w: erfc(3.29 / sqrt 2) = 0.0010019; the 0.001 quantile 3.290527.
  EXPECT_NEAR(hc::alpha_of_critical_w(3.29), 1.0018738e-3, 1e-9);
  EXPECT_NEAR(hc::critical_w_of_alpha(0.001), 3.290527, 1e-6);
  EXPECT_NEAR(hc::critical_w_of_alpha(0.05), 1.959964, 1e-6);
  // chi2(2) critical value: -2 ln alpha (closed form), 13.8155 at 0.001.
  for (const double alpha : {0.05, 0.01, 0.001, 1e-4, 1e-10}) {
    EXPECT_NEAR(hc::chi2_critical(alpha, 2), -2.0 * std::log(alpha), 1e-12) << alpha;
    EXPECT_NEAR(hc::chi2_log_survival(hc::chi2_critical(alpha, 2), 2), std::log(alpha), 1e-12);
  }
  EXPECT_NEAR(hc::chi2_critical(0.001, 2), 13.8155, 1e-4);
  // Table values: chi2(1) 10.828, chi2(3) 16.266 at 0.001; chi2(3) 7.815 at 0.05.
  EXPECT_NEAR(hc::chi2_critical(0.001, 1), 10.828, 1e-3);
  EXPECT_NEAR(hc::chi2_critical(0.001, 3), 16.266, 1e-3);
  EXPECT_NEAR(hc::chi2_critical(0.05, 3), 7.815, 1e-3);
  // chi2(1) = z^2: P = erfc(sqrt(t / 2)); chi2(3) closed form; far tails without underflow.
  EXPECT_NEAR(hc::chi2_log_survival(4.0, 1), std::log(std::erfc(std::sqrt(2.0))), 1e-12);
  EXPECT_NEAR(std::exp(hc::chi2_log_survival(5.0, 3)),
              std::erfc(std::sqrt(2.5)) + std::sqrt(10.0 / std::numbers::pi) * std::exp(-2.5),
              1e-12);
  EXPECT_NEAR(hc::chi2_log_survival(5000.0, 2), -2500.0, 1e-9);
  EXPECT_TRUE(std::isfinite(hc::chi2_log_survival(5000.0, 1)));
  EXPECT_TRUE(std::isfinite(hc::chi2_log_survival(5000.0, 3)));
  // The equivalent w of a 1-D test is |w| itself, also far in the tail (asymptotic erfc).
  for (const double w : {0.0, 0.3, 1.0, 3.29, 8.0, 30.0, 60.0}) {
    EXPECT_NEAR(hc::equivalent_w(hc::chi2_log_survival(w * w, 1)), w, 1e-9 * std::max(1.0, w));
  }
  // ... and monotone across dof: T = 13.8155 (2 dof) is p = 0.001, w 3.2905.
  EXPECT_NEAR(hc::equivalent_w(hc::chi2_log_survival(13.8155, 2)), 3.2905, 1e-3);
  // Noncentral chi2: lambda 0 is the central one; 1 dof is the two-sided normal power.
  EXPECT_NEAR(hc::noncentral_chi2_survival(13.8155, 2, 0.0), 0.001, 1e-7);
  for (const double mu : {0.5, 2.0, 4.13, 7.0}) {
    const double c = 3.29;
    const double power = normal_cdf(mu - c) + normal_cdf(-mu - c);
    EXPECT_NEAR(hc::noncentral_chi2_survival(c * c, 1, mu * mu), power, 1e-9) << mu;
  }
  // 2 dof: Marcum's Q_1(sqrt lambda, sqrt t) by quadrature of the Rice density.
  for (const double lambda : {1.0, 10.0, 17.07, 40.0, 150.0}) {
    const double a = std::sqrt(lambda), lo = std::sqrt(13.8155), hi = a + lo + 20.0;
    const int n = 20000;
    const auto f = [&](double x) {
      // x exp(-(x^2 + a^2) / 2) I0(a x), with I0 scaled against overflow.
      return x * std::exp(-0.5 * (x - a) * (x - a)) * std::exp(-a * x) *
             std::cyl_bessel_i(0.0, a * x);
    };
    double sum = f(lo) + f(hi);
    const double h = (hi - lo) / n;
    for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * f(lo + i * h);
    EXPECT_NEAR(hc::noncentral_chi2_survival(13.8155, 2, lambda), sum * h / 3.0, 1e-7) << lambda;
  }
}

// The joint test of one observation on hand-made redundancy blocks.
TEST(DataSnooping, JointTestOnHandMadeBlocks) {
  // Full rank: T = v^T R^-1 v. R = [0.6 0.2; 0.2 0.5], det 0.26, v = (1.5, -2):
  // v^T adj(R) v = 0.5 * 2.25 + 2 * 0.2 * 3 + 0.6 * 4 = 4.725, T = 4.725 / 0.26.
  Eigen::MatrixXd R(2, 2);
  R << 0.6, 0.2, 0.2, 0.5;
  Eigen::VectorXd v(2);
  v << 1.5, -2.0;
  hc::JointTest t = hc::joint_test(v, R, 0.05);
  EXPECT_EQ(t.dof, 2);
  EXPECT_NEAR(t.statistic, 4.725 / 0.26, 1e-12);
  EXPECT_NEAR(t.log_p, -0.5 * 4.725 / 0.26, 1e-12);
  EXPECT_TRUE(t.untestable.empty());
  // The joint statistic is not the sum of the squared per-coordinate w: the correlation counts
  // (w_x^2 + w_y^2 = 2.25 / 0.6 + 4 / 0.5 = 11.75, below the critical 13.82; T = 18.17 above).
  EXPECT_GT(t.statistic, hc::chi2_critical(0.001, 2));
  EXPECT_LT(2.25 / 0.6 + 4.0 / 0.5, hc::chi2_critical(0.001, 2));
  // Rank 1 (a 2-ray point's along-base direction): eigenvalues 0.7 along u = (0.6, 0.8) and
  // 0.01 along (-0.8, 0.6), which is untestable (named x, its larger component): 1 dof on u.
  const Eigen::Vector2d u(0.6, 0.8), n(-0.8, 0.6);
  R = 0.7 * u * u.transpose() + 0.01 * n * n.transpose();
  v << 2.0, 1.0;
  t = hc::joint_test(v, R, 0.05);
  EXPECT_EQ(t.dof, 1);
  EXPECT_NEAR(t.statistic, std::pow(u.dot(Eigen::Vector2d(v)), 2) / 0.7, 1e-12);
  EXPECT_NEAR(t.log_p, hc::chi2_log_survival(t.statistic, 1), 1e-15);
  ASSERT_EQ(t.untestable.size(), 1u);
  EXPECT_NEAR(t.untestable[0].first, 0.01, 1e-12);
  EXPECT_EQ(t.untestable[0].second, 0);
  // A zero block: nothing testable.
  t = hc::joint_test(v, Eigen::MatrixXd::Zero(2, 2), 0.05);
  EXPECT_EQ(t.dof, 0);
  EXPECT_EQ(t.untestable.size(), 2u);
  EXPECT_EQ(t.log_p, 0.0);
  // A diagonal 3x3 (a control point): the sum of the squared w, chi2(3).
  Eigen::MatrixXd R3 = Eigen::Vector3d(0.5, 0.8, 0.2).asDiagonal();
  Eigen::VectorXd v3(3);
  v3 << 1.0, -2.0, 0.5;
  t = hc::joint_test(v3, R3, 0.05);
  EXPECT_EQ(t.dof, 3);
  EXPECT_NEAR(t.statistic, 1.0 / 0.5 + 4.0 / 0.8 + 0.25 / 0.2, 1e-12);
  // Under H0 with v ~ N(0, R) the statistic is chi2(2): the false-alarm rate of 0.001 on
  // 200,000 draws of the full-rank block above (expected 200, sd 14).
  R << 0.6, 0.2, 0.2, 0.5;
  const Eigen::Matrix2d R2 = R;
  const Eigen::LLT<Eigen::Matrix2d> llt(R2);
  const Eigen::Matrix2d L = llt.matrixL();
  std::uint64_t state = 12345;
  const auto uniform = [&]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (static_cast<double>(state >> 11) + 0.5) / 9007199254740992.0;
  };
  const double critical = hc::chi2_critical(0.001, 2);
  int above = 0;
  for (int k = 0; k < 200000; ++k) {
    const double r = std::sqrt(-2.0 * std::log(uniform())), a = 2.0 * std::numbers::pi * uniform();
    const Eigen::Vector2d z(r * std::cos(a), r * std::sin(a));
    const Eigen::VectorXd vw = L * z;
    above += hc::joint_test(vw, R, 0.05).statistic > critical ? 1 : 0;
  }
  EXPECT_NEAR(above, 200, 45);
}

// 1 % blunders of 20..100 um (the simulator's default range) in random directions, joint test.
// The found count is held to the single-blunder theory's expectation (minus 3 sd), the false
// rejections to alpha's (plus 3 sd of a Poisson count); docs/data-snooping.md has the figures.
TEST(DataSnooping, FindsImageBlunders) {
  const hp::Simulation sim = pavia(1, 0.01);
  const hc::SnoopingOptions o;
  const Snooped run = snoop_and_score(sim, o);
  const Score& s = run.score;
  ASSERT_GT(s.blunders_in_at, 40u);
  EXPECT_TRUE(run.result.converged);
  EXPECT_LE(run.result.max_abs_w, o.critical_w);
  EXPECT_EQ(run.result.rejected_image_points + run.result.rejected_control_points,
            s.found + s.false_rejections);
  // Blunders: at least the expectation minus 3 sd; the eliminated ones (gone with their point)
  // are not counted as found.
  EXPECT_GE(static_cast<double>(s.found), s.expected_found - 3.0 * std::sqrt(s.var_found));
  EXPECT_GE(s.found, (s.blunders_in_at * 90) / 100);  // the floor the 95 % sits on
  // False rejections: alpha's expectation plus 3 sd (Poisson), plus the one or two good rays of a
  // blunder's own few-ray point that the test cannot separate from it.
  EXPECT_LE(static_cast<double>(s.false_rejections),
            s.expected_false + 3.0 * std::sqrt(s.expected_false) + 2.0);
  // The cleaned project lost exactly the rejected image points.
  const hp::Project p = project_from_simulation(sim);
  EXPECT_EQ(run.result.project.image_points.size(),
            p.image_points.size() - run.result.rejected_image_points);
  // Every rejection was above the critical value when it was made (its chi2 p-value below
  // alpha, its equivalent w above W), and tested (r >= 0.05); a ray rejected as inseparable
  // from another went with that one's rejection, in the same round.
  int last_iteration = 0;
  const double alpha = hc::alpha_of_critical_w(o.critical_w);
  for (const hc::Rejection& x : run.result.rejections) {
    EXPECT_EQ(x.test, "joint");
    if (!x.inseparable_from.empty()) {
      EXPECT_GE(x.correlation, o.inseparable_correlation);
      EXPECT_LE(x.correlation, 1.0);
      EXPECT_TRUE(std::any_of(run.result.rejections.begin(), run.result.rejections.end(),
                              [&](const hc::Rejection& y) {
                                return y.image == x.inseparable_from && y.point == x.point &&
                                       y.iteration == x.iteration && y.inseparable_from.empty();
                              }))
          << x.image << "/" << x.point;
      continue;
    }
    EXPECT_GT(x.w_equivalent, o.critical_w) << x.image << "/" << x.point;
    EXPECT_LT(x.p_value, alpha) << x.image << "/" << x.point;
    EXPECT_GT(x.statistic, hc::chi2_critical(alpha, x.dof)) << x.image << "/" << x.point;
    EXPECT_NEAR(std::log(x.p_value), hc::chi2_log_survival(x.statistic, x.dof), 1e-9);
    EXPECT_TRUE(x.kind == hc::SnoopedKind::image_point ? x.dof >= 1 && x.dof <= 2
                                                       : x.dof >= 1 && x.dof <= 3);
    EXPECT_GE(x.redundancy, o.min_redundancy);
    EXPECT_NEAR(x.w, x.residual / (x.sigma * std::sqrt(x.redundancy)), 1e-9);
    EXPECT_GE(x.iteration, last_iteration);
    last_iteration = x.iteration;
  }
  EXPECT_LT(last_iteration, run.result.iterations);
}

// Several rejections per iteration (|w| >= 2 x W, distinct images and points) against the
// textbook one at a time on the same block: the same decisions up to the near-critical ones.
TEST(DataSnooping, BatchingAgreesWithOneAtATime) {
  const hp::Simulation sim = pavia(2, 0.01);
  hc::SnoopingOptions one;
  one.batch_factor = std::numeric_limits<double>::infinity();
  const Snooped a = snoop_and_score(sim, {});
  const Snooped b = snoop_and_score(sim, one);
  EXPECT_LT(a.result.iterations, b.result.iterations);
  std::set<Key> ra, rb;
  for (const hc::Rejection& x : a.result.rejections) ra.insert({x.image, x.point});
  for (const hc::Rejection& x : b.result.rejections) rb.insert({x.image, x.point});
  std::size_t differ = 0;
  for (const Key& k : ra) differ += rb.count(k) == 0 ? 1 : 0;
  for (const Key& k : rb) differ += ra.count(k) == 0 ? 1 : 0;
  std::printf("batched %d iterations, one at a time %d; %zu decisions differ\n",
              a.result.iterations, b.result.iterations, differ);
  EXPECT_LE(differ, 2u);
  // Each rejection of one-at-a-time is the largest |w| of its iteration, one per iteration (and
  // the rays inseparable from it).
  int iteration = 0;
  for (const hc::Rejection& x : b.result.rejections) {
    if (!x.inseparable_from.empty()) {
      EXPECT_EQ(x.iteration, iteration);
      continue;
    }
    EXPECT_EQ(x.iteration, ++iteration);
  }
}

// Local maxima (the large-block rule) from the first round on pavia seed 2: fewer rounds than the
// default; no two rejections of a round share an image or a point (but a ray and the rays
// inseparable from it), each was above critical, and the blunders are found as by the default.
TEST(DataSnooping, LocalMaximaRejectSeveralPerRoundAndFindTheSame) {
  const hp::Simulation sim = pavia(2, 0.01);
  hc::SnoopingOptions local;
  local.local_maxima_after = 0;
  const Snooped a = snoop_and_score(sim, {});
  const Snooped b = snoop_and_score(sim, local);
  EXPECT_LT(b.result.iterations, a.result.iterations);
  EXPECT_TRUE(b.result.converged);
  std::map<int, std::vector<const hc::Rejection*>> rounds;
  for (const hc::Rejection& x : b.result.rejections) rounds[x.iteration].push_back(&x);
  for (const auto& [round, list] : rounds) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (list[i]->inseparable_from.empty()) {
        EXPECT_GT(list[i]->w_equivalent, hc::kDefaultCriticalW);
      }
      for (std::size_t j = i + 1; j < list.size(); ++j) {
        const hc::Rejection& x = *list[i];
        const hc::Rejection& y = *list[j];
        if (x.inseparable_from == y.image || y.inseparable_from == x.image) continue;
        EXPECT_NE(x.point, y.point) << "round " << round;
        if (x.kind == hc::SnoopedKind::image_point && y.kind == hc::SnoopedKind::image_point) {
          EXPECT_NE(x.image, y.image) << "round " << round << " point " << x.point;
        }
      }
    }
  }
  // Found: within 1 of the default; false: alpha's expectation + 3 sd + 4 (the marginal ones).
  EXPECT_GE(b.score.found + 1, a.score.found);
  EXPECT_LE(static_cast<double>(b.score.false_rejections),
            b.score.expected_false + 3.0 * std::sqrt(b.score.expected_false) + 4.0);
}

// A blunder in a two-ray point: the point's four photo coordinates determine its three
// coordinates with one redundant direction (the parallax across the base), so both rays'
// residuals are that one number (up to the small part the poses take): the test statistics of
// the two rays are equal and rejecting the larger picks the blunder half of the time. The pair is
// rejected together (rho ~ 1); without the rule one ray goes and the blunder's ray leaves the AT
// with its point (a one-ray point), or stays if it was the partner's.
TEST(DataSnooping, TwoRayPointRaysAreRejectedTogether) {
  hp::Project p = project_from_simulation(pavia(7, 0.0));
  const hc::AtResult first = hc::run_at(p);
  const gb::Problem& fp = first.at.problem;
  std::map<std::string, std::vector<std::string>> rays;  // point -> images, in the first AT
  for (const gb::ImageObservation& ob : fp.image_observations()) {
    rays[fp.point_name(ob.point)].push_back(fp.image_name(ob.image));
  }
  std::set<std::string> control;
  for (const gb::ControlObservation& c : fp.control_points())
    control.insert(fp.point_name(c.point));
  std::string point;
  for (const auto& [name, images] : rays) {
    if (images.size() == 2 && control.count(name) == 0) {
      point = name;
      break;
    }
  }
  ASSERT_FALSE(point.empty()) << "no two-ray tie point in the block";
  const std::string blundered = rays[point][0], partner = rays[point][1];
  // 60 um in x and y: whatever the base direction, its testable part is ~42 um (~8 sigma).
  const std::size_t pj = p.point_index.at(point);
  for (hp::ImagePoint& ip : p.image_points) {
    if (ip.point == pj && p.images[ip.image].id == blundered) {
      ip.x_mm += 0.060;
      ip.y_mm += 0.060;
    }
  }
  const auto rejected = [&](const hc::SnoopingResult& r, const std::string& image) {
    return std::find_if(r.rejections.begin(), r.rejections.end(), [&](const hc::Rejection& x) {
      return x.image == image && x.point == point;
    });
  };
  const hc::SnoopingResult together = hc::snoop(p);
  const auto a = rejected(together, blundered), b = rejected(together, partner);
  ASSERT_NE(a, together.rejections.end());
  ASSERT_NE(b, together.rejections.end());
  EXPECT_EQ(a->iteration, b->iteration);
  // One of them is the round's rejection, the other went with it.
  const hc::Rejection& primary = a->inseparable_from.empty() ? *a : *b;
  const hc::Rejection& second = a->inseparable_from.empty() ? *b : *a;
  EXPECT_TRUE(primary.inseparable_from.empty());
  EXPECT_EQ(second.inseparable_from, primary.image);
  EXPECT_GT(second.correlation, 0.99);
  EXPECT_GT(primary.w_equivalent, 6.0);
  EXPECT_EQ(primary.dof, 1);  // the along-base direction is untestable
  EXPECT_EQ(second.dof, 1);
  // Its statistic is the same to the pose's share: within a few per cent.
  EXPECT_NEAR(second.statistic, primary.statistic, 0.05 * primary.statistic);

  hc::SnoopingOptions single;
  single.inseparable_correlation = 2.0;  // never
  const hc::SnoopingResult alone = hc::snoop(p, {}, {}, single);
  const bool blunder_ray = rejected(alone, blundered) != alone.rejections.end();
  const bool partner_ray = rejected(alone, partner) != alone.rejections.end();
  EXPECT_NE(blunder_ray, partner_ray);  // exactly one of the two
  for (const gb::ImageObservation& ob : alone.at.at.problem.image_observations()) {
    EXPECT_NE(alone.at.at.problem.point_name(ob.point), point);  // the point is gone
  }
}

// Without blunders: noise-free, nothing is rejected (every w is 0); with 5 um noise, what alpha
// allows (expected ~ 2 alpha per image point: ~9 of ~4600; bound + 3 sd).
TEST(DataSnooping, BlunderFreeBlock) {
  {
    hp::SimulationConfig c = hp::preset_config("pavia");
    c.make_noise_free();
    const hp::Project p = project_from_simulation(hp::simulate(c));
    const hc::SnoopingResult r = hc::snoop(p);
    EXPECT_TRUE(r.converged);
    EXPECT_EQ(r.iterations, 1);
    EXPECT_TRUE(r.rejections.empty());
    EXPECT_LT(r.max_abs_w, 1e-3);
  }
  const hp::Simulation sim = pavia(3, 0.0);
  const Snooped run = snoop_and_score(sim, {});
  EXPECT_EQ(run.score.blunders, 0u);
  EXPECT_LE(static_cast<double>(run.score.false_rejections),
            run.score.expected_false + 3.0 * std::sqrt(run.score.expected_false));
}

// A control point surveyed 0.5 m off (0.3 m east, 0.4 m north): rejected in the first iteration
// (the largest |w| of the block: ~ sqrt(r) 0.4 m / 0.02 m), made a check point, and as a check
// point its AT coordinates differ from the (wrong) surveyed ones by the shift.
TEST(DataSnooping, BlunderedControlPointBecomesCheckPoint) {
  const hp::Simulation sim = pavia(4, 0.0);
  hp::Project p = project_from_simulation(sim);
  std::size_t g = hp::Point::npos;
  for (std::size_t k = 0; k < p.ground_points.size(); ++k) {
    if (p.ground_points[k].role == hp::Role::control &&
        p.points[p.point_index.at(p.ground_points[k].id)].observations >= 6) {
      g = k;
      break;
    }
  }
  ASSERT_NE(g, hp::Point::npos);
  const std::string id = p.ground_points[g].id;
  const Eigen::Vector3d shift(0.3, 0.4, 0.0);
  p.ground_points[g].p_L += shift;
  const std::size_t control_before = p.control_point_count();
  const hc::SnoopingResult r = hc::snoop(p);
  ASSERT_FALSE(r.rejections.empty());
  const hc::Rejection& first = r.rejections.front();
  EXPECT_EQ(first.iteration, 1);
  EXPECT_EQ(first.kind, hc::SnoopedKind::control_point);
  EXPECT_EQ(first.point, id);
  EXPECT_TRUE(first.component == 'n' || first.component == 'e') << first.component;
  EXPECT_GT(std::abs(first.w), 10.0);
  // The joint test of its three axes: T = v_w^T R^-1 v_w is at least any one axis's w^2.
  EXPECT_EQ(first.test, "joint");
  EXPECT_EQ(first.dof, 3);
  EXPECT_GE(first.statistic, first.w * first.w * (1.0 - 1e-9));
  std::printf("control %s: w %.1f (%c), r %.3f, v %.3f m; %zu rejections in all\n", id.c_str(),
              first.w, first.component, first.redundancy, first.residual, r.rejections.size());
  EXPECT_EQ(r.rejected_control_points, 1u);
  EXPECT_EQ(r.project.ground_points[g].role, hp::Role::check);
  EXPECT_EQ(r.project.control_point_count(), control_before - 1);
  EXPECT_EQ(r.at.summary.control_points, control_before - 1);
  bool seen = false;
  for (const hp::CheckpointRow& row : r.at.checkpoints) {
    if (row.point != id) continue;
    seen = true;
    const auto d = row.difference();  // estimated - surveyed = -shift + AT error (~ 3 cm)
    EXPECT_NEAR(d[0], -shift.x(), 0.1);
    EXPECT_NEAR(d[1], -shift.y(), 0.1);
    EXPECT_NEAR(d[2], 0.0, 0.2);
  }
  EXPECT_TRUE(seen) << id << " is not among the AT's check points";
  // Its image points stay (they are good): none of them is rejected.
  for (const hc::Rejection& x : r.rejections) {
    if (x.kind == hc::SnoopedKind::image_point) {
      EXPECT_NE(x.point, id);
    }
  }
}

TEST(DataSnooping, InvalidOptionsAndFiles) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.make_noise_free();
  const hp::Project p = project_from_simulation(hp::simulate(c));
  const auto message = [&](const hc::SnoopingOptions& o) {
    try {
      hc::snoop(p, {}, {}, o);
    } catch (const hc::CalibrationError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  hc::SnoopingOptions o;
  o.critical_w = 0.0;
  EXPECT_EQ(message(o), "data snooping: critical_w: expected > 0, got 0");
  o = {};
  o.min_redundancy = 1.0;
  EXPECT_EQ(message(o), "data snooping: min_redundancy: expected a value in [0, 1), got 1");
  o = {};
  o.batch_factor = 0.5;
  EXPECT_EQ(message(o), "data snooping: batch_factor: expected >= 1 (or infinity), got 0.5");
  o = {};
  o.max_iterations = 0;
  EXPECT_EQ(message(o), "data snooping: max_iterations: expected >= 1, got 0");
  o = {};
  o.inseparable_correlation = 0.0;
  EXPECT_EQ(message(o), "data snooping: inseparable_correlation: expected > 0 (> 1: never), got 0");
  o = {};
  o.local_maxima_after = -1;
  EXPECT_EQ(message(o), "data snooping: local_maxima_after: expected >= 0, got -1");

  // rejected.csv / untestable.csv: the header and one row per entry, readable as a CSV table.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("georef-snoop-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  hc::Rejection a;
  a.iteration = 2;
  a.image = "12";
  a.point = "T0001";
  a.component = 'y';
  a.w = -5.25;
  a.redundancy = 0.75;
  a.residual = -22.73;
  a.sigma = 5.0;
  hc::Rejection b;
  b.iteration = 1;
  b.kind = hc::SnoopedKind::control_point;
  b.point = "A0017";
  b.component = 'u';
  b.w = 12.5;
  b.redundancy = 0.5;
  b.residual = 0.1768;
  b.sigma = 0.02;
  b.test = "w";
  b.dof = 1;
  b.statistic = 156.25;
  b.p_value = 1.2e-35;
  b.w_equivalent = 12.5;
  a.dof = 2;
  a.statistic = 31.5;
  a.p_value = std::exp(-31.5 / 2);
  a.w_equivalent = 5.03;
  a.inseparable_from = "13";
  a.correlation = 0.9987;
  hc::write_rejected_csv(dir / "rejected.csv", {a, b});
  const hp::CsvTable t = hp::CsvTable::read((dir / "rejected.csv").string());
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.text(0, t.column("kind")), "image");
  EXPECT_EQ(t.text(0, t.column("image")), "12");
  EXPECT_DOUBLE_EQ(t.number(0, t.column("w")), -5.25);
  EXPECT_DOUBLE_EQ(t.number(0, t.column("residual_um")), -22.73);
  EXPECT_EQ(t.text(0, t.column("residual_m")), "");
  EXPECT_EQ(t.text(1, t.column("kind")), "control");
  EXPECT_EQ(t.text(1, t.column("image")), "");
  EXPECT_EQ(t.text(1, t.column("component")), "u");
  EXPECT_DOUBLE_EQ(t.number(1, t.column("residual_m")), 0.1768);
  // The test columns, at the end.
  EXPECT_EQ(t.column("test"), 11u);
  EXPECT_EQ(t.text(0, t.column("test")), "joint");
  EXPECT_EQ(t.text(1, t.column("test")), "w");
  EXPECT_DOUBLE_EQ(t.number(0, t.column("dof")), 2.0);
  EXPECT_DOUBLE_EQ(t.number(0, t.column("statistic")), 31.5);
  EXPECT_NEAR(t.number(0, t.column("p_value")), std::exp(-31.5 / 2), 1e-9);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("p_value")), 1.2e-35);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("w_equivalent")), 12.5);
  EXPECT_EQ(t.text(0, t.column("inseparable_from")), "13");
  EXPECT_DOUBLE_EQ(t.number(0, t.column("correlation")), 0.9987);
  EXPECT_EQ(t.text(1, t.column("inseparable_from")), "");
  EXPECT_EQ(t.text(1, t.column("correlation")), "");
  hc::write_untestable_csv(dir / "untestable.csv",
                           {{hc::SnoopedKind::image_point, "12", "T0002", 'x', 0.001}});
  const hp::CsvTable u = hp::CsvTable::read((dir / "untestable.csv").string());
  ASSERT_EQ(u.rows(), 1u);
  EXPECT_DOUBLE_EQ(u.number(0, u.column("redundancy")), 0.001);
  std::filesystem::remove_all(dir);
}

// Measurement over many seeds (docs/data-snooping.md), not run by default:
//   GEOREF_SNOOP_SEEDS=N (default 10) GEOREF_SNOOP_CRITICAL=W (or GEOREF_SNOOP_ALPHA=A)
//   GEOREF_SNOOP_BATCH=F GEOREF_SNOOP_JOINT=0|1 (default 1)
//   test_calibration_data_snooping --gtest_also_run_disabled_tests --gtest_filter=*ManySeeds
TEST(DataSnooping, DISABLED_ManySeeds) {
  const char* env = std::getenv("GEOREF_SNOOP_SEEDS");
  const int n = env != nullptr ? std::atoi(env) : 10;
  hc::SnoopingOptions o;
  if (const char* b = std::getenv("GEOREF_SNOOP_BATCH")) o.batch_factor = std::atof(b);
  if (const char* c = std::getenv("GEOREF_SNOOP_CRITICAL")) o.critical_w = std::atof(c);
  if (const char* a = std::getenv("GEOREF_SNOOP_ALPHA")) {
    o.critical_w = hc::critical_w_of_alpha(std::atof(a));
  }
  if (const char* j = std::getenv("GEOREF_SNOOP_JOINT")) o.joint = std::atoi(j) != 0;
  if (const char* m = std::getenv("GEOREF_SNOOP_LOCAL_MAXIMA_AFTER")) {
    o.local_maxima_after = std::atoi(m);
  }
  if (const char* c = std::getenv("GEOREF_SNOOP_INSEPARABLE")) {
    o.inseparable_correlation = std::atof(c);
  }
  Score total;
  int iterations = 0;
  for (int seed = 1; seed <= n; ++seed) {
    const Snooped run = snoop_and_score(pavia(static_cast<std::uint64_t>(seed), 0.01), o);
    total.blunders_in_at += run.score.blunders_in_at;
    total.found += run.score.found;
    total.eliminated += run.score.eliminated;
    total.expected_found += run.score.expected_found;
    total.good += run.score.good;
    total.false_rejections += run.score.false_rejections;
    total.expected_false += run.score.expected_false;
    total.seconds += run.score.seconds;
    total.inseparable += run.score.inseparable;
    iterations += run.result.iterations;
  }
  std::printf(
      "all %d seeds, %s, critical %.3f (alpha %.2e), batch %g: found %.2f %% (expected %.2f %%), "
      "eliminated "
      "%.2f %%, false %.4f %% (expected %.4f %%), %zu inseparable, %.1f iterations and %.2f s "
      "per block\n",
      n, o.joint ? "joint" : "per component", o.critical_w, hc::alpha_of_critical_w(o.critical_w),
      o.batch_factor, percent(total.found, total.blunders_in_at),
      100.0 * total.expected_found / static_cast<double>(total.blunders_in_at),
      percent(total.eliminated, total.blunders_in_at), percent(total.false_rejections, total.good),
      100.0 * total.expected_false / static_cast<double>(total.good), total.inseparable,
      static_cast<double>(iterations) / n, total.seconds / n);
}

// Where the found rate goes below the single-blunder theory (docs/data-snooping.md), not run by
// default: each blunder alone, with the same noise (the project with every other blunder taken
// out of its observations), through one round of snooping -- is it the first rejection? -- against
// the full snooping of the block with all of them. "alone but not together" is what the other
// blunders cost the procedure; "neither" is the test's own miss with that noise.
//   GEOREF_SNOOP_SEEDS=N test_calibration_data_snooping --gtest_also_run_disabled_tests
//   --gtest_filter=*SingleBlunderRealised
TEST(DataSnooping, DISABLED_SingleBlunderRealised) {
  const char* env = std::getenv("GEOREF_SNOOP_SEEDS");
  const int n = env != nullptr ? std::atoi(env) : 5;
  // GEOREF_SNOOP_ALONE_FULL=1: each blunder alone through the whole snooping (found = among the
  // rejections); else one round (found = the first rejection).
  const bool full_alone = std::getenv("GEOREF_SNOOP_ALONE_FULL") != nullptr;
  hc::SnoopingOptions one_round;
  if (!full_alone) {
    one_round.max_iterations = 2;  // the first round's rejection, then the result
    one_round.batch_factor = std::numeric_limits<double>::infinity();
  }
  long alone_and_together = 0, alone_only = 0, together_only = 0, neither = 0;
  for (int seed = 1; seed <= n; ++seed) {
    const hp::Simulation sim = pavia(static_cast<std::uint64_t>(seed), 0.01);
    const Snooped full = snoop_and_score(sim, {});
    std::set<Key> found_together;
    for (const hc::Rejection& x : full.result.rejections) {
      if (x.kind == hc::SnoopedKind::image_point) found_together.insert({x.image, x.point});
    }
    hp::Project clean = project_from_simulation(sim);
    std::map<std::pair<std::size_t, std::size_t>, std::size_t> at_index;
    for (std::size_t k = 0; k < clean.image_points.size(); ++k) {
      at_index[{clean.image_points[k].image, clean.image_points[k].point}] = k;
    }
    for (const hp::SimBlunder& b : sim.blunders) {
      hp::ImagePoint& ip = clean.image_points[at_index.at({b.image, b.point})];
      ip.x_mm -= b.dx_um * 1e-3;
      ip.y_mm -= b.dy_um * 1e-3;
    }
    for (const hp::SimBlunder& b : sim.blunders) {
      const Key key{sim.images[b.image].id, sim.points[b.point].id};
      hp::Project alone = clean;
      hp::ImagePoint& ip = alone.image_points[at_index.at({b.image, b.point})];
      ip.x_mm += b.dx_um * 1e-3;
      ip.y_mm += b.dy_um * 1e-3;
      bool found_alone = false;
      try {
        const hc::SnoopingResult r = hc::snoop(alone, {}, {}, one_round);
        for (std::size_t i = 0; i < r.rejections.size() && (full_alone || i == 0); ++i) {
          found_alone = found_alone ||
                        (r.rejections[i].image == key.first && r.rejections[i].point == key.second);
        }
      } catch (const hc::CalibrationError&) {
        continue;  // not in the AT (a point the AT leaves out)
      }
      const bool together = found_together.count(key) != 0;
      if (found_alone && together) ++alone_and_together;
      if (found_alone && !together) {
        ++alone_only;
        std::printf("  seed %d %s/%s (%.1f, %.1f) um: found alone, not together\n", seed,
                    key.first.c_str(), key.second.c_str(), b.dx_um, b.dy_um);
      }
      if (!found_alone && together) ++together_only;
      if (!found_alone && !together) ++neither;
    }
  }
  std::printf(
      "%d seeds: found alone and together %ld, alone only %ld, together only %ld, "
      "neither %ld\n",
      n, alone_and_together, alone_only, together_only, neither);
}
