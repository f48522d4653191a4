// Bundle block adjustment (aerial triangulation): Gauss-Newton with a Levenberg-Marquardt
// fallback on the collinearity equations, points eliminated (Schur complement) and the reduced
// camera system solved by a supernodal sparse Cholesky (CHOLMOD); covariances of every EO and
// point by selected inversion of that factor. See docs/adjustment.md.
//
// Units and frames: positions in m in the local tangent frame L (x east, y north, z up); EO
// covariances 6x6 in the increment order of pose.hpp [dp_c_L E, N, U (m), dtheta_c x, y, z (rad),
// right-multiplied: R_L_c <- R_L_c exp([dtheta_c]x)]; image residuals in mm.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "georef/host/bundle/diagnostics.hpp"
#include "georef/host/bundle/navigation.hpp"
#include "georef/host/bundle/pose.hpp"
#include "georef/host/bundle/problem.hpp"

namespace georef::host::bundle {

/// One line of progress, handed to Options::on_iteration after every step tried.
struct IterationInfo {
  int iteration = 0;                   ///< 1-based
  double cost = 0.0;                   ///< v^T P v after the step (before it, if rejected)
  double cost_change_rel = 0.0;        ///< (cost_before - cost_after) / cost_before
  double max_position_update_m = 0.0;  ///< over images and points
  double max_angle_update_rad = 0.0;
  double lambda = 0.0;  ///< Marquardt damping used (0 = Gauss-Newton)
  bool accepted = true;
  double seconds = 0.0;            ///< wall time of this iteration
  double seconds_schur = 0.0;      ///< of which: linearising and eliminating the points
  double seconds_factorize = 0.0;  ///< of which: the sparse Cholesky of the reduced system
};

struct Options {
  // Stopping rule: converged after an accepted step whose largest update is below both
  // position_tol_m (any image or point coordinate) and angle_tol_rad, and whose cost decrease is
  // below cost_rel_tol * cost (+ 1e-12 per observation, for exact data).
  int max_iterations = 50;
  double cost_rel_tol = 1e-8;
  double position_tol_m = 1e-4;  ///< 0.1 mm: 100x below any sigma of an aerial block
  double angle_tol_rad = 1e-7;   ///< 0.006 mgon (0.24 mm at 2400 m)
  /// A step that raises the cost is retried with Marquardt damping (the diagonals of the point
  /// blocks and of the reduced camera matrix times 1 + lambda), lambda starting here and growing
  /// x10 (up to 1e8, then kNoProgress); accepted steps shrink it x10 back to 0 (Gauss-Newton).
  double initial_lambda = 1e-4;
  bool compute_covariance = true;        ///< EO 6x6 of every image
  bool compute_point_covariance = true;  ///< 3x3 of every point (needs compute_covariance)
  /// false: only the global blocks' covariances (mount, sync offset, strips, interior) and the
  /// pose functionals below, by solves with the factor (a few per global unknown) instead of the
  /// selected inversion of the whole reduced system; cov_pose, point covariances and redundancy
  /// numbers then stay empty. For a calibration whose per-image EO sigmas are not wanted.
  bool compute_pose_covariance = true;
  /// Keep the reduced system's factor in Solution::pose_functional_covariance (memory: the
  /// factor's, about that of the solve) for covariances of functions of several images' poses.
  /// When the selected inversion (compute_pose_covariance) has overwritten it, its first use
  /// factorises the kept matrix again (one factorisation; the peak stays one factor's).
  bool keep_factor = false;
  /// Also the cross-redundancy blocks between the rays of each point
  /// (Solution::image_cross_redundancy; needs compute_point_covariance and
  /// compute_pose_covariance). Memory: k (k - 1) / 2 2x2 blocks for a point of k rays.
  bool compute_cross_redundancy = false;
  /// Initial point coordinates: rays whose largest angle is below this are not intersected.
  double min_intersection_angle_deg = 1.0;
  std::function<void(const IterationInfo&)> on_iteration;
};

namespace detail {
class ReducedCameraSystem;
}

/// The factor of the reduced camera system at the solution, kept by solve() on request
/// (Options::keep_factor). Answers the covariance of linear functionals g_k^T dx of the image
/// poses with K solves (no inverse formed), which per-image 6x6 covariances cannot give.
class PoseFunctionalCovariance {
 public:
  PoseFunctionalCovariance(std::shared_ptr<detail::ReducedCameraSystem> system,
                           std::size_t n_images, double scale);
  /// G: 6 N x K, row 6 i + d for image i's increment d in the order of pose.hpp. Returns
  /// G^T Q_xx G (K x K), scaled by sigma0^2 like cov_pose. Throws std::invalid_argument when G
  /// does not have 6 N rows.
  [[nodiscard]] Eigen::MatrixXd operator()(const Eigen::MatrixXd& G) const;
  /// The 6x6 blocks Q(i, j) of the poses' joint covariance (pose.hpp's increment order, scaled
  /// like cov_pose) for the image pairs (i, j), both < N: 6 solves per distinct j. Throws
  /// std::invalid_argument for an image index out of range.
  [[nodiscard]] std::vector<Matrix6d> blocks(
      const std::vector<std::pair<std::size_t, std::size_t>>& pairs) const;

 private:
  std::shared_ptr<detail::ReducedCameraSystem> system_;  // solve() is not const: scratch
  std::size_t n_images_ = 0;
  double scale_ = 1.0;
};

enum class Termination {
  kConverged,
  kMaxIterations,
  kNoProgress,     ///< no step lowers the cost any more (damping exhausted); results still filled
  kRankDeficient,  ///< diagnose() found structural defects: see diagnostics
  kNotPositiveDefinite,  ///< a pivot vanished during the solve: see diagnostics (names it)
  kInitialValues,        ///< a point has no initial value: see diagnostics
};

const char* to_string(Termination termination);

struct Solution {
  Termination termination = Termination::kRankDeficient;
  std::string message;  ///< one line: why it stopped
  std::vector<Diagnostic> diagnostics;
  int iterations = 0;

  // Estimates (the initial values when the solve did not run), indexed as in the Problem.
  std::vector<Pose> poses;
  std::vector<Eigen::Vector3d> points_L;
  /// The mount, when the problem has one (navigation.hpp).
  std::optional<Mount> mount;
  /// The interior orientation, with self-calibration (Problem::add_interior_unknowns).
  std::optional<InteriorOrientation> interior;
  /// The sync offset (s), when estimated.
  std::optional<double> sync_offset_s;
  /// Per strip-drift block (problem.hpp's layout: shift E N U (m), drift E N U (m/s)).
  std::vector<Vector6d> strip_drift;

  // Statistics. cost = v^T P v (sum of squared residuals over their sigmas).
  double cost = 0.0;
  /// Scalar equations: 2 per image observation, the control ranks, 6 per pose prior and per
  /// navigation observation.
  long n_observations = 0;
  long n_unknowns = 0;  ///< 6 per image + 3 per point (+ 6 for the mount)
  long redundancy = 0;  ///< n_observations - n_unknowns
  double sigma0 = 0.0;  ///< a posteriori / a priori (unitless, expected 1): sqrt(cost / r)
  /// sigma0 in um: sigma0 times the a priori image sigma (their RMS when they differ).
  double sigma0_um = 0.0;

  // A posteriori covariances (scaled by sigma0^2; by 1 when redundancy is 0), empty when not
  // computed. cov_pose[i] in the increment order of pose.hpp; cov_point_L_m2[j] in L.
  std::vector<Matrix6d> cov_pose;
  /// With Options::keep_factor (and compute_covariance): covariances of linear functionals of the
  /// image poses, the images' cross-covariances included.
  std::shared_ptr<const PoseFunctionalCovariance> pose_functional_covariance;
  std::vector<Eigen::Matrix3d> cov_point_L_m2;
  /// The mount's 6x6 (increment order of navigation.hpp), when the problem has a mount.
  Matrix6d cov_mount = Matrix6d::Zero();
  double sigma_sync_offset_s = 0.0;
  Vector6d cov_mount_sync_offset =
      Vector6d::Zero();                   ///< of the mount increments with dt (m s, rad s)
  std::vector<Matrix6d> cov_strip_drift;  ///< per strip-drift block
  /// Self-calibration: the 8x8 of [focal, x0, y0 (mm), k1, k2, k3, p1, p2] (fixed ones 0), and
  /// its covariance with the mount increments (6 x 8). The point covariances and redundancy
  /// numbers include the interior orientation's share.
  Eigen::Matrix<double, 8, 8> cov_interior = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 6, 8> cov_mount_interior = Eigen::Matrix<double, 6, 8>::Zero();

  // Residuals v = computed - observed, per observation in the Problem's order.
  std::vector<Eigen::Vector2d> image_residuals_mm;
  std::vector<Eigen::Vector3d> control_residuals_m;  ///< p_L estimated - observed
  std::vector<Vector6d> pose_prior_residuals;        ///< pose_difference(observed, estimated)
  /// eps' (residuals of the navigation, not whitened: navigation.hpp's eps less the sync offset's
  /// and the strip drift's share) per navigation observation.
  std::vector<Vector6d> navigation_residuals;

  // Redundancy numbers (diagonal of Q_vv P, in [0, 1], summing to the redundancy) per observation
  // component, for data snooping: w = v / (sigma sqrt(r)). Computed with the point covariances.
  // A free control axis (sigma = inf) has 0.
  std::vector<Eigen::Vector2d> image_redundancy;
  /// The whole 2x2 of Q_vv P per image observation (whitened: symmetric, eigenvalues in [0, 1],
  /// its diagonal is image_redundancy), for the joint test of an image point's two coordinates.
  std::vector<Eigen::Matrix2d> image_redundancy_matrix;
  std::vector<Eigen::Vector3d> control_redundancy;
  std::vector<Vector6d> pose_prior_redundancy;
  /// With Options::compute_cross_redundancy: R_ab, the whitened 2x2 block of Q_vv P between two
  /// observations a < b (indices of image_observations) of the same point (rows a's x, y;
  /// columns b's; R_ba = R_ab^T). Whitened residuals of different rays are correlated through
  /// the point (and their images' poses): E(v_w,a) = -R_ab b_w for a whitened blunder b_w in b,
  /// so a blunder whose effect on a's residuals equals that on its own (canonical correlation 1)
  /// cannot be told from a blunder in a (docs/data-snooping.md). Grouped by point, in the order
  /// of the point's observations; other pairs (different points) have R_ab = -J_a Q J_b^T too,
  /// but through the poses only, and are not stored.
  struct CrossRedundancy {
    std::uint32_t a = 0;
    std::uint32_t b = 0;
    Eigen::Matrix2d R_ab = Eigen::Matrix2d::Zero();
  };
  std::vector<CrossRedundancy> image_cross_redundancy;

  [[nodiscard]] bool ok() const {
    return termination == Termination::kConverged || termination == Termination::kMaxIterations;
  }
  /// Standard deviations of image i's EO (m, mgon); zeros without covariances.
  [[nodiscard]] EoSigmas eo_sigmas(std::size_t image) const;
};

/// Runs diagnose(), computes missing initial point coordinates by forward intersection from the
/// initial poses, adjusts, and computes covariances and residuals.
Solution solve(const Problem& problem, const Options& options = {});

}  // namespace georef::host::bundle
