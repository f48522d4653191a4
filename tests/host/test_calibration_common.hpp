// Shared by the calibration tests: a Project built in memory from a Simulation (no file rounding,
// so noise-free data are exact), and small helpers.
#pragma once

#include <string>

#include "georef/host/bundle/navigation.hpp"
#include "georef/host/calibration/mount_estimate.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/simulate.hpp"

namespace georef::host::calibration::testing {

inline project::Project project_from_simulation(const project::Simulation& sim) {
  namespace hp = project;
  hp::Project p;
  p.folder = "sim";
  p.camera = sim.config.camera;
  p.camera.sigma_image_um = sim.config.image_sigma_um > 0.0 ? sim.config.image_sigma_um : 5.0;
  p.origin = sim.origin;
  p.frame = sim.frame;
  for (const hp::SimImage& im : sim.images) p.images.push_back(im.nav);
  for (const hp::SimPoint& sp : sim.points) {
    hp::Point pt;
    pt.id = sp.id;
    if (sp.kind != hp::PointKind::tie) {
      hp::GroundPoint g;
      g.id = sp.id;
      g.position = sp.surveyed;
      g.p_L = sim.frame.local_from_geodetic(sp.surveyed);
      g.kind = sp.kind == hp::PointKind::agcp ? "AGCP" : "NGCP";
      g.role = sp.control ? hp::Role::control : hp::Role::check;
      if (sp.sigma_en_m > 0.0) g.sigma_en_m = sp.sigma_en_m;
      if (sp.sigma_u_m > 0.0) g.sigma_u_m = sp.sigma_u_m;
      pt.ground = p.ground_points.size();
      p.ground_points.push_back(g);
    }
    p.points.push_back(pt);
  }
  for (const hp::SimObservation& o : sim.observations) {
    p.image_points.push_back(hp::ImagePoint{o.image, o.point, o.x_mm, o.y_mm});
  }
  hp::reindex(p);
  return p;
}

/// The increment from the true mount to `estimate` (bundle/navigation.hpp's order: lever (m),
/// then the boresight's dphi (rad)).
inline bundle::Vector6d mount_error(const bundle::Mount& estimate, const core::CameraMount& truth) {
  const bundle::Mount t = to_bundle_mount(truth);
  bundle::Vector6d d;
  d.head<3>() = estimate.lever_b - t.lever_b;
  d.tail<3>() = bundle::rotation_log(t.R_b_c.transpose() * estimate.R_b_c);
  return d;
}

}  // namespace georef::host::calibration::testing
