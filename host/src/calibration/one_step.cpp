#include "georef/host/calibration/one_step.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <utility>

#include "georef/core/units.hpp"
#include "georef/host/calibration/report.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

namespace {

// The calibration.json names of the parameters, in MountEstimate::value order.
const char* const kParameterLabel[6] = {"boresight omega", "boresight phi", "boresight kappa",
                                        "lever x",         "lever y",       "lever z"};

// Lines naming what the block determines poorly: a mount sigma above the navigation's own a
// priori accuracy of the matching component (the calibration would then add more error than the
// navigation has), and correlations above 0.9 (two parameters the block cannot tell apart).
std::vector<std::string> poorly_determined(const MountEstimate& e,
                                           const NavigationErrorModel& model) {
  std::vector<std::string> out;
  // Boresight omega/phi/kappa against roll/pitch/heading; lever x/y/z against the position
  // sigmas (horizontal for x and y, vertical for z; the body axes are near those directions in
  // level flight).
  const double limit[6] = {model.sigma[3],
                           model.sigma[4],
                           model.sigma[5],
                           std::max(model.sigma[0], model.sigma[1]),
                           std::max(model.sigma[0], model.sigma[1]),
                           model.sigma[2]};
  for (int k = 0; k < 6; ++k) {
    if (!(e.sigma[static_cast<std::size_t>(k)] > limit[k])) continue;
    const bool angle = k < 3;
    out.push_back(std::string(kParameterLabel[k]) + ": sigma " +
                  format_fixed(angle ? core::rad_to_mgon(e.sigma[static_cast<std::size_t>(k)])
                                     : 100.0 * e.sigma[static_cast<std::size_t>(k)],
                               2) +
                  (angle ? " mgon" : " cm") + " exceeds the navigation's own " +
                  format_fixed(angle ? core::rad_to_mgon(limit[k]) : 100.0 * limit[k], 2) +
                  (angle ? " mgon" : " cm"));
  }
  for (int a = 0; a < 6; ++a) {
    for (int b = a + 1; b < 6; ++b) {
      const double r = e.correlation(a, b);
      if (std::abs(r) <= 0.9) continue;
      out.push_back(std::string(kParameterLabel[a]) + " and " + kParameterLabel[b] +
                    ": correlation " + format_fixed(r, 3));
    }
  }
  return out;
}

// The strip drift unknowns (OneStepOptions::strip_drift): one block per strip of the AT's images.
struct StripBlocks {
  std::vector<int> numbers;                  // the strips in block order
  std::vector<std::int32_t> block_of_image;  // per AT image; -1: none
};

// Adds a strip drift block per strip, at the strip's mid time.
StripBlocks add_strip_drifts(const hp::Project& project, AtProblem& at,
                             const OneStepOptions& options, const std::string& method) {
  StripBlocks strips;
  strips.block_of_image.assign(at.project_image.size(), -1);
  if (options.strip_drift == StripDrift::none) return strips;
  std::map<int, std::pair<double, double>> span;  // strip -> first, last exposure time
  for (const std::size_t pi : at.project_image) {
    const hp::Image& im = project.images[pi];
    if (im.strip <= 0) {
      throw CalibrationError(method + ": nav.csv line " + std::to_string(im.line) + ": image " +
                             im.id +
                             " has no strip number (the strip drift needs the strip column)");
    }
    auto [it, fresh] = span.try_emplace(im.strip, im.time_s, im.time_s);
    if (!fresh) {
      it->second.first = std::min(it->second.first, im.time_s);
      it->second.second = std::max(it->second.second, im.time_s);
    }
  }
  std::map<int, std::int32_t> block_of_strip;
  for (const auto& [strip, t] : span) {
    block_of_strip[strip] = static_cast<std::int32_t>(
        at.problem.add_strip_drift("strip " + std::to_string(strip), 0.5 * (t.first + t.second),
                                   options.strip_drift == StripDrift::shift_and_drift));
    strips.numbers.push_back(strip);
  }
  for (std::size_t i = 0; i < at.project_image.size(); ++i) {
    strips.block_of_image[i] = block_of_strip[project.images[at.project_image[i]].strip];
  }
  return strips;
}

// Adds the navigation of every image as an observation of its pose through the mount, along the
// chains (a chain's previous link is always added before it).
void add_navigation(const hp::Project& project, AtProblem& at, const OneStepOptions& options,
                    const std::string& method, const std::vector<ChainLink>& links,
                    const std::vector<std::int32_t>& strip_block) {
  for (const ChainLink& link : links) {
    const std::size_t pi = at.project_image[link.item];
    const hp::Image& im = project.images[pi];
    bundle::NavigationFix fix;
    fix.p_imu_L = project.imu_L(pi);
    fix.rph = im.rph;
    fix.R_L_n = project.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad);
    const std::array<double, 6> sigma = navigation_sigma(im, options.navigation);
    const bundle::Vector6d sigma_v = Eigen::Map<const bundle::Vector6d>(sigma.data());
    bundle::NavigationExtras extras;
    extras.strip = strip_block[link.item];
    extras.time_s = im.time_s;
    if (options.sync_offset) {
      if (!im.v_n_mps || !im.omega_b_radps) {
        throw CalibrationError(method + ": nav.csv line " + std::to_string(im.line) + ": image " +
                               im.id +
                               " has no velocity and body rates (the sync offset needs vn_mps, "
                               "ve_mps, vd_mps and the angular-rate columns)");
      }
      bundle::Vector6d rate;
      rate << im.v_n_mps->y(), im.v_n_mps->x(), -im.v_n_mps->z(),
          bundle::rph_rate_jacobian(im.rph) * *im.omega_b_radps;
      extras.rate = rate;
    }
    const std::string previous = link.previous == ChainLink::npos
                                     ? std::string()
                                     : project.images[at.project_image[link.previous]].id;
    at.problem.add_navigation_observation(im.id, fix, sigma_v, previous, rho_of_link(link), extras);
  }
}

// Set-up: the mount (with the lever prior), the sync offset, the interior unknowns and the strip
// drift on top of the AT's problem, then the navigation of every image in time order. Returns
// the strip drift blocks.
StripBlocks set_up(const hp::Project& project, const core::CameraMount& start,
                   const OneStepOptions& options, const std::string& method, AtProblem& at) {
  std::vector<double> times_s;
  times_s.reserve(at.project_image.size());
  for (const std::size_t pi : at.project_image) times_s.push_back(project.images[pi].time_s);
  const std::vector<ChainLink> links = navigation_chains(times_s, options.navigation);
  StripBlocks strips;
  try {
    at.problem.add_mount(to_bundle_mount(start));
    if (options.lever_prior_b_m) {
      if (!(options.lever_prior_sigma_m > 0.0) || !std::isfinite(options.lever_prior_sigma_m)) {
        throw CalibrationError(method + ": the lever prior's sigma must be > 0 m");
      }
      bundle::Mount observed = to_bundle_mount(start);
      observed.lever_b = *options.lever_prior_b_m;
      constexpr double kFree = std::numeric_limits<double>::infinity();
      bundle::Vector6d sigma;
      sigma << options.lever_prior_sigma_m, options.lever_prior_sigma_m,
          options.lever_prior_sigma_m, kFree, kFree, kFree;
      at.problem.add_mount_prior(observed, sigma);
    }
    if (options.sync_offset) at.problem.add_sync_offset(0.0);
    bool self_calibration = false;
    for (bool e : options.self_calibration) self_calibration = self_calibration || e;
    if (self_calibration) at.problem.add_interior_unknowns(options.self_calibration);
    strips = add_strip_drifts(project, at, options, method);
    add_navigation(project, at, options, method, links, strips.block_of_image);
  } catch (const bundle::InputError& e) {
    throw CalibrationError(method + ": " + e.what());
  }
  return strips;
}

// Solve: the adjustment; a failure or a lever arm beyond +-100 m is an error.
bundle::Solution solve_one_step(const AtProblem& at, const OneStepOptions& options,
                                const std::string& method) {
  bundle::Solution solution = bundle::solve(at.problem, options.solver);
  if (!solution.ok()) {
    std::string hint;
    if (solution.termination == bundle::Termination::kNoProgress ||
        solution.termination == bundle::Termination::kNotPositiveDefinite) {
      hint =
          " (start it from the two-step estimate: from a poor start the lever arm can jump to "
          "metres)";
    }
    throw CalibrationError(method + " failed: " + solution.message + hint);
  }
  if (!solution.mount || !(solution.mount->lever_b.cwiseAbs().maxCoeff() <= 100.0)) {
    throw CalibrationError(method +
                           " diverged: the lever arm left +-100 m (start it from the two-step "
                           "estimate; check the navigation's sigmas and the control)");
  }
  return solution;
}

// The interior orientation's estimated parameters, and the correlation of focal and lever z.
void add_interior_parameters(const bundle::Solution& solution, const OneStepOptions& options,
                             MountEstimate& estimate) {
  const InteriorOrientation& io = *solution.interior;
  const double value[8] = {io.focal_mm,      io.x0_mm,         io.y0_mm,         io.distortion.k1,
                           io.distortion.k2, io.distortion.k3, io.distortion.p1, io.distortion.p2};
  const char* const unit[8] = {"mm", "mm", "mm", "mm^-2", "mm^-4", "mm^-6", "mm^-1", "mm^-1"};
  for (std::size_t k = 0; k < 8; ++k) {
    if (!options.self_calibration[k]) continue;
    const int kk = static_cast<int>(k);
    estimate.parameters.push_back({interior_parameter_names()[k], value[k],
                                   std::sqrt(solution.cov_interior(kk, kk)), unit[k]});
  }
  if (options.self_calibration[0]) {
    const double r = solution.cov_mount_interior(2, 0) /
                     std::sqrt(solution.cov_mount(2, 2) * solution.cov_interior(0, 0));
    estimate.parameters.push_back({"correlation_focal_lever_z", r, std::nullopt, "1"});
  }
}

// The shift (and drift) of every strip.
void add_strip_parameters(const bundle::Solution& solution, const OneStepOptions& options,
                          const std::vector<int>& strip_numbers, MountEstimate& estimate) {
  const char* const axis[3] = {"e", "n", "u"};
  for (std::size_t k = 0; k < strip_numbers.size(); ++k) {
    const bundle::Vector6d& v = solution.strip_drift[k];
    const bundle::Matrix6d& c = solution.cov_strip_drift[k];
    const std::string strip = "_strip_" + std::to_string(strip_numbers[k]);
    for (int a = 0; a < 3; ++a) {
      estimate.parameters.push_back(
          {std::string("shift_") + axis[a] + strip, v(a), std::sqrt(c(a, a)), "m"});
    }
    if (options.strip_drift != StripDrift::shift_and_drift) continue;
    for (int a = 0; a < 3; ++a) {
      estimate.parameters.push_back(
          {std::string("drift_") + axis[a] + strip, v(3 + a), std::sqrt(c(3 + a, 3 + a)), "m/s"});
    }
  }
}

// Results: the mount estimate with its covariance and the further parameters.
MountEstimate estimate_of(const bundle::Solution& solution, const OneStepOptions& options,
                          const std::string& method, const std::vector<int>& strip_numbers) {
  MountEstimate estimate;
  estimate.method = method;
  estimate.mount = *solution.mount;
  estimate.cov = solution.cov_mount;
  estimate.sigma0 = solution.sigma0;
  estimate.sigma0_um = solution.sigma0_um;
  estimate.redundancy = solution.redundancy;
  estimate.iterations = solution.iterations;
  estimate.converged = solution.termination == bundle::Termination::kConverged;
  estimate.message = solution.message;
  fill_parameters(estimate);
  if (solution.sync_offset_s) {
    estimate.parameters.push_back(
        {"sync_offset", 1e3 * *solution.sync_offset_s, 1e3 * solution.sigma_sync_offset_s, "ms"});
  }
  if (solution.interior) add_interior_parameters(solution, options, estimate);
  add_strip_parameters(solution, options, strip_numbers, estimate);
  return estimate;
}

}  // namespace

const std::vector<std::string>& interior_parameter_names() {
  static const std::vector<std::string> names{"focal", "x0", "y0", "k1", "k2", "k3", "p1", "p2"};
  return names;
}

OneStepResult one_step(const hp::Project& project, const core::CameraMount& start,
                       const OneStepOptions& options) {
  if (const std::string bad = check(options.navigation); !bad.empty()) {
    throw CalibrationError("one-step: " + bad);
  }
  const bool correlated = options.navigation.correlated();
  const std::string method = correlated ? "one-step-corr" : "one-step";
  AtOptions at_options = options.at;
  at_options.nominal_mount = start;
  AtProblem at = build_at_problem(project, at_options);
  if (at.project_image.size() < 2) throw CalibrationError(method + ": fewer than 2 images");

  const StripBlocks strips = set_up(project, start, options, method, at);
  bundle::Solution solution = solve_one_step(at, options, method);
  MountEstimate estimate = estimate_of(solution, options, method, strips.numbers);
  OneStepResult r{at_result(project, std::move(at), std::move(solution)), std::move(estimate), {}};
  r.at.summary.method = method;
  r.poorly_determined = poorly_determined(r.estimate, options.navigation);
  return r;
}

}  // namespace georef::host::calibration
