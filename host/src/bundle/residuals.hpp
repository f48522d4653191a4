// The residuals of the adjustment, one type per observation type (private to the library).
//
// Every residual is whitened (divided by its sigma / multiplied by the whitening matrix), so the
// cost is the plain sum of squares v^T P v, and every Jacobian is that of the whitened residual
// with respect to the parameter increments of the blocks it touches:
//   pose block  (6): [dp_c_L east, north, up (m), dtheta_c x, y, z (rad)],
//                    R_L_c <- R_L_c * exp([dtheta_c]x) (pose.hpp)
//   point block (3): [dp_L east, north, up (m)]
// A new observation type (navigation EO with boresight and lever arm, time-correlated navigation)
// adds one struct here with its own parameter layout and one accumulation loop in
// solver_linearize.cpp.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "georef/host/bundle/navigation.hpp"
#include "georef/host/bundle/pose.hpp"
#include "georef/host/camera_model.hpp"

namespace georef::host::bundle::detail {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

/// Image observation: e (2) = (project_mm(io, R_L_c, p_c_L, p_L) - xy_obs_mm) / sigma_mm.
/// Parameter blocks: pose of the image (6), point (3), and with self-calibration the interior
/// orientation (8: [focal, x0, y0 (mm), k1, k2, k3, p1, p2] of camera_model.hpp), J_io filled when
/// `interior` is true.
struct ImageObservationResidual {
  Eigen::Vector2d e;
  Eigen::Matrix<double, 2, 6> J_pose;
  Eigen::Matrix<double, 2, 3> J_point;
  Eigen::Matrix<double, 2, 8> J_io;

  /// Returns false when the point is not in front of the camera (v_c.z >= 0): no valid residual.
  template <bool kJacobians>
  bool evaluate(const InteriorOrientation& io, const Pose& pose, const Eigen::Vector3d& p_L,
                const Eigen::Vector2d& xy_obs_mm, double inv_sigma_mm, bool interior = false) {
    const Eigen::Vector3d v_c = pose.R_L_c.transpose() * (p_L - pose.p_c_L);
    if (!(v_c.z() < 0.0)) return false;
    const double f = io.focal_mm;
    const double iz = 1.0 / v_c.z();
    const double u = -f * v_c.x() * iz;
    const double v = -f * v_c.y() * iz;
    const Distortion& d = io.distortion;
    const Eigen::Vector2d shift = distortion_shift_mm(d, u, v);
    e = (Eigen::Vector2d(io.x0_mm + u + shift.x(), io.y0_mm + v + shift.y()) - xy_obs_mm) *
        inv_sigma_mm;
    if constexpr (kJacobians) {
      // d(u, v) / d v_c
      Eigen::Matrix<double, 2, 3> duv;
      duv << -f * iz, 0.0, f * v_c.x() * iz * iz, 0.0, -f * iz, f * v_c.y() * iz * iz;
      // d(measured) / d(u, v) = I + d(shift) / d(u, v)   (camera_model.hpp's Brown model)
      Eigen::Matrix2d D = Eigen::Matrix2d::Identity();
      if (!d.none()) {
        const double r2 = u * u + v * v;
        const double radial = r2 * (d.k1 + r2 * (d.k2 + r2 * (d.k3 + r2 * d.k4)));
        // d radial / d r2
        const double dradial = d.k1 + r2 * (2.0 * d.k2 + r2 * (3.0 * d.k3 + 4.0 * r2 * d.k4));
        D(0, 0) += radial + 2.0 * u * u * dradial + 6.0 * d.p1 * u + 2.0 * d.p2 * v;
        D(0, 1) += 2.0 * u * v * dradial + 2.0 * d.p1 * v + 2.0 * d.p2 * u;
        D(1, 0) += 2.0 * u * v * dradial + 2.0 * d.p2 * u + 2.0 * d.p1 * v;
        D(1, 1) += radial + 2.0 * v * v * dradial + 6.0 * d.p2 * v + 2.0 * d.p1 * u;
      }
      const Eigen::Matrix<double, 2, 3> J_vc = inv_sigma_mm * (D * duv);
      // v_c = R^T (p_L - p_c_L): d/dp_L = R^T, d/dp_c_L = -R^T; with R <- R exp([dtheta]x),
      // v_c <- exp(-[dtheta]x) v_c = v_c + [v_c]x dtheta, so d/dtheta = [v_c]x.
      J_point = J_vc * pose.R_L_c.transpose();
      J_pose.leftCols<3>() = -J_point;
      J_pose.rightCols<3>() = J_vc * skew(v_c);
      if (interior) {
        // u, v scale with f: d/df = D (u, v) / f; the principal point shifts the measurement;
        // the distortion terms are linear in their coefficients (camera_model.hpp).
        const double r2 = u * u + v * v;
        J_io.col(0) = inv_sigma_mm * (D * Eigen::Vector2d(u, v)) / f;
        J_io.col(1) = Eigen::Vector2d(inv_sigma_mm, 0.0);
        J_io.col(2) = Eigen::Vector2d(0.0, inv_sigma_mm);
        J_io.col(3) = inv_sigma_mm * r2 * Eigen::Vector2d(u, v);
        J_io.col(4) = J_io.col(3) * r2;
        J_io.col(5) = J_io.col(4) * r2;
        J_io.col(6) = inv_sigma_mm * Eigen::Vector2d(r2 + 2.0 * u * u, 2.0 * u * v);
        J_io.col(7) = inv_sigma_mm * Eigen::Vector2d(2.0 * u * v, r2 + 2.0 * v * v);
      }
    }
    return true;
  }
};

/// Control point: e (3) = sqrt_weight * (p_L - p_obs_L). Parameter block: point (3).
struct ControlPointResidual {
  Eigen::Vector3d e;
  Eigen::Matrix3d J_point;
  void evaluate(const Eigen::Vector3d& p_L, const Eigen::Vector3d& p_obs_L,
                const Eigen::Matrix3d& sqrt_weight) {
    e = sqrt_weight * (p_L - p_obs_L);
    J_point = sqrt_weight;
  }
};

/// The inverse of the right Jacobian of SO(3) at w: d log(R0 exp(w) exp(dw)) / d dw = Jr^-1(w).
inline Eigen::Matrix3d right_jacobian_inverse(const Eigen::Vector3d& w) {
  const double a2 = w.squaredNorm();
  const Eigen::Matrix3d K = skew(w);
  if (a2 < 1e-10) return Eigen::Matrix3d::Identity() + 0.5 * K + (1.0 / 12.0) * K * K;
  const double a = std::sqrt(a2);
  const double c = 1.0 / a2 - (1.0 + std::cos(a)) / (2.0 * a * std::sin(a));
  return Eigen::Matrix3d::Identity() + 0.5 * K + c * K * K;
}

/// Pose prior: e (6) = sqrt_weight * [p_c_L - p_obs_c_L; log(R_obs^T R_L_c)], i.e. the increment
/// from the observed to the current pose (pose_difference). Parameter block: pose (6).
struct PosePriorResidual {
  Vector6d e;
  Matrix6d J_pose;
  void evaluate(const Pose& pose, const Pose& observed, const Matrix6d& sqrt_weight) {
    const Vector6d d = pose_difference(observed, pose);
    e = sqrt_weight * d;
    Matrix6d J = Matrix6d::Identity();
    J.bottomRightCorner<3, 3>() = right_jacobian_inverse(d.tail<3>());
    J_pose = sqrt_weight * J;
  }
};

/// Navigation observation k (navigation.hpp), whitened along its Gauss-Markov chain:
///   e (6) = scale * (diag(w_k) eps'_k - rho diag(w_p) eps'_p),
///   eps' = eps - dt_sync * rate - [shift_s + drift_s * (t - t_ref_s); 0]
/// p the previous observation of the chain (without one: e = diag(w_k) eps'_k), w = 1 / sigma,
/// dt_sync the sync offset, s the image's strip-drift block (problem.hpp). Parameter blocks, up
/// to six, listed in `block` with their Jacobians: pose of image k, pose of image p, mount,
/// timing (the sync offset is its first component), strip of k, strip of p (one entry when the
/// same). The solver fills it (solver_linearize.cpp: it knows the block numbering).
struct NavigationResidual {
  Vector6d e = Vector6d::Zero();
  int blocks = 0;
  std::uint32_t block[6] = {};
  Matrix6d J[6];

  void clear() {
    e.setZero();
    blocks = 0;
  }
  void add(std::uint32_t b, const Matrix6d& J_b) {
    for (int i = 0; i < blocks; ++i) {
      if (block[i] == b) {
        J[i] += J_b;
        return;
      }
    }
    block[blocks] = b;
    J[blocks++] = J_b;
  }
};

/// Mount prior: e (6) = W [lever_b - lever_obs; log(R_obs^T R_b_c)]. Parameter block: mount (6).
struct MountPriorResidual {
  Vector6d e;
  Matrix6d J_mount;
  void evaluate(const Mount& mount, const Mount& observed, const Vector6d& inv_sigma) {
    Vector6d d;
    d.head<3>() = mount.lever_b - observed.lever_b;
    d.tail<3>() = rotation_log(observed.R_b_c.transpose() * mount.R_b_c);
    e = inv_sigma.asDiagonal() * d;
    Matrix6d J = Matrix6d::Identity();
    J.bottomRightCorner<3, 3>() = right_jacobian_inverse(d.tail<3>());
    J_mount = inv_sigma.asDiagonal() * J;
  }
};

}  // namespace georef::host::bundle::detail
