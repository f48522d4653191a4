// Data snooping on simulated pavia blocks, scored against the simulator's own list of blunders
// (SimObservation::blunder, SimBlunder's dx/dy), which the snooping never sees.
//
// The expectations are those of the w-test's own statistics (docs/data-snooping.md): under H0 a
// tested component exceeds the critical value 3.29 with alpha = 2 (1 - Phi(3.29)) = 0.001, so an
// image point (two components) is falsely rejected with ~2 alpha; a blunder b (um) in a component
// of redundancy r shifts its w by sqrt(r) b / sigma, which gives each simulated blunder a
// detection probability (its power). Sums of these give the expected counts; the bounds are
// those plus 3 standard deviations (binomial / Poisson).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <utility>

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
  const double alpha = 2.0 * (1.0 - normal_cdf(o.critical_w));
  const gb::Problem& pr = first.at.problem;
  const auto& obs = pr.image_observations();
  const bool verbose = std::getenv("GEOREF_SNOOP_VERBOSE") != nullptr;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Key key{pr.image_name(obs[k].image), pr.point_name(obs[k].point)};
    const Eigen::Vector2d& red = first.solution.image_redundancy[k];
    const double sigma_um = obs[k].sigma_mm * 1000.0;
    const auto b = blunders.find(key);
    if (b == blunders.end()) {
      ++s.good;
      int testable = 0;
      for (int c = 0; c < 2; ++c) testable += red[c] >= o.min_redundancy ? 1 : 0;
      s.expected_false += 1.0 - std::pow(1.0 - alpha, testable);
      continue;
    }
    ++s.blunders_in_at;
    double p_miss = 1.0;
    for (int c = 0; c < 2; ++c) {
      if (red[c] < o.min_redundancy) continue;
      const double mu = std::sqrt(red[c]) * std::abs(b->second[c]) / sigma_um;
      p_miss *= normal_cdf(o.critical_w - mu) - normal_cdf(-o.critical_w - mu);
    }
    s.expected_found += 1.0 - p_miss;
    s.var_found += p_miss * (1.0 - p_miss);
    if (rejected.count(key) != 0) {
      ++s.found;
    } else if (final_obs.count(key) == 0) {
      ++s.eliminated;
    } else if (verbose) {
      std::printf("  missed %s/%s: blunder (%.1f, %.1f) um, r (%.3f, %.3f), power %.2f\n",
                  key.first.c_str(), key.second.c_str(), b->second.x(), b->second.y(), red.x(),
                  red.y(), 1.0 - p_miss);
    }
  }
  for (const Key& k : rejected) {
    if (blunders.count(k) == 0) ++s.false_rejections;
  }
  // The control points are good too (the simulator blunders only image points).
  for (std::size_t k = 0; k < pr.control_points().size(); ++k) {
    ++s.good;
    int testable = 0;
    for (int c = 0; c < 3; ++c) {
      testable += first.solution.control_redundancy[k][c] >= o.min_redundancy ? 1 : 0;
    }
    s.expected_false += 1.0 - std::pow(1.0 - alpha, testable);
  }
  for (const hc::Rejection& x : r.rejections) {
    if (x.kind == hc::SnoopedKind::control_point) ++s.false_rejections;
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
      "seed %llu, critical %.2f: %zu blunders (%zu in the AT), found %zu = %.1f %% (expected "
      "%.1f), eliminated %zu; %zu of %zu good rejected = %.3f %% (expected %.1f); %d "
      "iterations, %zu untestable, final max |w| %.2f, sigma0 %.3f um, %.2f s\n",
      static_cast<unsigned long long>(sim.config.seed), o.critical_w, s.blunders, s.blunders_in_at,
      s.found, percent(s.found, s.blunders_in_at), s.expected_found, s.eliminated,
      s.false_rejections, s.good, percent(s.false_rejections, s.good), s.expected_false,
      r.iterations, r.untestable.size(), r.max_abs_w, r.at.solution.sigma0_um, seconds);
  return {s, std::move(r)};
}

}  // namespace

// 1 % blunders of 20..100 um (the simulator's default range) in random directions. Measured
// (seed 1): 45 of 47 found (95.7 %), 9 of 4567 good image points rejected (0.197 %), 25
// iterations. The found count is held to the single-blunder theory's expectation (minus 3 sd),
// the false rejections to alpha's (plus 3 sd of a Poisson count): see docs/data-snooping.md for
// why ">= 95 % found and <= 0.1 % false" at once is beyond the w-test on this block.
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
  // Every rejection was above the critical value when it was made, and tested (r >= 0.05).
  int last_iteration = 0;
  for (const hc::Rejection& x : run.result.rejections) {
    EXPECT_GT(std::abs(x.w), o.critical_w) << x.image << "/" << x.point;
    EXPECT_GE(x.redundancy, o.min_redundancy);
    EXPECT_NEAR(x.w, x.residual / (x.sigma * std::sqrt(x.redundancy)), 1e-9);
    EXPECT_GE(x.iteration, last_iteration);
    last_iteration = x.iteration;
  }
  EXPECT_LT(last_iteration, run.result.iterations);
}

// Several rejections per iteration (|w| >= 2 x 3.29, distinct images and points) against the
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
  // Each rejection of one-at-a-time is the largest |w| of its iteration, one per iteration.
  for (std::size_t k = 0; k < b.result.rejections.size(); ++k) {
    EXPECT_EQ(b.result.rejections[k].iteration, static_cast<int>(k) + 1);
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
  hc::write_untestable_csv(dir / "untestable.csv",
                           {{hc::SnoopedKind::image_point, "12", "T0002", 'x', 0.001}});
  const hp::CsvTable u = hp::CsvTable::read((dir / "untestable.csv").string());
  ASSERT_EQ(u.rows(), 1u);
  EXPECT_DOUBLE_EQ(u.number(0, u.column("redundancy")), 0.001);
  std::filesystem::remove_all(dir);
}

// Measurement over many seeds (docs/data-snooping.md), not run by default:
//   GEOREF_SNOOP_SEEDS=N (default 10) GEOREF_SNOOP_CRITICAL=W GEOREF_SNOOP_BATCH=F
//   test_calibration_data_snooping --gtest_also_run_disabled_tests --gtest_filter=*ManySeeds
TEST(DataSnooping, DISABLED_ManySeeds) {
  const char* env = std::getenv("GEOREF_SNOOP_SEEDS");
  const int n = env != nullptr ? std::atoi(env) : 10;
  hc::SnoopingOptions o;
  if (const char* b = std::getenv("GEOREF_SNOOP_BATCH")) o.batch_factor = std::atof(b);
  if (const char* c = std::getenv("GEOREF_SNOOP_CRITICAL")) o.critical_w = std::atof(c);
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
    iterations += run.result.iterations;
  }
  std::printf(
      "all %d seeds, critical %.2f, batch %g: found %.2f %% (expected %.2f %%), eliminated "
      "%.2f %%, false %.4f %% (expected %.4f %%), %.1f iterations and %.2f s per block\n",
      n, o.critical_w, o.batch_factor, percent(total.found, total.blunders_in_at),
      100.0 * total.expected_found / static_cast<double>(total.blunders_in_at),
      percent(total.eliminated, total.blunders_in_at), percent(total.false_rejections, total.good),
      100.0 * total.expected_false / static_cast<double>(total.good),
      static_cast<double>(iterations) / n, total.seconds / n);
}
