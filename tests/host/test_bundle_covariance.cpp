// Covariances of the adjustment: against a dense inverse of the full normal matrix built from
// numerical derivatives, against the spread of a Monte Carlo, and the omega/phi/kappa propagation.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "bundle_test_block.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/solver.hpp"
#include "reduced_system.hpp"

namespace gb = georef::host::bundle;
namespace gt = georef::host::bundle::testing;
using georef::core::mgon_to_rad;

namespace {

// Whitened residuals of the whole problem at the poses/points moved by x (6 per image, then 3
// per point), written independently of the library's residual code: camera_model.hpp's
// project_mm and pose.hpp's increment only.
struct Prior {
  int image;
  gb::Pose observed;
  gb::Vector6d sigma;
};

Eigen::VectorXd residuals(const gt::Block& b, const std::vector<Prior>& priors,
                          const std::vector<gb::Pose>& poses,
                          const std::vector<Eigen::Vector3d>& points, const Eigen::VectorXd& x,
                          const georef::host::InteriorOrientation* interior = nullptr) {
  const georef::host::InteriorOrientation& io = interior != nullptr ? *interior : b.io;
  const std::size_t n = poses.size();
  Eigen::VectorXd r(static_cast<Eigen::Index>(2 * b.observations.size() + 3 * b.control.size() +
                                              6 * priors.size()));
  Eigen::Index k = 0;
  const double inv_sigma = 1.0 / (b.spec.image_sigma_um * 1e-3);
  for (const gt::SimObservation& o : b.observations) {
    const gb::Pose p = gb::apply_increment(poses[o.image], x.segment<6>(6 * o.image));
    const Eigen::Vector3d q = points[o.point] + x.segment<3>(6 * n + 3 * o.point);
    const Eigen::Vector2d xy = georef::host::project_mm(io, p.R_L_c, p.p_c_L, q);
    r.segment<2>(k) = (xy - Eigen::Vector2d(o.x_mm, o.y_mm)) * inv_sigma;
    k += 2;
  }
  for (std::size_t c = 0; c < b.control.size(); ++c) {
    const int j = b.control[c];
    const Eigen::Vector3d q = points[j] + x.segment<3>(6 * n + 3 * j);
    r.segment<3>(k) = (q - b.control_observed[c]) / b.spec.control_sigma_m;
    k += 3;
  }
  for (const Prior& p : priors) {
    const gb::Pose pose = gb::apply_increment(poses[p.image], x.segment<6>(6 * p.image));
    r.segment<6>(k) = gb::pose_difference(p.observed, pose).cwiseQuotient(p.sigma);
    k += 6;
  }
  return r;
}

// Solution::image_cross_redundancy against the dense Q_vv P (whitened, I - J Q J^T): one block
// per pair of rays of a point, each equal to the dense off-diagonal block of the two.
void expect_cross_redundancy(const gb::Solution& s, const gb::Problem& problem,
                             const Eigen::MatrixXd& redundancy_matrix, double tolerance) {
  const auto& obs = problem.image_observations();
  std::vector<std::size_t> rays(problem.point_count(), 0);
  for (const gb::ImageObservation& o : obs) ++rays[o.point];
  std::size_t pairs = 0;
  for (std::size_t k : rays) pairs += k * (k - 1) / 2;
  ASSERT_EQ(s.image_cross_redundancy.size(), pairs);
  double largest = 0.0;
  for (const gb::Solution::CrossRedundancy& c : s.image_cross_redundancy) {
    ASSERT_LT(c.a, c.b);
    ASSERT_EQ(obs[c.a].point, obs[c.b].point);
    const Eigen::Matrix2d expected = redundancy_matrix.block<2, 2>(
        2 * static_cast<Eigen::Index>(c.a), 2 * static_cast<Eigen::Index>(c.b));
    EXPECT_LT((c.R_ab - expected).norm(), tolerance) << "observations " << c.a << ", " << c.b;
    largest = std::max(largest, expected.cwiseAbs().maxCoeff());
  }
  // The blocks are not all trivially small: rays of one point are correlated through it.
  EXPECT_GT(largest, 0.1);
}

}  // namespace

// The library eliminates the points, factorises the reduced camera system and inverts it
// selectively; here the full (6N + 3M) normal matrix is formed densely from central differences
// and inverted. Two pose priors 0.3 m / 50 mgon off the truth at 0.1 m / 5 mgon pull on their
// images, so their residuals are not small and the rotation part of their Jacobian is exercised.
// Agreement to 1e-5 relative: the differences are accurate to ~1e-8 relative (step 1e-4 m / 1e-7
// rad, second-order error), the normal matrix's condition number is ~1e3.
TEST(BundleCovariance, MatchesDenseInverseOfFullNormalMatrix) {
  gt::BlockSpec spec;
  spec.strips = 2;
  spec.images_per_strip = 4;
  spec.point_spacing_m = 450.0;
  spec.image_noise = true;
  spec.seed = 4;
  const gt::Block b = gt::make_block(spec);
  gb::Problem problem = gt::to_problem(b, b.truth_poses);
  std::vector<Prior> priors;
  for (int i : {0, 5}) {
    gb::Vector6d offset;
    offset << 0.3, -0.2, 0.3, mgon_to_rad(50.0), mgon_to_rad(-40.0), mgon_to_rad(30.0);
    gb::Vector6d sigma;
    sigma << 0.1, 0.1, 0.1, mgon_to_rad(5.0), mgon_to_rad(5.0), mgon_to_rad(5.0);
    priors.push_back({i, gb::apply_increment(b.truth_poses[i], offset), sigma});
    problem.add_pose_prior(b.image_names[i], priors.back().observed,
                           sigma.cwiseAbs2().asDiagonal().toDenseMatrix());
  }
  gb::Options options;
  options.keep_factor = true;
  options.compute_cross_redundancy = true;
  const gb::Solution s = gb::solve(problem, options);
  ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
  ASSERT_TRUE(s.pose_functional_covariance);
  const std::size_t n = b.truth_poses.size(), m = b.truth_points.size();
  const auto u = static_cast<Eigen::Index>(6 * n + 3 * m);
  ASSERT_LT(u, 700);
  const Eigen::VectorXd r0 = residuals(b, priors, s.poses, s.points_L, Eigen::VectorXd::Zero(u));
  // The independent residuals reproduce the library's cost at its solution.
  EXPECT_NEAR(r0.squaredNorm(), s.cost, 1e-9 * s.cost);
  Eigen::MatrixXd J(r0.size(), u);
  for (Eigen::Index c = 0; c < u; ++c) {
    const bool angle = c < static_cast<Eigen::Index>(6 * n) && c % 6 >= 3;
    const double h = angle ? 1e-7 : 1e-4;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(u);
    x[c] = h;
    const Eigen::VectorXd plus = residuals(b, priors, s.poses, s.points_L, x);
    x[c] = -h;
    J.col(c) = (plus - residuals(b, priors, s.poses, s.points_L, x)) / (2.0 * h);
  }
  // The solution is a minimum of the independent cost: its gradient vanishes (relative to the
  // gradient of a single observation, |J col| ~ 1e4 .. 1e8).
  const Eigen::VectorXd gradient = J.transpose() * r0;
  for (Eigen::Index c = 0; c < u; ++c) {
    EXPECT_LT(std::abs(gradient[c]), 1e-3 * J.col(c).norm()) << "unknown " << c;
  }
  const Eigen::MatrixXd N = J.transpose() * J;
  const Eigen::MatrixXd Q = N.ldlt().solve(Eigen::MatrixXd::Identity(u, u));
  const double s2 = s.sigma0 * s.sigma0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::MatrixXd expected = s2 * Q.block<6, 6>(6 * i, 6 * i);
    EXPECT_LT((s.cov_pose[i] - expected).norm(), 1e-5 * expected.norm()) << "image " << i;
  }
  for (std::size_t j = 0; j < m; ++j) {
    const Eigen::MatrixXd expected = s2 * Q.block<3, 3>(6 * n + 3 * j, 6 * n + 3 * j);
    EXPECT_LT((s.cov_point_L_m2[j] - expected).norm(), 1e-5 * expected.norm()) << "point " << j;
  }
  // Linear functionals of several images' poses (the cross-image covariances included): three
  // random combinations of every pose increment.
  {
    std::mt19937 rng(7);
    std::normal_distribution<double> g01(0.0, 1.0);
    Eigen::MatrixXd G(static_cast<Eigen::Index>(6 * n), 3);
    for (Eigen::Index r = 0; r < G.rows(); ++r) {
      for (Eigen::Index c = 0; c < G.cols(); ++c) G(r, c) = g01(rng);
    }
    const Eigen::MatrixXd expected = s2 * G.transpose() * Q.topLeftCorner(G.rows(), G.rows()) * G;
    const Eigen::MatrixXd got = (*s.pose_functional_covariance)(G);
    EXPECT_LT((got - expected).norm(), 1e-5 * expected.norm());
    EXPECT_THROW((void)(*s.pose_functional_covariance)(G.topRows(6)), std::invalid_argument);
  }
  // Redundancy numbers: diag(I - J Q J^T), in the order of the residuals (images, control,
  // priors); they sum to the redundancy (trace of the projector).
  const Eigen::MatrixXd redundancy_matrix =
      Eigen::MatrixXd::Identity(J.rows(), J.rows()) - J * Q * J.transpose();
  for (std::size_t a = 0; a < s.image_redundancy_matrix.size(); ++a) {
    const auto r2 = static_cast<Eigen::Index>(2 * a);
    EXPECT_LT((s.image_redundancy_matrix[a] - redundancy_matrix.block<2, 2>(r2, r2)).norm(), 1e-6)
        << "image observation " << a;
  }
  expect_cross_redundancy(s, problem, redundancy_matrix, 1e-6);
  const Eigen::VectorXd red = redundancy_matrix.diagonal();
  EXPECT_NEAR(red.sum(), static_cast<double>(s.redundancy),
              1e-6 * static_cast<double>(s.redundancy));
  double total = 0.0;
  Eigen::Index row = 0;
  for (const Eigen::Vector2d& r : s.image_redundancy) {
    EXPECT_NEAR(r.x(), red[row], 1e-6);
    EXPECT_NEAR(r.y(), red[row + 1], 1e-6);
    EXPECT_GE(r.minCoeff(), -1e-9);
    EXPECT_LE(r.maxCoeff(), 1.0 + 1e-9);
    total += r.sum();
    row += 2;
  }
  for (const Eigen::Vector3d& r : s.control_redundancy) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r[k], red[row + k], 1e-6);
    total += r.sum();
    row += 3;
  }
  for (const gb::Vector6d& r : s.pose_prior_redundancy) {
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(r[k], red[row + k], 1e-6);
    total += r.sum();
    row += 6;
  }
  EXPECT_NEAR(total, static_cast<double>(s.redundancy), 1e-6 * static_cast<double>(s.redundancy));
}

// Self-calibration (focal, x0, y0, k1 unknown; the rest held): the point covariances, the EO
// covariances, the interior's covariance and the 2x2 redundancy blocks against the dense inverse of
// the full normal matrix with the four interior unknowns appended (central differences as above;
// steps 1e-4 mm for focal and principal point, 1e-11 mm^-2 for k1, whose image displacement at
// the format's corner is ~1e-7 mm). The terrain's relief and two pose priors separate the focal
// length from the flying height. Agreement to 1e-4 relative (the focal / height correlation
// raises the condition number).
TEST(BundleCovariance, SelfCalibrationMatchesDenseInverse) {
  gt::BlockSpec spec;
  spec.strips = 2;
  spec.images_per_strip = 4;
  spec.point_spacing_m = 450.0;
  spec.image_noise = true;
  spec.seed = 5;
  const gt::Block b = gt::make_block(spec);
  gb::Problem problem = gt::to_problem(b, b.truth_poses);
  problem.add_interior_unknowns({true, true, true, true, false, false, false, false});
  std::vector<Prior> priors;
  for (int i : {0, 6}) {
    gb::Vector6d sigma;
    sigma << 0.05, 0.05, 0.05, mgon_to_rad(5.0), mgon_to_rad(5.0), mgon_to_rad(5.0);
    priors.push_back({i, b.truth_poses[i], sigma});
    problem.add_pose_prior(b.image_names[i], b.truth_poses[i],
                           sigma.cwiseAbs2().asDiagonal().toDenseMatrix());
  }
  gb::Options options;
  options.compute_cross_redundancy = true;
  const gb::Solution s = gb::solve(problem, options);
  ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
  ASSERT_TRUE(s.interior.has_value());
  const std::size_t n = b.truth_poses.size(), m = b.truth_points.size();
  const auto u0 = static_cast<Eigen::Index>(6 * n + 3 * m);
  const Eigen::Index u = u0 + 4;
  const auto at = [&](const Eigen::VectorXd& x) {
    georef::host::InteriorOrientation io = *s.interior;
    io.focal_mm += x[u0];
    io.x0_mm += x[u0 + 1];
    io.y0_mm += x[u0 + 2];
    io.distortion.k1 += x[u0 + 3];
    return residuals(b, priors, s.poses, s.points_L, x.head(u0), &io);
  };
  const Eigen::VectorXd r0 = at(Eigen::VectorXd::Zero(u));
  EXPECT_NEAR(r0.squaredNorm(), s.cost, 1e-9 * s.cost);
  Eigen::MatrixXd J(r0.size(), u);
  for (Eigen::Index c = 0; c < u; ++c) {
    double h = 1e-4;
    if (c < static_cast<Eigen::Index>(6 * n) && c % 6 >= 3) h = 1e-7;
    if (c == u0 + 3) h = 1e-11;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(u);
    x[c] = h;
    const Eigen::VectorXd plus = at(x);
    x[c] = -h;
    J.col(c) = (plus - at(x)) / (2.0 * h);
  }
  const Eigen::MatrixXd Q = (J.transpose() * J).ldlt().solve(Eigen::MatrixXd::Identity(u, u));
  const double s2 = s.sigma0 * s.sigma0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::MatrixXd expected = s2 * Q.block<6, 6>(6 * i, 6 * i);
    EXPECT_LT((s.cov_pose[i] - expected).norm(), 1e-4 * expected.norm()) << "image " << i;
  }
  ASSERT_EQ(s.cov_point_L_m2.size(), m);
  for (std::size_t j = 0; j < m; ++j) {
    const Eigen::MatrixXd expected = s2 * Q.block<3, 3>(6 * n + 3 * j, 6 * n + 3 * j);
    EXPECT_LT((s.cov_point_L_m2[j] - expected).norm(), 1e-4 * expected.norm()) << "point " << j;
  }
  const Eigen::MatrixXd expected_io = s2 * Q.bottomRightCorner<4, 4>();
  EXPECT_LT((s.cov_interior.topLeftCorner<4, 4>() - expected_io).norm(), 1e-4 * expected_io.norm());
  const Eigen::MatrixXd redundancy_matrix =
      Eigen::MatrixXd::Identity(J.rows(), J.rows()) - J * Q * J.transpose();
  ASSERT_EQ(s.image_redundancy_matrix.size(), b.observations.size());
  double total = 0.0;
  for (std::size_t a = 0; a < s.image_redundancy_matrix.size(); ++a) {
    const auto r2 = static_cast<Eigen::Index>(2 * a);
    EXPECT_LT((s.image_redundancy_matrix[a] - redundancy_matrix.block<2, 2>(r2, r2)).norm(), 1e-5)
        << "image observation " << a;
    total += s.image_redundancy[a].sum();
  }
  expect_cross_redundancy(s, problem, redundancy_matrix, 1e-5);
  for (const Eigen::Vector3d& r : s.control_redundancy) total += r.sum();
  for (const gb::Vector6d& r : s.pose_prior_redundancy) total += r.sum();
  EXPECT_NEAR(total, static_cast<double>(s.redundancy), 1e-5 * static_cast<double>(s.redundancy));
}

// The reported EO sigmas against the spread of 20 adjustments of the same block with fresh image
// and control noise. For each of the 6 EO elements the ratio (RMS error over runs and images /
// RMS reported sigma) must lie in 0.7 .. 1.4. The errors of neighbouring images are strongly
// correlated (one noise realisation deforms the whole block), so pooling over images does not
// tighten the ratio much beyond one chi distribution with 20 degrees of freedom (relative
// standard deviation 1/sqrt(40) = 16 %): 0.7 .. 1.4 is about -2 .. +2.5 of those. The exact check
// of the covariance algebra is the dense comparison above; this one checks the stochastic model.
TEST(BundleCovariance, EoSigmasAgreeWithMonteCarloSpread) {
  constexpr int kRuns = 20;
  gt::BlockSpec spec;
  spec.strips = 3;
  spec.images_per_strip = 5;
  spec.point_spacing_m = 300.0;
  spec.image_noise = true;
  spec.control_noise = true;
  const gt::Block truth = gt::make_block(spec);
  const std::size_t n = truth.truth_poses.size();
  Eigen::MatrixXd sum_sq = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 6);
  Eigen::MatrixXd sigma = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 6);
  for (int run = 0; run < kRuns; ++run) {
    spec.noise_seed = 100 + static_cast<unsigned>(run);  // same geometry, fresh noise
    const gt::Block noisy = gt::make_block(spec);
    ASSERT_EQ(noisy.observations.size(), truth.observations.size());
    const gb::Solution s = gb::solve(gt::to_problem(noisy, truth.truth_poses));
    ASSERT_EQ(s.termination, gb::Termination::kConverged) << s.message;
    for (std::size_t i = 0; i < n; ++i) {
      const gb::Vector6d d = gb::pose_difference(truth.truth_poses[i], s.poses[i]);
      for (int k = 0; k < 6; ++k) {
        sum_sq(static_cast<Eigen::Index>(i), k) += d[k] * d[k];
        sigma(static_cast<Eigen::Index>(i), k) += std::sqrt(s.cov_pose[i](k, k)) / kRuns;
      }
    }
  }
  for (int k = 0; k < 6; ++k) {
    double err2 = 0.0, sig2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      err2 += sum_sq(ii, k) / kRuns;
      sig2 += sigma(ii, k) * sigma(ii, k);
    }
    const double ratio = std::sqrt(err2 / sig2);
    EXPECT_GT(ratio, 0.7) << "element " << k;
    EXPECT_LT(ratio, 1.4) << "element " << k;
  }
}

// At R_L_c = I a small right-multiplied rotation (tx, ty, tz) is Rx(tx) Ry(ty) Rz(tz) to first
// order: d(omega, phi, kappa) / d(theta) = I. At kappa = 180 deg (a westward strip) the camera's
// x and y axes point west and south: d(omega, phi) = -(tx, ty), kappa = tz.
TEST(BundleCovariance, OpkJacobianOfTheRotationVector) {
  EXPECT_LT((gb::opk_jacobian(Eigen::Matrix3d::Identity()) - Eigen::Matrix3d::Identity()).norm(),
            1e-8);
  const Eigen::Matrix3d J = gb::opk_jacobian(georef::core::rot_z(georef::core::kPi));
  EXPECT_LT((J - Eigen::Vector3d(-1.0, -1.0, 1.0).asDiagonal().toDenseMatrix()).norm(), 1e-8);
  gb::Matrix6d cov = gb::Matrix6d::Zero();
  cov.diagonal() << 0.01, 0.04, 0.09, std::pow(mgon_to_rad(2.0), 2), std::pow(mgon_to_rad(3.0), 2),
      std::pow(mgon_to_rad(4.0), 2);
  const gb::EoSigmas e = gb::eo_sigmas(Eigen::Matrix3d::Identity(), cov);
  EXPECT_NEAR(e.sigma_p_c_L_m.y(), 0.2, 1e-12);
  EXPECT_NEAR(e.sigma_omega_mgon, 2.0, 1e-6);
  EXPECT_NEAR(e.sigma_phi_mgon, 3.0, 1e-6);
  EXPECT_NEAR(e.sigma_kappa_mgon, 4.0, 1e-6);
}

// The selected inversion overwrites the factor; a kept factor (keep_factor) is factorised again
// at its first solve. The covariances are the same to the bit either way, and the kept factor's
// solves agree with the selected inverse.
TEST(BundleCovariance, KeptFactorAfterTheSelectedInversionSolvesAgain) {
  gt::BlockSpec spec;
  spec.strips = 4;
  spec.images_per_strip = 9;
  spec.point_spacing_m = 300.0;
  spec.image_noise = true;
  spec.seed = 11;
  const gt::Block b = gt::make_block(spec);
  const gb::Problem problem = gt::to_problem(b, b.truth_poses);
  gb::Options in_place;
  in_place.keep_factor = false;
  gb::Options kept = in_place;
  kept.keep_factor = true;
  const gb::Solution a = gb::solve(problem, in_place);
  const gb::Solution c = gb::solve(problem, kept);
  ASSERT_EQ(a.termination, gb::Termination::kConverged) << a.message;
  ASSERT_EQ(c.termination, gb::Termination::kConverged) << c.message;
  EXPECT_FALSE(a.pose_functional_covariance);
  ASSERT_TRUE(c.pose_functional_covariance);
  ASSERT_EQ(a.cov_pose.size(), c.cov_pose.size());
  for (std::size_t i = 0; i < a.cov_pose.size(); ++i) {
    EXPECT_EQ(a.cov_pose[i], c.cov_pose[i]) << "image " << i;
  }
  ASSERT_EQ(a.cov_point_L_m2.size(), c.cov_point_L_m2.size());
  for (std::size_t j = 0; j < a.cov_point_L_m2.size(); ++j) {
    EXPECT_EQ(a.cov_point_L_m2[j], c.cov_point_L_m2[j]) << "point " << j;
  }
  // The kept factor: image 0's pose block through solves equals the selected inverse's.
  const std::vector<gb::Matrix6d> q = c.pose_functional_covariance->blocks({{0, 0}});
  ASSERT_EQ(q.size(), 1u);
  EXPECT_LT((q[0] - c.cov_pose[0]).norm(), 1e-9 * c.cov_pose[0].norm());
}

// Two workers (factorisation and selected inversion over disjoint subtrees) against one: the
// same estimates and covariances to rounding. The threshold is lowered so that this small block
// takes the two-worker path, and raised so that it does not.
TEST(BundleCovariance, TwoWorkersAgreeWithOne) {
  namespace gd = georef::host::bundle::detail;
  gt::BlockSpec spec;
  spec.strips = 5;
  spec.images_per_strip = 10;
  spec.point_spacing_m = 300.0;
  spec.image_noise = true;
  spec.seed = 12;
  const gt::Block b = gt::make_block(spec);
  const gb::Problem problem = gt::to_problem(b, b.truth_poses);
  gd::ReducedCameraSystem::set_min_parallel_work(0.0);
  const gb::Solution two = gb::solve(problem, {});
  gd::ReducedCameraSystem::set_min_parallel_work(1e300);
  const gb::Solution one = gb::solve(problem, {});
  gd::ReducedCameraSystem::set_min_parallel_work(gd::ReducedCameraSystem::kDefaultMinParallelWork);
  ASSERT_EQ(two.termination, gb::Termination::kConverged) << two.message;
  ASSERT_EQ(one.termination, gb::Termination::kConverged) << one.message;
  EXPECT_EQ(two.iterations, one.iterations);
  for (std::size_t i = 0; i < one.poses.size(); ++i) {
    EXPECT_LT((two.poses[i].p_c_L - one.poses[i].p_c_L).norm(), 1e-9) << "image " << i;
    EXPECT_LT((two.poses[i].R_L_c - one.poses[i].R_L_c).norm(), 1e-12) << "image " << i;
    EXPECT_LT((two.cov_pose[i] - one.cov_pose[i]).norm(), 1e-10 * one.cov_pose[i].norm())
        << "image " << i;
  }
  for (std::size_t j = 0; j < one.points_L.size(); ++j) {
    EXPECT_LT((two.points_L[j] - one.points_L[j]).norm(), 1e-9) << "point " << j;
    EXPECT_LT((two.cov_point_L_m2[j] - one.cov_point_L_m2[j]).norm(),
              1e-10 * one.cov_point_L_m2[j].norm())
        << "point " << j;
  }
}
