// The camera mount as a parameter block of the adjustment, and the navigation (GNSS/INS)
// observation of an image as a function of its camera pose and the mount (seed eq. 3, inverted):
//   R_L_b = R_L_c R_b_c^T,   R_n_b = R_L_n^T R_L_b,   p_imu_L = p_c_L - R_L_b lever_b.
//
// Mount increment (the 6 parameters of the mount block, and the order of its covariance):
//   [dlever_b x, y, z (m, body frame),  dphi x, y, z (rad)],  R_b_c <- R_b_c exp([dphi]x)
// (right-multiplied: dphi is a small rotation in the camera frame, like the pose's dtheta_c).
//
// Navigation error (what the navigation reports minus what the pose and mount imply), in order:
//   eps = [p_imu east, north, up (m, in L); roll, pitch, heading (rad)]
// the heading difference wrapped into (-pi, pi].
#pragma once

#include <Eigen/Core>

#include "georef/core/rotation.hpp"
#include "georef/host/bundle/pose.hpp"

namespace georef::host::bundle {

struct Mount {
  Eigen::Vector3d lever_b = Eigen::Vector3d::Zero();    ///< IMU point -> projection centre, m, b
  Eigen::Matrix3d R_b_c = Eigen::Matrix3d::Identity();  ///< boresight, camera -> body
};

/// The mount with an increment (layout above) applied.
Mount apply_increment(const Mount& mount, const Vector6d& delta);

/// One image's navigation as observed: the IMU position in L and the INS attitude, with R_L_n at
/// the observed position (held fixed in the adjustment: a 10 cm change of position turns it by
/// 1.6e-8 rad).
struct NavigationFix {
  Eigen::Vector3d p_imu_L = Eigen::Vector3d::Zero();  ///< m
  core::RollPitchHeading rph;                         ///< rad
  Eigen::Matrix3d R_L_n = Eigen::Matrix3d::Identity();
};

/// eps of `fix` for a camera pose and mount, with Jacobians with respect to the pose increment
/// (pose.hpp) and the mount increment (above).
struct NavigationError {
  Vector6d eps = Vector6d::Zero();
  Matrix6d J_pose = Matrix6d::Zero();
  Matrix6d J_mount = Matrix6d::Zero();
};
NavigationError navigation_error(const NavigationFix& fix, const Pose& camera, const Mount& mount,
                                 bool jacobians = true);

/// E = d(delta) / d(roll, pitch, heading): R_n_b(rph + e) = R_n_b exp([E e]x), delta in the
/// body frame (the aerospace sequence's body-rate matrix).
Eigen::Matrix3d rph_rate_matrix(const core::RollPitchHeading& rph);
/// Its inverse, d(roll, pitch, heading) / d(delta) for R_n_b <- R_n_b exp([delta]x); also the map
/// from body rates (rad/s) to roll/pitch/heading rates. Singular at |pitch| = 90 deg.
Eigen::Matrix3d rph_rate_jacobian(const core::RollPitchHeading& rph);

/// The camera pose that the navigation and a mount give (eps = 0): core's chain in L.
Pose camera_pose_from_navigation(const NavigationFix& fix, const Mount& mount);

}  // namespace georef::host::bundle
