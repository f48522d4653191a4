#include "georef/host/bundle/solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "georef/host/bundle/forward_intersection.hpp"
#include "reduced_system.hpp"
#include "residuals.hpp"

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

namespace {

using Clock = std::chrono::steady_clock;
using Matrix63 = Eigen::Matrix<double, 6, 3>;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A point block whose smallest eigenvalue is below this fraction of its largest one has no
// determined position (rays parallel to 1e-12): reported as a vanishing pivot.
constexpr double kPointPivotTolerance = 1e-12;

class Engine {
 public:
  explicit Engine(const Problem& problem) : pb_(problem), io_(problem.interior()) {
    n_images_ = problem.image_count();
    n_points_ = problem.point_count();
    const auto& obs = problem.image_observations();
    // Observations grouped by point (CSR): the unit of the Schur elimination.
    point_obs_start_.assign(n_points_ + 1, 0);
    for (const auto& o : obs) ++point_obs_start_[o.point + 1];
    for (std::size_t j = 0; j < n_points_; ++j) point_obs_start_[j + 1] += point_obs_start_[j];
    point_obs_.resize(obs.size());
    std::vector<std::size_t> fill(point_obs_start_.begin(), point_obs_start_.end() - 1);
    for (std::size_t a = 0; a < obs.size(); ++a) point_obs_[fill[obs[a].point]++] = a;
    control_of_point_.assign(n_points_, -1);
    for (std::size_t c = 0; c < problem.control_points().size(); ++c) {
      control_of_point_[problem.control_points()[c].point] = static_cast<int>(c);
    }
    inv_sigma_.resize(obs.size());
    for (std::size_t a = 0; a < obs.size(); ++a) inv_sigma_[a] = 1.0 / obs[a].sigma_mm;
  }

  // Block pattern of S: images i <= k sharing a point; slots of every observation pair.
  void build_pattern() {
    const auto& obs = pb_.image_observations();
    std::vector<std::vector<std::uint32_t>> rows(n_images_);
    for (std::size_t k = 0; k < n_images_; ++k) rows[k].push_back(static_cast<std::uint32_t>(k));
    std::size_t pairs = 0;
    for (std::size_t j = 0; j < n_points_; ++j) {
      const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
      pairs += (b1 - b0) * (b1 - b0 - (b1 > b0 ? 1 : 0)) / 2;
      for (std::size_t a = b0; a < b1; ++a) {
        for (std::size_t b = a + 1; b < b1; ++b) {
          const std::uint32_t ia = obs[point_obs_[a]].image, ib = obs[point_obs_[b]].image;
          rows[std::max(ia, ib)].push_back(std::min(ia, ib));
        }
      }
    }
    for (auto& r : rows) {
      std::sort(r.begin(), r.end());
      r.erase(std::unique(r.begin(), r.end()), r.end());
    }
    system_.set_pattern(std::move(rows));
    pair_slot_start_.assign(n_points_ + 1, 0);
    pair_slot_.clear();
    pair_slot_.reserve(pairs);
    for (std::size_t j = 0; j < n_points_; ++j) {
      const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
      for (std::size_t a = b0; a < b1; ++a) {
        for (std::size_t b = a + 1; b < b1; ++b) {
          const std::uint32_t ia = obs[point_obs_[a]].image, ib = obs[point_obs_[b]].image;
          pair_slot_.push_back(
              static_cast<std::uint32_t>(system_.slot(std::min(ia, ib), std::max(ia, ib))));
        }
      }
      pair_slot_start_[j + 1] = pair_slot_.size();
    }
  }

  // Cost v^T P v at (poses, points); +inf if a point falls behind a camera.
  double cost(const std::vector<Pose>& poses, const std::vector<Eigen::Vector3d>& points) const {
    const auto& obs = pb_.image_observations();
    double sum = 0.0;
    detail::ImageObservationResidual r;
    for (std::size_t a = 0; a < obs.size(); ++a) {
      if (!r.evaluate<false>(io_, poses[obs[a].image], points[obs[a].point], obs[a].xy_mm,
                             inv_sigma_[a])) {
        return std::numeric_limits<double>::infinity();
      }
      sum += r.e.squaredNorm();
    }
    detail::ControlPointResidual rc;
    for (const auto& c : pb_.control_points()) {
      rc.evaluate(points[c.point], c.p_L, c.sqrt_weight);
      sum += rc.e.squaredNorm();
    }
    detail::PosePriorResidual rp;
    for (const auto& p : pb_.pose_priors()) {
      rp.evaluate(poses[p.image], p.observed, p.sqrt_weight);
      sum += rp.e.squaredNorm();
    }
    return sum;
  }

  struct Failure {
    DiagnosticKind kind;
    std::string message;
  };

  // Normal equations with the points eliminated, Marquardt damping lambda * diag(N).
  // Returns false (with failure_) on a point behind a camera or a vanishing point pivot.
  bool build(const std::vector<Pose>& poses, const std::vector<Eigen::Vector3d>& points,
             double lambda) {
    const auto& obs = pb_.image_observations();
    system_.set_zero();
    g_pose_.setZero(static_cast<Eigen::Index>(6 * n_images_));
    u_diag_.setZero(static_cast<Eigen::Index>(6 * n_images_));
    v_inv_.resize(n_points_);
    g_point_.resize(n_points_);
    detail::ImageObservationResidual r;
    detail::PosePriorResidual rp;
    for (const auto& p : pb_.pose_priors()) {
      rp.evaluate(poses[p.image], p.observed, p.sqrt_weight);
      system_.block(system_.diagonal_slot(p.image)) += rp.J_pose.transpose() * rp.J_pose;
      u_diag_.segment<6>(6 * p.image) += rp.J_pose.colwise().squaredNorm().transpose();
      g_pose_.segment<6>(6 * p.image) -= rp.J_pose.transpose() * rp.e;
    }
    for (std::size_t j = 0; j < n_points_; ++j) {
      const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
      const std::size_t m = b1 - b0;
      W_.resize(std::max(W_.size(), m));
      T_.resize(std::max(T_.size(), m));
      Eigen::Matrix3d V = Eigen::Matrix3d::Zero();
      Eigen::Vector3d gp = Eigen::Vector3d::Zero();
      for (std::size_t q = 0; q < m; ++q) {
        const std::size_t a = point_obs_[b0 + q];
        const ImageObservation& o = obs[a];
        if (!r.evaluate<true>(io_, poses[o.image], points[j], o.xy_mm, inv_sigma_[a])) {
          failure_ = {DiagnosticKind::kNotPositivePivot,
                      "point " + pb_.point_name(static_cast<std::uint32_t>(j)) +
                          " lies behind image " + pb_.image_name(o.image)};
          return false;
        }
        W_[q] = r.J_pose.transpose() * r.J_point;
        system_.block(system_.diagonal_slot(o.image)) += r.J_pose.transpose() * r.J_pose;
        u_diag_.segment<6>(6 * o.image) += r.J_pose.colwise().squaredNorm().transpose();
        g_pose_.segment<6>(6 * o.image) -= r.J_pose.transpose() * r.e;
        V += r.J_point.transpose() * r.J_point;
        gp -= r.J_point.transpose() * r.e;
      }
      if (control_of_point_[j] >= 0) {
        const ControlObservation& c = pb_.control_points()[control_of_point_[j]];
        detail::ControlPointResidual rc;
        rc.evaluate(points[j], c.p_L, c.sqrt_weight);
        V += rc.J_point.transpose() * rc.J_point;
        gp -= rc.J_point.transpose() * rc.e;
      }
      V.diagonal() *= 1.0 + lambda;
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(V);
      const Eigen::Vector3d ev = eig.eigenvalues();
      if (!(ev(0) > kPointPivotTolerance * ev(2))) {
        failure_ = {DiagnosticKind::kNotPositivePivot,
                    "point " + pb_.point_name(static_cast<std::uint32_t>(j)) +
                        ": position not determined (vanishing pivot of its 3x3 block)"};
        return false;
      }
      const Eigen::Matrix3d Vinv =
          eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
      v_inv_[j] = Vinv;
      g_point_[j] = gp;
      // Schur complement: S -= W V^-1 W^T, g -= W V^-1 g_p.
      const std::size_t* slot = pair_slot_.data() + pair_slot_start_[j];
      for (std::size_t q = 0; q < m; ++q) {
        T_[q] = W_[q] * Vinv;
        const std::uint32_t iq = obs[point_obs_[b0 + q]].image;
        g_pose_.segment<6>(6 * iq) -= T_[q] * gp;
        system_.block(system_.diagonal_slot(iq)).noalias() -= T_[q] * W_[q].transpose();
      }
      for (std::size_t q = 0; q < m; ++q) {
        const std::uint32_t iq = obs[point_obs_[b0 + q]].image;
        for (std::size_t p = q + 1; p < m; ++p, ++slot) {
          const std::uint32_t ip = obs[point_obs_[b0 + p]].image;
          if (iq < ip) {
            system_.block(*slot).noalias() -= T_[q] * W_[p].transpose();
          } else {
            system_.block(*slot).noalias() -= T_[p] * W_[q].transpose();
          }
        }
      }
    }
    // Damping of the reduced matrix by its own diagonal (scale-invariant like Marquardt's).
    if (lambda > 0.0) {
      for (std::size_t i = 0; i < n_images_; ++i) {
        Matrix6d& d = system_.block(system_.diagonal_slot(static_cast<std::uint32_t>(i)));
        d.diagonal() *= 1.0 + lambda;
      }
    }
    return true;
  }

  // Back-substitution of the points: dp_j = V^-1 (g_p - sum W^T dc).
  void back_substitute(const std::vector<Pose>& poses, const std::vector<Eigen::Vector3d>& points,
                       const Eigen::VectorXd& d_pose, std::vector<Eigen::Vector3d>* d_point) {
    const auto& obs = pb_.image_observations();
    d_point->resize(n_points_);
    detail::ImageObservationResidual r;
    for (std::size_t j = 0; j < n_points_; ++j) {
      Eigen::Vector3d rhs = g_point_[j];
      for (std::size_t b = point_obs_start_[j]; b < point_obs_start_[j + 1]; ++b) {
        const std::size_t a = point_obs_[b];
        r.evaluate<true>(io_, poses[obs[a].image], points[j], obs[a].xy_mm, inv_sigma_[a]);
        rhs -= r.J_point.transpose() * (r.J_pose * d_pose.segment<6>(6 * obs[a].image));
      }
      (*d_point)[j] = v_inv_[j] * rhs;
    }
  }

  const Problem& pb_;
  const InteriorOrientation& io_;
  std::size_t n_images_ = 0, n_points_ = 0;
  std::vector<std::size_t> point_obs_start_, point_obs_;
  std::vector<int> control_of_point_;
  std::vector<double> inv_sigma_;
  std::vector<std::size_t> pair_slot_start_;
  std::vector<std::size_t> pair_slot_;
  detail::ReducedCameraSystem system_;
  Eigen::VectorXd g_pose_, u_diag_;
  std::vector<Eigen::Matrix3d> v_inv_;
  std::vector<Eigen::Vector3d> g_point_;
  std::vector<Matrix63> W_, T_;
  Failure failure_{DiagnosticKind::kNotPositivePivot, ""};
};

// Initial point coordinates: given, intersected from the initial poses, or the control values.
bool initial_points(const Problem& pb, const Options& opt, std::vector<Eigen::Vector3d>* points,
                    std::vector<Diagnostic>* diagnostics) {
  const std::size_t n_points = pb.point_count();
  points->assign(n_points, Eigen::Vector3d::Zero());
  std::vector<std::vector<std::size_t>> obs_of_point(n_points);
  const auto& obs = pb.image_observations();
  for (std::size_t a = 0; a < obs.size(); ++a) obs_of_point[obs[a].point].push_back(a);
  std::vector<const ControlObservation*> control(n_points, nullptr);
  for (const auto& c : pb.control_points()) control[c.point] = &c;
  IntersectionOptions iopt;
  iopt.min_intersection_angle_deg = opt.min_intersection_angle_deg;
  bool ok = true;
  std::vector<RayObservation> rays;
  for (std::size_t j = 0; j < n_points; ++j) {
    const auto jj = static_cast<std::uint32_t>(j);
    if (pb.point_initial(jj).has_value()) {
      (*points)[j] = *pb.point_initial(jj);
      continue;
    }
    if (obs_of_point[j].size() >= 2) {
      rays.clear();
      for (std::size_t a : obs_of_point[j]) {
        rays.push_back({pb.image_name(obs[a].image), pb.initial_pose(obs[a].image),
                        obs[a].xy_mm.x(), obs[a].xy_mm.y(), obs[a].sigma_mm * 1e3});
      }
      const Intersection x = intersect_point(pb.interior(), pb.point_name(jj), rays, iopt);
      if (x.ok()) {
        (*points)[j] = x.p_L;
        continue;
      }
      if (control[j] == nullptr) {
        diagnostics->push_back({DiagnosticKind::kInitialValues, x.message});
        ok = false;
        continue;
      }
    }
    if (control[j] != nullptr) {
      Eigen::Vector3d p = control[j]->p_L;
      if (!control[j]->horizontal && obs_of_point[j].size() == 1) {
        // Height-only control seen once: the ray meets the control height.
        const ImageObservation& o = obs[obs_of_point[j][0]];
        const Pose& pose = pb.initial_pose(o.image);
        const Eigen::Vector3d d = pose.R_L_c * ray_camera(pb.interior(), o.xy_mm.x(), o.xy_mm.y());
        if (std::abs(d.z()) > 1e-9) p = pose.p_c_L + (p.z() - pose.p_c_L.z()) / d.z() * d;
      }
      (*points)[j] = p;
      continue;
    }
    diagnostics->push_back(
        {DiagnosticKind::kInitialValues,
         "point " + pb.point_name(jj) + ": no initial value (fewer than 2 rays)"});
    ok = false;
  }
  return ok;
}

}  // namespace

Solution solve(const Problem& problem, const Options& options) {
  Solution sol;
  const std::size_t n_images = problem.image_count();
  const std::size_t n_points = problem.point_count();
  sol.poses.resize(n_images);
  for (std::size_t i = 0; i < n_images; ++i) {
    sol.poses[i] = problem.initial_pose(static_cast<std::uint32_t>(i));
  }
  sol.points_L.assign(n_points, Eigen::Vector3d::Zero());
  for (const auto& c : problem.control_points()) sol.points_L[c.point] = c.p_L;
  sol.n_unknowns = static_cast<long>(6 * n_images + 3 * n_points);
  sol.n_observations =
      static_cast<long>(2 * problem.image_observations().size() + 6 * problem.pose_priors().size());
  for (const auto& c : problem.control_points()) sol.n_observations += c.rank;
  sol.redundancy = sol.n_observations - sol.n_unknowns;

  sol.diagnostics = diagnose(problem);
  if (!sol.diagnostics.empty()) {
    sol.termination = Termination::kRankDeficient;
    sol.message = std::string(to_string(sol.termination)) + ": " + sol.diagnostics[0].message +
                  (sol.diagnostics.size() > 1
                       ? " (and " + std::to_string(sol.diagnostics.size() - 1) + " more)"
                       : "");
    return sol;
  }
  std::vector<Eigen::Vector3d> points;
  if (!initial_points(problem, options, &points, &sol.diagnostics)) {
    sol.termination = Termination::kInitialValues;
    sol.message = std::string(to_string(sol.termination)) + ": " + sol.diagnostics[0].message;
    return sol;
  }
  sol.points_L = points;
  if (n_images == 0) {
    sol.termination = Termination::kRankDeficient;
    sol.message = "no images";
    return sol;
  }

  Engine engine(problem);
  engine.build_pattern();
  std::vector<Pose> poses = sol.poses;
  double cost = engine.cost(poses, points);
  if (!std::isfinite(cost)) {
    sol.termination = Termination::kInitialValues;
    sol.message = "initial values: a point lies behind a camera that observes it";
    sol.diagnostics.push_back({DiagnosticKind::kInitialValues, sol.message});
    return sol;
  }
  const double cost_floor = 1e-12 * static_cast<double>(std::max<long>(sol.n_observations, 1));
  const auto not_positive = [&](const std::string& message) {
    sol.termination = Termination::kNotPositiveDefinite;
    sol.diagnostics.push_back({DiagnosticKind::kNotPositivePivot, message});
    sol.message = std::string(to_string(sol.termination)) + ": " + message;
  };
  const auto pivot_message = [&](long image) {
    return "image " + problem.image_name(static_cast<std::uint32_t>(image)) +
           ": vanishing pivot in the reduced camera system (its EO is not determined: check its "
           "points and the datum)";
  };

  double lambda = 0.0;
  bool done = false;
  // The factor in engine.system_ is undamped and belongs to the state before the last accepted
  // step: the covariances may reuse it (the step is below the tolerances, so the Jacobians differ
  // by ~step / distance ~ 1e-8 relative).
  bool factor_reusable = false;
  sol.termination = Termination::kMaxIterations;
  std::vector<Eigen::Vector3d> d_point;
  std::vector<Pose> trial_poses(n_images);
  std::vector<Eigen::Vector3d> trial_points(n_points);
  for (int it = 1; it <= options.max_iterations && !done; ++it) {
    const auto t0 = Clock::now();
    IterationInfo info;
    info.iteration = it;
    info.lambda = lambda;
    if (!engine.build(poses, points, lambda)) {
      not_positive(engine.failure_.message);
      break;
    }
    info.seconds_schur = seconds_since(t0);
    const auto t1 = Clock::now();
    const long bad = engine.system_.factorize(&engine.u_diag_);
    info.seconds_factorize = seconds_since(t1);
    if (bad >= 0) {
      if (lambda == 0.0) {
        not_positive(pivot_message(bad));
        break;
      }
      lambda *= 10.0;
      continue;
    }
    const Eigen::VectorXd d_pose = engine.system_.solve(engine.g_pose_);
    engine.back_substitute(poses, points, d_pose, &d_point);
    double max_pos = 0.0, max_ang = 0.0;
    for (std::size_t i = 0; i < n_images; ++i) {
      const Vector6d d = d_pose.segment<6>(static_cast<Eigen::Index>(6 * i));
      max_pos = std::max(max_pos, d.head<3>().lpNorm<Eigen::Infinity>());
      max_ang = std::max(max_ang, d.tail<3>().lpNorm<Eigen::Infinity>());
      trial_poses[i] = apply_increment(poses[i], d);
    }
    for (std::size_t j = 0; j < n_points; ++j) {
      max_pos = std::max(max_pos, d_point[j].lpNorm<Eigen::Infinity>());
      trial_points[j] = points[j] + d_point[j];
    }
    const double trial_cost = engine.cost(trial_poses, trial_points);
    info.max_position_update_m = max_pos;
    info.max_angle_update_rad = max_ang;
    const bool finite_step = std::isfinite(max_pos) && std::isfinite(max_ang);
    // Accept a step that does not raise the cost beyond rounding.
    if (finite_step && trial_cost <= cost * (1.0 + 1e-12) + cost_floor) {
      info.accepted = true;
      info.cost = trial_cost;
      info.cost_change_rel = cost > 0.0 ? (cost - trial_cost) / cost : 0.0;
      const bool small_step = max_pos < options.position_tol_m && max_ang < options.angle_tol_rad;
      const bool small_change =
          std::abs(cost - trial_cost) <= options.cost_rel_tol * cost + cost_floor;
      poses.swap(trial_poses);
      points.swap(trial_points);
      cost = trial_cost;
      factor_reusable = lambda == 0.0 && small_step;
      if (lambda > 0.0) lambda = lambda < 1e-7 ? 0.0 : lambda / 10.0;
      if (small_step && small_change) {
        sol.termination = Termination::kConverged;
        done = true;
      }
    } else {
      info.accepted = false;
      info.cost = cost;
      factor_reusable = false;
      lambda = lambda == 0.0 ? options.initial_lambda : lambda * 10.0;
      if (lambda > 1e8) {
        sol.termination = Termination::kNoProgress;
        done = true;
      }
    }
    sol.iterations = it;
    info.seconds = seconds_since(t0);
    if (options.on_iteration) options.on_iteration(info);
  }
  if (sol.termination == Termination::kNotPositiveDefinite) return sol;

  sol.poses = poses;
  sol.points_L = points;
  sol.cost = cost;
  sol.sigma0 = sol.redundancy > 0 ? std::sqrt(cost / static_cast<double>(sol.redundancy)) : 0.0;
  {
    double sum = 0.0;
    for (const auto& o : problem.image_observations()) sum += o.sigma_mm * o.sigma_mm;
    const auto n = static_cast<double>(problem.image_observations().size());
    sol.sigma0_um = n > 0 ? sol.sigma0 * std::sqrt(sum / n) * 1e3 : 0.0;
  }
  sol.message = std::string(to_string(sol.termination)) + " after " +
                std::to_string(sol.iterations) + " iterations, sigma0 " +
                std::to_string(sol.sigma0_um) + " um";

  // Residuals v = computed - observed.
  const auto& obs = problem.image_observations();
  sol.image_residuals_mm.resize(obs.size());
  detail::ImageObservationResidual r;
  for (std::size_t a = 0; a < obs.size(); ++a) {
    r.evaluate<false>(problem.interior(), poses[obs[a].image], points[obs[a].point], obs[a].xy_mm,
                      1.0);
    sol.image_residuals_mm[a] = r.e;
  }
  for (const auto& c : problem.control_points()) {
    sol.control_residuals_m.push_back(points[c.point] - c.p_L);
  }
  for (const auto& p : problem.pose_priors()) {
    sol.pose_prior_residuals.push_back(pose_difference(p.observed, poses[p.image]));
  }

  if (!options.compute_covariance) return sol;
  // Covariances: S^-1 blocks by selected inversion of the undamped factor at the solution (or at
  // the state one converged step before it, see factor_reusable).
  std::vector<Pose> lin_poses;
  std::vector<Eigen::Vector3d> lin_points;
  if (factor_reusable) {
    lin_poses.swap(trial_poses);  // the state the last factor was built at
    lin_points.swap(trial_points);
  } else {
    lin_poses = poses;
    lin_points = points;
    if (!engine.build(poses, points, 0.0)) {
      not_positive(engine.failure_.message);
      return sol;
    }
    const long bad = engine.system_.factorize(&engine.u_diag_);
    if (bad >= 0) {
      not_positive(pivot_message(bad));
      return sol;
    }
  }
  engine.system_.compute_selected_inverse();
  const double s2 = sol.redundancy > 0 ? sol.sigma0 * sol.sigma0 : 1.0;
  sol.cov_pose.resize(n_images);
  for (std::size_t i = 0; i < n_images; ++i) {
    const auto ii = static_cast<std::uint32_t>(i);
    const Matrix6d c = engine.system_.inverse_block(ii, ii);
    sol.cov_pose[i] = s2 * 0.5 * (c + c.transpose());
  }
  if (!options.compute_point_covariance) return sol;
  // With Z the cofactor blocks of the images (S^-1) and the point eliminated:
  //   Q_pp = V^-1 + V^-1 (sum_ab W_a^T Z_ab W_b) V^-1,   Q_(c_a) p = -(sum_b Z_ab W_b) V^-1.
  // Redundancy numbers of observation a (whitened Jacobian J_a = [J_c, J_p]):
  //   r_a = 1 - diag(J_a Q_a J_a^T), Q_a the joint cofactor of its image and point.
  sol.cov_point_L_m2.resize(n_points);
  sol.image_redundancy.assign(obs.size(), Eigen::Vector2d::Zero());
  sol.control_redundancy.assign(problem.control_points().size(), Eigen::Vector3d::Zero());
  std::vector<Matrix63> W, ZW;
  std::vector<Eigen::Matrix<double, 2, 6>> Jc;
  std::vector<Eigen::Matrix<double, 2, 3>> Jp;
  std::vector<std::uint32_t> img;
  std::vector<std::size_t> index;
  std::vector<Matrix6d> Z;
  for (std::size_t j = 0; j < n_points; ++j) {
    W.clear();
    Jc.clear();
    Jp.clear();
    img.clear();
    index.clear();
    for (std::size_t b = engine.point_obs_start_[j]; b < engine.point_obs_start_[j + 1]; ++b) {
      const std::size_t a = engine.point_obs_[b];
      r.evaluate<true>(problem.interior(), lin_poses[obs[a].image], lin_points[j], obs[a].xy_mm,
                       engine.inv_sigma_[a]);
      W.push_back(r.J_pose.transpose() * r.J_point);
      Jc.push_back(r.J_pose);
      Jp.push_back(r.J_point);
      img.push_back(obs[a].image);
      index.push_back(a);
    }
    const std::size_t k = W.size();
    Z.resize(k * k);
    for (std::size_t a = 0; a < k; ++a) {
      Z[a * k + a] = engine.system_.inverse_block(img[a], img[a]);
      for (std::size_t b = a + 1; b < k; ++b) {
        Z[a * k + b] = engine.system_.inverse_block(img[a], img[b]);
        Z[b * k + a] = Z[a * k + b].transpose();
      }
    }
    ZW.assign(k, Matrix63::Zero());
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (std::size_t a = 0; a < k; ++a) {
      for (std::size_t b = 0; b < k; ++b) ZW[a] += Z[a * k + b] * W[b];
      M += W[a].transpose() * ZW[a];
    }
    const Eigen::Matrix3d& Vinv = engine.v_inv_[j];
    Eigen::Matrix3d Qp = Vinv + Vinv * M * Vinv;
    Qp = 0.5 * (Qp + Qp.transpose());
    sol.cov_point_L_m2[j] = s2 * Qp;
    for (std::size_t a = 0; a < k; ++a) {
      const Matrix63 Qcp = -ZW[a] * Vinv;
      const Eigen::Matrix2d cross = Jc[a] * Qcp * Jp[a].transpose();
      const Eigen::Matrix2d q = Jc[a] * Z[a * k + a] * Jc[a].transpose() + cross +
                                cross.transpose() + Jp[a] * Qp * Jp[a].transpose();
      sol.image_redundancy[index[a]] = Eigen::Vector2d::Ones() - q.diagonal();
    }
    if (engine.control_of_point_[j] >= 0) {
      const ControlObservation& c = problem.control_points()[engine.control_of_point_[j]];
      const Eigen::Matrix3d q = c.sqrt_weight * Qp * c.sqrt_weight.transpose();
      Eigen::Vector3d red = Eigen::Vector3d::Ones() - q.diagonal();
      for (int d = 0; d < 3; ++d) {
        if (c.sqrt_weight.row(d).isZero()) red[d] = 0.0;  // a free axis is no observation
      }
      sol.control_redundancy[engine.control_of_point_[j]] = red;
    }
  }
  detail::PosePriorResidual rp;
  for (const auto& p : problem.pose_priors()) {
    rp.evaluate(lin_poses[p.image], p.observed, p.sqrt_weight);
    const Matrix6d q =
        rp.J_pose * engine.system_.inverse_block(p.image, p.image) * rp.J_pose.transpose();
    sol.pose_prior_redundancy.push_back(Vector6d::Ones() - q.diagonal());
  }
  return sol;
}

}  // namespace georef::host::bundle
