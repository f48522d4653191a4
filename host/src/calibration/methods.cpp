#include "georef/host/calibration/methods.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "georef/core/units.hpp"
#include "georef/host/calibration/report.hpp"

#include "georef/host/calibration/mount_estimate.hpp"
#include "georef/host/calibration/one_step.hpp"
#include "georef/host/calibration/two_step_corr.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

AtOptions method_at_options(const MethodOptions& o) {
  AtOptions at_options;
  at_options.nominal_mount = o.nominal_mount;
  return at_options;
}

bundle::Options method_at_solver(const MethodOptions& o) {
  // The factor is kept for the two-step's propagated covariance (cross-image AT covariances).
  bundle::Options solver = o.solver;
  solver.keep_factor = true;
  solver.compute_pose_covariance = true;  // the two-step weights by the EO covariances
  return solver;
}

namespace {

// The AT of `selected`, computed once per cache.
std::shared_ptr<const AtResult> cached_at(const hp::Project& selected, const MethodOptions& o,
                                          MethodCache* cache) {
  if (cache != nullptr && cache->at) return cache->at;
  auto at =
      std::make_shared<const AtResult>(run_at(selected, method_at_options(o), method_at_solver(o)));
  if (cache != nullptr) cache->at = at;
  return at;
}

// The two-step estimate with diagonal weights (the start of the mount methods), once per cache.
std::shared_ptr<const TwoStepResult> cached_two_step(const hp::Project& selected,
                                                     const AtResult& at, const MethodOptions& o,
                                                     MethodCache* cache) {
  if (cache != nullptr && cache->two_step) return cache->two_step;
  TwoStepOptions ts = o.two_step;
  ts.weights = TwoStepWeights::diagonal;
  ts.navigation_model = o.navigation;
  auto r = std::make_shared<const TwoStepResult>(two_step(selected, at, ts));
  if (cache != nullptr) cache->two_step = r;
  return r;
}

// What calibration.json records of the navigation model a method used.
hp::NavigationModelRecord model_record(const NavigationErrorModel& m) {
  hp::NavigationModelRecord r;
  r.position_sigma_m = std::array<double, 3>{m.sigma[0], m.sigma[1], m.sigma[2]};
  // mgon to 1e-9 (the round trip through radians leaves 8.000000000000002).
  const auto mgon = [](double rad) { return std::round(core::rad_to_mgon(rad) * 1e9) / 1e9; };
  r.attitude_sigma_mgon =
      std::array<double, 3>{mgon(m.sigma[3]), mgon(m.sigma[4]), mgon(m.sigma[5])};
  r.row_sigmas = m.row_sigmas;
  r.correlation_time_s = m.correlation_time_s;
  r.attitude_correlation_time_s = m.group_correlation_time_s(3);
  return r;
}

// The AT's reason for stopping when it is not convergence, else empty.
std::string at_not_converged(const AtResult& at) {
  if (at.solution.termination == bundle::Termination::kConverged) return {};
  return std::string("the AT did not converge (") + bundle::to_string(at.solution.termination) +
         "; " + std::to_string(at.solution.iterations) + " iterations, sigma0 " +
         format_fixed(at.solution.sigma0_um, 1) + " um): " + at.solution.message;
}

std::string at_line(const AtResult& at) {
  return "AT " + std::to_string(at.summary.images) + " images, " +
         std::to_string(at.summary.control_points) + " control points, sigma0 " +
         format_fixed(at.solution.sigma0_um, 2) + " um, " + std::to_string(at.solution.iterations) +
         " iterations";
}

// The images (project ids) and control points (ids) an adjustment used, as two_step's
// to_calibration lists them.
void used_by(const hp::Project& project, const AtResult& at, std::vector<std::string>& images,
             std::vector<std::string>& control) {
  for (const std::size_t i : at.at.project_image) images.push_back(project.images[i].id);
  for (const hp::GroundPoint& g : project.ground_points) {
    if (g.role == hp::Role::control && at.at.problem.point_index(g.id).has_value()) {
      control.push_back(g.id);
    }
  }
}

// The start of a mount method: the given one, or the two-step estimate of the same selection.
core::CameraMount mount_start(const std::string& method, const hp::Project& selected,
                              const MethodOptions& o, MethodCache* cache, std::string& how) {
  if (o.start) {
    how = "given start";
    return *o.start;
  }
  try {
    const std::shared_ptr<const AtResult> at = cached_at(selected, o, cache);
    const std::shared_ptr<const TwoStepResult> ts = cached_two_step(selected, *at, o, cache);
    how = "start: two-step of the same block";
    return to_calibration(selected, *at, *ts, o.nominal_mount.boresight).mount();
  } catch (const CalibrationError& e) {
    throw CalibrationError(method +
                           " starts from the two-step estimate of the same block, which "
                           "failed (" +
                           e.what() +
                           "); give it another start (--start nominal or --start "
                           "calibration.json)");
  }
}

}  // namespace

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names{"at",       "two-step",      "two-step-full",
                                              "one-step", "one-step-corr", "two-step-corr"};
  return names;
}

std::string method_list() {
  std::string out;
  for (const std::string& m : method_names()) out += (out.empty() ? "" : ", ") + m;
  return out;
}

std::vector<std::string> variance_factor_warnings(const MethodRun& run) {
  constexpr double kLow = 0.25, kHigh = 4.0;
  std::vector<std::string> out;
  const std::string advice =
      ": the navigation sigmas (nav.csv's, the --nav-* options or the defaults) do not match the "
      "scatter of the discrepancies, and the calibration's sigmas are off by the square root; "
      "--noise-model estimate fits them";
  if (run.two_step) {
    static const char* kNames[6] = {"lever x",    "lever y",    "lever z",
                                    "rotation x", "rotation y", "rotation z"};
    std::string bad;
    for (int k = 0; k < 6; ++k) {
      const double f = run.two_step->variance_factor[k];
      if (f < kLow || f > kHigh) {
        bad += (bad.empty() ? "" : ", ") + std::string(kNames[k]) + " " + format_fixed(f, 2);
      }
    }
    if (!bad.empty()) {
      out.push_back("the two-step's variance factors are far from 1 (" + bad +
                    "; expected 0.25-4)" + advice);
    }
  } else if (run.method == "two-step-corr" && run.calibration && run.calibration->variance_factor) {
    const double f = *run.calibration->variance_factor * *run.calibration->variance_factor;
    if (f < kLow || f > kHigh) {
      out.push_back("two-step-corr's variance factor is " + format_fixed(f, 2) +
                    " (expected 0.25-4)" + advice);
    }
  }
  return out;
}

MethodRun run_method(const std::string& method, const hp::Project& selected, const MethodOptions& o,
                     MethodCache* cache) {
  const auto& names = method_names();
  if (std::find(names.begin(), names.end(), method) == names.end()) {
    throw CalibrationError("unknown method '" + method + "'; expected one of " + method_list());
  }
  // A private cache when the caller has none: the mount methods reuse the AT of their start.
  MethodCache local;
  if (cache == nullptr) cache = &local;
  const Clock::time_point t0 = Clock::now();
  MethodRun r;
  r.method = method;

  if (method == "at") {
    r.at = cached_at(selected, o, cache);
    r.checkpoints = r.at->checkpoints;
    r.summary = r.at->summary;
    r.sigma0_um = r.at->solution.sigma0_um;
    r.images = r.at->summary.images;
    r.control_points = r.at->summary.control_points;
    r.note = at_line(*r.at) + "; check points from the AT itself";
    r.not_converged = at_not_converged(*r.at);
    r.warnings = r.at->at.warnings;
    r.seconds = seconds_since(t0);
    return r;
  }

  // The model the method runs with: the given one, or the estimate.
  NavigationErrorModel model = o.navigation;
  if (o.estimate_navigation) {
    const std::shared_ptr<const AtResult> at = cached_at(selected, o, cache);
    const std::shared_ptr<const TwoStepResult> ts = cached_two_step(selected, *at, o, cache);
    NoiseModelEstimateOptions eo;
    eo.max_gap_s = o.navigation.max_gap_s;
    eo.progress = o.progress;
    r.noise_model = estimate_noise_model(selected, *at, *ts, eo);
    model = r.noise_model->model(o.navigation);
  }
  const auto record = [&](const NavigationErrorModel& m) {
    hp::NavigationModelRecord rec = model_record(m);
    rec.source = o.estimate_navigation ? "estimated" : "given";
    return rec;
  };

  if (method == "two-step" || method == "two-step-full") {
    r.at = cached_at(selected, o, cache);
    if (method == "two-step" && !o.estimate_navigation) {
      r.two_step = cached_two_step(selected, *r.at, o, cache);
    } else {
      TwoStepOptions ts = o.two_step;
      ts.weights = method == "two-step" ? TwoStepWeights::diagonal : TwoStepWeights::full;
      ts.navigation_model = model;
      r.two_step = std::make_shared<const TwoStepResult>(two_step(selected, *r.at, ts));
    }
    r.calibration = to_calibration(selected, *r.at, *r.two_step, o.nominal_mount.boresight);
    r.sigma0_um = r.at->solution.sigma0_um;
    r.images = r.calibration->images.size();
    r.control_points = r.calibration->control_points.size();
    r.note = at_line(*r.at) + "; two-step " + to_string(r.two_step->weights) + " weights, " +
             std::to_string(r.two_step->iterations) + " iterations" +
             (r.two_step->converged ? "" : " (not converged)") + ", " +
             to_string(r.two_step->covariance) + " covariance" +
             (model.correlated()
                  ? ", navigation T " + format_fixed(model.group_correlation_time_s(0), 0) +
                        " s (position), " + format_fixed(model.group_correlation_time_s(3), 0) +
                        " s (attitude)"
                  : "");
    r.calibration->navigation_model = record(model);
    r.not_converged = at_not_converged(*r.at);
    if (r.not_converged.empty() && !r.two_step->converged) {
      r.not_converged = "the two-step estimate did not converge (" +
                        std::to_string(r.two_step->iterations) + " iterations)";
    }
    r.warnings = r.at->at.warnings;
    r.seconds = seconds_since(t0);
    return r;
  }

  std::string how;
  const core::CameraMount start = mount_start(method, selected, o, cache, how);
  if (cache->release_at_after_start && (method == "one-step" || method == "one-step-corr")) {
    cache->at.reset();
  }
  NavigationErrorModel navigation = model;
  if (method == "one-step") {
    navigation.correlation_time_s = 0.0;
    navigation.attitude_correlation_time_s = std::nullopt;
  } else if (!o.estimate_navigation) {
    navigation.correlation_time_s = o.correlation_time_s;
    navigation.attitude_correlation_time_s = o.attitude_correlation_time_s;
  }
  std::vector<std::string> images, control;
  if (method == "one-step" || method == "one-step-corr") {
    OneStepOptions os;
    os.navigation = navigation;
    os.at.nominal_mount = o.nominal_mount;
    os.solver = o.solver;
    os.sync_offset = o.sync_offset;
    os.strip_drift = o.strip_drift;
    os.lever_prior_b_m = o.lever_prior_b_m;
    os.lever_prior_sigma_m = o.lever_prior_sigma_m;
    os.self_calibration = o.self_calibration;
    OneStepResult one = one_step(selected, start, os);
    used_by(selected, one.at, images, control);
    r.calibration =
        to_calibration(selected, one.estimate, images, control, o.nominal_mount.boresight);
    r.calibration->navigation_model = record(navigation);
    r.sigma0_um = one.estimate.sigma0_um;
    r.note = method + ": " + std::to_string(one.estimate.iterations) + " iterations" +
             (one.estimate.converged ? "" : " (not converged)") + ", sigma0 " +
             format_fixed(one.estimate.sigma0_um, 2) + " um; " + how;
    if (!one.estimate.converged) {
      r.not_converged = "the " + method + " adjustment did not converge (" +
                        std::to_string(one.estimate.iterations) + " iterations, sigma0 " +
                        format_fixed(one.estimate.sigma0_um, 1) + " um)";
    }
    r.warnings = one.at.at.warnings;
    if (method == "one-step" && r.noise_model &&
        (r.noise_model->position.p_white < 1e-3 || r.noise_model->attitude.p_white < 1e-3)) {
      r.warnings.push_back(
          "the estimated navigation errors are correlated in time (T " +
          format_fixed(r.noise_model->position.correlation_time_s, 0) + " s position, " +
          format_fixed(r.noise_model->attitude.correlation_time_s, 0) +
          " s attitude): one-step takes them as white and its sigmas are too optimistic; use "
          "--method one-step-corr");
    }
    for (const std::string& p : one.poorly_determined) {
      r.warnings.push_back("poorly determined: " + p);
    }
    r.at = std::make_shared<const AtResult>(std::move(one.at));
  } else {  // two-step-corr
    r.at = cached_at(selected, o, cache);
    TwoStepCorrOptions tc;
    tc.navigation = navigation;
    tc.solver = o.solver;
    const TwoStepCorrResult corr = two_step_corr(selected, *r.at, start, tc);
    used_by(selected, *r.at, images, control);
    r.calibration =
        to_calibration(selected, corr.estimate, images, control, o.nominal_mount.boresight);
    r.calibration->navigation_model = record(navigation);
    // Its own adjustment has discrepancies only: its sigma0 is unitless; the image observations'
    // sigma0 is the AT's it started from.
    r.calibration->variance_factor = corr.estimate.sigma0;
    r.calibration->sigma0_um = r.at->solution.sigma0_um;
    r.sigma0_um = corr.estimate.sigma0_um;
    r.note = at_line(*r.at) + "; two-step-corr T " +
             format_fixed(navigation.group_correlation_time_s(0), 0) + " s (position), " +
             format_fixed(navigation.group_correlation_time_s(3), 0) + " s (attitude), " +
             std::to_string(corr.chains) + " chains, " + std::to_string(corr.estimate.iterations) +
             " iterations" + (corr.estimate.converged ? "" : " (not converged)") + ", sigma0 " +
             format_fixed(corr.estimate.sigma0, 3) + "; " + how;
    r.not_converged = at_not_converged(*r.at);
    if (r.not_converged.empty() && !corr.estimate.converged) {
      r.not_converged = "the two-step-corr estimate did not converge (" +
                        std::to_string(corr.estimate.iterations) + " iterations)";
    }
    r.warnings = r.at->at.warnings;
  }
  r.images = images.size();
  r.control_points = control.size();
  r.seconds = seconds_since(t0);
  return r;
}

}  // namespace georef::host::calibration
