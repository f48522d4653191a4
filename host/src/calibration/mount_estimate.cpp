#include "georef/host/calibration/mount_estimate.hpp"

#include <cmath>
#include <set>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/two_step.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

void fill_parameters(MountEstimate& estimate) {
  const bundle::Mount& m = estimate.mount;
  const core::OmegaPhiKappa opk = core::opk_from_R(m.R_b_c);
  estimate.value = {opk.omega_rad, opk.phi_rad,   opk.kappa_rad,
                    m.lever_b.x(), m.lever_b.y(), m.lever_b.z()};
  // [opk; lever] = P [dlever; dphi]: dphi is the right increment of R_b_c, which is what
  // opk_jacobian differentiates (the increment of pose.hpp has the same form).
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();
  P.topRightCorner<3, 3>() = bundle::opk_jacobian(m.R_b_c);
  P.bottomLeftCorner<3, 3>().setIdentity();
  const Eigen::Matrix<double, 6, 6> C = P * estimate.cov * P.transpose();
  for (int k = 0; k < 6; ++k) {
    estimate.sigma[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, C(k, k)));
  }
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      const double den = std::sqrt(std::max(0.0, C(a, a) * C(b, b)));
      estimate.correlation(a, b) = a == b ? 1.0 : (den > 0.0 ? C(a, b) / den : 0.0);
    }
  }
}

core::CameraMount to_camera_mount(const bundle::Mount& mount) {
  core::CameraMount m;
  m.boresight = core::opk_from_R(mount.R_b_c);
  m.lever_b = mount.lever_b;
  return m;
}

bundle::Mount to_bundle_mount(const core::CameraMount& mount) {
  bundle::Mount m;
  m.R_b_c = core::R_from_opk(mount.boresight);
  m.lever_b = mount.lever_b;
  return m;
}

hp::Calibration to_calibration(const hp::Project& project, const MountEstimate& estimate,
                               const std::vector<std::string>& images,
                               const std::vector<std::string>& control_points,
                               const core::OmegaPhiKappa& near) {
  hp::Calibration c;
  // omega and kappa near 180 deg: report 180.67, not -179.33 (the nominal mount's branch).
  const auto wrap = [](double deg, double near_rad) {
    const double n = core::rad_to_deg(near_rad);
    return deg - 360.0 * std::round((deg - n) / 360.0);
  };
  const std::array<double, 6>& v = estimate.value;
  const std::array<double, 6>& s = estimate.sigma;
  c.method = estimate.method;
  c.boresight_opk_deg = {wrap(core::rad_to_deg(v[0]), near.omega_rad), core::rad_to_deg(v[1]),
                         wrap(core::rad_to_deg(v[2]), near.kappa_rad)};
  c.boresight_sigma_mgon = std::array<double, 3>{core::rad_to_mgon(s[0]), core::rad_to_mgon(s[1]),
                                                 core::rad_to_mgon(s[2])};
  c.lever_arm_m = {v[3], v[4], v[5]};
  c.lever_arm_sigma_m = std::array<double, 3>{s[3], s[4], s[5]};
  // Only an adjustment with image observations has a sigma0 in um (two-step-corr has none).
  if (estimate.sigma0_um > 0.0) c.sigma0_um = estimate.sigma0_um;
  c.parameters = estimate.parameters;
  c.correlation_names = calibration_parameter_names();
  c.correlation.resize(36);
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      c.correlation[static_cast<std::size_t>(6 * a + b)] = estimate.correlation(a, b);
    }
  }
  std::set<int> strips;
  for (const std::string& id : images) {
    const auto it = project.image_index.find(id);
    if (it == project.image_index.end()) {
      throw CalibrationError("calibration: image '" + id + "' is not in the project");
    }
    const int strip = project.images[it->second].strip;
    if (strip > 0) strips.insert(strip);
  }
  c.images = images;
  c.strips.assign(strips.begin(), strips.end());
  c.control_points = control_points;
  c.iterations = estimate.iterations;
  c.converged = estimate.converged;
  c.origin_lat_lon_deg = std::array<double, 2>{project.origin.lat_deg, project.origin.lon_deg};
  c.project = project.folder.string();
  return c;
}

}  // namespace georef::host::calibration
