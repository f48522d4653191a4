// The bundle adjustment against synthetic blocks whose truth is known (bundle_test_block.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "bundle_test_block.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/solver.hpp"

namespace gb = georef::host::bundle;
namespace gt = georef::host::bundle::testing;
using georef::core::mgon_to_rad;

namespace {

struct Errors {
  double position_m = 0.0;
  double angle_rad = 0.0;
  double point_m = 0.0;
};

Errors max_errors(const gt::Block& b, const gb::Solution& s) {
  Errors e;
  for (std::size_t i = 0; i < b.truth_poses.size(); ++i) {
    const gb::Vector6d d = gb::pose_difference(b.truth_poses[i], s.poses[i]);
    e.position_m = std::max(e.position_m, d.head<3>().lpNorm<Eigen::Infinity>());
    e.angle_rad = std::max(e.angle_rad, d.tail<3>().lpNorm<Eigen::Infinity>());
  }
  for (std::size_t j = 0; j < b.truth_points.size(); ++j) {
    e.point_m = std::max(e.point_m, (s.points_L[j] - b.truth_points[j]).lpNorm<Eigen::Infinity>());
  }
  return e;
}

}  // namespace

// Exact observations and control: the truth is the exact minimum (cost 0), so the adjustment must
// return it to the convergence tolerance; 1e-6 m / 1e-6 rad leaves room for rounding
// (coordinates ~1e3 m carry ~1e-13 m of it) and is 100x below the 5 um noise effect (~1e-2 m).
TEST(BundleAdjustment, NoiseFreeBlockFromPerturbedStartReproducesTruth) {
  const gt::Block b = gt::make_block({});
  ASSERT_EQ(b.truth_poses.size(), 24u);
  ASSERT_GT(b.control.size(), 8u);
  const auto start = gt::perturbed(b.truth_poses, 1.0, mgon_to_rad(10.0), 7);
  const gb::Problem problem = gt::to_problem(b, start);
  std::vector<gb::IterationInfo> progress;
  gb::Options opt;
  opt.on_iteration = [&](const gb::IterationInfo& info) { progress.push_back(info); };
  const gb::Solution s = gb::solve(problem, opt);
  ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
  EXPECT_TRUE(s.diagnostics.empty());
  const Errors e = max_errors(b, s);
  EXPECT_LT(e.position_m, 1e-6);
  EXPECT_LT(e.angle_rad, 1e-6);
  EXPECT_LT(e.point_m, 1e-6);
  EXPECT_LT(s.sigma0, 1e-3);  // exact data: v^T P v at rounding level
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.size(), static_cast<std::size_t>(s.iterations));
  EXPECT_LT(s.iterations, 10);  // Gauss-Newton from 1 m / 10 mgon: quadratic convergence
  EXPECT_TRUE(progress.back().accepted);
  EXPECT_LT(progress.back().max_position_update_m, opt.position_tol_m);
  EXPECT_EQ(s.redundancy, s.n_observations - s.n_unknowns);
  EXPECT_EQ(s.cov_pose.size(), b.truth_poses.size());
  EXPECT_EQ(s.image_residuals_mm.size(), b.observations.size());
  for (const auto& v : s.image_residuals_mm) EXPECT_LT(v.norm(), 1e-6);
}

// With image noise sigma = 5 um (and control noise at its sigma), sigma0 estimates 5 um: its
// relative standard deviation is 1 / sqrt(2 r) (r ~ 1000 here: 2 %), so 5 % is 2.5 of them.
// Each EO element is within 3 of its sigmas of the truth with probability 99.73 %; >= 99 % of the
// 6 x 48 elements leaves room for 2.9 of them outside (0.8 expected).
TEST(BundleAdjustment, NoisyBlockSigma0AndEoWithinThreeSigma) {
  gt::BlockSpec spec;
  spec.strips = 6;
  spec.images_per_strip = 8;
  spec.image_noise = true;
  spec.control_noise = true;
  spec.seed = 11;
  const gt::Block b = gt::make_block(spec);
  const auto start = gt::perturbed(b.truth_poses, 1.0, mgon_to_rad(10.0), 3);
  const gb::Solution s = gb::solve(gt::to_problem(b, start));
  ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
  ASSERT_GT(s.redundancy, 500);
  EXPECT_NEAR(s.sigma0_um, 5.0, 0.25);
  EXPECT_NEAR(s.sigma0, 1.0, 0.05);
  int inside = 0, total = 0;
  for (std::size_t i = 0; i < b.truth_poses.size(); ++i) {
    const gb::Vector6d d = gb::pose_difference(b.truth_poses[i], s.poses[i]);
    for (int k = 0; k < 6; ++k) {
      const double sigma = std::sqrt(s.cov_pose[i](k, k));
      ASSERT_GT(sigma, 0.0);
      inside += std::abs(d[k]) < 3.0 * sigma ? 1 : 0;
      ++total;
    }
  }
  EXPECT_GE(inside, static_cast<int>(std::ceil(0.99 * total))) << inside << " of " << total;
  // Human figures: a 1:8000 block with 5 um images gives EO sigmas of a few cm and mgon.
  const gb::EoSigmas es = s.eo_sigmas(10);
  EXPECT_GT(es.sigma_p_c_L_m.x(), 0.005);
  EXPECT_LT(es.sigma_p_c_L_m.x(), 0.5);
  EXPECT_GT(es.sigma_kappa_mgon, 0.1);
  EXPECT_LT(es.sigma_kappa_mgon, 10.0);
}

// A camera with Brown distortion (34 um radial at the format corner, 2 um decentring): the
// adjustment models it in the collinearity equations, so exact data reproduce the truth exactly
// again -- and ignoring the distortion would not (a control test that the case is not trivial).
TEST(BundleAdjustment, DistortionIsModelled) {
  gt::BlockSpec spec;
  spec.distortion.k1 = 1.5e-8;
  spec.distortion.k2 = -2e-13;
  spec.distortion.p1 = 1e-7;
  spec.distortion.p2 = -1e-7;
  const gt::Block b = gt::make_block(spec);
  const auto start = gt::perturbed(b.truth_poses, 1.0, mgon_to_rad(10.0), 5);
  const gb::Solution s = gb::solve(gt::to_problem(b, start));
  ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
  const Errors e = max_errors(b, s);
  EXPECT_LT(e.position_m, 1e-6);
  EXPECT_LT(e.angle_rad, 1e-6);
  EXPECT_LT(e.point_m, 1e-6);

  gt::Block wrong = b;
  wrong.io.distortion = {};
  const gb::Solution w = gb::solve(gt::to_problem(wrong, start));
  ASSERT_TRUE(w.ok()) << w.message;
  EXPECT_GT(max_errors(b, w).point_m, 1e-2);
}

// Pose priors alone (no control) fix the datum: exact priors on every image reproduce the truth.
TEST(BundleAdjustment, PosePriorsGiveTheDatum) {
  gt::Block b = gt::make_block({});
  b.control.clear();
  b.control_observed.clear();
  const auto start = gt::perturbed(b.truth_poses, 1.0, mgon_to_rad(10.0), 9);
  gb::Problem problem = gt::to_problem(b, start);
  gb::Matrix6d cov = gb::Matrix6d::Zero();
  cov.diagonal() << 0.0036, 0.0036, 0.01, 2e-8, 2e-8, 3e-8;
  for (std::size_t i = 0; i < b.truth_poses.size(); ++i) {
    problem.add_pose_prior(b.image_names[i], b.truth_poses[i], cov);
  }
  const gb::Solution s = gb::solve(problem);
  ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
  const Errors e = max_errors(b, s);
  EXPECT_LT(e.position_m, 1e-6);
  EXPECT_LT(e.angle_rad, 1e-6);
  EXPECT_LT(e.point_m, 1e-6);
  ASSERT_EQ(s.pose_prior_residuals.size(), b.truth_poses.size());
  EXPECT_LT(s.pose_prior_residuals[0].norm(), 1e-6);
}

// A pose prior that disagrees with the images by a known amount: with a very loose prior the
// images win (the estimate stays at the truth, the residual is the offset); with a very tight one
// the prior wins for that image.
TEST(BundleAdjustment, PosePriorWeighting) {
  const gt::Block b = gt::make_block({});
  const auto start = gt::perturbed(b.truth_poses, 1.0, mgon_to_rad(10.0), 2);
  gb::Vector6d offset;
  offset << 0.5, -0.3, 0.2, mgon_to_rad(20.0), mgon_to_rad(-10.0), mgon_to_rad(5.0);
  const gb::Pose wrong = gb::apply_increment(b.truth_poses[7], offset);
  for (double sigma_scale : {1e3, 1e-3}) {
    gb::Problem problem = gt::to_problem(b, start);
    gb::Matrix6d cov = gb::Matrix6d::Zero();
    cov.diagonal() << 0.01, 0.01, 0.01, 1e-8, 1e-8, 1e-8;
    cov *= sigma_scale * sigma_scale;
    problem.add_pose_prior(b.image_names[7], wrong, cov);
    const gb::Solution s = gb::solve(problem);
    ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
    const gb::Vector6d d = gb::pose_difference(b.truth_poses[7], s.poses[7]);
    if (sigma_scale > 1.0) {
      EXPECT_LT(d.norm(), 1e-5);
      EXPECT_LT((s.pose_prior_residuals[0] + offset).norm(), 1e-5);
    } else {
      EXPECT_LT((d - offset).head<3>().norm(), 1e-3);
    }
  }
}

TEST(BundleAdjustment, InvalidInputIsRejectedByName) {
  const gt::Block b = gt::make_block({});
  gb::Problem problem(b.io);
  problem.add_image("a", b.truth_poses[0]);
  EXPECT_THROW(problem.add_image("a", b.truth_poses[1]), gb::InputError);
  EXPECT_THROW(problem.add_image_observation("nope", "p", 0.0, 0.0, 5.0), gb::InputError);
  EXPECT_THROW(problem.add_image_observation("a", "p", 0.0, 0.0, 0.0), gb::InputError);
  problem.add_image_observation("a", "p", 1.0, 2.0, 5.0);
  EXPECT_THROW(problem.add_image_observation("a", "p", 1.0, 2.0, 5.0), gb::InputError);
  EXPECT_THROW(problem.add_control_point("p", Eigen::Vector3d::Zero(), -1.0, 0.1), gb::InputError);
  EXPECT_THROW(problem.add_control_point("p", Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero()),
               gb::InputError);
  gb::Pose bad = b.truth_poses[0];
  bad.R_L_c(0, 0) += 0.1;
  EXPECT_THROW(problem.add_image("b", bad), gb::InputError);
  try {
    problem.add_image_observation("nope", "p", 0.0, 0.0, 5.0);
  } catch (const gb::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'nope'"), std::string::npos) << e.what();
  }
}

// Plan-and-height control on four points only (two corners and their neighbours along the
// edges), height-only control elsewhere (sigma east/north infinite), and one height control point
// seen in a single image (its initial value is where the ray meets the control height; 2 + 1
// equations determine it). Exact data: truth again.
TEST(BundleAdjustment, HeightOnlyControlAndSingleRayHeightPoint) {
  const gt::Block b = gt::make_block({});
  const auto start = gt::perturbed(b.truth_poses, 1.0, mgon_to_rad(10.0), 13);
  gb::Problem problem(b.io);
  for (std::size_t i = 0; i < b.truth_poses.size(); ++i) {
    problem.add_image(b.image_names[i], start[i]);
  }
  for (const gt::SimObservation& o : b.observations) {
    problem.add_image_observation(b.image_names[o.image], b.point_names[o.point], o.x_mm, o.y_mm,
                                  5.0);
  }
  const double inf = std::numeric_limits<double>::infinity();
  int plan = 0;
  for (std::size_t c = 0; c < b.control.size(); ++c) {
    const Eigen::Vector3d& p = b.control_observed[c];
    const bool corner = c < 4;  // (0, 0), (0, y_max), (step, 0), (step, y_max): make_block's order
    problem.add_control_point(b.point_names[b.control[c]], p, corner ? 0.02 : inf, 0.02);
    plan += corner ? 1 : 0;
  }
  ASSERT_GE(plan, 2);
  // A point seen only in image 5, 300 m from its nadir.
  const gb::Pose& pose = b.truth_poses[5];
  const Eigen::Vector3d single(
      pose.p_c_L.x() + 300.0, pose.p_c_L.y() - 200.0,
      gt::terrain_height_m(pose.p_c_L.x() + 300.0, pose.p_c_L.y() - 200.0));
  const Eigen::Vector2d xy = georef::host::project_mm(b.io, pose.R_L_c, pose.p_c_L, single);
  problem.add_image_observation(b.image_names[5], "single", xy.x(), xy.y(), 5.0);
  problem.add_control_point("single", single, inf, 0.02);
  const gb::Solution s = gb::solve(problem);
  ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
  const Errors e = max_errors(b, s);
  EXPECT_LT(e.position_m, 1e-6);
  EXPECT_LT(e.angle_rad, 1e-6);
  EXPECT_LT(e.point_m, 1e-6);
  const auto j = problem.point_index("single");
  ASSERT_TRUE(j.has_value());
  EXPECT_LT((s.points_L[*j] - single).norm(), 1e-6);
  // Its plan position rests on one ray: far weaker than its height.
  EXPECT_GT(s.cov_point_L_m2[*j](0, 0), 0.0);
}

TEST(BundleAdjustment, TerminationNames) {
  EXPECT_STREQ(gb::to_string(gb::Termination::kConverged), "converged");
  EXPECT_STREQ(gb::to_string(gb::Termination::kNotPositiveDefinite),
               "normal matrix not positive definite");
}
