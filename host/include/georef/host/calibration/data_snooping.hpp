// Data snooping (Baarda): iterated w-tests on the image observations and the ground control of
// the AT, with the redundancy numbers of the bundle adjustment. See docs/data-snooping.md.
//
// Each iteration (test round) adjusts the block and tests every observation component on its own:
//   w = v / (sigma * sqrt(r))
// v the residual (computed - observed), sigma its A PRIORI standard deviation (camera.json's
// sigma_image_um for photo coordinates x, y; the survey sigma of a control point's east, north or
// up axis), r its redundancy number (bundle::Solution::image_redundancy / control_redundancy).
// Under H0 (no blunder, right sigmas) each w is N(0, 1): this is Baarda's test with the a priori
// variance factor, not Pope's tau with sigma0 a posteriori (docs/data-snooping.md says why). A good
// image point has two chances: it is rejected with probability ~2 alpha (0.2 % at 3.29).
// A component with r < min_redundancy cannot be tested (its w would divide a tiny residual by a
// tiny number: the blunder hides in the unknowns): it is reported as untestable, never rejected.
//
// The observation with the largest |w| above critical_w is rejected and the AT re-run: an image
// point (x and y together, by the larger of its two |w|) is removed from the project; a control
// point becomes a check point (its surveyed coordinates stay for the check-point comparison, its
// image points stay). To keep it fast, further observations are rejected in the same iteration
// when their |w| is at least batch_factor * critical_w AND they share neither the image nor the
// point with any observation already rejected in this iteration (a blunder's echo is largest in
// the observations of its own point and image; see docs/data-snooping.md). batch_factor =
// infinity gives the textbook one-at-a-time procedure. The rounds after the first adjust the
// previous problem minus its rejections from the previous solution (2-4 Gauss-Newton steps
// instead of 5, no forward intersections); the result is always run_at of the cleaned project.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::calibration {

/// Critical value of |w| for a two-sided test at alpha0 = 0.001 (the standard normal's 0.9995
/// quantile): Baarda's classical choice, with beta0 = 0.80 and lambda0 = 17.07.
inline constexpr double kDefaultCriticalW = 3.29;

struct SnoopingOptions {
  /// |w| above this rejects (unitless, > 0; the two-sided N(0, 1) quantile of the chosen alpha0).
  double critical_w = kDefaultCriticalW;
  /// Components whose redundancy number is below this are not tested (unitless, in [0, 1)).
  double min_redundancy = 0.05;
  /// Several rejections per iteration only at |w| >= batch_factor * critical_w (>= 1; infinity:
  /// one at a time). See the header comment for the other condition.
  double batch_factor = 2.0;
  /// The largest number of test rounds (>= 1). When the last one still has |w| > critical_w,
  /// the result is its AT, with nothing rejected after it (SnoopingResult::converged false).
  int max_iterations = 500;
  /// Test the control points too (otherwise only the image points).
  bool test_control = true;
};

enum class SnoopedKind { image_point, control_point };
const char* to_string(SnoopedKind kind);

/// One rejected observation, with the test values of the iteration that rejected it.
struct Rejection {
  int iteration = 0;  ///< 1-based test round whose residuals rejected it
  SnoopedKind kind = SnoopedKind::image_point;
  std::string image;      ///< image id; empty for a control point
  std::string point;      ///< point id
  char component = 'x';   ///< the component with the largest |w|: x, y (image); e, n, u (control)
  double w = 0.0;         ///< its w (signed, unitless)
  double redundancy = 0;  ///< its redundancy number r
  /// Its residual v = computed - observed: um for an image point, m for a control axis.
  double residual = 0.0;
  double sigma = 0.0;  ///< its a priori sigma, same unit as residual
};

/// An observation component that cannot be tested (r < min_redundancy) in the final AT.
struct Untestable {
  SnoopedKind kind = SnoopedKind::image_point;
  std::string image;  ///< empty for a control point
  std::string point;
  char component = 'x';
  double redundancy = 0.0;
};

/// One line of progress per test round.
struct SnoopingIteration {
  int iteration = 0;  ///< 1-based
  double sigma0_um = 0.0;
  long redundancy = 0;             ///< of the AT
  std::size_t tested = 0;          ///< components tested
  std::size_t untestable = 0;      ///< components with r < min_redundancy
  std::size_t above_critical = 0;  ///< tested components with |w| > critical_w
  double max_abs_w = 0.0;          ///< over the tested components (0 when none)
  std::string worst;               ///< "image 12 point 4711 y" / "control A17 u"; empty when none
  std::size_t rejected = 0;        ///< observations rejected after this run
  double seconds = 0.0;            ///< wall time of the run and the tests
};

struct SnoopingResult {
  project::Project project;  ///< the cleaned project: rejected image points removed, rejected
                             ///< control points turned check points
  AtResult at;               ///< the AT of `project` (the last run)
  std::vector<Rejection> rejections;  ///< in the order they were rejected
  std::vector<Untestable> untestable;
  /// Test rounds. Each round adjusts once; from the second on, the problem is the previous one
  /// minus its rejections, started at its solution (fast), and the round that finds nothing to
  /// reject (or the last allowed one) re-runs run_at on the cleaned project, whose AT is `at`:
  /// AT runs = iterations + 1 at most.
  int iterations = 0;
  bool converged = false;  ///< the last run had no |w| > critical_w
  std::size_t rejected_image_points = 0;
  std::size_t rejected_control_points = 0;
  double max_abs_w = 0.0;  ///< of the last run
};

/// Snoops `project` (already selected; its AT as run_at builds it). Throws CalibrationError on an
/// invalid option (one line naming it) and when an AT fails (prefixed "data snooping iteration
/// N: "), e.g. when the rejections leave an image with too few points. `solver` is used with
/// covariances switched on (the redundancy numbers need the point covariances); on_iteration, when
/// set, gets one SnoopingIteration per test round.
SnoopingResult snoop(const project::Project& project, const AtOptions& at_options = {},
                     const bundle::Options& solver = {}, const SnoopingOptions& options = {},
                     const std::function<void(const SnoopingIteration&)>& on_iteration = {});

/// rejected.csv (docs/project-folder.md): one row per rejection. Throws WriteError.
const char* rejected_csv_header();
void write_rejected_csv(const std::filesystem::path& path, const std::vector<Rejection>& rows);
/// untestable.csv: one row per untestable component of the final AT. Throws WriteError.
const char* untestable_csv_header();
void write_untestable_csv(const std::filesystem::path& path, const std::vector<Untestable>& rows);

}  // namespace georef::host::calibration
