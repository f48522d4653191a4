#include "georef/host/calibration/at.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/errors.hpp"
#include "georef/host/bundle/forward_intersection.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

bundle::Pose navigation_pose(const hp::Project& project, std::size_t image,
                             const core::CameraMountModel& mount) {
  const hp::Image& im = project.images[image];
  const core::CameraPoseLocal c =
      core::camera_pose_local(project.frame, im.imu, core::R_n_b_from_rph(im.rph), mount);
  bundle::Pose pose;
  pose.p_c_L = c.p_c_L;
  pose.R_L_c = c.R_L_c;
  return pose;
}

namespace {

// Initial coordinates of the points that are not control. With a nominal boresight ~0.7 deg off
// the true one, rays of images taken at the same place in opposite directions (a strip flown back
// and forth) diverge by ~1.3 deg and their intersection can land behind the cameras; so a point
// whose rays' largest angle is below kMinStartAngleDeg (or whose intersection fails) starts at the
// mean of its rays' intersections with the plane z = the ground points' mean height in L.
constexpr double kMinStartAngleDeg = 5.0;
// A point that is not control and whose projection centres see it under a largest angle below
// this (e.g. seen only by the two passes of a strip flown back and forth) has no depth: left out.
constexpr double kMinBaseAngleDeg = 2.0;

std::optional<Eigen::Vector3d> initial_point(const InteriorOrientation& io, const std::string& name,
                                             const std::vector<bundle::RayObservation>& rays,
                                             double z_ground) {
  bundle::IntersectionOptions xo;
  xo.min_intersection_angle_deg = kMinStartAngleDeg;
  const bundle::Intersection x = bundle::intersect_point(io, name, rays, xo);
  if (x.ok()) return x.p_L;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const bundle::RayObservation& r : rays) {
    const Eigen::Vector3d d =
        r.pose.R_L_c * Eigen::Vector3d(r.x_mm - io.x0_mm, r.y_mm - io.y0_mm, -io.focal_mm);
    if (std::abs(d.z()) < 1e-12) continue;
    const double t = (z_ground - r.pose.p_c_L.z()) / d.z();
    if (t <= 0.0) continue;
    sum += r.pose.p_c_L + t * d;
    ++n;
  }
  if (n == 0) return std::nullopt;
  return Eigen::Vector3d(sum / n);
}

double largest_base_angle_deg(const Eigen::Vector3d& p,
                              const std::vector<bundle::RayObservation>& rays) {
  double best = 0.0;
  for (std::size_t a = 0; a < rays.size(); ++a) {
    const Eigen::Vector3d u = (p - rays[a].pose.p_c_L).normalized();
    for (std::size_t b = a + 1; b < rays.size(); ++b) {
      const Eigen::Vector3d v = (p - rays[b].pose.p_c_L).normalized();
      best = std::max(best, std::atan2(u.cross(v).norm(), u.dot(v)));
    }
  }
  return core::rad_to_deg(best);
}

}  // namespace

AtProblem build_at_problem(const hp::Project& project, const AtOptions& options) {
  core::CameraMountModel mount;
  if (const core::ConfigCheck cc = mount.configure(options.nominal_mount); !cc.ok()) {
    throw CalibrationError(std::string("nominal mount: ") + cc.field + ": expected " + cc.expected);
  }
  AtProblem at(project.camera.io);
  const InteriorOrientation& io = project.camera.io;
  const double sigma_um = project.camera.sigma_image_um;
  try {
    std::vector<bundle::Pose> poses(project.images.size());
    for (std::size_t i = 0; i < project.images.size(); ++i) {
      poses[i] = navigation_pose(project, i, mount);
    }
    double z_sum = 0.0;
    for (const hp::GroundPoint& g : project.ground_points) z_sum += g.p_L.z();
    const double z_ground = project.ground_points.empty()
                                ? 0.0
                                : z_sum / static_cast<double>(project.ground_points.size());
    std::vector<std::vector<bundle::RayObservation>> rays(project.points.size());
    for (const hp::ImagePoint& ip : project.image_points) {
      bundle::RayObservation r;
      r.image = project.images[ip.image].id;
      r.pose = poses[ip.image];
      r.x_mm = ip.x_mm;
      r.y_mm = ip.y_mm;
      r.sigma_um = sigma_um;
      rays[ip.point].push_back(r);
    }
    // Which points take part, and their initial coordinates.
    std::vector<bool> use_point(project.points.size(), false);
    std::vector<std::optional<Eigen::Vector3d>> start(project.points.size());
    std::vector<std::string> no_depth;  // "tie 'T0328'"
    double no_depth_max_deg = 0.0;
    for (std::size_t j = 0; j < project.points.size(); ++j) {
      const hp::Point& pt = project.points[j];
      const bool control =
          !pt.is_tie() && project.ground_points[pt.ground].role == hp::Role::control;
      if (rays[j].empty()) continue;  // a ground point in no image: nothing to adjust
      if (control) {
        use_point[j] = true;
        continue;
      }
      const std::string what = pt.is_tie() ? "tie" : "check";
      if (rays[j].size() < 2) {
        at.warnings.push_back(what + " point '" + pt.id + "' is in 1 image: left out of the AT");
        continue;
      }
      start[j] = initial_point(io, pt.id, rays[j], z_ground);
      if (!start[j]) {
        at.warnings.push_back(what + " point '" + pt.id +
                              "' has no initial value: left out of the AT");
        continue;
      }
      const double angle = largest_base_angle_deg(*start[j], rays[j]);
      if (angle < kMinBaseAngleDeg) {
        no_depth.push_back(what + " '" + pt.id + "'");
        no_depth_max_deg = std::max(no_depth_max_deg, angle);
        continue;
      }
      use_point[j] = true;
    }
    // One line for all of them (a strip flown back and forth leaves dozens).
    if (!no_depth.empty()) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.2f", no_depth_max_deg);
      std::string list;
      for (std::size_t k = 0; k < no_depth.size(); ++k) {
        if (k == 12) {
          list += ", ... (" + std::to_string(no_depth.size() - k) + " more)";
          break;
        }
        list += (k == 0 ? "" : ", ") + no_depth[k];
      }
      at.warnings.push_back(std::to_string(no_depth.size()) + " point" +
                            (no_depth.size() == 1 ? " is" : "s are") + " seen under at most " +
                            buf + " deg (no depth): left out of the AT: " + list);
    }
    std::vector<std::size_t> per_image(project.images.size(), 0);
    for (const hp::ImagePoint& ip : project.image_points) {
      if (use_point[ip.point]) ++per_image[ip.image];
    }
    for (std::size_t i = 0; i < project.images.size(); ++i) {
      if (per_image[i] == 0) {
        at.warnings.push_back("image '" + project.images[i].id +
                              "' has no image points: left out of the AT");
        continue;
      }
      at.problem.add_image(project.images[i].id, poses[i]);
      at.project_image.push_back(i);
    }
    if (at.project_image.empty()) throw CalibrationError("no image has image points");
    for (const hp::ImagePoint& ip : project.image_points) {
      if (!use_point[ip.point]) continue;
      const std::size_t before = at.problem.point_count();
      at.problem.add_image_observation(project.images[ip.image].id, project.points[ip.point].id,
                                       ip.x_mm, ip.y_mm, sigma_um);
      if (at.problem.point_count() != before) at.project_point.push_back(ip.point);
      ++at.image_points;
    }
    for (std::size_t j = 0; j < project.points.size(); ++j) {
      if (!use_point[j]) continue;
      const hp::Point& pt = project.points[j];
      if (start[j]) at.problem.set_point_initial(pt.id, *start[j]);
      if (pt.is_tie()) continue;
      const hp::GroundPoint& g = project.ground_points[pt.ground];
      if (g.role != hp::Role::control) continue;
      at.problem.add_control_point(g.id, g.p_L,
                                   g.sigma_en_m.value_or(options.default_control_sigma_en_m),
                                   g.sigma_u_m.value_or(options.default_control_sigma_u_m));
      ++at.control_points;
    }
  } catch (const bundle::InputError& e) {
    throw CalibrationError(e.what());
  }
  return at;
}

SelectedProject read_selected_project(const std::filesystem::path& folder,
                                      const std::vector<int>& strips,
                                      const std::vector<std::string>& images,
                                      const std::vector<std::string>& control,
                                      bool* selection_error) {
  if (selection_error != nullptr) *selection_error = false;
  SelectedProject sp{hp::read_project(folder), {}};
  try {
    if (!control.empty()) sp.full = hp::select_control(sp.full, control);
    sp.selected = sp.full;
    if (!strips.empty()) sp.selected = hp::select_strips(sp.selected, strips);
    if (!images.empty()) sp.selected = hp::select_images(sp.selected, images);
  } catch (const hp::ProjectError&) {
    if (selection_error != nullptr) *selection_error = true;
    throw;
  }
  return sp;
}

hp::EoRow eo_row(const hp::Project& project, std::size_t image, const bundle::Pose& pose,
                 const bundle::Matrix6d* cov) {
  const hp::Image& im = project.images[image];
  hp::EoRow row;
  row.image = im.id;
  row.time_s = im.time_s;
  if (im.strip > 0) row.strip = im.strip;
  row.p_c_L_m = {pose.p_c_L.x(), pose.p_c_L.y(), pose.p_c_L.z()};
  const core::Geodetic g = project.frame.geodetic_from_local(pose.p_c_L);
  row.lat_deg = core::rad_to_deg(g.lat_rad);
  row.lon_deg = core::rad_to_deg(g.lon_rad);
  row.h_m = g.h_ell_m;
  const core::OmegaPhiKappa opk = core::opk_from_R(pose.R_L_c);
  row.opk_deg = {core::rad_to_deg(opk.omega_rad), core::rad_to_deg(opk.phi_rad),
                 core::rad_to_deg(opk.kappa_rad)};
  if (cov != nullptr) {
    const bundle::EoSigmas s = bundle::eo_sigmas(pose.R_L_c, *cov);
    row.sigma_p_m = {s.sigma_p_c_L_m.x(), s.sigma_p_c_L_m.y(), s.sigma_p_c_L_m.z()};
    row.sigma_opk_mgon = {s.sigma_omega_mgon, s.sigma_phi_mgon, s.sigma_kappa_mgon};
  }
  return row;
}

AtResult run_at(const hp::Project& project, const AtOptions& options,
                const bundle::Options& solver) {
  AtProblem at = build_at_problem(project, options);
  bundle::Solution solution = bundle::solve(at.problem, solver);
  return at_result(project, std::move(at), std::move(solution));
}

AtResult at_result(const hp::Project& project, AtProblem at, bundle::Solution solution) {
  if (!solution.ok()) throw CalibrationError("AT failed: " + solution.message);
  AtResult r{std::move(at), std::move(solution), {}, {}, {}};
  const bundle::Solution& s = r.solution;
  const bool have_cov = s.cov_pose.size() == s.poses.size();
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    r.eo.push_back(
        eo_row(project, r.at.project_image[i], s.poses[i], have_cov ? &s.cov_pose[i] : nullptr));
  }
  for (std::size_t j = 0; j < s.points_L.size(); ++j) {
    const hp::Point& pt = project.points[r.at.project_point[j]];
    if (pt.is_tie()) continue;
    const hp::GroundPoint& g = project.ground_points[pt.ground];
    if (g.role != hp::Role::check) continue;
    hp::CheckpointRow row;
    row.point = g.id;
    row.kind = g.kind;
    row.images = static_cast<int>(pt.observations);
    row.reference_L_m = {g.p_L.x(), g.p_L.y(), g.p_L.z()};
    row.estimated_L_m = {s.points_L[j].x(), s.points_L[j].y(), s.points_L[j].z()};
    r.checkpoints.push_back(row);
  }
  r.summary.method = "at";
  r.summary.sigma0_um = s.sigma0_um;
  r.summary.images = s.poses.size();
  r.summary.image_points = r.at.image_points;
  r.summary.control_points = r.at.control_points;
  r.summary.checkpoints = hp::checkpoint_statistics(r.checkpoints);
  return r;
}

}  // namespace georef::host::calibration
