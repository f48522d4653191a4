#include "georef/host/bundle/problem.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "georef/host/bundle/errors.hpp"

namespace georef::host::bundle {

namespace {

[[noreturn]] void fail(const std::string& message) {
  throw InputError(message);
}

bool finite(const Eigen::MatrixXd& m) {
  return m.allFinite();
}

std::string quoted(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out.push_back('\'');
  out.append(s);
  out.push_back('\'');
  return out;
}

// R is a rotation to 1e-9 (orthonormal, det +1): navigation and user inputs are rotations to
// rounding; anything worse is a caller's bug we would otherwise silently absorb.
bool is_rotation(const Eigen::Matrix3d& R) {
  return R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-9 &&
         R.determinant() > 0.0;
}

// Whitening W = L^-1 of cov = L L^T (so W^T W = cov^-1), or nothing when cov is not positive
// definite.
template <int N>
bool whitening(const Eigen::Matrix<double, N, N>& cov, Eigen::Matrix<double, N, N>* W) {
  if (!cov.allFinite() || (cov - cov.transpose()).norm() > 1e-9 * cov.norm()) return false;
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  if (llt.matrixL().toDenseMatrix().diagonal().minCoeff() <= 0.0) return false;
  *W = llt.matrixL().solve(Eigen::Matrix<double, N, N>::Identity());
  return W->allFinite();
}

}  // namespace

Problem::Problem(const InteriorOrientation& io) : io_(io) {
  const double values[] = {io.focal_mm,      io.x0_mm,         io.y0_mm,         io.distortion.k1,
                           io.distortion.k2, io.distortion.k3, io.distortion.p1, io.distortion.p2};
  for (double v : values) {
    if (!std::isfinite(v)) fail("interior orientation: non-finite value");
  }
  if (!(io.focal_mm > 0.0)) fail("interior orientation: focal_mm must be > 0");
}

std::uint32_t Problem::add_image(std::string_view name, const Pose& initial) {
  if (name.empty()) fail("image: empty name");
  if (image_by_name_.count(std::string(name)) != 0) fail("image " + quoted(name) + ": added twice");
  if (!finite(initial.p_c_L)) fail("image " + quoted(name) + ": non-finite p_c_L");
  if (!is_rotation(initial.R_L_c)) fail("image " + quoted(name) + ": R_L_c is not a rotation");
  const auto index = static_cast<std::uint32_t>(image_names_.size());
  image_names_.emplace_back(name);
  image_by_name_.emplace(std::string(name), index);
  initial_poses_.push_back(initial);
  prior_of_image_.push_back(-1);
  navigation_of_image_.push_back(-1);
  return index;
}

std::uint32_t Problem::point_for(std::string_view name) {
  if (name.empty()) fail("point: empty name");
  const auto it = point_by_name_.find(std::string(name));
  if (it != point_by_name_.end()) return it->second;
  const auto index = static_cast<std::uint32_t>(point_names_.size());
  point_names_.emplace_back(name);
  point_by_name_.emplace(std::string(name), index);
  point_initial_.emplace_back();
  control_of_point_.push_back(-1);
  return index;
}

std::uint32_t Problem::existing_image(std::string_view name, const char* what) const {
  const auto it = image_by_name_.find(std::string(name));
  if (it == image_by_name_.end()) fail(std::string(what) + ": unknown image " + quoted(name));
  return it->second;
}

void Problem::add_image_observation(std::string_view image, std::string_view point, double x_mm,
                                    double y_mm, double sigma_um) {
  const std::uint32_t i = existing_image(image, "image observation");
  if (!std::isfinite(x_mm) || !std::isfinite(y_mm)) {
    fail("image observation " + quoted(image) + " / " + quoted(point) + ": non-finite x_mm/y_mm");
  }
  if (!(sigma_um > 0.0) || !std::isfinite(sigma_um)) {
    fail("image observation " + quoted(image) + " / " + quoted(point) +
         ": sigma_um must be finite and > 0");
  }
  const std::uint32_t j = point_for(point);
  const std::uint64_t key = (static_cast<std::uint64_t>(i) << 32) | j;
  if (!observed_pairs_.emplace(key, static_cast<std::uint32_t>(observations_.size())).second) {
    fail("image observation " + quoted(image) + " / " + quoted(point) + ": observed twice");
  }
  observations_.push_back({i, j, Eigen::Vector2d(x_mm, y_mm), sigma_um * 1e-3});
}

void Problem::add_control_point(std::string_view point, const Eigen::Vector3d& p_L,
                                const Eigen::Matrix3d& cov_L_m2) {
  Eigen::Matrix3d W;
  if (!whitening<3>(cov_L_m2, &W)) {
    fail("control point " + quoted(point) + ": covariance not symmetric positive definite");
  }
  if (!finite(p_L)) fail("control point " + quoted(point) + ": non-finite p_L");
  const std::uint32_t j = point_for(point);
  if (control_of_point_[j] >= 0) fail("control point " + quoted(point) + ": added twice");
  control_of_point_[j] = static_cast<std::int32_t>(controls_.size());
  controls_.push_back({j, p_L, W, 3, true, true});
}

void Problem::add_control_point(std::string_view point, const Eigen::Vector3d& p_L,
                                double sigma_en_m, double sigma_u_m) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto valid = [](double s) { return s > 0.0 && !std::isnan(s); };
  if (!valid(sigma_en_m) || !valid(sigma_u_m)) {
    fail("control point " + quoted(point) + ": sigmas must be > 0 (+inf for a free axis)");
  }
  if (sigma_en_m == kInf && sigma_u_m == kInf) {
    fail("control point " + quoted(point) + ": at least one sigma must be finite");
  }
  if (!finite(p_L)) fail("control point " + quoted(point) + ": non-finite p_L");
  const std::uint32_t j = point_for(point);
  if (control_of_point_[j] >= 0) fail("control point " + quoted(point) + ": added twice");
  ControlObservation c;
  c.point = j;
  c.p_L = p_L;
  c.horizontal = sigma_en_m != kInf;
  c.vertical = sigma_u_m != kInf;
  if (c.horizontal) {
    c.sqrt_weight(0, 0) = c.sqrt_weight(1, 1) = 1.0 / sigma_en_m;
    c.rank += 2;
  }
  if (c.vertical) {
    c.sqrt_weight(2, 2) = 1.0 / sigma_u_m;
    c.rank += 1;
  }
  control_of_point_[j] = static_cast<std::int32_t>(controls_.size());
  controls_.push_back(c);
}

void Problem::add_pose_prior(std::string_view image, const Pose& observed,
                             const Matrix6d& cov_pose) {
  const std::uint32_t i = existing_image(image, "pose prior");
  if (!finite(observed.p_c_L)) fail("pose prior " + quoted(image) + ": non-finite p_c_L");
  if (!is_rotation(observed.R_L_c)) fail("pose prior " + quoted(image) + ": R_L_c not a rotation");
  Matrix6d W;
  if (!whitening<6>(cov_pose, &W)) {
    fail("pose prior " + quoted(image) + ": covariance not symmetric positive definite");
  }
  if (prior_of_image_[i] >= 0) fail("pose prior " + quoted(image) + ": added twice");
  prior_of_image_[i] = static_cast<std::int32_t>(pose_priors_.size());
  pose_priors_.push_back({i, observed, W});
}

void Problem::add_mount(const Mount& initial) {
  if (has_mount_) fail("mount: added twice");
  if (!navigation_.empty()) fail("mount: must be added before the navigation observations");
  if (!finite(initial.lever_b) || initial.lever_b.cwiseAbs().maxCoeff() > 100.0) {
    fail("mount: lever_b must be finite and within +-100 m");
  }
  if (!is_rotation(initial.R_b_c)) fail("mount: R_b_c is not a rotation");
  has_mount_ = true;
  initial_mount_ = initial;
}

void Problem::add_sync_offset(double initial_s) {
  if (!has_mount_) fail("sync offset: add the mount first");
  if (has_sync_offset_) fail("sync offset: added twice");
  if (!navigation_.empty()) fail("sync offset: must be added before the navigation observations");
  if (!(std::abs(initial_s) <= 1.0)) fail("sync offset: initial value must be within +-1 s");
  has_sync_offset_ = true;
  initial_sync_offset_s_ = initial_s;
}

std::uint32_t Problem::add_strip_drift(std::string_view name, double t_ref_s, bool drift) {
  const std::string what = "strip drift " + quoted(name);
  if (!has_mount_) fail(what + ": add the mount first");
  if (!navigation_.empty()) fail(what + ": must be added before the navigation observations");
  if (!std::isfinite(t_ref_s)) fail(what + ": non-finite t_ref_s");
  for (const StripDrift& s : strip_drifts_) {
    if (s.name == name) fail(what + ": added twice");
  }
  strip_drifts_.push_back({std::string(name), t_ref_s, drift});
  return static_cast<std::uint32_t>(strip_drifts_.size() - 1);
}

void Problem::add_mount_prior(const Mount& observed, const Vector6d& sigma) {
  if (!has_mount_) fail("mount prior: add the mount first");
  if (mount_prior_) fail("mount prior: added twice");
  if (!finite(observed.lever_b)) fail("mount prior: non-finite lever_b");
  if (!is_rotation(observed.R_b_c)) fail("mount prior: R_b_c is not a rotation");
  MountPrior p;
  p.observed = observed;
  for (int k = 0; k < 6; ++k) {
    if (!(sigma(k) > 0.0)) fail("mount prior: sigmas must be > 0 (+inf for a free component)");
    p.inv_sigma(k) = std::isinf(sigma(k)) ? 0.0 : 1.0 / sigma(k);
  }
  mount_prior_ = p;
}

void Problem::add_interior_unknowns(const std::array<bool, 8>& estimated) {
  if (has_interior_unknowns_) fail("interior unknowns: added twice");
  bool any = false;
  for (bool e : estimated) any = any || e;
  if (!any) fail("interior unknowns: none flagged");
  interior_unknowns_ = estimated;
  has_interior_unknowns_ = true;
}

void Problem::add_navigation_observation(std::string_view image, const NavigationFix& fix,
                                         const Vector6d& sigma, std::string_view previous_image,
                                         double rho, const NavigationExtras& extras) {
  add_navigation_observation(image, fix, sigma, previous_image, Vector6d::Constant(rho), extras);
}

void Problem::add_navigation_observation(std::string_view image, const NavigationFix& fix,
                                         const Vector6d& sigma, std::string_view previous_image,
                                         const Vector6d& rho, const NavigationExtras& extras) {
  const std::uint32_t i = existing_image(image, "navigation observation");
  const std::string what = "navigation observation " + quoted(image);
  if (!has_mount_) fail(what + ": add the mount first");
  if (navigation_of_image_[i] >= 0) fail(what + ": added twice");
  if (!finite(fix.p_imu_L)) fail(what + ": non-finite p_imu_L");
  if (!std::isfinite(fix.rph.roll_rad) || !std::isfinite(fix.rph.pitch_rad) ||
      !std::isfinite(fix.rph.heading_rad)) {
    fail(what + ": non-finite attitude");
  }
  if (!is_rotation(fix.R_L_n)) fail(what + ": R_L_n is not a rotation");
  if (!finite(sigma) || !(sigma.minCoeff() > 0.0)) fail(what + ": sigmas must be finite and > 0");
  NavigationObservation n;
  n.image = i;
  n.fix = fix;
  n.inv_sigma = sigma.cwiseInverse();
  if (has_sync_offset_) {
    if (!extras.rate) fail(what + ": the sync offset needs the navigation's velocity and rates");
    if (!finite(*extras.rate)) fail(what + ": non-finite rates");
    n.rate = *extras.rate;
  }
  if (extras.strip >= 0) {
    if (static_cast<std::size_t>(extras.strip) >= strip_drifts_.size()) {
      fail(what + ": unknown strip-drift block " + std::to_string(extras.strip));
    }
    if (!std::isfinite(extras.time_s)) fail(what + ": non-finite time_s");
    n.strip = extras.strip;
    n.strip_dt_s = extras.time_s - strip_drifts_[static_cast<std::size_t>(extras.strip)].t_ref_s;
  }
  if (!previous_image.empty()) {
    const std::uint32_t p = existing_image(previous_image, "navigation observation (previous)");
    if (navigation_of_image_[p] < 0) {
      fail(what + ": previous image " + quoted(previous_image) + " has no navigation observation");
    }
    if (p == i) fail(what + ": its own previous image");
    if (!finite(rho) || !(rho.minCoeff() >= 0.0 && rho.maxCoeff() < 1.0)) {
      fail(what + ": rho must be in [0, 1)");
    }
    n.previous = navigation_of_image_[p];
    n.rho = rho;
    for (int c = 0; c < 6; ++c) n.scale[c] = 1.0 / std::sqrt(1.0 - rho[c] * rho[c]);
  }
  navigation_of_image_[i] = static_cast<std::int32_t>(navigation_.size());
  navigation_.push_back(n);
}

void Problem::set_point_initial(std::string_view point, const Eigen::Vector3d& p_L) {
  if (!finite(p_L)) fail("point " + quoted(point) + ": non-finite initial p_L");
  point_initial_[point_for(point)] = p_L;
}

std::optional<std::uint32_t> Problem::image_index(std::string_view name) const {
  const auto it = image_by_name_.find(std::string(name));
  if (it == image_by_name_.end()) return std::nullopt;
  return it->second;
}

std::optional<std::uint32_t> Problem::point_index(std::string_view name) const {
  const auto it = point_by_name_.find(std::string(name));
  if (it == point_by_name_.end()) return std::nullopt;
  return it->second;
}

}  // namespace georef::host::bundle
