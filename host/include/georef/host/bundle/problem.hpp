// The bundle block adjustment problem: what is observed and what is unknown.
//
// Unknowns: the pose of every image (6 each, see pose.hpp for the increment and its order) and the
// coordinates p_L (m, local tangent frame L: x east, y north, z up) of every point. Images and
// points are identified by string names (used in every message) mapped to dense indices in the
// order they are added / first mentioned.
//
// Observations (each kind has its own residual, see src/bundle/residuals.hpp):
//  - image observation: photo coordinates (x_mm, y_mm; origin at the fiducial centre, x right,
//    y up) of a point in an image, with an isotropic sigma in um;
//  - control point: a weighted pseudo-observation of a point's coordinates in L (3x3 covariance,
//    or sigma east/north and up; an infinite sigma leaves that axis free);
//  - pose prior: a pseudo-observation of an image's p_c_L and R_L_c with a 6x6 covariance in the
//    increment order (pose.hpp): the observed attitude R_obs is related to the true one by
//    R_L_c = R_obs * exp([e_theta_c]x);
//  - navigation observation (one-step calibration): an image's GNSS/INS position and attitude as a
//    function of its pose and the mount (navigation.hpp), with sigmas per component and optionally
//    a first-order Gauss-Markov correlation with the previous image of its chain (whitened as in
//    calibration/navigation_errors.hpp: r = (u - rho u_prev) / sqrt(1 - rho^2), u = eps / sigma).
// Points that are not control points are tie points. The mount (6 unknowns, navigation.hpp), when
// added, is the block after the images in the reduced system: a dense border that the sparse
// Cholesky orders last.
//
// Every add_* function validates its arguments and throws InputError with one line naming the
// image/point on bad input; a Problem that exists is well-formed (rank and datum are checked
// later, by diagnose() in diagnostics.hpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "georef/host/bundle/errors.hpp"
#include "georef/host/bundle/navigation.hpp"
#include "georef/host/bundle/pose.hpp"
#include "georef/host/camera_model.hpp"

namespace georef::host::bundle {

struct ImageObservation {
  std::uint32_t image = 0;
  std::uint32_t point = 0;
  Eigen::Vector2d xy_mm = Eigen::Vector2d::Zero();
  double sigma_mm = 0.0;  ///< isotropic, > 0
};

struct ControlObservation {
  std::uint32_t point = 0;
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();
  /// Whitening matrix: sqrt_weight^T * sqrt_weight = covariance^-1 (rows of free axes are zero).
  Eigen::Matrix3d sqrt_weight = Eigen::Matrix3d::Zero();
  int rank = 0;             ///< number of constrained directions (1..3)
  bool horizontal = false;  ///< constrains east and north
  bool vertical = false;    ///< constrains up
};

struct PosePriorObservation {
  std::uint32_t image = 0;
  Pose observed;
  Matrix6d sqrt_weight = Matrix6d::Zero();  ///< sqrt_weight^T sqrt_weight = covariance^-1
};

/// What a navigation observation needs for the further parameters.
struct NavigationExtras {
  /// Rates of the eps quantities (navigation.hpp order): ENU velocity of the IMU (m/s) and
  /// roll/pitch/heading rates (rad/s). Required when the problem estimates a sync offset.
  std::optional<Vector6d> rate;
  /// The strip-drift block of this image (add_strip_drift's index), -1 for none.
  std::int32_t strip = -1;
  double time_s = 0.0;  ///< exposure time (s), for the strip drift's t - t_ref
};

struct NavigationObservation {
  std::uint32_t image = 0;
  NavigationFix fix;
  Vector6d inv_sigma = Vector6d::Ones();  ///< 1 / sigma per eps component (navigation.hpp)
  std::int32_t previous = -1;  ///< index of the previous observation of the chain, -1 at a start
  /// Correlation with `previous` per eps component, in [0, 1) (a position group and an attitude
  /// group may have correlation times of their own).
  Vector6d rho = Vector6d::Zero();
  Vector6d scale = Vector6d::Ones();  ///< 1 / sqrt(1 - rho^2) per component
  Vector6d rate = Vector6d::Zero();   ///< NavigationExtras::rate (zero without a sync offset)
  std::int32_t strip = -1;            ///< strip-drift block, -1 for none
  double strip_dt_s = 0.0;            ///< time_s - the strip's t_ref_s
};

/// A strip's GNSS position error model (the classical remedy for strip-wise GNSS errors):
/// the navigation positions of its images are off by shift + drift (t - t_ref). Block layout:
/// [shift east, north, up (m); drift east, north, up (m/s)] (without drift the last three are
/// held at 0).
struct StripDrift {
  std::string name;
  double t_ref_s = 0.0;
  bool drift = true;
};

/// A measured mount (lever arm taped or surveyed on the ground, boresight from a previous
/// calibration): pseudo-observation e = W [lever - lever_obs; log(R_obs^T R_b_c)].
struct MountPrior {
  Mount observed;
  Vector6d inv_sigma = Vector6d::Zero();  ///< 0 for a free component
};

class Problem {
 public:
  /// io must have focal_mm > 0 and finite values (InputError otherwise).
  explicit Problem(const InteriorOrientation& io);

  /// A new image with its initial pose (from navigation). Returns its index.
  std::uint32_t add_image(std::string_view name, const Pose& initial);

  /// Photo coordinates of `point` in `image` (the image must exist; the point is created on first
  /// mention). One observation per (image, point).
  void add_image_observation(std::string_view image, std::string_view point, double x_mm,
                             double y_mm, double sigma_um);

  /// The point is a control point observed at p_L with covariance cov_L_m2 (positive definite).
  void add_control_point(std::string_view point, const Eigen::Vector3d& p_L,
                         const Eigen::Matrix3d& cov_L_m2);
  /// Same with independent sigmas; +infinity leaves the axes free (height-only or plan-only
  /// control). At least one must be finite, all > 0.
  void add_control_point(std::string_view point, const Eigen::Vector3d& p_L, double sigma_en_m,
                         double sigma_u_m);

  /// A pseudo-observation of the pose of `image`; cov_pose in the increment order of pose.hpp
  /// ([m, m, m, rad, rad, rad]), positive definite.
  void add_pose_prior(std::string_view image, const Pose& observed, const Matrix6d& cov_pose);

  /// Makes the mount an unknown, starting at `initial` (lever within +-100 m, R_b_c a rotation).
  /// At most once; before any navigation observation.
  void add_mount(const Mount& initial);
  /// The navigation of `image` (at most one per image; needs the mount) with its 6 sigmas
  /// (> 0, finite; eps order of navigation.hpp). `previous_image` (empty: a chain start) is the
  /// image before it in its Gauss-Markov chain, which must have its navigation observation
  /// already; rho in [0, 1) its correlation, per eps component (the first form: the same for
  /// all six).
  void add_navigation_observation(std::string_view image, const NavigationFix& fix,
                                  const Vector6d& sigma, std::string_view previous_image = {},
                                  double rho = 0.0, const NavigationExtras& extras = {});
  void add_navigation_observation(std::string_view image, const NavigationFix& fix,
                                  const Vector6d& sigma, std::string_view previous_image,
                                  const Vector6d& rho, const NavigationExtras& extras = {});
  /// Estimates a synchronisation offset dt (s, |initial| <= 1): the navigation given for an
  /// exposure at t is the state at t + dt, i.e. eps <- eps - dt * rate. Needs the mount, before
  /// any navigation observation (each then needs its rate).
  void add_sync_offset(double initial_s = 0.0);
  /// A strip-drift block (layout of StripDrift); returns its index for NavigationExtras::strip.
  /// Needs the mount, before any navigation observation.
  std::uint32_t add_strip_drift(std::string_view name, double t_ref_s, bool drift = true);
  /// A pseudo-observation of the mount with sigmas (m, m, m, rad, rad, rad; > 0, +inf = free).
  void add_mount_prior(const Mount& observed, const Vector6d& sigma);
  /// Self-calibration: the interior orientation's parameters flagged here become unknowns, in
  /// the order focal, x0, y0, k1, k2, k3, p1, p2 (camera_model.hpp; starting at interior()).
  /// At least one; once.
  void add_interior_unknowns(const std::array<bool, 8>& estimated);

  /// Optional initial coordinates of a point (otherwise solve() intersects them from the initial
  /// poses, or takes the control coordinates).
  void set_point_initial(std::string_view point, const Eigen::Vector3d& p_L);

  [[nodiscard]] const InteriorOrientation& interior() const { return io_; }
  [[nodiscard]] std::size_t image_count() const { return image_names_.size(); }
  [[nodiscard]] std::size_t point_count() const { return point_names_.size(); }
  [[nodiscard]] const std::string& image_name(std::uint32_t i) const { return image_names_[i]; }
  [[nodiscard]] const std::string& point_name(std::uint32_t j) const { return point_names_[j]; }
  [[nodiscard]] std::optional<std::uint32_t> image_index(std::string_view name) const;
  [[nodiscard]] std::optional<std::uint32_t> point_index(std::string_view name) const;
  [[nodiscard]] const Pose& initial_pose(std::uint32_t i) const { return initial_poses_[i]; }
  [[nodiscard]] const std::optional<Eigen::Vector3d>& point_initial(std::uint32_t j) const {
    return point_initial_[j];
  }

  [[nodiscard]] const std::vector<ImageObservation>& image_observations() const {
    return observations_;
  }
  [[nodiscard]] const std::vector<ControlObservation>& control_points() const { return controls_; }
  [[nodiscard]] const std::vector<PosePriorObservation>& pose_priors() const {
    return pose_priors_;
  }
  [[nodiscard]] bool has_mount() const { return has_mount_; }
  [[nodiscard]] const Mount& initial_mount() const { return initial_mount_; }
  [[nodiscard]] const std::vector<NavigationObservation>& navigation_observations() const {
    return navigation_;
  }
  [[nodiscard]] bool has_sync_offset() const { return has_sync_offset_; }
  [[nodiscard]] double initial_sync_offset_s() const { return initial_sync_offset_s_; }
  [[nodiscard]] const std::vector<StripDrift>& strip_drifts() const { return strip_drifts_; }
  [[nodiscard]] const std::optional<MountPrior>& mount_prior() const { return mount_prior_; }
  /// Which interior parameters are unknowns (all false without self-calibration).
  [[nodiscard]] const std::array<bool, 8>& interior_unknowns() const { return interior_unknowns_; }
  [[nodiscard]] bool has_interior_unknowns() const { return has_interior_unknowns_; }

 private:
  std::uint32_t point_for(std::string_view name);
  std::uint32_t existing_image(std::string_view name, const char* what) const;

  InteriorOrientation io_;
  std::vector<std::string> image_names_;
  std::vector<std::string> point_names_;
  std::unordered_map<std::string, std::uint32_t> image_by_name_;
  std::unordered_map<std::string, std::uint32_t> point_by_name_;
  std::vector<Pose> initial_poses_;
  std::vector<std::optional<Eigen::Vector3d>> point_initial_;
  std::vector<ImageObservation> observations_;
  std::vector<ControlObservation> controls_;
  std::vector<PosePriorObservation> pose_priors_;
  std::vector<std::int32_t> control_of_point_;  ///< index into controls_ or -1
  std::vector<std::int32_t> prior_of_image_;    ///< index into pose_priors_ or -1
  bool has_mount_ = false;
  Mount initial_mount_;
  std::vector<NavigationObservation> navigation_;
  bool has_sync_offset_ = false;
  double initial_sync_offset_s_ = 0.0;
  std::vector<StripDrift> strip_drifts_;
  std::optional<MountPrior> mount_prior_;
  std::array<bool, 8> interior_unknowns_{};
  bool has_interior_unknowns_ = false;
  std::vector<std::int32_t> navigation_of_image_;  ///< index into navigation_ or -1
  // (image, point) pairs already observed, to reject duplicates.
  std::unordered_map<std::uint64_t, std::uint32_t> observed_pairs_;
};

}  // namespace georef::host::bundle
