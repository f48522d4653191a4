#include "georef/host/calibration/evaluate.hpp"

#include <cmath>

#include "georef/host/bundle/errors.hpp"
#include "georef/host/bundle/forward_intersection.hpp"
#include "georef/host/calibration/at.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

Evaluation evaluate(const hp::Project& project, const hp::Calibration& calibration,
                    const std::string& method) {
  core::CameraMountModel mount;
  if (const core::ConfigCheck cc = mount.configure(calibration.mount()); !cc.ok()) {
    throw CalibrationError(std::string("calibration: ") + cc.field + ": expected " + cc.expected);
  }
  Evaluation e;
  for (std::size_t i = 0; i < project.images.size(); ++i) {
    e.poses.push_back(navigation_pose(project, i, mount));
    e.eo.push_back(eo_row(project, i, e.poses.back(), nullptr));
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
      x = bundle::intersect_point(project.camera.io, gp.id, rays[g]);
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
