// Data snooping (Baarda): iterated tests on the image observations and the ground control of the
// AT, with the redundancy matrices of the bundle adjustment. See docs/data-snooping.md.
//
// Each iteration (test round) adjusts the block and tests every observation, an image point's two
// photo coordinates together and a control point's east, north and up together (the joint test,
// the default):
//   T = v_w^T R^+ v_w,   v_w = v / sigma (whitened residual, v = computed - observed),
//   R = (Q_vv P) block of the observation (2x2 for an image point,
//       bundle::Solution::image_redundancy_matrix; 3x3 for a control point, I - W Q_pp W^T)
// sigma the A PRIORI standard deviation (camera.json's sigma_image_um; the survey sigmas), R^+
// the pseudo-inverse on R's eigen-directions with eigenvalue >= min_redundancy; the number of
// these is the test's degrees of freedom, and under H0 (no blunder, right sigmas) T ~ chi2(dof).
// This is Baarda's test with the a priori variance factor, not Pope's tau with sigma0 a
// posteriori (docs/data-snooping.md says why). Tests of different dof are compared through their
// p-value, expressed as the equivalent |w| of a 1-D two-sided test (w with erfc(w/sqrt 2) = p):
// an observation is above critical when that equivalent w > critical_w, i.e. p < alpha =
// erfc(critical_w / sqrt 2), so a good observation is rejected with probability alpha whatever
// its dof (0.1 % at 3.29). A 1-D test is the w-test itself: w_eq = |w| = sqrt(T).
// An eigen-direction with eigenvalue < min_redundancy cannot be tested (a blunder along it hides
// in the unknowns): it is reported as untestable; an observation with no testable direction is
// never rejected. SnoopingOptions::joint = false gives the per-component w-test instead
// (w = v / (sigma sqrt(r)) on each coordinate, r the diagonal of R; a point rejected by its
// largest |w|: ~2 alpha per good image point).
//
// The observation with the largest equivalent w above critical_w is rejected and the AT re-run: an
// image point (x and y together) is removed from the project; a control point becomes a check
// point (its surveyed coordinates stay for the check-point comparison, its image points stay).
// An image point goes together with the other rays of its point that it cannot be told from
// (SnoopingOptions::inseparable_correlation: with the whitened cross-redundancy R_ji of
// bundle::Solution::image_cross_redundancy, the blunder b estimated for ray i shows in ray j's
// test with noncentrality (R_ji b)^T R_jj^+ (R_ji b), against b^T R_ii b in its own). To
// keep it fast, further observations are rejected in the same iteration when their equivalent w is
// at least batch_factor * critical_w AND no more significant observation above critical_w
// (rejected or not) touches them: shares their image or point, or is touched so itself (a
// blunder's echo is largest in the observations of its own point and image; see
// docs/data-snooping.md); after local_maxima_after rounds, the same below batch_factor *
// critical_w. batch_factor = infinity gives the textbook one-at-a-time procedure. The rounds after
// the first adjust the previous problem minus its rejections from the previous solution (2-4
// Gauss-Newton steps instead of 5, no forward intersections); the result is always run_at of the
// cleaned project.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::calibration {

/// Critical value of |w|: alpha = erfc(3.35 / sqrt 2) = 0.0008 per tested observation (chi2(2)
/// critical 14.26), a little below Baarda's classical 0.001 (3.29). Iterating rejects a few good
/// observations more than alpha (echoes of blunders near them, ~0.005-0.013 % of the good ones,
/// docs/data-snooping.md), and 0.0008 keeps the total at or below 0.1 %.
inline constexpr double kDefaultCriticalW = 3.35;

struct SnoopingOptions {
  /// Equivalent w above this rejects (unitless, > 0; the two-sided N(0, 1) quantile of the chosen
  /// alpha: alpha = erfc(critical_w / sqrt 2), critical_w_of_alpha() the other way).
  double critical_w = kDefaultCriticalW;
  /// Eigen-directions of an observation's redundancy matrix (joint) or components (per
  /// component) whose redundancy is below this are not tested (unitless, in [0, 1)).
  double min_redundancy = 0.05;
  /// Several rejections per iteration only at w_eq >= batch_factor * critical_w (>= 1; infinity:
  /// one at a time). See the header comment for the other condition.
  double batch_factor = 2.0;
  /// After this many rounds (>= 0), also reject in the same round every observation above
  /// critical_w that no more significant observation above critical_w touches (shares its image
  /// or point, or is touched so itself; rejected or not), in rounds where nothing is at
  /// batch_factor * critical_w: a blunder's echoes are in the observations of its image and
  /// point and less significant than the blunder. Without it a large block with hundreds of
  /// observations just above the critical value takes a round for each. Not from the start,
  /// because it rejects more of the marginal ones (docs/data-snooping.md). Ignored when
  /// batch_factor is infinity.
  int local_maxima_after = 30;
  /// The joint test per observation (chi2 with 2 dof for an image point, up to 3 for a control
  /// point); false: Baarda's w-test on each coordinate separately (the earlier procedure).
  bool joint = true;
  /// The largest number of test rounds (>= 1). When the last one still has |w| > critical_w,
  /// the result is its AT, with nothing rejected after it (SnoopingResult::converged false).
  int max_iterations = 500;
  /// Test the control points too (otherwise only the image points).
  bool test_control = true;
  /// Inseparable rays: when an image point is rejected, every other ray of its point whose
  /// residuals would show the estimated blunder as strongly as its own (correlation rho >= this,
  /// unitless, in (0, 1]; > 1: never) is rejected with it. The test cannot tell which of the two
  /// is wrong (a two-ray point; two rays of a point whose residuals are perfectly correlated), so
  /// rejecting one leaves the blunder in the block half of the time. See Rejection::correlation.
  double inseparable_correlation = 0.99;
};

enum class SnoopedKind { image_point, control_point };
const char* to_string(SnoopedKind kind);

/// One rejected observation, with the test values of the iteration that rejected it.
struct Rejection {
  int iteration = 0;  ///< 1-based test round whose residuals rejected it
  SnoopedKind kind = SnoopedKind::image_point;
  std::string image;  ///< image id; empty for a control point
  std::string point;  ///< point id
  /// The tested component with the largest |w| (r >= min_redundancy when there is one): x, y
  /// (image); e, n, u (control). With the joint test it only describes the observation.
  char component = 'x';
  double w = 0.0;         ///< its w = v / (sigma sqrt(r)) (signed, unitless)
  double redundancy = 0;  ///< its redundancy number r (the diagonal element of R)
  /// Its residual v = computed - observed: um for an image point, m for a control axis.
  double residual = 0.0;
  double sigma = 0.0;  ///< its a priori sigma, same unit as residual
  /// The test that rejected it: "joint" (T = v_w^T R^+ v_w against chi2(dof)) or "w" (the
  /// per-component w-test, T = w^2, dof 1).
  std::string test = "joint";
  int dof = 0;                ///< degrees of freedom of the test (1..3)
  double statistic = 0.0;     ///< T (unitless)
  double p_value = 0.0;       ///< P(chi2(dof) > T)
  double w_equivalent = 0.0;  ///< the 1-D |w| of the same p-value, compared with critical_w
  /// Rejected with another ray of its point that the test could not tell it from (its test
  /// values above are its own, and may be below critical): that ray's image, empty otherwise.
  std::string inseparable_from;
  /// Then rho = sqrt(lambda_j / lambda_i): how much of that ray's estimated blunder this ray's
  /// test sees (its noncentrality lambda_j against the rejected ray's own lambda_i; unitless,
  /// 0..1); 0 otherwise.
  double correlation = 0.0;
};

/// An observation component that cannot be tested in the final AT. Joint test: an eigen-direction
/// of the observation's redundancy matrix with eigenvalue < min_redundancy, named by the axis it
/// is closest to (its largest component), `redundancy` the eigenvalue. Per component: a component
/// with r < min_redundancy.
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
  std::size_t tested = 0;          ///< degrees of freedom tested (components, per component)
  std::size_t untestable = 0;      ///< directions (components) not tested
  std::size_t above_critical = 0;  ///< tested observations with w_eq > critical_w
  double max_abs_w = 0.0;          ///< the largest w_eq (|w| per component; 0 when none)
  /// "image 12 point 4711 chi2(2) 45.1" / "control A17 chi2(3) 20.3" / "image 12 point 4711 y"
  /// (per component); empty when none.
  std::string worst;
  std::size_t rejected = 0;  ///< observations rejected after this run
  double seconds = 0.0;      ///< wall time of the run and the tests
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
  double max_abs_w = 0.0;  ///< the largest w_eq of the last run
};

/// Snoops `project` (already selected; its AT as run_at builds it). Throws CalibrationError on an
/// invalid option (one line naming it) and when an AT fails (prefixed "data snooping iteration
/// N: "), e.g. when the rejections leave an image with too few points. `solver` is used with
/// covariances switched on (the redundancy numbers need the point covariances); on_iteration, when
/// set, gets one SnoopingIteration per test round.
SnoopingResult snoop(const project::Project& project, const AtOptions& at_options = {},
                     const bundle::Options& solver = {}, const SnoopingOptions& options = {},
                     const std::function<void(const SnoopingIteration&)>& on_iteration = {});

// The statistics of the tests (closed forms; exposed for the tests and the measurements).

/// ln erfc(x) for x >= 0, accurate far in the tail (an asymptotic series beyond x = 26).
double log_erfc(double x);
/// alpha of a two-sided 1-D test with critical |w|: erfc(w / sqrt 2) (3.29 -> 0.001).
double alpha_of_critical_w(double critical_w);
/// The inverse: the w with erfc(w / sqrt 2) = alpha, alpha in (0, 1].
double critical_w_of_alpha(double alpha);
/// ln P(chi2(dof) > t), t >= 0, dof >= 1 (closed forms: dof 2 is -t / 2).
double chi2_log_survival(double t, int dof);
/// The chi2(dof) quantile with P(chi2(dof) > c) = alpha: dof 1 critical_w_of_alpha^2, dof 2
/// -2 ln alpha (closed form), others solved on chi2_log_survival.
double chi2_critical(double alpha, int dof);
/// The equivalent 1-D w of a p-value given as ln p (<= 0): w >= 0 with ln erfc(w / sqrt 2) = ln p.
double equivalent_w(double log_p);
/// P(chi2'(dof, lambda) > t), the noncentral chi-square's survival: the power of the test of
/// critical value t against a blunder of noncentrality lambda (b_w^T R b_w for a whitened
/// blunder b_w of the observation).
double noncentral_chi2_survival(double t, int dof, double lambda);

/// The joint test of one observation.
struct JointTest {
  int dof = 0;             ///< eigen-directions tested (0: untestable)
  double statistic = 0.0;  ///< T = sum over them of (u_i^T v_w)^2 / lambda_i
  double log_p = 0.0;      ///< ln P(chi2(dof) > T) (0 when dof = 0)
  /// The eigen-directions not tested: eigenvalue and the index of the axis closest to it.
  std::vector<std::pair<double, int>> untestable;
};
/// `v_w` the whitened residuals, `R` their redundancy matrix (symmetric, eigenvalues in [0, 1];
/// size 1..3).
JointTest joint_test(const Eigen::VectorXd& v_w, const Eigen::MatrixXd& R, double min_redundancy);

/// rejected.csv (docs/project-folder.md): one row per rejection. Throws WriteError.
const char* rejected_csv_header();
void write_rejected_csv(const std::filesystem::path& path, const std::vector<Rejection>& rows);
/// untestable.csv: one row per untestable component of the final AT. Throws WriteError.
const char* untestable_csv_header();
void write_untestable_csv(const std::filesystem::path& path, const std::vector<Untestable>& rows);

}  // namespace georef::host::calibration
