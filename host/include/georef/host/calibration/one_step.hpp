// The one-step calibration (seed section 2.4) and its time-correlated variant one-step-corr
// (docs/calibration.md).
//
// The bundle adjustment of the AT (at.hpp: image points, control as pseudo-observations, tie
// points as unknowns) plus the mount as unknown and every image's navigation as a navigation
// observation (bundle/navigation.hpp) with the sigmas of navigation_errors.hpp. Equivalent to
// the seed's parameterisation (the navigation positions and angles as unknowns with
// pseudo-observations): each image's camera pose and its navigation state are one-to-one for a
// given mount. With correlation_time_s > 0 (one-step-corr) the navigation observations are
// whitened along time, which couples consecutive images in the reduced camera system (one more
// off-diagonal block each).
//
// Starts from `start` (normally the two-step estimate: from zero the lever arm can "jump to
// metres"), the initial poses from the navigation through `start`.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/mount_estimate.hpp"
#include "georef/host/calibration/navigation_errors.hpp"

namespace georef::host::calibration {

/// Strip-wise GNSS position errors (the `strip` column of nav.csv).
enum class StripDrift { none, shift, shift_and_drift };

struct OneStepOptions {
  NavigationErrorModel navigation;  ///< correlation_time_s > 0 makes it one-step-corr
  AtOptions at;                     ///< nominal_mount is replaced by `start`
  bundle::Options solver;
  /// Estimate the synchronisation offset (s; nav.csv needs vn_mps, ve_mps, vd_mps and the body
  /// rates). Nearly inseparable from the lever arm's x when every strip is flown at the same
  /// speed: give a lever-arm prior (see the correlation it reports).
  bool sync_offset = false;
  /// Per strip: a GNSS position shift (3, m), and with shift_and_drift a drift (3, m/s) about the
  /// strip's mid time. A vertical shift of every strip is the lever arm's z: give a lever prior.
  StripDrift strip_drift = StripDrift::none;
  /// A measured lever arm (m, body frame) with its sigma (m, > 0) as a pseudo-observation.
  std::optional<Eigen::Vector3d> lever_prior_b_m;
  double lever_prior_sigma_m = 0.01;
  /// Self-calibration: which of focal, x0, y0, k1, k2, k3, p1, p2 (interior_parameter_names())
  /// to estimate. The focal length and the lever arm's z both scale the heights: their
  /// correlation is reported (parameter correlation_focal_lever_z).
  std::array<bool, 8> self_calibration{};
};

/// focal, x0, y0, k1, k2, k3, p1, p2: the interior parameters in self_calibration's order.
const std::vector<std::string>& interior_parameter_names();

struct OneStepResult {
  AtResult at;             ///< the adjustment (problem with navigation, solution, EO rows)
  MountEstimate estimate;  ///< "one-step" or "one-step-corr"
  /// One line per parameter or pair that the block determines poorly (a sigma above the
  /// navigation's own accuracy, or a correlation above 0.9), e.g. with a single control point.
  std::vector<std::string> poorly_determined;
};

/// CalibrationError with the adjustment's one-line message when it fails or diverges (a lever arm
/// beyond 100 m or a step that never lowers the cost), naming the likely cause.
OneStepResult one_step(const project::Project& project, const core::CameraMount& start,
                       const OneStepOptions& options = {});

}  // namespace georef::host::calibration
