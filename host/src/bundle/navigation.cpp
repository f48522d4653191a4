#include "georef/host/bundle/navigation.hpp"

#include <Eigen/LU>
#include <cmath>

#include "georef/core/units.hpp"
#include "residuals.hpp"

namespace georef::host::bundle {

Mount apply_increment(const Mount& mount, const Vector6d& delta) {
  Mount out;
  out.lever_b = mount.lever_b + delta.head<3>();
  out.R_b_c = mount.R_b_c * rotation_exp(delta.tail<3>());
  return out;
}

// The body rates' map delta = E [droll, dpitch, dheading],
//   E = [1 0 -sin p; 0 cos r sin r cos p; 0 -sin r cos r cos p].
Eigen::Matrix3d rph_rate_matrix(const core::RollPitchHeading& rph) {
  const double sr = std::sin(rph.roll_rad), cr = std::cos(rph.roll_rad);
  const double sp = std::sin(rph.pitch_rad), cp = std::cos(rph.pitch_rad);
  Eigen::Matrix3d E;
  E << 1.0, 0.0, -sp, 0.0, cr, sr * cp, 0.0, -sr, cr * cp;
  return E;
}

Eigen::Matrix3d rph_rate_jacobian(const core::RollPitchHeading& rph) {
  return rph_rate_matrix(rph).inverse();
}

NavigationError navigation_error(const NavigationFix& fix, const Pose& camera, const Mount& mount,
                                 bool jacobians) {
  NavigationError out;
  const Eigen::Matrix3d R_L_b = camera.R_L_c * mount.R_b_c.transpose();
  const Eigen::Vector3d p_imu_L = camera.p_c_L - R_L_b * mount.lever_b;
  const core::RollPitchHeading rph = core::rph_from_R_n_b(fix.R_L_n.transpose() * R_L_b);
  out.eps.head<3>() = fix.p_imu_L - p_imu_L;
  out.eps(3) = core::wrap_pi(fix.rph.roll_rad - rph.roll_rad);
  out.eps(4) = core::wrap_pi(fix.rph.pitch_rad - rph.pitch_rad);
  out.eps(5) = core::wrap_pi(fix.rph.heading_rad - rph.heading_rad);
  if (!jacobians) return out;
  // Position: p_imu = p_c - R_L_c a_c with a_c = R_b_c^T lever_b. R_L_c <- R_L_c exp(theta)
  // moves p_imu by +R_L_c [a_c]x theta; R_b_c <- R_b_c exp(phi) moves a_c by +[a_c]x phi.
  const Eigen::Vector3d a_c = mount.R_b_c.transpose() * mount.lever_b;
  const Eigen::Matrix3d RA = camera.R_L_c * detail::skew(a_c);
  out.J_pose.topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
  out.J_pose.topRightCorner<3, 3>() = -RA;
  out.J_mount.topLeftCorner<3, 3>() = R_L_b;
  out.J_mount.topRightCorner<3, 3>() = RA;
  // Attitude: R_n_b <- R_n_b exp([R_b_c theta]x) for the pose, exp(-[R_b_c phi]x) for the mount.
  const Eigen::Matrix3d JR = rph_rate_jacobian(rph) * mount.R_b_c;
  out.J_pose.bottomRightCorner<3, 3>() = -JR;
  out.J_mount.bottomRightCorner<3, 3>() = JR;
  return out;
}

Pose camera_pose_from_navigation(const NavigationFix& fix, const Mount& mount) {
  const Eigen::Matrix3d R_L_b = fix.R_L_n * core::R_n_b_from_rph(fix.rph);
  Pose pose;
  pose.R_L_c = R_L_b * mount.R_b_c;
  pose.p_c_L = fix.p_imu_L + R_L_b * mount.lever_b;
  return pose;
}

}  // namespace georef::host::bundle
