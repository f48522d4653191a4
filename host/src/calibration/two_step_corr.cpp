#include "georef/host/calibration/two_step_corr.hpp"

#include <string>

#include "georef/core/rotation.hpp"
#include "georef/host/bundle/errors.hpp"
#include "georef/host/bundle/problem.hpp"

namespace georef::host::calibration {

namespace hp = host::project;
using bundle::Matrix6d;
using bundle::Vector6d;

TwoStepCorrResult two_step_corr(const hp::Project& project, const AtResult& at,
                                const core::CameraMount& start, const TwoStepCorrOptions& options) {
  const bundle::Solution& s = at.solution;
  const std::size_t n = s.poses.size();
  if (n < 2) throw CalibrationError("two-step-corr: the AT has fewer than 2 images");
  if (s.cov_pose.size() != n) throw CalibrationError("two-step-corr: the AT has no EO covariances");
  if (at.at.project_image.size() != n) {
    throw CalibrationError("two-step-corr: the AT's image map does not match its solution");
  }
  if (const std::string e = check(options.navigation); !e.empty()) {
    throw CalibrationError("two-step-corr: " + e);
  }

  // Exposure times in AT order, and their Gauss-Markov chains (time order).
  std::vector<double> times_s(n);
  for (std::size_t i = 0; i < n; ++i) times_s[i] = project.images[at.at.project_image[i]].time_s;
  const std::vector<ChainLink> links = navigation_chains(times_s, options.navigation);

  // The Gauss-Markov form: no points; each image's pose an unknown held by its AT EO (pose prior)
  // and by its navigation through the mount. The images' names are the project ids.
  bundle::Problem problem(project.camera.io);
  std::vector<std::size_t> nav_of_image(n, 0);  // AT index -> navigation observation index
  try {
    for (std::size_t i = 0; i < n; ++i) {
      const std::string& id = project.images[at.at.project_image[i]].id;
      problem.add_image(id, s.poses[i]);
      problem.add_pose_prior(id, s.poses[i], s.cov_pose[i]);
    }
    problem.add_mount(to_bundle_mount(start));
    for (std::size_t k = 0; k < links.size(); ++k) {
      const ChainLink& link = links[k];
      const std::size_t pi = at.at.project_image[link.item];
      const hp::Image& im = project.images[pi];
      const bundle::NavigationFix fix{project.imu_L(pi), im.rph,
                                      project.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad)};
      const std::array<double, 6> sigma = navigation_sigma(im, options.navigation);
      const Vector6d sigma_v = Eigen::Map<const Vector6d>(sigma.data());
      const std::string previous = link.previous == ChainLink::npos
                                       ? std::string()
                                       : project.images[at.at.project_image[link.previous]].id;
      problem.add_navigation_observation(im.id, fix, sigma_v, previous, rho_of_link(link));
      nav_of_image[link.item] = k;
    }
  } catch (const bundle::InputError& e) {
    throw CalibrationError(std::string("two-step-corr: ") + e.what());
  }

  bundle::Options solver = options.solver;
  solver.compute_covariance = true;  // the mount's covariance is the result
  solver.compute_point_covariance = false;
  const bundle::Solution sol = bundle::solve(problem, solver);
  if (!sol.ok()) throw CalibrationError("two-step-corr: " + sol.message);
  if (!sol.mount) throw CalibrationError("two-step-corr: the adjustment returned no mount");

  TwoStepCorrResult r;
  MountEstimate& e = r.estimate;
  e.method = "two-step-corr";
  e.mount = *sol.mount;
  e.cov = 0.5 * (sol.cov_mount + sol.cov_mount.transpose());
  e.sigma0 = sol.sigma0;
  e.sigma0_um = 0.0;  // no image observations in this adjustment
  e.redundancy = sol.redundancy;
  e.iterations = sol.iterations;
  e.converged = sol.termination == bundle::Termination::kConverged;
  e.message = sol.message;
  fill_parameters(e);

  r.poses = sol.poses;  // the Problem's images are in AT order
  r.navigation_residuals.resize(n, Vector6d::Zero());
  if (sol.navigation_residuals.size() == n) {
    for (std::size_t i = 0; i < n; ++i) {
      r.navigation_residuals[i] = sol.navigation_residuals[nav_of_image[i]];
    }
  }
  for (const ChainLink& link : links) r.chains += link.previous == ChainLink::npos ? 1u : 0u;
  return r;
}

}  // namespace georef::host::calibration
