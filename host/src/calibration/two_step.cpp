#include "georef/host/calibration/two_step.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <Eigen/Dense>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/navigation.hpp"

namespace georef::host::calibration {

namespace hp = host::project;
using bundle::Matrix6d;
using bundle::Vector6d;

const char* to_string(TwoStepWeights weights) {
  return weights == TwoStepWeights::full ? "full" : "diagonal";
}

const char* to_string(TwoStepCovariance covariance) {
  return covariance == TwoStepCovariance::propagated ? "propagated" : "independent-images";
}

const std::vector<std::string>& calibration_parameter_names() {
  static const std::vector<std::string> names{"boresight_omega", "boresight_phi", "boresight_kappa",
                                              "lever_x",         "lever_y",       "lever_z"};
  return names;
}

namespace {

// What the set-up gives the solve and the covariance: per AT image the weight matrix, the
// transformation T of the AT's EO covariance into the discrepancy's, the navigation's part of
// the discrepancy's covariance and its factor F diag(sigma).
struct Weights {
  std::vector<Matrix6d> W, T_of, cov_nav, F_sigma;
  bool every_image_has_nav_sigmas = true;
  Matrix6d Ninv;  // (sum of W)^-1
};

// The navigation's part of image discrepancy d: F diag(nav_sigma), F the effect of the IMU's
// position error (east, north, up) and attitude error on d.
Matrix6d navigation_factor(const hp::Project& project, const hp::Image& im,
                           const ImageDiscrepancy& d, const Eigen::Matrix3d& R_b_L,
                           const std::array<double, 6>& nav_sigma) {
  // Position: the IMU position error (east, north, up) enters a_b as -R_b_n P dp_imu, P the
  // ENU-to-NED permutation. (The attitude error's effect on a_b, |dtheta| |p_c - p_imu| ~
  // 1e-4 * 0.3 m, is neglected.)
  const Eigen::Matrix3d R_L_n = project.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad);
  Eigen::Matrix3d P_ned_enu;
  P_ned_enu << 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0;
  // Attitude: R_n_b(rph + e) = R_n_b exp([E e]x), E the body-frame rate matrix of the
  // aerospace sequence; in R_b_c_i = R_b_n(nav) R_n_c this is R_b_c exp(-[R_c_b E e]x).
  const Eigen::Matrix3d E = bundle::rph_rate_matrix(im.rph);
  Matrix6d F = Matrix6d::Zero();
  F.topLeftCorner<3, 3>() = -(R_b_L * R_L_n) * P_ned_enu;
  F.bottomRightCorner<3, 3>() = -d.R_b_c.transpose() * E;
  for (int c = 0; c < 6; ++c) F.col(c) *= nav_sigma[static_cast<std::size_t>(c)];
  return F;
}

// The weight matrix of a discrepancy: its inverse variances (diagonal) or the inverse of its
// covariance (full).
Matrix6d weight_of(const ImageDiscrepancy& d, const hp::Image& im, TwoStepWeights weights) {
  Matrix6d W;
  if (weights == TwoStepWeights::diagonal) {
    W = Matrix6d::Zero();
    for (int k = 0; k < 6; ++k) {
      if (!(d.cov(k, k) > 0.0)) {
        throw CalibrationError("two-step: image '" + im.id + "' has a zero EO variance");
      }
      W(k, k) = 1.0 / d.cov(k, k);
    }
  } else {
    Eigen::LDLT<Matrix6d> ldlt(d.cov);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
      throw CalibrationError("two-step: image '" + im.id +
                             "' has an EO covariance that is not positive definite");
    }
    W = ldlt.solve(Matrix6d::Identity());
    W = 0.5 * (W + W.transpose()).eval();
  }
  return W;
}

// Set-up: every image's discrepancy (the AT's camera EO against the navigation) with its
// covariance (the AT's, and with navigation_covariance the navigation's) and weight.
Weights set_up(const hp::Project& project, const AtResult& at, const TwoStepOptions& options,
               TwoStepResult& r) {
  const bundle::Solution& s = at.solution;
  const std::size_t n = s.poses.size();
  r.images.resize(n);
  Weights w;
  w.W.resize(n);
  w.T_of.resize(n);
  w.cov_nav.assign(n, Matrix6d::Zero());
  w.F_sigma.assign(n, Matrix6d::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t pi = at.at.project_image[i];
    const hp::Image& im = project.images[pi];
    const Eigen::Matrix3d R_L_b =
        project.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad) * core::R_n_b_from_rph(im.rph);
    const Eigen::Matrix3d R_b_L = R_L_b.transpose();
    ImageDiscrepancy& d = r.images[i];
    d.image = pi;
    d.time_s = im.time_s;
    d.strip = im.strip;
    d.R_b_c = R_b_L * s.poses[i].R_L_c;
    d.lever_b_m = R_b_L * (s.poses[i].p_c_L - project.imu_L(pi));
    Matrix6d T = Matrix6d::Zero();
    T.topLeftCorner<3, 3>() = R_b_L;
    T.bottomRightCorner<3, 3>().setIdentity();
    d.cov = T * s.cov_pose[i] * T.transpose();
    w.T_of[i] = T;
    // The navigation's sigmas: the model's (row sigmas where it takes them), else nav.csv's.
    std::optional<std::array<double, 6>> nav_sigma;  // east, north, up (m); roll, pitch, heading
    if (options.navigation_model) {
      nav_sigma = navigation_sigma(im, *options.navigation_model);
    } else if (im.sigmas) {
      nav_sigma = navigation_sigma(im, NavigationErrorModel{});  // the row's, row_sigmas on
    }
    w.every_image_has_nav_sigmas = w.every_image_has_nav_sigmas && nav_sigma.has_value();
    if (options.navigation_covariance && nav_sigma) {
      const Matrix6d F = navigation_factor(project, im, d, R_b_L, *nav_sigma);
      w.F_sigma[i] = F;
      w.cov_nav[i] = F * F.transpose();
      d.cov += w.cov_nav[i];
    }
    d.cov = 0.5 * (d.cov + d.cov.transpose()).eval();
    w.W[i] = weight_of(d, im, options.weights);
  }
  Matrix6d N = Matrix6d::Zero();
  for (const Matrix6d& wi : w.W) N += wi;
  const Eigen::LDLT<Matrix6d> Nf(N);
  w.Ninv = Nf.solve(Matrix6d::Identity());
  return w;
}

// Solve: the weighted mean of the discrepancies, the rotation on the group (start: the first
// image's boresight); then every image's residual.
void solve_mean(const Weights& w, const TwoStepOptions& options, TwoStepResult& r) {
  const std::size_t n = r.images.size();
  Eigen::Matrix3d R_ref = r.images[0].R_b_c;
  Eigen::Vector3d lever = Eigen::Vector3d::Zero();
  for (r.iterations = 1; r.iterations <= options.max_iterations; ++r.iterations) {
    Vector6d b = Vector6d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      Vector6d di;
      di.head<3>() = r.images[i].lever_b_m;
      di.tail<3>() = bundle::rotation_log(R_ref.transpose() * r.images[i].R_b_c);
      b += w.W[i] * di;
    }
    const Vector6d x = w.Ninv * b;
    lever = x.head<3>();
    R_ref = R_ref * bundle::rotation_exp(x.tail<3>());
    if (x.tail<3>().norm() < options.tolerance_rad) {
      r.converged = true;
      break;
    }
  }
  r.iterations = std::min(r.iterations, options.max_iterations);
  r.R_b_c = R_ref;
  r.lever_b_m = lever;
  for (ImageDiscrepancy& d : r.images) {
    d.residual.head<3>() = d.lever_b_m - lever;
    d.residual.tail<3>() = bundle::rotation_log(R_ref.transpose() * d.R_b_c);
  }
}

// Variance factors and the covariance of the estimate with independent images.
void independent_covariance(const Weights& w, const TwoStepOptions& options, TwoStepResult& r) {
  const std::size_t n = r.images.size();
  const double dof = static_cast<double>(n - 1);
  if (options.weights == TwoStepWeights::diagonal) {
    for (int k = 0; k < 6; ++k) {
      double sum = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        sum += w.W[i](k, k) * r.images[i].residual[k] * r.images[i].residual[k];
      }
      r.variance_factor[k] = sum / dof;
    }
    const Vector6d sk = r.variance_factor.cwiseSqrt();
    r.cov.setZero();
    for (std::size_t i = 0; i < n; ++i) {
      const Matrix6d A = w.Ninv * w.W[i];
      const Matrix6d C = sk.asDiagonal() * r.images[i].cov * sk.asDiagonal();
      r.cov += A * C * A.transpose();
    }
  } else {
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      sum += r.images[i].residual.dot(w.W[i] * r.images[i].residual);
    }
    r.variance_factor.setConstant(sum / (6.0 * dof));
    r.cov = r.variance_factor[0] * w.Ninv;
  }
}

// Covariance: the variance factors, then the propagated covariance where the AT kept its factor
// and the navigation's sigmas are known, and the cross-image terms of correlated navigation.
void covariance(const AtResult& at, const Weights& w, const TwoStepOptions& options,
                TwoStepResult& r) {
  const bundle::Solution& s = at.solution;
  const std::size_t n = r.images.size();
  independent_covariance(w, options, r);
  // Propagated: x = sum_i A_i d_i, A_i = N^-1 W_i, with the AT's joint covariance (cross-image
  // terms included, from the kept factor) and the navigation's a priori sigmas.
  r.covariance = TwoStepCovariance::independent_images;
  if (options.propagate_covariance && s.pose_functional_covariance &&
      options.navigation_covariance && w.every_image_has_nav_sigmas) {
    Eigen::MatrixXd G(static_cast<Eigen::Index>(6 * n), 6);
    Matrix6d cov = Matrix6d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Matrix6d A = w.Ninv * w.W[i];
      G.middleRows<6>(static_cast<Eigen::Index>(6 * i)) = (A * w.T_of[i]).transpose();
      cov += A * w.cov_nav[i] * A.transpose();
    }
    r.cov = cov + (*s.pose_functional_covariance)(G);
    r.covariance = TwoStepCovariance::propagated;
  }
  // Navigation errors correlated in time: the cross-image terms of the navigation's part,
  // sum_(i != j) B_i R_ij B_j^T with B_i = A_i F_i diag(sigma_i) and R_ij the product of the
  // links' rho (per component) between i and j. Along a chain in time order,
  // H_k = B_k + H_(k-1) diag(rho_k) sums B_j R_jk over j <= k, and the cross terms are
  // sum_k (B_k H_k^T + H_k B_k^T - 2 B_k B_k^T).
  if (options.navigation_model && options.navigation_model->correlated() &&
      options.navigation_covariance && w.every_image_has_nav_sigmas) {
    std::vector<double> times(n);
    for (std::size_t i = 0; i < n; ++i) times[i] = r.images[i].time_s;
    const std::vector<ChainLink> links = navigation_chains(times, *options.navigation_model);
    Matrix6d H = Matrix6d::Zero(), cross = Matrix6d::Zero();
    for (const ChainLink& link : links) {
      const Matrix6d B = w.Ninv * w.W[link.item] * w.F_sigma[link.item];
      if (link.previous == ChainLink::npos) {
        H = B;
      } else {
        H = B + H * rho_of_link(link).asDiagonal();
      }
      cross += B * H.transpose() + H * B.transpose() - 2.0 * B * B.transpose();
    }
    // (In the independent-images fallback the variance factors scale the per-image part only:
    // the cross terms are the a priori model's.)
    r.cov += cross;
  }
  r.cov = 0.5 * (r.cov + r.cov.transpose()).eval();
}

// Results: to docs/project-folder.md's order and omega/phi/kappa: [opk; lever] = P [lever;
// dtheta], with the sigmas and correlations.
void results(TwoStepResult& r) {
  const Eigen::Matrix3d J = bundle::opk_jacobian(r.R_b_c);
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();
  P.topRightCorner<3, 3>() = J;
  P.bottomLeftCorner<3, 3>().setIdentity();
  const Eigen::Matrix<double, 6, 6> C = P * r.cov * P.transpose();
  const core::OmegaPhiKappa opk = core::opk_from_R(r.R_b_c);
  const Eigen::Vector3d& lever = r.lever_b_m;
  r.value = {opk.omega_rad, opk.phi_rad, opk.kappa_rad, lever.x(), lever.y(), lever.z()};
  for (int k = 0; k < 6; ++k) r.sigma[static_cast<std::size_t>(k)] = std::sqrt(C(k, k));
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      const double den = std::sqrt(C(a, a) * C(b, b));
      r.correlation(a, b) = a == b ? 1.0 : (den > 0.0 ? C(a, b) / den : 0.0);
    }
  }
}

}  // namespace

TwoStepResult two_step(const hp::Project& project, const AtResult& at,
                       const TwoStepOptions& options) {
  const bundle::Solution& s = at.solution;
  const std::size_t n = s.poses.size();
  if (n < 2) throw CalibrationError("two-step: the AT has fewer than 2 images");
  if (s.cov_pose.size() != n) throw CalibrationError("two-step: the AT has no EO covariances");

  TwoStepResult r;
  r.weights = options.weights;
  r.navigation_covariance = options.navigation_covariance;
  const Weights w = set_up(project, at, options, r);
  solve_mean(w, options, r);
  covariance(at, w, options, r);
  results(r);
  return r;
}

hp::Calibration to_calibration(const hp::Project& project, const AtResult& at,
                               const TwoStepResult& r, const core::OmegaPhiKappa& near) {
  hp::Calibration c;
  const auto wrap = [](double deg, double near_rad) {
    const double n = core::rad_to_deg(near_rad);
    return deg - 360.0 * std::round((deg - n) / 360.0);
  };
  c.method = r.weights == TwoStepWeights::full ? "two-step-full" : "two-step";
  c.boresight_opk_deg = {wrap(core::rad_to_deg(r.value[0]), near.omega_rad),
                         core::rad_to_deg(r.value[1]),
                         wrap(core::rad_to_deg(r.value[2]), near.kappa_rad)};
  c.boresight_sigma_mgon = std::array<double, 3>{
      core::rad_to_mgon(r.sigma[0]), core::rad_to_mgon(r.sigma[1]), core::rad_to_mgon(r.sigma[2])};
  c.lever_arm_m = {r.value[3], r.value[4], r.value[5]};
  c.lever_arm_sigma_m = std::array<double, 3>{r.sigma[3], r.sigma[4], r.sigma[5]};
  c.sigma0_um = at.solution.sigma0_um;
  // The two-step weights by the AT's covariance and, with navigation_covariance, nav.csv's own
  // sigma columns: no fixed sigmas, white (docs/project-folder.md, calibration.json).
  hp::NavigationModelRecord navigation;
  navigation.row_sigmas = r.navigation_covariance;
  c.navigation_model = navigation;
  c.correlation_names = calibration_parameter_names();
  c.correlation.resize(36);
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b)
      c.correlation[static_cast<std::size_t>(6 * a + b)] = r.correlation(a, b);
  }
  std::set<int> strips;
  for (const std::size_t i : at.at.project_image) {
    c.images.push_back(project.images[i].id);
    if (project.images[i].strip > 0) strips.insert(project.images[i].strip);
  }
  c.strips.assign(strips.begin(), strips.end());
  for (const hp::GroundPoint& g : project.ground_points) {
    if (g.role == hp::Role::control && at.at.problem.point_index(g.id).has_value()) {
      c.control_points.push_back(g.id);
    }
  }
  c.iterations = at.solution.iterations;
  c.converged = at.solution.termination == bundle::Termination::kConverged;
  c.origin_lat_lon_deg = std::array<double, 2>{project.origin.lat_deg, project.origin.lon_deg};
  c.project = project.folder.string();
  return c;
}

}  // namespace georef::host::calibration
