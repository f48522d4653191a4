// The two-step method with time-correlated navigation errors (seed section 2.5, eqs. 4-6) on
// whole blocks (docs/calibration.md).
//
// Observed per image: the AT's EO (6, with its 6x6 covariance from the AT) and the navigation
// (6: IMU position and roll/pitch/heading, errors correlated in time as navigation_errors.hpp
// says). The seed's Gauss-Helmert model (conditions p_c = p_imu + R_L_b a_b and R_L_c(AT) =
// R_L_b R_b_c) is solved in its equivalent Gauss-Markov form: the true camera pose of every
// image is an unknown, the AT EO is its pose prior, the navigation its navigation observation
// with the mount (bundle/navigation.hpp), whitened along time (tridiagonal precision). The normal
// matrix is block tridiagonal with the mount as a dense border, so the sparse Cholesky costs
// linear time in the number of images. The dense Gauss-Helmert solution of the same model
// (tests/host) agrees with it to 1e-9.
#pragma once

#include <cstddef>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/mount_estimate.hpp"
#include "georef/host/calibration/navigation_errors.hpp"

namespace georef::host::calibration {

struct TwoStepCorrOptions {
  /// The navigation errors; T defaults to 600 s here (the correlation the method is about).
  NavigationErrorModel navigation = [] {
    NavigationErrorModel m;
    m.correlation_time_s = 600.0;
    return m;
  }();
  bundle::Options solver;  ///< compute_point_covariance is ignored (there are no points)
};

struct TwoStepCorrResult {
  MountEstimate estimate;                              ///< method "two-step-corr"
  std::vector<bundle::Pose> poses;                     ///< adjusted camera poses, AT (bundle) order
  std::vector<bundle::Vector6d> navigation_residuals;  ///< eps at the solution, AT order
  std::size_t chains = 0;                              ///< continuous recordings found
};

/// Runs the method on a solved AT of `project` (the project run_at was given), starting from
/// `start` (the two-step estimate). CalibrationError when the AT has no covariances, fewer than 2
/// images, or the adjustment fails (its one-line message).
TwoStepCorrResult two_step_corr(const project::Project& project, const AtResult& at,
                                const core::CameraMount& start,
                                const TwoStepCorrOptions& options = {});

}  // namespace georef::host::calibration
