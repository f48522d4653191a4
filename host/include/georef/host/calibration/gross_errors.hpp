// Gross errors out before the adjustment that matters (docs/calibration.md, "Gross errors"): a
// robust first pass over the AT of a project, so that a blunder of millimetres to metres in image
// space (a mistyped coordinate, a wrong point id, a swapped image) is named and left out instead
// of dragging the least-squares solution, and the calibration with it. Data snooping (--snoop,
// data_snooping.hpp) then tests what is left at the precision of the block.
//
// The pass:
//  1. The AT by least squares (the same problem and solver options as run_at). When it converged
//     and no image point's residual is beyond the cut (below), the block is clean: the AT is
//     handed back for reuse and nothing else is done (no cost on clean data).
//  2. Otherwise iteratively reweighted least squares per image point, r = |v| (the 2-D
//     residual, um), s the robust scale of one coordinate: median(|v|) / 1.1774 (the median of a
//     Rayleigh distribution is sigma sqrt(2 ln 2)). Each round adjusts from the last solution
//     (from the navigation start when the least-squares AT did not converge) with the image
//     sigmas divided by sqrt(w). First Huber weights, w = min(1, k s / r), k = 1.345, until no
//     weight moves by more than 0.01 (at most max_rounds): a convex loss, which no blunder can
//     lead into a wrong minimum; then 3 rounds of Cauchy weights, w = 1 / (1 + (r / (c s))^2),
//     c = 2.385, under which a blunder's weight goes to zero (both constants give 95 % efficiency
//     at the normal).
//  3. The gross errors: image points whose robust residual exceeds cut * max(s, sigma a priori)
//     (cut 8 by default: far beyond any Gaussian tail, P(r > 8 s) = exp(-32) per point; and
//     not below the camera's own sigma, so that an over-optimistic block cannot cut good data).
//     They are removed from the project and listed, each with the other ray of its point when the
//     point has only two (which of two rays is wrong cannot be told).
// Control points are not screened here (data snooping tests them).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::calibration {

struct GrossErrorOptions {
  bool enabled = true;
  /// Cut, in robust scales (and at least this many a priori sigmas); > 0.
  double cut = 8.0;
  /// Huber constant k (in robust scales); > 0.
  double huber_k = 1.345;
  /// Cauchy constant c (in robust scales); > 0.
  double cauchy_c = 2.385;
  /// Huber rounds at most (>= 1); then 3 Cauchy rounds.
  int max_rounds = 10;
};

/// One image point left out.
struct GrossError {
  std::string image;
  std::string point;
  double x_mm = 0.0;  ///< the measured coordinates
  double y_mm = 0.0;
  double residual_um = 0.0;  ///< |v| in the robust solution (2-D)
  double scale_um = 0.0;     ///< the robust scale s it was judged against
  /// Left out with the gross error of the only other ray of its point (that ray's image): a
  /// point of two rays cannot tell which is wrong. Empty for a gross error of its own.
  std::string inseparable_from;
};

struct GrossErrorResult {
  project::Project project;  ///< the input less the gross errors
  std::vector<GrossError> removed;
  /// The AT of the input by least squares when the block was clean (nothing removed, converged):
  /// the AT a method would run next, to be reused. Empty otherwise.
  std::optional<AtResult> clean_at;
  int rounds = 0;         ///< reweighting rounds run (0: clean at the first look)
  double scale_um = 0.0;  ///< the final robust scale of one image coordinate
  bool least_squares_converged = false;
};

/// Screens `project` (already selected). `solver` as for run_at (the clean AT is made with it).
/// Throws CalibrationError as run_at does when the AT cannot be built or solved at all.
GrossErrorResult remove_gross_errors(const project::Project& project, const AtOptions& at_options,
                                     const bundle::Options& solver,
                                     const GrossErrorOptions& options = {});

/// `project` without the image points in `removed` (by image and point id; those of images or
/// points it does not have are ignored): the whole block gets the selection's gross errors out.
project::Project without_gross_errors(const project::Project& project,
                                      const std::vector<GrossError>& removed);

/// gross_errors.csv (docs/project-folder.md): one row per image point left out, those outside the
/// format (`left_out` lines of the project, reason outside-format) and those of the robust pass
/// (reason robust-residual). Written atomically.
void write_gross_errors_csv(const std::filesystem::path& path,
                            const std::vector<project::LeftOutImagePoint>& outside_format,
                            const std::vector<GrossError>& removed);

/// One line per gross error ("image 'A' point 'P' at (x, y) mm: residual R um = N x the robust
/// scale S um: left out").
std::string describe(const GrossError& e);

}  // namespace georef::host::calibration
