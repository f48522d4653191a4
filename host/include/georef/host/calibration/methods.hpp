// The calibration methods by name: one entry point for `georef experiment` (and, later,
// `georef calibrate --method`), so that every command runs a method the same way
// (docs/calibration.md, docs/experiment.md).
//
// Methods (method_names()):
//   at             the reference AT alone: no calibration; its own adjusted check points are the
//                  result (the seed's "reference AT" rows), sigma0 the AT's
//   two-step       AT + weighted mean of the per-image discrepancies, diagonal weights (seed)
//   two-step-full  the same with the AT's full 6x6 EO covariances as weights
//   one-step       the AT with the mount as unknown and the navigation as observations
//                  (one_step.hpp), uncorrelated navigation errors
//   one-step-corr  the same, navigation errors correlated in time (T = correlation_time_s)
//   two-step-corr  the two-step model with time-correlated navigation errors (two_step_corr.hpp)
// The last three start from MethodOptions::start, or by default from the two-step estimate of
// the same selection (from zero the lever arm "can jump to metres", seed).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/navigation_errors.hpp"
#include "georef/host/calibration/noise_model_estimate.hpp"
#include "georef/host/calibration/one_step.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/results.hpp"

namespace georef::host::calibration {

/// Every method name run_method knows, in the order above.
const std::vector<std::string>& method_names();
/// "at, two-step, ..." for messages.
std::string method_list();

/// bundle::Options with compute_point_covariance off: what the methods need (the EO covariances,
/// the global blocks'), not the points' 3x3 nor the redundancy numbers.
inline bundle::Options without_point_covariance() {
  bundle::Options o;
  o.compute_point_covariance = false;
  return o;
}

struct MethodOptions {
  /// The mount of the AT's initial poses (default boresight (180, 0, 180) deg, lever 0); omega
  /// and kappa of the result are given within +-180 deg of its boresight.
  core::CameraMount nominal_mount;
  /// The navigation error model, the one every method uses (two-step: the navigation's part of
  /// its weights and covariance, with the model's correlation times; one-step: white, the
  /// model's sigmas; the -corr methods: the sigmas with `correlation_time_s` below).
  NavigationErrorModel navigation;
  /// Estimate the model from the data first (noise_model_estimate.hpp, on the AT and the two-step
  /// of the selection) and run the method with it: its sigmas (row sigmas off) and, but for the
  /// one-step, its correlation times. The estimate is in MethodRun::noise_model.
  bool estimate_navigation = false;
  /// Progress lines of the work that is not an adjustment (the noise-model estimate); none when
  /// empty. The adjustments report through solver.on_iteration.
  std::function<void(const std::string& line)> progress;
  /// T (s, > 0) of one-step-corr and two-step-corr (rho = exp(-dt / T), seed eq. 4): the
  /// position group's, and the attitude group's unless attitude_correlation_time_s is given.
  double correlation_time_s = 600.0;
  std::optional<double> attitude_correlation_time_s;
  /// Two-step options; `weights` is set by the method name.
  TwoStepOptions two_step;
  /// Start of one-step, one-step-corr and two-step-corr; nullopt: the two-step estimate (diagonal
  /// weights) of the same selection.
  std::optional<core::CameraMount> start;
  /// The further parameters of one-step and one-step-corr (one_step.hpp): sync offset, strip
  /// shift/drift, a measured lever arm.
  bool sync_offset = false;
  StripDrift strip_drift = StripDrift::none;
  std::optional<Eigen::Vector3d> lever_prior_b_m;
  double lever_prior_sigma_m = 0.01;
  std::array<bool, 8> self_calibration{};  ///< focal, x0, y0, k1, k2, k3, p1, p2
  /// Of every adjustment (AT, one-step, two-step-corr): tolerances, progress callback. No point
  /// covariances or redundancy numbers by default: only data snooping uses them (it asks for
  /// them itself), and at 10,000 images they cost 1-2 s per adjustment.
  bundle::Options solver = without_point_covariance();
};

/// Work that methods on the same selection share (the AT, the two-step start). Pass the same
/// cache only for the same `selected` project and the same nominal mount and solver options.
/// The AT options and solver options the methods' AT is made with: an AT made with these (by
/// remove_gross_errors, gross_errors.hpp) may go into MethodCache::at.
AtOptions method_at_options(const MethodOptions& o);
bundle::Options method_at_solver(const MethodOptions& o);

struct MethodCache {
  std::shared_ptr<const AtResult> at;
  std::shared_ptr<const TwoStepResult> two_step;  ///< diagonal weights
  /// A command that runs one method sets this: a one-step method then lets go of the AT (its
  /// problem and kept factor, about 0.4 GB at 10,000 images) once it has its start, before its
  /// own adjustment. A cache shared by several methods (an experiment) keeps it.
  bool release_at_after_start = false;
};

struct MethodRun {
  std::string method;
  /// The estimated calibration (calibration.json's content); nullopt for "at".
  std::optional<project::Calibration> calibration;
  /// "at" only: the AT's check points (adjusted vs surveyed, roles of `selected`) and summary.
  std::vector<project::CheckpointRow> checkpoints;
  std::optional<project::Summary> summary;
  /// A-posteriori sigma0 of the method's own adjustment (um): the AT's for at and the two-step
  /// methods, the one-step bundle's, 0 for two-step-corr (it has no image observations).
  double sigma0_um = 0.0;
  std::size_t images = 0;          ///< images the method used
  std::size_t control_points = 0;  ///< control points the method used
  std::string note;                ///< one line: what ran, iterations, start
  /// Why the method's adjustment (or the AT it starts from) did not converge, one line; empty
  /// when it did. A result with a reason here must not be handed over as a calibration.
  std::string not_converged;
  std::vector<std::string> warnings;
  /// The estimated navigation model (MethodOptions::estimate_navigation).
  std::optional<NoiseModelEstimate> noise_model;
  double seconds = 0.0;  ///< wall time of this call (cached work is not counted again)
  std::shared_ptr<const AtResult> at;             ///< the AT used (at, two-step*, *-corr start)
  std::shared_ptr<const TwoStepResult> two_step;  ///< two-step and two-step-full: the estimate
};

/// Warnings (one line each) when a method's variance factors are far from 1 (outside 0.25-4: the
/// sigmas off by more than a factor 2): the navigation model does not match the scatter of the
/// discrepancies. The two-step's per component, two-step-corr's one (its sigma0 squared).
std::vector<std::string> variance_factor_warnings(const MethodRun& run);

/// Runs `method` on `selected` (a project already cut to the calibration block, with the control
/// roles of the run). CalibrationError (one line) for an unknown method (listing the known ones),
/// a method not built in, or a failing adjustment; `cache` (may be null) is read and filled.
MethodRun run_method(const std::string& method, const project::Project& selected,
                     const MethodOptions& options, MethodCache* cache = nullptr);

}  // namespace georef::host::calibration
