// bundle::solve: the order of its steps (set-up, iterations, results, covariances); the steps
// are in solver_*.cpp (solver_internal.hpp).
#include "georef/host/bundle/solver.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "reduced_system.hpp"
#include "solver_internal.hpp"

namespace georef::host::bundle {

const char* to_string(Termination termination) {
  switch (termination) {
    case Termination::kConverged:
      return "converged";
    case Termination::kMaxIterations:
      return "maximum number of iterations reached";
    case Termination::kNoProgress:
      return "no further progress";
    case Termination::kRankDeficient:
      return "rank deficient";
    case Termination::kNotPositiveDefinite:
      return "normal matrix not positive definite";
    case Termination::kInitialValues:
      return "no initial values";
  }
  return "?";
}

EoSigmas Solution::eo_sigmas(std::size_t image) const {
  if (image >= cov_pose.size() || image >= poses.size()) return {};
  return bundle::eo_sigmas(poses[image].R_L_c, cov_pose[image]);
}

PoseFunctionalCovariance::PoseFunctionalCovariance(
    std::shared_ptr<detail::ReducedCameraSystem> system, std::size_t n_images, double scale)
    : system_(std::move(system)), n_images_(n_images), scale_(scale) {}

Eigen::MatrixXd PoseFunctionalCovariance::operator()(const Eigen::MatrixXd& G) const {
  if (G.rows() != static_cast<Eigen::Index>(6 * n_images_)) {
    throw std::invalid_argument("bundle: pose functionals with " + std::to_string(G.rows()) +
                                " rows for " + std::to_string(n_images_) +
                                " images (6 per image expected)");
  }
  const auto n_rows = static_cast<Eigen::Index>(6 * system_->blocks());
  Eigen::MatrixXd QG(G.rows(), G.cols());
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n_rows);
  for (Eigen::Index k = 0; k < G.cols(); ++k) {
    rhs.head(G.rows()) = G.col(k);
    QG.col(k) = system_->solve(rhs).head(G.rows());
  }
  const Eigen::MatrixXd c = G.transpose() * QG;
  return scale_ * 0.5 * (c + c.transpose());
}

std::vector<Matrix6d> PoseFunctionalCovariance::blocks(
    const std::vector<std::pair<std::size_t, std::size_t>>& pairs) const {
  std::vector<Matrix6d> out(pairs.size());
  // By column image j: its 6 columns of Q once, then every pair (i, j) reads its rows.
  std::vector<std::size_t> order(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (pairs[k].first >= n_images_ || pairs[k].second >= n_images_) {
      throw std::invalid_argument("bundle: pose covariance block of an image out of range");
    }
    order[k] = k;
  }
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return pairs[a].second < pairs[b].second; });
  const auto n_rows = static_cast<Eigen::Index>(6 * system_->blocks());
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n_rows);
  Eigen::MatrixXd columns(static_cast<Eigen::Index>(6 * n_images_), 6);
  std::size_t current = static_cast<std::size_t>(-1);
  for (const std::size_t k : order) {
    const std::size_t j = pairs[k].second;
    if (j != current) {
      for (int d = 0; d < 6; ++d) {
        rhs.setZero();
        rhs[static_cast<Eigen::Index>(6 * j) + d] = 1.0;
        columns.col(d) = system_->solve(rhs).head(columns.rows());
      }
      current = j;
    }
    out[k] = scale_ * columns.middleRows<6>(static_cast<Eigen::Index>(6 * pairs[k].first));
  }
  return out;
}

Solution solve(const Problem& problem, const Options& options) {
  // Set-up: the layout of the unknowns, the initial values, the reduced system's pattern.
  Solution sol = detail::initial_solution(problem);
  std::vector<Eigen::Vector3d> points;
  if (!detail::check_start(problem, options, &sol, &points)) return sol;
  detail::Engine engine(problem);
  engine.build_pattern();
  detail::Iterations its = detail::start_iterations(problem, sol.poses, std::move(points));
  its.cost = engine.cost(its.current);
  if (!std::isfinite(its.cost)) {
    sol.termination = Termination::kInitialValues;
    sol.message = "initial values: a point lies behind a camera that observes it";
    sol.diagnostics.push_back({DiagnosticKind::kInitialValues, sol.message});
    return sol;
  }
  // The iterations, then the results and their covariances.
  if (!detail::iterate(problem, options, &engine, &its, &sol)) return sol;
  detail::store_estimates(problem, its, &sol);
  detail::store_residuals(problem, its.current, &sol);
  if (options.compute_covariance) detail::compute_covariances(problem, options, &engine, its, &sol);
  return sol;
}

}  // namespace georef::host::bundle
