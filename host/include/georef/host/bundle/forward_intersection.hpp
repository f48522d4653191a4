// Forward intersection: the point p_L (m, local tangent frame L: x east, y north, z up) seen by
// >= 2 images of known EO, by least squares on the collinearity equations (poses held fixed).
//
// Used for the initial values of the bundle adjustment and by `georef evaluate` to compute check
// points from given EO. Start: the point nearest to all rays (sum of squared perpendicular
// distances); then Gauss-Newton on the photo coordinates (distortion included, camera_model.hpp),
// weighted by 1 / sigma^2.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <string_view>

#include "georef/host/bundle/pose.hpp"
#include "georef/host/camera_model.hpp"

namespace georef::host::bundle {

/// One ray: the image's EO and the measured photo coordinates of the point in it.
struct RayObservation {
  std::string image;  ///< for messages
  Pose pose;          ///< p_c_L (m), R_L_c
  double x_mm = 0.0;  ///< photo coordinates, origin at the fiducial centre, x right, y up
  double y_mm = 0.0;
  double sigma_um = 5.0;  ///< isotropic, > 0
};

struct IntersectionOptions {
  /// Rays whose largest pairwise angle is below this are near-parallel (depth undetermined).
  double min_intersection_angle_deg = 1.0;
  int max_iterations = 20;
  double tolerance_m = 1e-9;  ///< stop when the update is below this
};

enum class IntersectionStatus {
  kOk,
  kTooFewRays,        ///< fewer than 2 rays
  kNearParallelRays,  ///< largest intersection angle below the option's minimum
  kBehindCamera,      ///< the solution lies behind a camera
  kNotConverged,
};

struct Intersection {
  IntersectionStatus status = IntersectionStatus::kTooFewRays;
  std::string message;  ///< one line, names the point (empty when ok)
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();
  /// A priori covariance (m^2) from the given ray sigmas: (A^T P A)^-1. Multiply by sigma0^2
  /// for the a posteriori one (meaningful only with a good redundancy).
  Eigen::Matrix3d cov_apriori_L_m2 = Eigen::Matrix3d::Zero();
  double sigma0 = 0.0;  ///< a posteriori / a priori (unitless): sqrt(v^T P v / redundancy)
  int redundancy = 0;   ///< 2 * rays - 3
  int rays = 0;
  double max_intersection_angle_deg = 0.0;
  int iterations = 0;
  [[nodiscard]] bool ok() const { return status == IntersectionStatus::kOk; }
};

/// Intersects the rays of one point. Throws InputError for invalid values (sigma <= 0, non
/// finite); geometric failures are returned in status/message, naming `point`.
Intersection intersect_point(const InteriorOrientation& io, std::string_view point,
                             std::span<const RayObservation> rays,
                             const IntersectionOptions& options = {});

}  // namespace georef::host::bundle
