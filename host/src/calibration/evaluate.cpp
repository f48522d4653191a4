#include "georef/host/calibration/evaluate.hpp"

#include <cmath>
#include <optional>
#include <string>

#include "georef/host/bundle/errors.hpp"
#include "georef/host/bundle/forward_intersection.hpp"
#include "georef/host/bundle/navigation.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/one_step.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

InteriorOrientation calibrated_interior(const InteriorOrientation& camera,
                                        const hp::Calibration& calibration) {
  InteriorOrientation io = camera;
  double* const slot[8] = {&io.focal_mm,      &io.x0_mm,         &io.y0_mm,
                           &io.distortion.k1, &io.distortion.k2, &io.distortion.k3,
                           &io.distortion.p1, &io.distortion.p2};
  const std::vector<std::string>& names = interior_parameter_names();
  for (const hp::EstimatedParameter& p : calibration.parameters) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (p.name == names[k]) *slot[k] = p.value;
    }
  }
  if (!(io.focal_mm > 0.0) || !std::isfinite(io.focal_mm)) {
    throw CalibrationError("calibration: parameters: focal: expected > 0 mm, got " +
                           std::to_string(io.focal_mm));
  }
  return io;
}

std::optional<double> calibrated_sync_offset_s(const hp::Calibration& calibration) {
  for (const hp::EstimatedParameter& p : calibration.parameters) {
    if (p.name == "sync_offset") return 1e-3 * p.value;
  }
  return std::nullopt;
}

Evaluation evaluate(const hp::Project& project, const hp::Calibration& calibration,
                    const std::string& method) {
  core::CameraMountModel mount;
  if (const core::ConfigCheck cc = mount.configure(calibration.mount()); !cc.ok()) {
    throw CalibrationError(std::string("calibration: ") + cc.field + ": expected " + cc.expected);
  }
  const InteriorOrientation io = calibrated_interior(project.camera.io, calibration);
  const std::optional<double> dt_s = calibrated_sync_offset_s(calibration);
  Evaluation e;
  std::size_t without_rates = 0;
  for (std::size_t i = 0; i < project.images.size(); ++i) {
    const hp::Image& im = project.images[i];
    if (dt_s && im.v_n_mps && im.omega_b_radps) {
      // The navigation is observed dt late (navigation.hpp: eps' = eps - dt [v; rph rates]):
      // moved back along its velocity and angular rates to the exposure.
      core::RollPitchHeading rph = im.rph;
      const Eigen::Vector3d d_rph = *dt_s * bundle::rph_rate_jacobian(im.rph) * *im.omega_b_radps;
      rph.roll_rad -= d_rph.x();
      rph.pitch_rad -= d_rph.y();
      rph.heading_rad -= d_rph.z();
      const core::CameraPoseLocal c =
          core::camera_pose_local(project.frame, im.imu, core::R_n_b_from_rph(rph), mount);
      bundle::Pose pose;
      pose.p_c_L =
          c.p_c_L - *dt_s * project.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad) * *im.v_n_mps;
      pose.R_L_c = c.R_L_c;
      e.poses.push_back(pose);
    } else {
      if (dt_s) ++without_rates;
      e.poses.push_back(navigation_pose(project, i, mount));
    }
    e.eo.push_back(eo_row(project, i, e.poses.back(), nullptr));
  }
  if (without_rates > 0) {
    e.warnings.push_back("sync offset not applied to " + std::to_string(without_rates) +
                         " image(s) without velocity and body rates in nav.csv");
  }
  // Rays of every ground point.
  std::vector<std::vector<bundle::RayObservation>> rays(project.ground_points.size());
  for (const hp::ImagePoint& ip : project.image_points) {
    const hp::Point& pt = project.points[ip.point];
    if (pt.is_tie() || project.ground_points[pt.ground].role != hp::Role::check) continue;
    bundle::RayObservation r;
    r.image = project.images[ip.image].id;
    r.pose = e.poses[ip.image];
    r.x_mm = ip.x_mm;
    r.y_mm = ip.y_mm;
    r.sigma_um = project.camera.sigma_image_um;
    rays[pt.ground].push_back(r);
  }
  double vpv = 0.0;
  for (std::size_t g = 0; g < project.ground_points.size(); ++g) {
    const hp::GroundPoint& gp = project.ground_points[g];
    if (gp.role != hp::Role::check || rays[g].empty()) continue;
    bundle::Intersection x;
    try {
      x = bundle::intersect_point(io, gp.id, rays[g]);
    } catch (const bundle::InputError& err) {
      throw CalibrationError(err.what());
    }
    if (!x.ok()) {
      e.warnings.push_back("check point '" + gp.id + "' not intersected: " + x.message);
      continue;
    }
    hp::CheckpointRow row;
    row.point = gp.id;
    row.kind = gp.kind;
    row.images = x.rays;
    row.reference_L_m = {gp.p_L.x(), gp.p_L.y(), gp.p_L.z()};
    row.estimated_L_m = {x.p_L.x(), x.p_L.y(), x.p_L.z()};
    e.checkpoints.push_back(row);
    e.image_points += static_cast<std::size_t>(x.rays);
    e.redundancy += x.redundancy;
    vpv += x.sigma0 * x.sigma0 * x.redundancy;
  }
  if (e.redundancy > 0) e.sigma0 = std::sqrt(vpv / static_cast<double>(e.redundancy));
  e.sigma0_um = e.sigma0 * project.camera.sigma_image_um;
  e.summary.method = method;
  e.summary.sigma0_um = e.sigma0_um;
  e.summary.images = project.images.size();
  e.summary.image_points = e.image_points;
  e.summary.control_points = project.control_point_count();
  e.summary.checkpoints = hp::checkpoint_statistics(e.checkpoints);
  return e;
}

}  // namespace georef::host::calibration
