// An independent reference for two-step-corr (tests only): the seed's Gauss-Helmert model
// (section 2.5, eq. 6)
//   B v + A dx + w = 0,   minimise v^T Q^-1 v,
// written out densely, with the FULL covariance Q of all 12 n observations, and none of the
// bundle library's code (no Problem, no solver, no navigation_error, no whitening).
//
// Observations, 12 per image (the vector l, corrected l + v):
//  - the AT's EO: [p_c_L (m), attitude], its correction [v_p; v_theta] with
//    p_c = p_c_L(AT) + v_p and R_L_c = R_L_c(AT) exp([v_theta]x) (v_theta right-multiplied, in c:
//    the order and convention of the AT's 6x6 cov_pose, which is Q's block for the image);
//  - the navigation: [p_imu_L east, north, up (m); roll, pitch, heading (rad)], corrections added
//    to each; component c of images i and j has covariance sigma_ic sigma_jc exp(-|t_i - t_j| / T)
//    inside one recording (chain: consecutive images at most max_gap_s apart), 0 across
//    components and across chains (T = 0: 0 between different images). R_L_n is held at the
//    observed position (as in the library: 10 cm move it by 1.6e-8 rad).
// AT and navigation errors are uncorrelated with each other.
//
// Unknowns: the mount, lever_b (m, b) and R_b_c, increment [dlever_b; dphi] with
// R_b_c <- R_b_c exp([dphi]x).
//
// Conditions, 6 per image (seed eq. 5): with R_L_b = R_L_n R_n_b(roll, pitch, heading),
//   position:  p_c - p_imu_L - R_L_b lever_b = 0
//   attitude:  dR = R_L_c^T R_L_b R_b_c, elements r12, r23, r13 (0-based (0,1), (1,2), (0,2)) = 0.
// The seed takes r12, r23, r13 of R_c^L itself (R_L_c(AT) vs R_L_b R_b_c). That is degenerate at
// kappa near +-90 deg, where r12 = -cos(phi) sin(kappa) is stationary in kappa, so the condition
// loses kappa; we take the same three elements of the relative rotation dR instead, which is near
// the identity, where r12, r23, r13 are -w_z, -w_x, w_y of dR = exp([w]x): locally the same
// constraint set (dR = I), regular for every attitude.
//
// Solution: iterate, re-linearising at the corrected observations l + v_k and the current mount
// x_k (B = df/dl, A = df/dx there; w = f(l + v_k, x_k) - B v_k):
//   M = (B Q B^T)^-1,  dx = -(A^T M A)^-1 A^T M w,  v = -Q B^T M (A dx + w),  x <- x + dx,
// until the updates of x and v vanish. Cov(x) = sigma0^2 (A^T M A)^-1 at the solution, sigma0^2 =
// v^T Q^-1 v / (6 n - 6). Jacobians: the linear parts exactly, the rotational parts by central
// differences (step 1e-5 rad: truncation and rounding both ~1e-11 relative).
//
// Q is held densely (its navigation part is the full 6n x 6n matrix); B, block diagonal per image,
// is kept as 6x6 blocks so that B Q B^T costs O(n^2) block products. Meant for <= ~60 images.
//
// With GhOptions::actual_correlation_time_s it also gives what the estimator's covariance really
// is when the navigation errors have another correlation time than the model assumes
// (K B Q_actual B^T K^T, the "sandwich"): how wrong the sigmas of a model that ignores the
// correlation are.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <vector>

#include "georef/core/rotation.hpp"

namespace georef::host::calibration::testing {

struct GhImage {
  // The AT's EO and its 6x6 covariance ([dp_c_L E, N, U (m); dtheta_c (rad)], right increment).
  Eigen::Vector3d p_c_L = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_L_c = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 6, 6> cov_pose = Eigen::Matrix<double, 6, 6>::Identity();
  // The navigation.
  Eigen::Vector3d p_imu_L = Eigen::Vector3d::Zero();  ///< m
  core::RollPitchHeading rph;                         ///< rad
  Eigen::Matrix3d R_L_n = Eigen::Matrix3d::Identity();
  std::array<double, 6> sigma{};  ///< east, north, up (m); roll, pitch, heading (rad)
  double time_s = 0.0;
};

struct GhOptions {
  double correlation_time_s = 0.0;  ///< T (s), >= 0
  double max_gap_s = std::numeric_limits<double>::infinity();
  int max_iterations = 50;
  double tolerance = 1e-12;  ///< on the largest update of x and of v (m and rad)
  /// When set: also the actual covariance of this estimator when the navigation errors really
  /// have this correlation time (s) and the a priori sigmas are right (GhResult::actual_cov).
  std::optional<double> actual_correlation_time_s;
};

struct GhResult {
  Eigen::Vector3d lever_b = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_b_c = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();       ///< sigma0^2 scaled
  Eigen::Matrix<double, 6, 6> cofactor = Eigen::Matrix<double, 6, 6>::Zero();  ///< (A^T M A)^-1
  double sigma0 = 0.0;
  long redundancy = 0;
  int iterations = 0;
  bool converged = false;
  /// The estimator's covariance under GhOptions::actual_correlation_time_s (a priori, sigma0 = 1):
  /// equal to `cofactor` when the model's T is the actual one.
  Eigen::Matrix<double, 6, 6> actual_cov = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::VectorXd v;  ///< corrections, [AT of image 0..n-1 (6 each); nav of image 0..n-1]
};

namespace gh_detail {

inline Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// The 6 conditions of one image at corrections vat (AT, 6) and vnav (nav, 6) and a mount.
inline Eigen::Matrix<double, 6, 1> condition(const GhImage& im,
                                             const Eigen::Matrix<double, 6, 1>& vat,
                                             const Eigen::Matrix<double, 6, 1>& vnav,
                                             const Eigen::Vector3d& lever_b,
                                             const Eigen::Matrix3d& R_b_c) {
  const Eigen::Vector3d p_c = im.p_c_L + vat.head<3>();
  const Eigen::Matrix3d R_L_c = im.R_L_c * exp_so3(vat.tail<3>());
  const Eigen::Vector3d p_imu = im.p_imu_L + vnav.head<3>();
  const core::RollPitchHeading rph{im.rph.roll_rad + vnav[3], im.rph.pitch_rad + vnav[4],
                                   im.rph.heading_rad + vnav[5]};
  const Eigen::Matrix3d R_L_b = im.R_L_n * core::R_n_b_from_rph(rph);
  const Eigen::Matrix3d dR = R_L_c.transpose() * R_L_b * R_b_c;
  Eigen::Matrix<double, 6, 1> f;
  f.head<3>() = p_c - p_imu - R_L_b * lever_b;
  f[3] = dR(0, 1);
  f[4] = dR(1, 2);
  f[5] = dR(0, 2);
  return f;
}

}  // namespace gh_detail

// The navigation part of Q (6n x 6n, image-major, component-minor): sigma_ic sigma_jc
// exp(-|t_i - t_j| / T) inside a chain, 0 across chains and components (T = 0: diagonal).
inline Eigen::MatrixXd gh_navigation_covariance(const std::vector<GhImage>& images, double T,
                                                double max_gap_s) {
  const int n = static_cast<int>(images.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return images[a].time_s < images[b].time_s; });
  std::vector<int> chain(n, 0);
  for (int k = 1; k < n; ++k) {
    const double dt = images[order[k]].time_s - images[order[k - 1]].time_s;
    chain[order[k]] = chain[order[k - 1]] + (dt > max_gap_s ? 1 : 0);
  }
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(6 * n, 6 * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (chain[i] != chain[j]) continue;
      const double dt = std::abs(images[i].time_s - images[j].time_s);
      const double rho = i == j ? 1.0 : (T > 0.0 ? std::exp(-dt / T) : 0.0);
      if (rho == 0.0) continue;
      for (int c = 0; c < 6; ++c) {
        Q(6 * i + c, 6 * j + c) = images[i].sigma[static_cast<std::size_t>(c)] *
                                  images[j].sigma[static_cast<std::size_t>(c)] * rho;
      }
    }
  }
  return Q;
}

inline GhResult dense_gauss_helmert(const std::vector<GhImage>& images,
                                    const Eigen::Vector3d& lever0_b, const Eigen::Matrix3d& R0_b_c,
                                    const GhOptions& options) {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Eigen::MatrixXd;
  using Eigen::VectorXd;
  const int n = static_cast<int>(images.size());
  const int nc = 6 * n;

  // Q = blockdiag(Q_at, Q_nav): the AT's 6x6 blocks, and the navigation's full covariance.
  const MatrixXd Q_nav =
      gh_navigation_covariance(images, options.correlation_time_s, options.max_gap_s);

  GhResult r;
  r.lever_b = lever0_b;
  r.R_b_c = R0_b_c;
  r.v = VectorXd::Zero(12 * n);
  r.redundancy = nc - 6;
  constexpr double h = 1e-5;

  // B = [B_at, B_nav] is block diagonal in each part (image i's conditions involve only image i's
  // observations): kept as 6x6 blocks so that B Q B^T costs O(n^2) blocks, not O((12 n)^3).
  std::vector<Mat6> B_at(n), B_nav(n);
  MatrixXd A(nc, 6);
  VectorXd F(nc);
  const auto linearise = [&]() {
    A.setZero();
    for (int i = 0; i < n; ++i) {
      const GhImage& im = images[i];
      const Vec6 vat = r.v.segment<6>(6 * i);
      const Vec6 vnav = r.v.segment<6>(6 * n + 6 * i);
      F.segment<6>(6 * i) = gh_detail::condition(im, vat, vnav, r.lever_b, r.R_b_c);
      // Linear parts, exact: f_pos = p_c - p_imu - R_L_b lever.
      B_at[i].setZero();
      B_nav[i].setZero();
      B_at[i].topLeftCorner<3, 3>().setIdentity();
      B_nav[i].topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
      const core::RollPitchHeading rph{im.rph.roll_rad + vnav[3], im.rph.pitch_rad + vnav[4],
                                       im.rph.heading_rad + vnav[5]};
      A.block<3, 3>(6 * i, 0) = -(im.R_L_n * core::R_n_b_from_rph(rph));
      // Rotational parts by central differences: the AT attitude, the nav angles, the boresight.
      for (int k = 3; k < 6; ++k) {
        Vec6 e = Vec6::Zero();
        e[k] = h;
        B_at[i].col(k) = (gh_detail::condition(im, vat + e, vnav, r.lever_b, r.R_b_c) -
                          gh_detail::condition(im, vat - e, vnav, r.lever_b, r.R_b_c)) /
                         (2.0 * h);
        B_nav[i].col(k) = (gh_detail::condition(im, vat, vnav + e, r.lever_b, r.R_b_c) -
                           gh_detail::condition(im, vat, vnav - e, r.lever_b, r.R_b_c)) /
                          (2.0 * h);
        A.block<6, 1>(6 * i, k) =
            (gh_detail::condition(im, vat, vnav, r.lever_b,
                                  r.R_b_c * gh_detail::exp_so3(e.tail<3>())) -
             gh_detail::condition(im, vat, vnav, r.lever_b,
                                  r.R_b_c * gh_detail::exp_so3(-e.tail<3>()))) /
            (2.0 * h);
      }
    }
  };
  // B Q B^T for a navigation covariance Qn (the AT part is block diagonal).
  const auto BQBt = [&](const MatrixXd& Qn) {
    MatrixXd S = MatrixXd::Zero(nc, nc);
    for (int i = 0; i < n; ++i) {
      S.block<6, 6>(6 * i, 6 * i) += B_at[i] * images[i].cov_pose * B_at[i].transpose();
      for (int j = 0; j < n; ++j) {
        const Mat6 q = Qn.block<6, 6>(6 * i, 6 * j);
        if (q.isZero(0.0)) continue;
        S.block<6, 6>(6 * i, 6 * j) += B_nav[i] * q * B_nav[j].transpose();
      }
    }
    return S;
  };
  // v = -Q B^T lambda.
  const auto corrections = [&](const VectorXd& lambda) {
    VectorXd v(12 * n), bl(nc);
    for (int i = 0; i < n; ++i) {
      v.segment<6>(6 * i) =
          -(images[i].cov_pose * (B_at[i].transpose() * lambda.segment<6>(6 * i)));
      bl.segment<6>(6 * i) = B_nav[i].transpose() * lambda.segment<6>(6 * i);
    }
    v.tail(nc) = -(Q_nav * bl);
    return v;
  };
  const auto misclosure = [&]() {
    VectorXd w = F;  // w = f(l + v_k, x_k) - B v_k
    for (int i = 0; i < n; ++i) {
      w.segment<6>(6 * i) -=
          B_at[i] * r.v.segment<6>(6 * i) + B_nav[i] * r.v.segment<6>(6 * n + 6 * i);
    }
    return w;
  };

  for (r.iterations = 1; r.iterations <= options.max_iterations; ++r.iterations) {
    linearise();
    const VectorXd w = misclosure();
    const Eigen::LLT<MatrixXd> Mf(BQBt(Q_nav));
    const MatrixXd MA = Mf.solve(A);
    const Mat6 N = A.transpose() * MA;
    const Vec6 dx = -N.ldlt().solve(MA.transpose() * w);
    const VectorXd v_new = corrections(Mf.solve(A * dx + w));
    const double dv = (v_new - r.v).cwiseAbs().maxCoeff();
    r.v = v_new;
    r.lever_b += dx.head<3>();
    r.R_b_c = r.R_b_c * gh_detail::exp_so3(dx.tail<3>());
    if (dx.cwiseAbs().maxCoeff() < options.tolerance && dv < options.tolerance) {
      r.converged = true;
      break;
    }
  }
  r.iterations = std::min(r.iterations, options.max_iterations);

  // Covariance at the solution.
  linearise();
  const Eigen::LLT<MatrixXd> Mf(BQBt(Q_nav));
  const MatrixXd MA = Mf.solve(A);
  const Mat6 N = A.transpose() * MA;
  r.cofactor = N.ldlt().solve(Mat6::Identity());
  r.cofactor = 0.5 * (r.cofactor + r.cofactor.transpose()).eval();
  double vPv = r.v.tail(nc).dot(Eigen::LLT<MatrixXd>(Q_nav).solve(r.v.tail(nc)));
  for (int i = 0; i < n; ++i) {
    const Vec6 va = r.v.segment<6>(6 * i);
    vPv += va.dot(images[i].cov_pose.llt().solve(va));
  }
  const double s2 = r.redundancy > 0 ? vPv / static_cast<double>(r.redundancy) : 1.0;
  r.sigma0 = std::sqrt(s2);
  r.cov = s2 * r.cofactor;

  // The estimator dx = -K w, K = N^-1 A^T M, is linear in the observation errors (w = B e to
  // first order): with errors of covariance Q_actual its covariance is K B Q_actual B^T K^T.
  if (options.actual_correlation_time_s) {
    const MatrixXd K = r.cofactor * MA.transpose();
    const MatrixXd Q_act =
        gh_navigation_covariance(images, *options.actual_correlation_time_s, options.max_gap_s);
    r.actual_cov = K * BQBt(Q_act) * K.transpose();
    r.actual_cov = 0.5 * (r.actual_cov + r.actual_cov.transpose()).eval();
  }
  return r;
}

}  // namespace georef::host::calibration::testing
