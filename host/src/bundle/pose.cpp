#include "georef/host/bundle/pose.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"

namespace georef::host::bundle {

namespace {
Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}
}  // namespace

Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& w_rad) {
  const double angle2 = w_rad.squaredNorm();
  const Eigen::Matrix3d K = skew(w_rad);
  if (angle2 < 1e-16) {
    // Taylor to second order: the error (angle^3 / 6) is below rounding.
    return Eigen::Matrix3d::Identity() + K + 0.5 * K * K;
  }
  const double angle = std::sqrt(angle2);
  return Eigen::Matrix3d::Identity() + (std::sin(angle) / angle) * K +
         ((1.0 - std::cos(angle)) / angle2) * K * K;
}

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  // Eigen's AngleAxis takes the quaternion route, robust near 0 and near pi.
  const Eigen::AngleAxisd aa(Eigen::Quaterniond(R).normalized());
  return aa.angle() * aa.axis();
}

Pose apply_increment(const Pose& pose, const Vector6d& delta) {
  Pose out;
  out.p_c_L = pose.p_c_L + delta.head<3>();
  out.R_L_c = pose.R_L_c * rotation_exp(delta.tail<3>());
  return out;
}

Vector6d pose_difference(const Pose& from, const Pose& to) {
  Vector6d d;
  d.head<3>() = to.p_c_L - from.p_c_L;
  d.tail<3>() = rotation_log(from.R_L_c.transpose() * to.R_L_c);
  return d;
}

Eigen::Matrix3d opk_jacobian(const Eigen::Matrix3d& R_L_c) {
  constexpr double kStep = 1e-6;  // rad: truncation ~1e-13, rounding ~1e-10 relative
  Eigen::Matrix3d J;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    w[k] = kStep;
    const core::OmegaPhiKappa plus = core::opk_from_R(R_L_c * rotation_exp(w));
    const core::OmegaPhiKappa minus = core::opk_from_R(R_L_c * rotation_exp(-w));
    // wrap_pi: omega and kappa may cross +-pi between the two evaluations.
    J(0, k) = core::wrap_pi(plus.omega_rad - minus.omega_rad) / (2.0 * kStep);
    J(1, k) = core::wrap_pi(plus.phi_rad - minus.phi_rad) / (2.0 * kStep);
    J(2, k) = core::wrap_pi(plus.kappa_rad - minus.kappa_rad) / (2.0 * kStep);
  }
  return J;
}

EoSigmas eo_sigmas(const Eigen::Matrix3d& R_L_c, const Matrix6d& cov_pose) {
  EoSigmas s;
  s.sigma_p_c_L_m = cov_pose.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt();
  const Eigen::Matrix3d J = opk_jacobian(R_L_c);
  s.cov_opk_rad2 = J * cov_pose.bottomRightCorner<3, 3>() * J.transpose();
  s.sigma_omega_mgon = core::rad_to_mgon(std::sqrt(std::max(0.0, s.cov_opk_rad2(0, 0))));
  s.sigma_phi_mgon = core::rad_to_mgon(std::sqrt(std::max(0.0, s.cov_opk_rad2(1, 1))));
  s.sigma_kappa_mgon = core::rad_to_mgon(std::sqrt(std::max(0.0, s.cov_opk_rad2(2, 2))));
  return s;
}

}  // namespace georef::host::bundle
