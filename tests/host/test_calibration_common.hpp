// Shared by the calibration tests: a Project built in memory from a Simulation (no file rounding,
// so noise-free data are exact), and small helpers.
#pragma once

#include <string>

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

}  // namespace georef::host::calibration::testing
