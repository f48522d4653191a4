#include "georef/host/calibration/data_snooping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <unordered_set>
#include <utility>

#include <Eigen/Eigenvalues>

#include "georef/host/project/atomic_write.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

const char* to_string(SnoopedKind kind) {
  return kind == SnoopedKind::image_point ? "image" : "control";
}

double log_erfc(double x) {
  if (x < 26.0) return std::log(std::erfc(x));
  // erfc(x) = exp(-x^2) / (x sqrt(pi)) (1 - 1/(2x^2) + 3/(4x^4) - 15/(8x^6) + ...)
  const double u = 1.0 / (2.0 * x * x);
  return -x * x - std::log(x * std::sqrt(std::numbers::pi)) +
         std::log1p(-u + 3.0 * u * u - 15.0 * u * u * u);
}

double alpha_of_critical_w(double critical_w) {
  return std::erfc(critical_w / std::numbers::sqrt2);
}

double equivalent_w(double log_p) {
  if (!(log_p < 0.0)) return 0.0;
  // f(w) = ln erfc(w / sqrt 2) - ln p is decreasing and concave, and erfc(x) <= exp(-x^2) puts
  // sqrt(-2 ln p) at or beyond the root: Newton converges monotonically from there.
  double w = std::sqrt(-2.0 * log_p);
  for (int k = 0; k < 60; ++k) {
    const double le = log_erfc(w / std::numbers::sqrt2);
    const double slope = -std::sqrt(2.0 / std::numbers::pi) * std::exp(-0.5 * w * w - le);
    const double step = (le - log_p) / slope;
    w = std::max(0.0, w - step);
    if (std::abs(step) <= 1e-13 * std::max(1.0, w)) break;
  }
  return w;
}

double critical_w_of_alpha(double alpha) {
  return equivalent_w(std::log(alpha));
}

namespace {

double log_add(double a, double b) {
  if (a < b) std::swap(a, b);
  return b == -std::numeric_limits<double>::infinity() ? a : a + std::log1p(std::exp(b - a));
}

}  // namespace

double chi2_log_survival(double t, int dof) {
  if (!(t > 0.0)) return 0.0;
  const double x = 0.5 * t;
  // Q(k/2, x): Q(s + 1, x) = Q(s, x) + x^s e^-x / Gamma(s + 1), from Q(1/2, x) = erfc(sqrt x)
  // or Q(1, x) = e^-x.
  double s = dof % 2 == 1 ? 0.5 : 1.0;
  double log_q = dof % 2 == 1 ? log_erfc(std::sqrt(x)) : -x;
  for (; s < 0.5 * dof; s += 1.0) {
    log_q = log_add(log_q, s * std::log(x) - x - std::lgamma(s + 1.0));
  }
  return log_q;
}

double chi2_critical(double alpha, int dof) {
  if (dof == 1) {
    const double w = critical_w_of_alpha(alpha);
    return w * w;
  }
  if (dof == 2) return -2.0 * std::log(alpha);
  const double target = std::log(alpha);
  double lo = 0.0, hi = 1.0;
  while (chi2_log_survival(hi, dof) > target) hi *= 2.0;
  for (int k = 0; k < 200 && hi - lo > 1e-12 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (chi2_log_survival(mid, dof) > target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double noncentral_chi2_survival(double t, int dof, double lambda) {
  if (!(t > 0.0)) return 1.0;
  if (!(lambda > 0.0)) return std::exp(chi2_log_survival(t, dof));
  // Far beyond the critical value the power is 1 to double precision.
  if (std::sqrt(lambda) - std::sqrt(t) > 12.0) return 1.0;
  // sum_j Poisson(j; lambda / 2) P(chi2(dof + 2 j) > t); P(chi2(k + 2) > t) = P(chi2(k) > t) +
  // x^(k/2) e^-x / Gamma(k/2 + 1), x = t / 2.
  const double x = 0.5 * t, m = 0.5 * lambda;
  double q = std::exp(chi2_log_survival(t, dof));
  double total = 0.0;
  const int last = static_cast<int>(m + 12.0 * std::sqrt(m) + 30.0);
  for (int j = 0; j <= last; ++j) {
    const double weight = std::exp(j * std::log(m) - m - std::lgamma(j + 1.0));
    total += weight * q;
    const double s = 0.5 * dof + j;
    q = std::min(1.0, q + std::exp(s * std::log(x) - x - std::lgamma(s + 1.0)));
  }
  return std::min(1.0, total);
}

namespace {

// The eigen-directions of a redundancy block R (symmetrised): f(lambda, u, tested) for each, in
// the eigen-solver's order. Tested: lambda >= min_redundancy (a NaN is untestable too). The one
// rule for the joint test and for the inseparable rays' pseudo-inverse.
template <class Matrix, class F>
void for_each_eigen_direction(const Matrix& R, double min_redundancy, F&& f) {
  const Matrix sym = 0.5 * (R + R.transpose());
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(sym);
  for (Eigen::Index i = 0; i < sym.rows(); ++i) {
    const double lambda = eig.eigenvalues()[i];
    f(lambda, eig.eigenvectors().col(i), lambda >= min_redundancy);
  }
}

}  // namespace

JointTest joint_test(const Eigen::VectorXd& v_w, const Eigen::MatrixXd& R, double min_redundancy) {
  JointTest jt;
  for_each_eigen_direction(R, min_redundancy, [&](double lambda, const auto& u, bool tested) {
    if (!tested) {
      Eigen::Index axis = 0;
      u.cwiseAbs().maxCoeff(&axis);
      // (reported clamped: an eigenvalue of I - q is 0 to rounding when q is 1)
      jt.untestable.emplace_back(std::clamp(lambda, 0.0, 1.0), static_cast<int>(axis));
      return;
    }
    const double z = u.dot(v_w);
    jt.statistic += z * z / lambda;
    ++jt.dof;
  });
  if (jt.dof > 0) jt.log_p = chi2_log_survival(jt.statistic, jt.dof);
  return jt;
}

namespace {

std::string number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", value);
  return buf;
}

void check_options(const SnoopingOptions& o) {
  const auto bad = [](const char* field, const char* expected, double value) {
    throw CalibrationError(std::string("data snooping: ") + field + ": expected " + expected +
                           ", got " + number(value));
  };
  if (!std::isfinite(o.critical_w) || o.critical_w <= 0.0) bad("critical_w", "> 0", o.critical_w);
  if (!(o.min_redundancy >= 0.0 && o.min_redundancy < 1.0)) {
    bad("min_redundancy", "a value in [0, 1)", o.min_redundancy);
  }
  if (!(o.batch_factor >= 1.0)) bad("batch_factor", ">= 1 (or infinity)", o.batch_factor);
  if (o.max_iterations < 1) bad("max_iterations", ">= 1", o.max_iterations);
  if (o.local_maxima_after < 0) bad("local_maxima_after", ">= 0", o.local_maxima_after);
  if (!(o.inseparable_correlation > 0.0)) {
    bad("inseparable_correlation", "> 0 (> 1: never)", o.inseparable_correlation);
  }
}

// One tested observation (image point or control point) of an AT run.
struct Candidate {
  SnoopedKind kind = SnoopedKind::image_point;
  std::size_t index = 0;    // into the problem's image_observations() or control_points()
  std::uint32_t image = 0;  // bundle indices
  std::uint32_t point = 0;
  int component = 0;  // the reported component: 0..1 (x, y) or 0..2 (e, n, u)
  double w = 0.0;     // its w
  double redundancy = 0.0;
  double residual = 0.0;  // um or m
  double sigma = 0.0;     // um or m
  int dof = 0;
  int tested = 0;  // degrees of freedom (joint) or components (per component) tested
  double statistic = 0.0;
  double log_p = 0.0;  // the ordering: the smallest p is the worst
  double w_eq = 0.0;   // computed for the candidates above critical and the worst
  // Set on a ray rejected as inseparable from another (the Rejection fields of that name).
  std::uint32_t inseparable_from_image = 0;
  double correlation = 0.0;
};

// What the inseparability of an image point's rays needs: its whitened residuals and the
// pseudo-inverse of its redundancy block on the tested directions (zero when untestable), and the
// blocks R_ji (the effect of a whitened blunder in this ray on ray j's residuals).
struct RayTest {
  std::optional<Candidate> candidate;  // empty when no direction is testable
  Eigen::Vector2d e = Eigen::Vector2d::Zero();
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d R_pinv = Eigen::Matrix2d::Zero();
  std::vector<std::pair<std::size_t, Eigen::Matrix2d>> partners;  // (j, R_ji)
};

Eigen::Matrix2d tested_pseudo_inverse(const Eigen::Matrix2d& R, double min_redundancy) {
  Eigen::Matrix2d pinv = Eigen::Matrix2d::Zero();
  for_each_eigen_direction(R, min_redundancy, [&](double lambda, const auto& u, bool tested) {
    if (tested) pinv += u * u.transpose() / lambda;
  });
  return pinv;
}

// rho of ray j for the blunder estimated in ray i: b = -R_ii^+ e_i (the whitened blunder that
// explains e_i), lambda_i = b^T R_ii b (= T_i), lambda_j = (R_ji b)^T R_jj^+ (R_ji b); rho =
// sqrt(lambda_j / lambda_i) <= 1 (Cauchy-Schwarz in the metric of Q_vv P). 1: ray j's test
// would show exactly the same blunder signal, so the two hypotheses cannot be told apart.
double inseparability(const RayTest& i, const RayTest& j, const Eigen::Matrix2d& R_ji) {
  const Eigen::Vector2d b = -i.R_pinv * i.e;
  const double lambda_i = b.dot(i.R * b);
  if (!(lambda_i > 0.0)) return 0.0;
  const Eigen::Vector2d u = R_ji * b;
  const double lambda_j = u.dot(j.R_pinv * u);
  return std::sqrt(std::clamp(lambda_j / lambda_i, 0.0, 1.0));
}

constexpr char kImageAxis[2] = {'x', 'y'};
constexpr char kControlAxis[3] = {'e', 'n', 'u'};

struct Tests {
  std::vector<Candidate> above;  // w_eq > critical, worst first
  std::vector<RayTest> rays;     // per image observation
  std::vector<Untestable> untestable;
  std::size_t tested = 0;  // degrees of freedom
  double max_abs_w = 0.0;
  std::string worst;
};

// Orders by significance: the smaller p first, the larger statistic on a tie (p underflow).
bool more_significant(const Candidate& a, const Candidate& b) {
  if (a.log_p != b.log_p) return a.log_p < b.log_p;
  return a.statistic > b.statistic;
}

// Fills a candidate's test from its whitened residuals `e`, their redundancy block R (axes
// `axis[0..k)`) and per-axis v, sigma; returns the untestable directions as axis indices.
template <typename Push>
bool test_observation(Candidate& c, const Eigen::VectorXd& e, const Eigen::MatrixXd& R,
                      const int* axis, const double* v, const double* sigma,
                      const SnoopingOptions& o, Push&& untestable) {
  const auto k = static_cast<int>(e.size());
  // The reported component: the largest |w| among the components with r >= min_redundancy (the
  // largest r when none has).
  int best = -1;
  for (int i = 0; i < k; ++i) {
    if (!(R(i, i) >= o.min_redundancy)) continue;
    const double w = e[i] / std::sqrt(R(i, i));
    if (best < 0 || std::abs(w) > std::abs(c.w)) {
      best = i;
      c.w = w;
    }
  }
  if (o.joint) {
    const JointTest jt = joint_test(e, R, o.min_redundancy);
    for (const auto& [lambda, i] : jt.untestable) untestable(axis[i], lambda);
    if (jt.dof == 0) return false;
    if (best < 0) {
      best = 0;
      for (int i = 1; i < k; ++i) best = R(i, i) > R(best, best) ? i : best;
      c.w = R(best, best) > 0.0 ? e[best] / std::sqrt(R(best, best)) : 0.0;
    }
    c.dof = jt.dof;
    c.tested = jt.dof;
    c.statistic = jt.statistic;
    c.log_p = jt.log_p;
  } else {
    for (int i = 0; i < k; ++i) {
      if (!(R(i, i) >= o.min_redundancy)) untestable(axis[i], R(i, i));  // (NaN too)
    }
    if (best < 0) return false;
    for (int i = 0; i < k; ++i) c.tested += R(i, i) >= o.min_redundancy ? 1 : 0;
    c.dof = 1;
    c.statistic = c.w * c.w;
    c.log_p = chi2_log_survival(c.statistic, 1);
  }
  c.component = axis[best];
  c.redundancy = R(best, best);
  c.residual = v[best];
  c.sigma = sigma[best];
  return true;
}

Tests run_tests(const AtProblem& at, const bundle::Solution& s, const SnoopingOptions& o) {
  const bundle::Problem& problem = at.problem;
  Tests t;
  const auto& obs = problem.image_observations();
  if (s.image_redundancy.size() != obs.size() || s.image_redundancy_matrix.size() != obs.size() ||
      s.control_redundancy.size() != problem.control_points().size()) {
    throw CalibrationError("data snooping: the AT returned no redundancy numbers");
  }
  const double log_alpha = log_erfc(o.critical_w / std::sqrt(2.0));
  std::optional<Candidate> worst;
  const auto consider = [&](const Candidate& c) {
    t.tested += static_cast<std::size_t>(c.tested);
    if (!worst || more_significant(c, *worst)) worst = c;
    if (c.log_p < log_alpha) t.above.push_back(c);
  };
  Eigen::VectorXd e(2);
  Eigen::MatrixXd R(2, 2);
  t.rays.resize(obs.size());
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const bundle::ImageObservation& ob = obs[k];
    const double sigma_um = ob.sigma_mm * 1000.0;
    const double v[2] = {s.image_residuals_mm[k][0] * 1000.0, s.image_residuals_mm[k][1] * 1000.0};
    const double sigma[2] = {sigma_um, sigma_um};
    constexpr int axis[2] = {0, 1};
    e << v[0] / sigma_um, v[1] / sigma_um;
    R = s.image_redundancy_matrix[k];
    Candidate c;
    c.kind = SnoopedKind::image_point;
    c.index = k;
    c.image = ob.image;
    c.point = ob.point;
    RayTest& ray = t.rays[k];
    ray.e = e;
    ray.R = R;
    ray.R_pinv = tested_pseudo_inverse(ray.R, o.min_redundancy);
    if (test_observation(c, e, R, axis, v, sigma, o, [&](int a, double red) {
          t.untestable.push_back({SnoopedKind::image_point, problem.image_name(ob.image),
                                  problem.point_name(ob.point), kImageAxis[a], red});
        })) {
      consider(c);
      ray.candidate = c;
    }
  }
  for (const bundle::Solution::CrossRedundancy& x : s.image_cross_redundancy) {
    t.rays[x.a].partners.emplace_back(x.b, x.R_ab.transpose());  // a's blunder seen by b: R_ba
    t.rays[x.b].partners.emplace_back(x.a, x.R_ab);
  }
  if (o.test_control) {
    const auto& controls = problem.control_points();
    // The control point's redundancy matrix I - W Q_pp W^T from the point covariance (sigma0^2
    // Q_pp); the diagonal alone (the components as independent) when that is not there or does
    // not reproduce control_redundancy.
    const double s2 = s.redundancy > 0 ? s.sigma0 * s.sigma0 : 1.0;
    for (std::size_t k = 0; k < controls.size(); ++k) {
      const bundle::ControlObservation& co = controls[k];
      // build_at_problem's control weights are diagonal (sigma_en, sigma_en, sigma_u), so the
      // whitened components are the L axes; a zero row is a free axis (no observation).
      const Eigen::Vector3d ew = co.sqrt_weight * s.control_residuals_m[k];
      Eigen::Matrix3d full = Eigen::Vector3d(s.control_redundancy[k]).asDiagonal();
      if (co.point < s.cov_point_L_m2.size() && s2 > 0.0) {
        const Eigen::Matrix3d q =
            co.sqrt_weight * (s.cov_point_L_m2[co.point] / s2) * co.sqrt_weight.transpose();
        const Eigen::Matrix3d r = Eigen::Matrix3d::Identity() - 0.5 * (q + q.transpose());
        bool same = true;
        for (int i = 0; i < 3; ++i) {
          if (!co.sqrt_weight.row(i).isZero() &&
              !(std::abs(r(i, i) - s.control_redundancy[k][i]) <= 1e-6)) {
            same = false;
          }
        }
        if (same) full = r;
      }
      int axis[3];
      int n = 0;
      for (int i = 0; i < 3; ++i) {
        if (!co.sqrt_weight.row(i).isZero()) axis[n++] = i;
      }
      if (n == 0) continue;
      Eigen::VectorXd ec(n);
      Eigen::MatrixXd Rc(n, n);
      double v[3], sigma[3];
      for (int i = 0; i < n; ++i) {
        ec[i] = ew[axis[i]];
        v[i] = s.control_residuals_m[k][axis[i]];
        sigma[i] = 1.0 / co.sqrt_weight(axis[i], axis[i]);
        for (int j = 0; j < n; ++j) Rc(i, j) = full(axis[i], axis[j]);
      }
      Candidate c;
      c.kind = SnoopedKind::control_point;
      c.index = k;
      c.point = co.point;
      if (test_observation(c, ec, Rc, axis, v, sigma, o, [&](int a, double red) {
            t.untestable.push_back({SnoopedKind::control_point,
                                    {},
                                    problem.point_name(co.point),
                                    kControlAxis[a],
                                    red});
          })) {
        consider(c);
      }
    }
  }
  std::sort(t.above.begin(), t.above.end(), more_significant);
  for (Candidate& c : t.above) c.w_eq = equivalent_w(c.log_p);
  if (worst) {
    t.max_abs_w = equivalent_w(worst->log_p);
    std::string test;
    if (o.joint) {
      char buf[48];
      std::snprintf(buf, sizeof buf, " chi2(%d) %.1f", worst->dof, worst->statistic);
      test = buf;
    } else {
      test = std::string(" ") + (worst->kind == SnoopedKind::image_point
                                     ? kImageAxis[worst->component]
                                     : kControlAxis[worst->component]);
    }
    t.worst =
        (worst->kind == SnoopedKind::image_point ? "image " + problem.image_name(worst->image) +
                                                       " point " + problem.point_name(worst->point)
                                                 : "control " + problem.point_name(worst->point)) +
        test;
  }
  return t;
}

// The rejections of one iteration: the worst, then every further candidate far above the critical
// value that no more significant candidate above critical (rejected or not) touches: shares its
// image or its point, or is touched so itself. A blunder shifts the residuals of its own point's
// other rays (through the point) and of its image's other points (through the EO) most;
// observations sharing neither are affected only at second hand. After local_maxima_after
// rounds, the same for every candidate above critical: the local maxima of the significance over
// the graph of shared images and points. An image point's inseparable partners
// (inseparable_correlation) go with it; they count as touched like the rejection itself.
std::vector<Candidate> select(const Tests& t, const SnoopingOptions& o, int iteration) {
  std::vector<Candidate> chosen;
  const std::vector<Candidate>& above = t.above;
  if (above.empty()) return chosen;
  std::unordered_set<std::uint32_t> images, points;
  const auto mark = [&](const Candidate& c) {
    if (c.kind == SnoopedKind::image_point) images.insert(c.image);
    points.insert(c.point);
  };
  const auto choose = [&](const Candidate& c) {
    chosen.push_back(c);
    mark(c);
    if (c.kind != SnoopedKind::image_point) return;
    const RayTest& ray = t.rays[c.index];
    for (const auto& [j, R_ji] : ray.partners) {
      const RayTest& partner = t.rays[j];
      if (!partner.candidate) continue;  // nothing of it is tested: rho is 0
      const double rho = inseparability(ray, partner, R_ji);
      if (!(rho >= o.inseparable_correlation)) continue;
      Candidate p = *partner.candidate;
      p.w_eq = equivalent_w(p.log_p);
      p.inseparable_from_image = c.image;
      p.correlation = rho;
      chosen.push_back(p);
      mark(p);
    }
  };
  choose(above.front());
  if (!std::isfinite(o.batch_factor)) return chosen;
  const double far = o.batch_factor * o.critical_w;
  // Local maxima only when nothing is far above critical: a large blunder's echoes reach past
  // its image and point (through the pose, into the other rays of that image's points).
  const bool local_maxima = iteration > o.local_maxima_after && above.front().w_eq < far;
  for (std::size_t k = 1; k < above.size(); ++k) {
    const Candidate& c = above[k];
    if (c.w_eq < far && !local_maxima) break;
    const bool touched = points.count(c.point) != 0 ||
                         (c.kind == SnoopedKind::image_point && images.count(c.image) != 0);
    if (!touched) {
      choose(c);
    } else {
      // A more significant neighbour (rejected or not): c may be its echo, and so may c's
      // neighbours. (A blunder whose own rejection waits behind a larger one of its image
      // still blocks its point's other rays.)
      mark(c);
    }
  }
  return chosen;
}

// The AT problem of the next iteration derived from the last one: the rejected observations
// removed, the rejected control points freed, and the last solution as initial values, so that
// Gauss-Newton starts within the rejections' effect (cm) of the answer instead of at the
// navigation (m, 0.7 deg of boresight) and build_at_problem's forward intersections are skipped.
// It applies build_at_problem's rule that a point that is not control needs two images (and
// leaves out images without points); its no-depth rule (base angle < 2 deg) is left to the final
// run_at on the cleaned project, which snoop() always makes.
AtProblem derive_problem(const AtProblem& last, const bundle::Solution& solution,
                         const hp::Project& current, const std::vector<bool>& removed_observation,
                         const std::vector<bool>& freed_point, const AtOptions& options) {
  const bundle::Problem& prev = last.problem;
  const auto& obs = prev.image_observations();
  std::vector<bool> control(prev.point_count(), false);
  for (const bundle::ControlObservation& c : prev.control_points()) {
    control[c.point] = !freed_point[c.point];
  }
  std::vector<std::size_t> rays(prev.point_count(), 0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (!removed_observation[k]) ++rays[obs[k].point];
  }
  std::vector<bool> keep(obs.size(), false);
  std::vector<std::size_t> per_image(prev.image_count(), 0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const std::uint32_t j = obs[k].point;
    keep[k] = !removed_observation[k] && (control[j] || rays[j] >= 2);
    if (keep[k]) ++per_image[obs[k].image];
  }
  AtProblem at(prev.interior());
  std::vector<std::int64_t> new_point(prev.point_count(), -1);
  try {
    for (std::uint32_t i = 0; i < prev.image_count(); ++i) {
      if (per_image[i] == 0) continue;
      at.problem.add_image(prev.image_name(i), solution.poses[i]);
      at.project_image.push_back(last.project_image[i]);
    }
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!keep[k]) continue;
      const bundle::ImageObservation& o = obs[k];
      const std::string& name = prev.point_name(o.point);
      at.problem.add_image_observation(prev.image_name(o.image), name, o.xy_mm.x(), o.xy_mm.y(),
                                       o.sigma_mm * 1000.0);
      if (new_point[o.point] < 0) {
        new_point[o.point] = static_cast<std::int64_t>(at.project_point.size());
        at.project_point.push_back(current.point_index.at(name));
        at.problem.set_point_initial(name, solution.points_L[o.point]);
      }
      ++at.image_points;
    }
    for (const bundle::ControlObservation& c : prev.control_points()) {
      if (!control[c.point] || new_point[c.point] < 0) continue;
      const std::string& name = prev.point_name(c.point);
      const hp::GroundPoint& g =
          current.ground_points[current.points[current.point_index.at(name)].ground];
      at.problem.add_control_point(name, g.p_L,
                                   g.sigma_en_m.value_or(options.default_control_sigma_en_m),
                                   g.sigma_u_m.value_or(options.default_control_sigma_u_m));
      ++at.control_points;
    }
  } catch (const bundle::InputError& e) {
    throw CalibrationError(e.what());
  }
  return at;
}

}  // namespace

SnoopingResult snoop(const hp::Project& project, const AtOptions& at_options,
                     const bundle::Options& solver, const SnoopingOptions& options,
                     const std::function<void(const SnoopingIteration&)>& on_iteration) {
  check_options(options);
  bundle::Options so = solver;
  so.compute_covariance = true;  // the redundancy numbers come with the point covariances
  so.compute_point_covariance = true;
  so.compute_pose_covariance = true;
  so.compute_cross_redundancy = options.inseparable_correlation <= 1.0;
  hp::Project current = project;
  std::vector<Rejection> rejections;
  // The adjustment being tested: a full run_at of `current` (`fresh`), or a problem derived from
  // the previous one (`derived` with `derived_solution`).
  std::optional<AtResult> fresh;
  std::optional<AtProblem> derived;
  bundle::Solution derived_solution;
  Tests tests;
  int iteration = 0;
  bool converged = false;
  std::size_t rejected_image = 0, rejected_control = 0;
  const auto run_fresh = [&]() {
    try {
      fresh.emplace(run_at(current, at_options, so));
    } catch (const CalibrationError& e) {
      throw CalibrationError("data snooping iteration " + std::to_string(iteration) + ": " +
                             e.what());
    }
    derived.reset();
  };
  while (iteration < options.max_iterations) {
    ++iteration;
    const auto t0 = std::chrono::steady_clock::now();
    // The last allowed run is the result, so it is a run_at of the project it adjusted.
    if (iteration == options.max_iterations) derived.reset();
    if (!fresh && !derived) run_fresh();
    if (derived) {
      derived_solution = bundle::solve(derived->problem, so);
      if (!derived_solution.ok()) run_fresh();  // let run_at judge (and name) the defect
    }
    tests = fresh ? run_tests(fresh->at, fresh->solution, options)
                  : run_tests(*derived, derived_solution, options);
    if (tests.above.empty() && !fresh) {
      // The derived problem is clean: confirm on the project's own AT, which is the result.
      run_fresh();
      tests = run_tests(fresh->at, fresh->solution, options);
    }
    const AtProblem& tested = fresh ? fresh->at : *derived;
    const bundle::Solution& tested_solution = fresh ? fresh->solution : derived_solution;
    converged = tests.above.empty();
    std::vector<Candidate> chosen;
    if (!converged && iteration < options.max_iterations) {
      chosen = select(tests, options, iteration);
    }
    const bundle::Problem& problem = tested.problem;
    std::vector<bool> removed(problem.image_observations().size(), false);
    std::vector<bool> freed(problem.point_count(), false);
    std::unordered_set<std::uint64_t> drop;
    for (const Candidate& c : chosen) {
      Rejection rej;
      rej.iteration = iteration;
      rej.kind = c.kind;
      rej.point = problem.point_name(c.point);
      rej.w = c.w;
      rej.redundancy = c.redundancy;
      rej.residual = c.residual;
      rej.sigma = c.sigma;
      rej.test = options.joint ? "joint" : "w";
      rej.dof = c.dof;
      rej.statistic = c.statistic;
      rej.p_value = std::exp(c.log_p);
      rej.w_equivalent = c.w_eq;
      if (c.correlation > 0.0) {
        rej.inseparable_from = problem.image_name(c.inseparable_from_image);
        rej.correlation = c.correlation;
      }
      const std::size_t pp = tested.project_point[c.point];
      if (c.kind == SnoopedKind::image_point) {
        rej.image = problem.image_name(c.image);
        rej.component = kImageAxis[c.component];
        removed[c.index] = true;
        drop.insert((static_cast<std::uint64_t>(tested.project_image[c.image]) << 32) | pp);
        ++rejected_image;
      } else {
        rej.component = kControlAxis[c.component];
        freed[c.point] = true;
        current.ground_points.at(current.points.at(pp).ground).role = hp::Role::check;
        ++rejected_control;
      }
      rejections.push_back(std::move(rej));
    }
    if (on_iteration) {
      SnoopingIteration it;
      it.iteration = iteration;
      it.sigma0_um = tested_solution.sigma0_um;
      it.redundancy = tested_solution.redundancy;
      it.tested = tests.tested;
      it.untestable = tests.untestable.size();
      it.above_critical = tests.above.size();
      it.max_abs_w = tests.max_abs_w;
      it.worst = tests.worst;
      it.rejected = chosen.size();
      it.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      on_iteration(it);
    }
    if (chosen.empty()) break;
    std::erase_if(current.image_points, [&](const hp::ImagePoint& ip) {
      return drop.count((static_cast<std::uint64_t>(ip.image) << 32) | ip.point) != 0;
    });
    hp::reindex(current);
    AtProblem next = derive_problem(tested, tested_solution, current, removed, freed, at_options);
    fresh.reset();
    derived.emplace(std::move(next));
  }
  SnoopingResult result{
      std::move(current), std::move(*fresh), std::move(rejections), std::move(tests.untestable),
      iteration,          converged,         rejected_image,        rejected_control,
      tests.max_abs_w};
  return result;
}

const char* rejected_csv_header() {
  return "iteration,kind,image,point,component,w,redundancy,residual_um,sigma_um,residual_m,"
         "sigma_m,test,dof,statistic,p_value,w_equivalent,inseparable_from,correlation";
}

void write_rejected_csv(const std::filesystem::path& path, const std::vector<Rejection>& rows) {
  hp::AtomicFile f(path);
  f.printf("%s\n", rejected_csv_header());
  for (const Rejection& r : rows) {
    if (r.kind == SnoopedKind::image_point) {
      f.printf("%d,image,%s,%s,%c,%.3f,%.4f,%.2f,%.2f,,", r.iteration, r.image.c_str(),
               r.point.c_str(), r.component, r.w, r.redundancy, r.residual, r.sigma);
    } else {
      f.printf("%d,control,,%s,%c,%.3f,%.4f,,,%.4f,%.4f", r.iteration, r.point.c_str(), r.component,
               r.w, r.redundancy, r.residual, r.sigma);
    }
    f.printf(",%s,%d,%.3f,%.3e,%.3f,%s,", r.test.c_str(), r.dof, r.statistic, r.p_value,
             r.w_equivalent, r.inseparable_from.c_str());
    if (!r.inseparable_from.empty()) f.printf("%.4f", r.correlation);
    f.printf("\n");
  }
  f.commit();
}

const char* untestable_csv_header() {
  return "kind,image,point,component,redundancy";
}

void write_untestable_csv(const std::filesystem::path& path, const std::vector<Untestable>& rows) {
  hp::AtomicFile f(path);
  f.printf("%s\n", untestable_csv_header());
  for (const Untestable& u : rows) {
    f.printf("%s,%s,%s,%c,%.4f\n", to_string(u.kind), u.image.c_str(), u.point.c_str(), u.component,
             u.redundancy);
  }
  f.commit();
}

}  // namespace georef::host::calibration
