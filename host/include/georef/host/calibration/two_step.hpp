// The two-step system calibration (seed paper, section "two-step"; docs/calibration.md): after a
// ground-controlled AT, each image's discrepancy between its AT EO and its navigation gives one
// observation of the mount,
//   boresight  R_b_c_i = R_b_L(nav) * R_L_c(AT),      R_b_L = (R_L_n(lat, lon) R_n_b)^T (core)
//   lever arm  a_b_i   = R_b_L(nav) * (p_c_L(AT) - p_imu_L(nav)),
// and the calibration is their weighted mean: the lever arm a linear mean, the boresight a mean on
// the rotation group (R <- R exp(x), x the weighted mean of log(R^T R_i), iterated).
//
// Internal order of a discrepancy and of the 6 parameters: [lever x, y, z (m, body), dtheta x, y, z
// (rad, right-multiplied in the camera frame: R_b_c <- R_b_c exp([dtheta]x))]. The AT's 6x6 EO
// covariance C_i ([dp_L, dtheta_c]) maps to it as T_i C_i T_i^T, T_i = blockdiag(R_b_L, I),
// neglecting the navigation's own errors (they enter through the a-posteriori variance factors).
//
// Weights:
//  - diagonal (the seed's: "correlations between EO elements neglected"): w_ik = 1 / (T C T^T)_kk,
//    i.e. each of the 6 components is an independent weighted mean with its own a-posteriori
//    variance factor s_k^2 = sum_i w_ik v_ik^2 / (n - 1). Its covariance is propagated from the
//    full AT covariances (scaled by the s_k): Cov = sum_i A_i S^1/2 (T C T^T)_i S^1/2 A_i^T,
//    A_i = (sum W)^-1 W_i -- the diagonal of that is s_k^2 / sum_i w_ik, the off-diagonal carries
//    the AT's correlations between position and attitude.
//  - full: W_i = (T C T^T)_i^-1, one variance factor s^2 = sum v^T W v / (6 (n - 1)),
//    Cov = s^2 (sum W)^-1.
// Inter-image correlations (of the AT and of the navigation, seed eq. 4) are neglected by both.
//
// The estimate's covariance ("propagated", the default when the AT kept its factor -- run_at's
// solver option keep_factor -- and every image has navigation sigmas): the estimate is linear in
// the discrepancies, x = sum_i A_i d_i, so Cov = G^T Q_AT G + sum_i A_i N_i A_i^T with G the
// stacked (A_i T_i)^T, Q_AT the AT's joint EO covariance (its cross-image terms included: the
// common datum and height errors of neighbouring images, which no per-image 6x6 expresses) and
// N_i the navigation's a priori covariance. The variance factors above are then reported but do
// not scale it. Otherwise ("independent-images") the formulas above.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "georef/host/bundle/pose.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/navigation_errors.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/results.hpp"

namespace georef::host::calibration {

enum class TwoStepWeights { diagonal, full };
const char* to_string(TwoStepWeights weights);

/// How TwoStepResult::cov was obtained (see the file comment).
enum class TwoStepCovariance { independent_images, propagated };
const char* to_string(TwoStepCovariance covariance);

struct TwoStepOptions {
  TwoStepWeights weights = TwoStepWeights::diagonal;
  int max_iterations = 30;
  double tolerance_rad = 1e-13;  ///< stop when the rotation update is below this
  /// Add the navigation's own covariance (nav.csv's sigmas, where a row has them) to each
  /// discrepancy's AT covariance: position sigmas rotated into b, attitude sigmas (roll, pitch,
  /// heading) mapped to a rotation vector in c. The seed weights by the AT alone (false); with
  /// the navigation errors dominating the discrepancies, AT-only weights are far from the
  /// discrepancies' real scatter and the reported sigmas are off by up to a factor ~1.7 (measured,
  /// docs/calibration.md).
  bool navigation_covariance = true;
  /// Propagate the AT's joint covariance when it is available (see the file comment).
  bool propagate_covariance = true;
  /// The navigation error model (navigation_errors.hpp), the one every method uses: the
  /// navigation covariance of an image comes from it (nav.csv's row sigmas where the model takes
  /// them, else the model's sigmas), and with correlation times the covariance of the estimate
  /// gains the cross-image terms sum_(i != j) A_i F_i Sigma_ij F_j^T A_j^T (F_i: eps to the
  /// discrepancy; computed along the chains in linear time). Unset: nav.csv's sigmas where a row
  /// has them, white (the seed's two-step).
  std::optional<NavigationErrorModel> navigation_model;
};

/// One image's discrepancy (its observation of the mount).
struct ImageDiscrepancy {
  std::size_t image = 0;  ///< Project::images index
  double time_s = 0.0;
  int strip = 0;
  Eigen::Vector3d lever_b_m = Eigen::Vector3d::Zero();  ///< a_b_i
  Eigen::Matrix3d R_b_c = Eigen::Matrix3d::Identity();  ///< R_b_c_i
  bundle::Vector6d residual =
      bundle::Vector6d::Zero();                     ///< [a_b_i - a (m), log(R^T R_b_c_i) (rad)]
  bundle::Matrix6d cov = bundle::Matrix6d::Zero();  ///< T C T^T of the AT (internal order)
};

struct TwoStepResult {
  TwoStepWeights weights = TwoStepWeights::diagonal;
  /// TwoStepOptions::navigation_covariance as used (recorded in calibration.json).
  bool navigation_covariance = true;
  Eigen::Matrix3d R_b_c = Eigen::Matrix3d::Identity();
  Eigen::Vector3d lever_b_m = Eigen::Vector3d::Zero();
  /// Covariance of [lever (m), dtheta_c (rad)] (internal order): propagated, or scaled by the
  /// variance factors (see `covariance`).
  bundle::Matrix6d cov = bundle::Matrix6d::Zero();
  TwoStepCovariance covariance = TwoStepCovariance::independent_images;
  /// A-posteriori variance factors per component (internal order); all equal for `full`.
  bundle::Vector6d variance_factor = bundle::Vector6d::Ones();
  /// docs/project-folder.md order: boresight omega, phi, kappa (rad) of R_b_c, lever x, y, z (m).
  std::array<double, 6> value{};
  std::array<double, 6> sigma{};  ///< rad, rad, rad, m, m, m
  Eigen::Matrix<double, 6, 6> correlation = Eigen::Matrix<double, 6, 6>::Identity();
  int iterations = 0;
  bool converged = false;
  std::vector<ImageDiscrepancy> images;  ///< in AT (bundle) order
};

/// The names of the six parameters in calibration.json's correlation matrix.
const std::vector<std::string>& calibration_parameter_names();

/// Runs the two-step estimate on a solved AT of `project` (the same project run_at was given).
/// CalibrationError when the AT has no covariances or fewer than 2 images.
TwoStepResult two_step(const project::Project& project, const AtResult& at,
                       const TwoStepOptions& options = {});

/// calibration.json's content for a two-step result ("two-step" or "two-step-full"), with what was
/// used (images, strips, control points) and the AT's sigma0 and iterations. Omega and kappa are
/// given within +-180 deg of `near` (the nominal mount: 180.67, not -179.33).
project::Calibration to_calibration(
    const project::Project& project, const AtResult& at, const TwoStepResult& result,
    const core::OmegaPhiKappa& near = core::CameraMount{}.boresight);

}  // namespace georef::host::calibration
