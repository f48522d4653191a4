#include "georef/host/bundle/forward_intersection.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "georef/core/units.hpp"
#include "georef/host/bundle/errors.hpp"
#include "residuals.hpp"

namespace georef::host::bundle {

namespace {

std::string fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

Intersection intersect_point(const InteriorOrientation& io, std::string_view point,
                             std::span<const RayObservation> rays,
                             const IntersectionOptions& options) {
  const std::string name = "point '" + std::string(point) + "'";
  for (const RayObservation& ray : rays) {
    if (!(ray.sigma_um > 0.0) || !std::isfinite(ray.sigma_um) || !std::isfinite(ray.x_mm) ||
        !std::isfinite(ray.y_mm) || !ray.pose.p_c_L.allFinite() || !ray.pose.R_L_c.allFinite()) {
      throw InputError(name + ", image '" + ray.image + "': non-finite value or sigma_um <= 0");
    }
  }
  Intersection out;
  out.rays = static_cast<int>(rays.size());
  if (rays.size() < 2) {
    out.status = IntersectionStatus::kTooFewRays;
    out.message = name + ": seen in " + std::to_string(rays.size()) + " image" +
                  (rays.size() == 1 ? " ('" + rays[0].image + "')" : std::string("s")) +
                  ", needs >= 2";
    return out;
  }

  // Unit ray directions in L and the largest pairwise angle (depth is determined by it).
  std::vector<Eigen::Vector3d> d_L(rays.size());
  for (std::size_t k = 0; k < rays.size(); ++k) {
    d_L[k] = (rays[k].pose.R_L_c * ray_camera(io, rays[k].x_mm, rays[k].y_mm)).normalized();
  }
  double max_angle = 0.0;
  for (std::size_t a = 0; a < rays.size(); ++a) {
    for (std::size_t b = a + 1; b < rays.size(); ++b) {
      // atan2 of |cross| and dot: accurate for small angles (acos is not).
      max_angle = std::max(max_angle, std::atan2(d_L[a].cross(d_L[b]).norm(), d_L[a].dot(d_L[b])));
    }
  }
  out.max_intersection_angle_deg = core::rad_to_deg(max_angle);
  if (out.max_intersection_angle_deg < options.min_intersection_angle_deg) {
    out.status = IntersectionStatus::kNearParallelRays;
    out.message = name + ": rays near-parallel (largest intersection angle " +
                  fmt(out.max_intersection_angle_deg, 3) + " deg < " +
                  fmt(options.min_intersection_angle_deg, 3) + " deg)";
    return out;
  }

  // Start: the point minimising the sum of squared perpendicular distances to the rays,
  // sum (I - d d^T) (p - c) = 0.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < rays.size(); ++k) {
    const Eigen::Matrix3d Pk = Eigen::Matrix3d::Identity() - d_L[k] * d_L[k].transpose();
    A += Pk;
    b += Pk * rays[k].pose.p_c_L;
  }
  Eigen::Vector3d p_L = A.ldlt().solve(b);

  // Gauss-Newton on the photo coordinates (the rigorous model, distortion included).
  detail::ImageObservationResidual r;
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  double cost = 0.0;
  bool converged = false;
  const auto behind = [&](std::size_t k) {
    out.status = IntersectionStatus::kBehindCamera;
    out.message = name + ": intersection lies behind image '" + rays[k].image + "'";
    out.p_L = p_L;
    return out;
  };
  for (int it = 0; it < options.max_iterations; ++it) {
    N.setZero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    cost = 0.0;
    for (std::size_t k = 0; k < rays.size(); ++k) {
      if (!r.evaluate<true>(io, rays[k].pose, p_L, {rays[k].x_mm, rays[k].y_mm},
                            1.0 / (rays[k].sigma_um * 1e-3))) {
        return behind(k);
      }
      N += r.J_point.transpose() * r.J_point;
      g -= r.J_point.transpose() * r.e;
      cost += r.e.squaredNorm();
    }
    const Eigen::Vector3d dp = N.ldlt().solve(g);
    p_L += dp;
    out.iterations = it + 1;
    if (dp.lpNorm<Eigen::Infinity>() < options.tolerance_m) {
      converged = true;
      break;
    }
  }
  // Statistics at the final point.
  N.setZero();
  cost = 0.0;
  for (std::size_t k = 0; k < rays.size(); ++k) {
    if (!r.evaluate<true>(io, rays[k].pose, p_L, {rays[k].x_mm, rays[k].y_mm},
                          1.0 / (rays[k].sigma_um * 1e-3))) {
      return behind(k);
    }
    N += r.J_point.transpose() * r.J_point;
    cost += r.e.squaredNorm();
  }
  out.p_L = p_L;
  out.redundancy = 2 * out.rays - 3;
  out.sigma0 = std::sqrt(cost / out.redundancy);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(N);
  if (eig.eigenvalues()(0) <= 1e-12 * eig.eigenvalues()(2)) {
    out.status = IntersectionStatus::kNearParallelRays;
    out.message = name + ": normal matrix singular (rays near-parallel)";
    return out;
  }
  out.cov_apriori_L_m2 = N.inverse();
  out.status = converged ? IntersectionStatus::kOk : IntersectionStatus::kNotConverged;
  if (!converged) {
    out.message =
        name + ": no convergence in " + std::to_string(options.max_iterations) + " iterations";
  }
  return out;
}

}  // namespace georef::host::bundle
