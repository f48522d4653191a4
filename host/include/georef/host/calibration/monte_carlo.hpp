// Monte Carlo of a calibration on the project's own geometry (docs/calibration.md, "georef
// montecarlo"): are the sigmas a method reports for this block honest under this noise model?
//
// The truth is the project itself, made consistent: the AT of the project gives the cameras'
// poses and the points' coordinates, the two-step estimate the mount, and the navigation that
// mount implies (p_imu = p_c - R_L_b lever_b, R_L_b = R_L_c R_b_c^T) is the true navigation.
// Each run perturbs a copy of the project:
//  - every image point (of the AT): the projection of its true point, plus N(0, sigma_image_um)
//    per coordinate;
//  - every ground point: its true coordinates plus N(0, its survey sigma) per axis;
//  - every image's navigation: position (east, north, up) and attitude (roll, pitch, heading)
//    errors with the model's sigmas (nav.csv's row sigmas where given, else the model's), white
//    or first-order Gauss-Markov along each strip's time with `correlation_time_s`
//    (e_k = rho e_(k-1) + sqrt(1 - rho^2) sigma w, rho = exp(-dt / T));
// and runs the method on it (methods.hpp's run_method, the same as `georef calibrate`). Per
// parameter: the RMS of the errors against the truth, the mean of the reported sigmas, their
// ratio (honest: about 1), and the share of errors beyond 3 sigma (honest: 0.3 %).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "georef/host/calibration/methods.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::calibration {

struct MonteCarloOptions {
  std::string method = "two-step";
  MethodOptions method_options;  ///< what the method runs with (as `calibrate` would)
  int runs = 30;                 ///< >= 2
  std::uint64_t seed = 1;
  /// The true navigation errors: sigmas (nav.csv's row sigmas where a row has them, else these)
  /// and the correlation time (s, >= 0; 0: white).
  NavigationErrorModel truth;
};

struct MonteCarloParameter {
  std::string name;             ///< boresight_omega ... lever_z
  std::string unit;             ///< mgon or m
  double truth = 0.0;           ///< deg for the boresight, m for the lever arm
  double rms_error = 0.0;       ///< unit
  double mean_error = 0.0;      ///< unit
  double mean_sigma = 0.0;      ///< unit, as the method reported it
  double ratio = 0.0;           ///< rms_error / mean_sigma
  double beyond_3_sigma = 0.0;  ///< share of runs with |error| > 3 reported sigma
  /// RMS of error / reported sigma over the runs (honest: about 1); with sigmas that vary from
  /// run to run (an estimated noise model) the fairer figure than `ratio`.
  double rms_z = 0.0;
};

/// With MethodOptions::estimate_navigation: the estimated model against the truth's, over the
/// runs whose estimate succeeded. Components: east, north, up (m); roll, pitch, heading (rad).
struct MonteCarloNoiseRecovery {
  int runs = 0;
  std::array<double, 6> truth_sigma{};
  std::array<double, 6> mean_sigma{};     ///< mean of the estimated sigmas
  std::array<double, 6> spread_sigma{};   ///< their standard deviation over the runs
  std::array<double, 6> mean_sigma_sd{};  ///< mean of the reported sigma_sd (honest: ~ spread)
  std::array<double, 2> truth_T_s{};      ///< position, attitude
  std::array<double, 2> median_T_s{};     ///< median of the estimated T
  std::array<double, 2> low_quartile_T_s{}, high_quartile_T_s{};
  /// Share of runs whose 95 % interval of T holds the truth (honest: ~0.95).
  std::array<double, 2> T_interval_coverage{};
  std::array<double, 2> white_rejected{};  ///< share of runs with p_white < 0.01
};

/// One run: its errors and reported sigmas (unit of each parameter), and the estimated model.
struct MonteCarloRun {
  bool ok = false;  ///< false: the method failed or did not converge
  std::array<double, 6> error{};
  std::array<double, 6> sigma{};
  std::optional<NoiseModelEstimate> noise_model;
};

struct MonteCarloResult {
  int runs = 0;
  int failed = 0;  ///< runs whose method failed or did not converge
  std::array<MonteCarloParameter, 6> parameters;
  double truth_misfit_m = 0.0;  ///< the truth's own check: camera pose from the navigation (m)
  std::optional<MonteCarloNoiseRecovery> noise_recovery;
  std::vector<MonteCarloRun> run_records;  ///< in run order
};

/// Runs the Monte Carlo. `on_run` (optional) after each run (1-based run, runs). Throws
/// CalibrationError when the project's own AT or two-step fails (no truth to build).
MonteCarloResult monte_carlo(const project::Project& project, const MonteCarloOptions& options,
                             const std::function<void(int, int)>& on_run = {});

}  // namespace georef::host::calibration
