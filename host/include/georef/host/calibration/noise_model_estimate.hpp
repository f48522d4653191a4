// The navigation error model estimated from the data (`--noise-model estimate`,
// docs/calibration.md, "The model estimated from the data").
//
// Both groups (position: east, north, up in L; attitude: roll, pitch, heading) are fitted
// together, by restricted maximum likelihood (REML) on the per-image discrepancies between the
// AT and the navigation:
//   y_i = X_i b + e_i + a_i,
// with, per image i of the AT (time order),
//   position: y_i = p_c_L(AT) - p_imu_L(nav) (m), X_i = R_L_b(nav): b is the lever arm;
//   attitude: y_i = M_i^-1 log(R_b_c^T R_b_L(nav) R_L_c(AT)) (rad), M_i = R_c_b E(roll, pitch) the
//             map of roll/pitch/heading errors to a rotation in c (two_step.hpp), X_i = M_i^-1:
//             b is the boresight's correction; R_b_c the two-step's estimate;
//   e_i the navigation error (navigation_errors.hpp's eps, the group's three components): each
//       component a first-order Gauss-Markov process in time, sigma_c and a common T,
//       rho(dt) = exp(-|dt| / T) along the chains of navigation_chains (max_gap_s);
//   a_i the AT's error of that image, its 6x6 EO covariance mapped like y_i; neighbouring images
//       share tie points and their AT errors correlate, so a_i is modelled as a vector
//       Gauss-Markov chain in time, a_k = Phi_k a_(k-1) + w_k, that reproduces each image's 6x6
//       and the AT's own cross-covariance of consecutive images (from its kept factor).
// The fixed effects b are the mount: REML integrates them out, so that sigma is not biased low by
// the 6 parameters fitted from the same data. The covariance V = S(sigma, T) + D, with S^-1
// block-tridiagonal in time (the whitening of navigation_errors.hpp) and D^-1 block-tridiagonal
// too (the chain's), is never formed: V^-1 = D^-1 - D^-1 M^-1 D^-1 and det V = det S det D det M
// with M = S^-1 + D^-1 block-tridiagonal (6x6 blocks), so one evaluation of the likelihood costs
// O(n).
//
// The fit: the REML profile over each group's T in turn (the six sigmas maximised by Nelder-Mead
// in log sigma) on a grid of T = 0 and 9 values log-spaced from a quarter of the median image
// spacing to 3 times the block's span, refined by golden section; the uncertainty of the sigmas
// from the observed information (numerical Hessian in log sigma, log T), the interval of T where
// twice the log likelihood is within 3.84 of its maximum (95 %, profile likelihood), and the
// p-value of the likelihood-ratio test of white errors (T = 0 is on the boundary: half a chi2(1)).
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <limits>
#include <string>

#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/navigation_errors.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::calibration {

/// One group's estimate.
struct NoiseGroupEstimate {
  std::array<double, 3> sigma{};  ///< m (position) or rad (attitude), > 0
  /// Standard deviation of each sigma's estimate (same unit); NaN where the likelihood is flat
  /// (a sigma at ~0: the AT's own error of that component dwarfs the navigation's).
  std::array<double, 3> sigma_sd{};
  double correlation_time_s = 0.0;     ///< T (s); 0: white
  double correlation_time_sd_s = 0.0;  ///< from the observed information; 0 when T = 0
  /// 95 % profile-likelihood interval of T (s); high is infinity when the likelihood stays
  /// within 3.84 up to the grid's end (the errors look constant over the block).
  double correlation_time_low_s = 0.0;
  double correlation_time_high_s = 0.0;
  double log_likelihood = 0.0;        ///< REML log likelihood at the estimate (constants dropped)
  double white_log_likelihood = 0.0;  ///< at the best sigmas with T = 0
  double p_white = 1.0;               ///< P of the likelihood-ratio test of T = 0
  int evaluations = 0;                ///< likelihood evaluations
};

struct NoiseModelEstimate {
  NoiseGroupEstimate position;  ///< east, north, up (m)
  NoiseGroupEstimate attitude;  ///< roll, pitch, heading (rad)
  std::size_t images = 0;
  std::size_t chains = 0;
  bool at_cross_covariance = false;  ///< the AT's consecutive-image covariances were used
  /// The model to run the methods with: `base` with these sigmas each one standard deviation up
  /// (base's where it is not determined; at least kSigmaFloorFraction of base's; row sigmas off:
  /// the estimate replaces them) and the two correlation times.
  [[nodiscard]] NavigationErrorModel model(const NavigationErrorModel& base) const;
  static constexpr double kSigmaFloorFraction = 0.25;
};

struct NoiseModelEstimateOptions {
  /// Chains as in navigation_chains: images further apart than this (s, > 0) are independent.
  double max_gap_s = std::numeric_limits<double>::infinity();
  /// Model the AT's errors as a chain in time with the AT's own covariance of consecutive images
  /// (needs the AT's kept factor: 6 solves per image); false: independent images.
  bool use_at_cross_covariance = true;
  /// Progress of the profile of the correlation times, at most a line a second (and one before the
  /// AT's cross-covariances, the long part on large blocks); none when empty.
  std::function<void(const std::string& line)> progress;
};

/// Fits both groups on the AT `at` of `project` with the two-step estimate `two_step` of the same
/// AT (its boresight makes the attitude discrepancies small; its lever arm is not used: REML
/// integrates the mount out). CalibrationError when the AT has fewer than 8 images with
/// navigation or no EO covariances.
NoiseModelEstimate estimate_noise_model(const project::Project& project, const AtResult& at,
                                        const TwoStepResult& two_step,
                                        const NoiseModelEstimateOptions& options = {});

/// One line per group for the console and the report: "position: sigma E N U 0.061 0.058 0.097 m
/// (+-0.005 ...), T 104 s (95 %: 61-190 s), white rejected p = 3e-12".
std::string describe(const NoiseModelEstimate& estimate);

}  // namespace georef::host::calibration
