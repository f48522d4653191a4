// The stochastic model of the navigation (GNSS/INS) errors, shared by every method that weighs the
// navigation: one-step, one-step-corr, two-step-corr (docs/calibration.md).
//
// The error of image i's navigation is the 6-vector, in this order,
//   eps_i = [p_imu east, north, up (m, in L); roll, pitch, heading (rad)]  (nav.csv - true)
// Each component is a first-order Gauss-Markov process in time, independent of the others, with
// the seed's correlation (eq. 4) between two images dt seconds apart:
//   rho(dt) = exp(-|dt| / T),   T of the component's group (0: uncorrelated, white errors):
// the position group's correlation_time_s and the attitude group's attitude_correlation_time_s
// (the same T unless given: GNSS positions and IMU attitude drift on different time scales,
// about 100 s and 300 s).
// The sigmas are nav.csv's per-row sigmas where a row has them (row_sigmas), else `sigma` (the
// seed's manufacturer accuracies by default).
//
// Whitening: along a chain of images in time order (a continuous recording), with
// u_k = eps_k / sigma_k per component, the whitened residuals
//   r_0 = u_0,   r_k = (u_k - rho_k u_(k-1)) / sqrt(1 - rho_k^2)
// have unit covariance exactly: their inverse covariance is tridiagonal in time, so an adjustment
// that uses them costs linear time in the number of images. Images further apart than max_gap_s
// start a new chain (separate recordings are uncorrelated).
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "georef/host/bundle/pose.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::calibration {

struct NavigationErrorModel {
  /// East, north, up (m); roll, pitch, heading (rad); > 0. Default: the seed's manufacturer
  /// accuracies (6 cm, 6 cm, 10 cm; 8, 8, 10 mgon).
  std::array<double, 6> sigma{0.06,
                              0.06,
                              0.10,
                              8e-3 * 3.14159265358979323846 / 200.0,
                              8e-3 * 3.14159265358979323846 / 200.0,
                              10e-3 * 3.14159265358979323846 / 200.0};
  /// nav.csv's own sigmas (all six) replace `sigma` for the rows that have them.
  bool row_sigmas = true;
  /// T (s) of rho = exp(-dt / T), >= 0; 0 makes the errors uncorrelated. The position group's,
  /// and the attitude group's unless attitude_correlation_time_s is given.
  double correlation_time_s = 0.0;
  /// The attitude group's own T (s, >= 0).
  std::optional<double> attitude_correlation_time_s;

  /// T of a component's group (0..2 position, 3..5 attitude).
  [[nodiscard]] double group_correlation_time_s(int component) const {
    return component >= 3 && attitude_correlation_time_s ? *attitude_correlation_time_s
                                                         : correlation_time_s;
  }
  [[nodiscard]] bool correlated() const {
    return group_correlation_time_s(0) > 0.0 || group_correlation_time_s(3) > 0.0;
  }
  /// Consecutive images (in time) further apart than this (s, > 0) are in separate chains.
  double max_gap_s = std::numeric_limits<double>::infinity();
};

/// One-line error for an invalid model (a sigma <= 0 or not finite, T < 0, gap <= 0); empty if ok.
std::string check(const NavigationErrorModel& model);

/// The six sigmas of an image's navigation errors (order above).
std::array<double, 6> navigation_sigma(const project::Image& image,
                                       const NavigationErrorModel& model);

/// rho between two images dt_s apart (s, any sign) of a component's group (0..2 position, 3..5
/// attitude): exp(-|dt| / T); with T = 0, 1 at dt = 0 and 0 elsewhere. The kernel only: whether
/// two images are in the same chain (max_gap_s) is navigation_chains' business.
double navigation_correlation(double dt_s, const NavigationErrorModel& model, int component = 0);

/// One image of a chain: its whitening coefficients.
struct ChainLink {
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::size_t item = 0;         ///< index into the `times` given to navigation_chains
  std::size_t previous = npos;  ///< the previous item of the same chain, npos at a start
  double rho = 0.0;             ///< correlation with `previous` (0 at a start), position group
  double scale = 1.0;           ///< 1 / sqrt(1 - rho^2)
  double attitude_rho = 0.0;    ///< the same for the attitude group
  double attitude_scale = 1.0;
  /// Of a component (0..2 position, 3..5 attitude).
  [[nodiscard]] double rho_of(int component) const { return component < 3 ? rho : attitude_rho; }
  [[nodiscard]] double scale_of(int component) const {
    return component < 3 ? scale : attitude_scale;
  }
};

/// A link's correlation per eps component, for bundle::Problem::add_navigation_observation.
inline bundle::Vector6d rho_of_link(const ChainLink& link) {
  bundle::Vector6d rho;
  for (int c = 0; c < 6; ++c) rho[c] = link.rho_of(c);
  return rho;
}

/// The whitening links of items with exposure times `times_s` (any order): one link per item, in
/// time order. Throws CalibrationError (at.hpp) when two items of a correlated chain have the same
/// time (rho = 1: the errors would be identical).
std::vector<ChainLink> navigation_chains(const std::vector<double>& times_s,
                                         const NavigationErrorModel& model);

}  // namespace georef::host::calibration
