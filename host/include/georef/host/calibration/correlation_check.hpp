// Are the navigation errors correlated in time? (docs/calibration.md, "Checks that warn"). The
// plain methods (two-step, one-step) weigh the navigation of every image as independent; with
// errors correlated over minutes (GNSS positions: T about 100 s; IMU attitude: T about 300 s)
// their sigmas are several times too small. The test looks at the two-step's discrepancies (AT
// minus navigation through the estimated mount, two_step.hpp's ImageDiscrepancy) in time order
// within each strip.
//
// Neighbouring images share tie points, so their AT errors, and with them their discrepancies,
// are correlated even when the navigation's are white (measured on pavia: 0.1-0.6 at the next
// image). Images that share no point are correlated through the AT only weakly: the test uses
// the lags k0 and k0 + 1, k0 the smallest lag at which fewer than 10 % of the pairs of a strip
// share an image point (2-3 on a 60 % overlap). For each component c of the six (lever x, y, z;
// rotation x, y, z), standardised over the block, and each of the two lags k,
//   s_ck = sum z_i z_(i+k)   (the n_k pairs of the same strip k images apart),
// which under white navigation errors is ~N(0, n_k) (unit-variance products, no two of which
// share a factor); rho_ck = s_ck / n_k is the autocorrelation, and the statistic
//   Q = sum_c sum_k s_ck^2 / n_k
// is compared with chi2(12): p < alpha warns.
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::calibration {

struct CorrelationCheckOptions {
  double alpha = 1e-3;  ///< false-alarm probability of the test, (0, 1)
};

struct CorrelationCheck {
  bool tested = false;  ///< false: too few pairs (< 20 at a lag), nothing said
  int lag = 0;          ///< k0 (images)
  double lag_s = 0.0;   ///< its median time span (s)
  /// rho_ck per component (lever x, y, z; rotation x, y, z), at k0 and k0 + 1.
  std::array<std::array<double, 2>, 6> rho{};
  std::array<std::size_t, 2> pairs{};
  double statistic = 0.0;  ///< Q
  int dof = 12;
  double p_value = 1.0;  ///< P(chi2(dof) > Q)
  bool correlated = false;
  /// One line when correlated, empty otherwise.
  std::string warning;
};

/// The test on the two-step discrepancies of `project` (the project the two-step ran on). The
/// warning is about `method`, whose sigmas assume white navigation errors.
CorrelationCheck check_navigation_correlation(const project::Project& project,
                                              const TwoStepResult& two_step,
                                              const std::string& method,
                                              const CorrelationCheckOptions& options = {});

/// P(chi2(dof) > x) for an even dof (closed form), x >= 0.
double chi2_survival_even(double x, int dof);

}  // namespace georef::host::calibration
