#include "georef/host/bundle/solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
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

// The parameters that are not per image or per point (problem.hpp): the mount, the sync offset
// and the strip drifts. In the reduced system they are the blocks after the images, in this
// order: mount, timing (the sync offset in its first component, the other five held at 0), one
// per strip drift (drift components held at 0 when the strip has no drift).
struct Globals {
  InteriorOrientation
      io;  // self-calibration: blocks io_a = [f, x0, y0, k1, k2, k3], io_b = [p1, p2]
  Mount mount;
  double sync_offset_s = 0.0;
  std::vector<Vector6d> strips;
};

class Engine {
 public:
  explicit Engine(const Problem& problem) : pb_(problem) {
    n_images_ = problem.image_count();
    n_points_ = problem.point_count();
    // The global blocks after the images (see Globals).
    mount_block_ = static_cast<std::uint32_t>(n_images_);
    timing_block_ = mount_block_ + (problem.has_mount() ? 1 : 0);
    strip_block0_ = timing_block_ + (problem.has_sync_offset() ? 1 : 0);
    io_a_block_ = strip_block0_ + static_cast<std::uint32_t>(problem.strip_drifts().size());
    n_blocks_ = io_a_block_ + (problem.has_interior_unknowns() ? 2 : 0);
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

  // Block pattern of S: images i <= k sharing a point, the blocks a navigation observation
  // couples (its image, the previous image of its chain, the mount); slots of every pair.
  void build_pattern() {
    const auto& obs = pb_.image_observations();
    const auto& nav = pb_.navigation_observations();
    std::vector<std::vector<std::uint32_t>> rows(n_blocks_);
    for (std::size_t k = 0; k < n_blocks_; ++k) rows[k].push_back(static_cast<std::uint32_t>(k));
    if (pb_.has_interior_unknowns()) {
      // Every image shares the interior orientation (two blocks).
      for (std::size_t k = 0; k < n_images_; ++k) {
        rows[io_a_block_].push_back(static_cast<std::uint32_t>(k));
        rows[io_a_block_ + 1].push_back(static_cast<std::uint32_t>(k));
      }
      rows[io_a_block_ + 1].push_back(io_a_block_);
      if (pb_.has_mount()) {
        // Not coupled by any observation, but their joint covariance is reported (the focal
        // length against the lever arm's z): the pattern has to hold the blocks.
        rows[io_a_block_].push_back(mount_block_);
        rows[io_a_block_ + 1].push_back(mount_block_);
      }
    }
    for (std::size_t k = 0; k < nav.size(); ++k) {
      std::uint32_t b[6];
      const int m = navigation_blocks(k, b);
      for (int x = 0; x < m; ++x) {
        for (int y = 0; y < m; ++y) {
          if (b[x] < b[y]) rows[b[y]].push_back(b[x]);
        }
      }
    }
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
    system_->set_pattern(std::move(rows));
    pair_slot_start_.assign(n_points_ + 1, 0);
    pair_slot_.clear();
    pair_slot_.reserve(pairs);
    for (std::size_t j = 0; j < n_points_; ++j) {
      const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
      for (std::size_t a = b0; a < b1; ++a) {
        for (std::size_t b = a + 1; b < b1; ++b) {
          const std::uint32_t ia = obs[point_obs_[a]].image, ib = obs[point_obs_[b]].image;
          pair_slot_.push_back(
              static_cast<std::uint32_t>(system_->slot(std::min(ia, ib), std::max(ia, ib))));
        }
      }
      pair_slot_start_[j + 1] = pair_slot_.size();
    }
    if (pb_.has_interior_unknowns()) {
      io_ab_slot_ = system_->slot(io_a_block_, io_a_block_ + 1);
      io_slot_.resize(n_images_);
      for (std::size_t k = 0; k < n_images_; ++k) {
        const auto i = static_cast<std::uint32_t>(k);
        io_slot_[k] = {system_->slot(i, io_a_block_), system_->slot(i, io_a_block_ + 1)};
      }
    }
  }

  // The interior-orientation Jacobian of an image residual split into the two IO blocks, the
  // columns of the parameters that stay fixed zeroed: held by their unit diagonal alone (with
  // their columns, a "fixed" k1 with a whitened derivative ~1e8 would be as free as the others).
  void split_io(const detail::ImageObservationResidual& r, Eigen::Matrix<double, 2, 6>* Ja,
                Eigen::Matrix<double, 2, 6>* Jb) const {
    *Ja = r.J_io.leftCols<6>();
    Jb->setZero();
    Jb->leftCols<2>() = r.J_io.rightCols<2>();
    const auto& estimated = pb_.interior_unknowns();
    for (int k = 0; k < 8; ++k) {
      if (estimated[static_cast<std::size_t>(k)]) continue;
      if (k < 6) {
        Ja->col(k).setZero();
      } else {
        Jb->col(k - 6).setZero();
      }
    }
  }

  // The blocks navigation observation k touches (as in NavigationResidual), into b; their count.
  int navigation_blocks(std::size_t k, std::uint32_t* b) const {
    const auto& nav = pb_.navigation_observations();
    int m = 0;
    const auto add = [&](std::uint32_t x) {
      for (int i = 0; i < m; ++i) {
        if (b[i] == x) return;
      }
      b[m++] = x;
    };
    const auto one = [&](const NavigationObservation& o) {
      add(o.image);
      add(mount_block_);
      if (pb_.has_sync_offset()) add(timing_block_);
      if (o.strip >= 0) add(strip_block0_ + static_cast<std::uint32_t>(o.strip));
    };
    one(nav[k]);
    if (nav[k].previous >= 0) one(nav[static_cast<std::size_t>(nav[k].previous)]);
    return m;
  }

  // The navigation errors of every navigation observation at (poses, mount).
  void evaluate_navigation(const std::vector<Pose>& poses, const Mount& mount, bool jacobians) {
    const auto& nav = pb_.navigation_observations();
    nav_eval_.resize(nav.size());
    for (std::size_t k = 0; k < nav.size(); ++k) {
      nav_eval_[k] = navigation_error(nav[k].fix, poses[nav[k].image], mount, jacobians);
    }
  }

  // The whitened residual of navigation observation k (after evaluate_navigation), with its
  // Jacobians when `jacobians`.
  void navigation_residual(std::size_t k, const Globals& g, bool jacobians,
                           detail::NavigationResidual* r) const {
    const auto& nav = pb_.navigation_observations();
    r->clear();
    // One observation's eps' (residuals.hpp) times c / sigma, and its Jacobians.
    const auto term = [&](std::size_t idx, const Vector6d& c) {
      const NavigationObservation& o = nav[idx];
      const NavigationError& ne = nav_eval_[idx];
      Vector6d eps = ne.eps;
      if (pb_.has_sync_offset()) eps -= g.sync_offset_s * o.rate;
      if (o.strip >= 0) {
        const Vector6d& sd = g.strips[static_cast<std::size_t>(o.strip)];
        eps.head<3>() -= sd.head<3>() + o.strip_dt_s * sd.tail<3>();
      }
      const Vector6d w = c.cwiseProduct(o.inv_sigma);
      r->e += w.asDiagonal() * eps;
      if (!jacobians) return;
      r->add(o.image, w.asDiagonal() * ne.J_pose);
      r->add(mount_block_, w.asDiagonal() * ne.J_mount);
      if (pb_.has_sync_offset()) {
        Matrix6d J = Matrix6d::Zero();
        J.col(0) = -(w.asDiagonal() * o.rate);
        r->add(timing_block_, J);
      }
      if (o.strip >= 0) {
        Matrix6d J = Matrix6d::Zero();
        J.topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
        J.topRightCorner<3, 3>() = -o.strip_dt_s * Eigen::Matrix3d::Identity();
        r->add(strip_block0_ + static_cast<std::uint32_t>(o.strip), w.asDiagonal() * J);
      }
    };
    const NavigationObservation& n = nav[k];
    if (n.previous < 0) {
      term(k, Vector6d::Ones());
    } else {
      term(k, n.scale);
      term(static_cast<std::size_t>(n.previous), -n.scale.cwiseProduct(n.rho));
    }
  }

  // Cost v^T P v at (poses, points, mount); +inf if a point falls behind a camera.
  double cost(const std::vector<Pose>& poses, const std::vector<Eigen::Vector3d>& points,
              const Globals& g) {
    const auto& obs = pb_.image_observations();
    double sum = 0.0;
    detail::ImageObservationResidual r;
    for (std::size_t a = 0; a < obs.size(); ++a) {
      if (!r.evaluate<false>(g.io, poses[obs[a].image], points[obs[a].point], obs[a].xy_mm,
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
    if (!pb_.navigation_observations().empty()) {
      evaluate_navigation(poses, g.mount, false);
      detail::NavigationResidual rn;
      for (std::size_t k = 0; k < nav_eval_.size(); ++k) {
        navigation_residual(k, g, false, &rn);
        sum += rn.e.squaredNorm();
      }
    }
    if (pb_.mount_prior()) {
      detail::MountPriorResidual rm;
      rm.evaluate(g.mount, pb_.mount_prior()->observed, pb_.mount_prior()->inv_sigma);
      sum += rm.e.squaredNorm();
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
             const Globals& g, double lambda) {
    const auto& obs = pb_.image_observations();
    system_->set_zero();
    g_pose_.setZero(static_cast<Eigen::Index>(6 * n_blocks_));
    u_diag_.setZero(static_cast<Eigen::Index>(6 * n_blocks_));
    v_inv_.resize(n_points_);
    g_point_.resize(n_points_);
    detail::ImageObservationResidual r;
    detail::PosePriorResidual rp;
    for (const auto& p : pb_.pose_priors()) {
      rp.evaluate(poses[p.image], p.observed, p.sqrt_weight);
      system_->block(system_->diagonal_slot(p.image)) += rp.J_pose.transpose() * rp.J_pose;
      u_diag_.segment<6>(6 * p.image) += rp.J_pose.colwise().squaredNorm().transpose();
      g_pose_.segment<6>(6 * p.image) -= rp.J_pose.transpose() * rp.e;
    }
    accumulate_navigation(poses, g);
    const bool self_cal = pb_.has_interior_unknowns();
    const Eigen::Index ga = 6 * static_cast<Eigen::Index>(io_a_block_);
    const std::uint32_t iob = io_a_block_ + 1;
    Eigen::Matrix<double, 2, 6> Ja, Jb;
    for (std::size_t j = 0; j < n_points_; ++j) {
      const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
      const std::size_t m = b1 - b0;
      W_.resize(std::max(W_.size(), m));
      T_.resize(std::max(T_.size(), m));
      Eigen::Matrix3d V = Eigen::Matrix3d::Zero();
      Eigen::Vector3d gp = Eigen::Vector3d::Zero();
      Matrix63 Wa = Matrix63::Zero(), Wb = Matrix63::Zero();  // the IO blocks' W
      for (std::size_t q = 0; q < m; ++q) {
        const std::size_t a = point_obs_[b0 + q];
        const ImageObservation& o = obs[a];
        if (!r.evaluate<true>(g.io, poses[o.image], points[j], o.xy_mm, inv_sigma_[a], self_cal)) {
          failure_ = {DiagnosticKind::kNotPositivePivot,
                      "point " + pb_.point_name(static_cast<std::uint32_t>(j)) +
                          " lies behind image " + pb_.image_name(o.image)};
          return false;
        }
        W_[q] = r.J_pose.transpose() * r.J_point;
        system_->block(system_->diagonal_slot(o.image)) += r.J_pose.transpose() * r.J_pose;
        u_diag_.segment<6>(6 * o.image) += r.J_pose.colwise().squaredNorm().transpose();
        g_pose_.segment<6>(6 * o.image) -= r.J_pose.transpose() * r.e;
        V += r.J_point.transpose() * r.J_point;
        gp -= r.J_point.transpose() * r.e;
        if (self_cal) {
          split_io(r, &Ja, &Jb);
          system_->block(system_->diagonal_slot(io_a_block_)) += Ja.transpose() * Ja;
          system_->block(io_ab_slot_) += Ja.transpose() * Jb;
          system_->block(system_->diagonal_slot(iob)) += Jb.transpose() * Jb;
          system_->block(io_slot_[o.image].first) += r.J_pose.transpose() * Ja;
          system_->block(io_slot_[o.image].second) += r.J_pose.transpose() * Jb;
          g_pose_.segment<6>(ga) -= Ja.transpose() * r.e;
          g_pose_.segment<6>(ga + 6) -= Jb.transpose() * r.e;
          u_diag_.segment<6>(ga) += Ja.colwise().squaredNorm().transpose();
          u_diag_.segment<6>(ga + 6) += Jb.colwise().squaredNorm().transpose();
          Wa += Ja.transpose() * r.J_point;
          Wb += Jb.transpose() * r.J_point;
        }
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
        system_->block(system_->diagonal_slot(iq)).noalias() -= T_[q] * W_[q].transpose();
      }
      if (self_cal) {
        const Matrix63 Ta = Wa * Vinv, Tb = Wb * Vinv;
        for (std::size_t q = 0; q < m; ++q) {
          const std::uint32_t iq = obs[point_obs_[b0 + q]].image;
          system_->block(io_slot_[iq].first).noalias() -= T_[q] * Wa.transpose();
          system_->block(io_slot_[iq].second).noalias() -= T_[q] * Wb.transpose();
        }
        system_->block(system_->diagonal_slot(io_a_block_)).noalias() -= Ta * Wa.transpose();
        system_->block(io_ab_slot_).noalias() -= Ta * Wb.transpose();
        system_->block(system_->diagonal_slot(iob)).noalias() -= Tb * Wb.transpose();
        g_pose_.segment<6>(ga) -= Ta * gp;
        g_pose_.segment<6>(ga + 6) -= Tb * gp;
      }
      for (std::size_t q = 0; q < m; ++q) {
        const std::uint32_t iq = obs[point_obs_[b0 + q]].image;
        for (std::size_t p = q + 1; p < m; ++p, ++slot) {
          const std::uint32_t ip = obs[point_obs_[b0 + p]].image;
          if (iq < ip) {
            system_->block(*slot).noalias() -= T_[q] * W_[p].transpose();
          } else {
            system_->block(*slot).noalias() -= T_[p] * W_[q].transpose();
          }
        }
      }
    }
    // Damping of the reduced matrix by its own diagonal (scale-invariant like Marquardt's).
    if (lambda > 0.0) {
      for (std::size_t i = 0; i < n_blocks_; ++i) {
        Matrix6d& d = system_->block(system_->diagonal_slot(static_cast<std::uint32_t>(i)));
        d.diagonal() *= 1.0 + lambda;
      }
    }
    return true;
  }

  // The normal equations of the navigation observations (every pair of the blocks each touches)
  // and of the mount prior; the held components of the timing and strip blocks get a unit
  // diagonal (their gradient is 0, so their increment stays 0).
  void accumulate_navigation(const std::vector<Pose>& poses, const Globals& g) {
    const auto& nav = pb_.navigation_observations();
    if (!nav.empty()) {
      evaluate_navigation(poses, g.mount, true);
      detail::NavigationResidual r;
      for (std::size_t k = 0; k < nav.size(); ++k) {
        navigation_residual(k, g, true, &r);
        for (int x = 0; x < r.blocks; ++x) {
          const std::uint32_t a = r.block[x];
          g_pose_.segment<6>(6 * static_cast<Eigen::Index>(a)) -= r.J[x].transpose() * r.e;
          u_diag_.segment<6>(6 * static_cast<Eigen::Index>(a)) +=
              r.J[x].colwise().squaredNorm().transpose();
          for (int y = 0; y < r.blocks; ++y) {
            const std::uint32_t b = r.block[y];
            if (a < b) {
              system_->block(system_->slot(a, b)) += r.J[x].transpose() * r.J[y];
            } else if (a == b) {
              system_->block(system_->diagonal_slot(a)) += r.J[x].transpose() * r.J[x];
            }
          }
        }
      }
    }
    if (pb_.mount_prior()) {
      detail::MountPriorResidual rm;
      rm.evaluate(g.mount, pb_.mount_prior()->observed, pb_.mount_prior()->inv_sigma);
      const Eigen::Index gm = 6 * static_cast<Eigen::Index>(mount_block_);
      system_->block(system_->diagonal_slot(mount_block_)) += rm.J_mount.transpose() * rm.J_mount;
      g_pose_.segment<6>(gm) -= rm.J_mount.transpose() * rm.e;
      u_diag_.segment<6>(gm) += rm.J_mount.colwise().squaredNorm().transpose();
    }
    const auto hold = [&](std::uint32_t block, int first) {
      Matrix6d& d = system_->block(system_->diagonal_slot(block));
      for (int c = first; c < 6; ++c) {
        d(c, c) += 1.0;
        u_diag_(6 * static_cast<Eigen::Index>(block) + c) += 1.0;
      }
    };
    if (pb_.has_sync_offset()) hold(timing_block_, 1);
    if (pb_.has_interior_unknowns()) {
      // The interior parameters that stay fixed, and io_b's four spare components.
      const auto& est = pb_.interior_unknowns();
      for (int k = 0; k < 8; ++k) {
        if (est[static_cast<std::size_t>(k)]) continue;
        const std::uint32_t block = io_a_block_ + (k < 6 ? 0 : 1);
        const int c = k < 6 ? k : k - 6;
        system_->block(system_->diagonal_slot(block))(c, c) += 1.0;
        u_diag_(6 * static_cast<Eigen::Index>(block) + c) += 1.0;
      }
      hold(io_a_block_ + 1, 2);
    }
    for (std::size_t s = 0; s < pb_.strip_drifts().size(); ++s) {
      if (!pb_.strip_drifts()[s].drift) hold(strip_block0_ + static_cast<std::uint32_t>(s), 3);
    }
  }

  // Back-substitution of the points: dp_j = V^-1 (g_p - sum W^T dc).
  void back_substitute(const std::vector<Pose>& poses, const std::vector<Eigen::Vector3d>& points,
                       const Globals& g, const Eigen::VectorXd& d_pose,
                       std::vector<Eigen::Vector3d>* d_point) {
    const auto& obs = pb_.image_observations();
    d_point->resize(n_points_);
    detail::ImageObservationResidual r;
    const bool self_cal = pb_.has_interior_unknowns();
    const Eigen::Index ga = 6 * static_cast<Eigen::Index>(io_a_block_);
    Eigen::Matrix<double, 2, 6> Ja, Jb;
    for (std::size_t j = 0; j < n_points_; ++j) {
      Eigen::Vector3d rhs = g_point_[j];
      for (std::size_t b = point_obs_start_[j]; b < point_obs_start_[j + 1]; ++b) {
        const std::size_t a = point_obs_[b];
        r.evaluate<true>(g.io, poses[obs[a].image], points[j], obs[a].xy_mm, inv_sigma_[a],
                         self_cal);
        Eigen::Vector2d dm = r.J_pose * d_pose.segment<6>(6 * obs[a].image);
        if (self_cal) {
          split_io(r, &Ja, &Jb);
          dm += Ja * d_pose.segment<6>(ga) + Jb * d_pose.segment<6>(ga + 6);
        }
        rhs -= r.J_point.transpose() * dm;
      }
      (*d_point)[j] = v_inv_[j] * rhs;
    }
  }

  const Problem& pb_;
  std::size_t n_images_ = 0, n_points_ = 0, n_blocks_ = 0;
  std::uint32_t mount_block_ = 0, timing_block_ = 0, strip_block0_ = 0, io_a_block_ = 0;
  std::vector<std::pair<std::size_t, std::size_t>> io_slot_;  // per image: (i, io_a), (i, io_b)
  std::size_t io_ab_slot_ = 0;
  std::vector<NavigationError> nav_eval_;
  std::vector<std::size_t> point_obs_start_, point_obs_;
  std::vector<int> control_of_point_;
  std::vector<double> inv_sigma_;
  std::vector<std::size_t> pair_slot_start_;
  std::vector<std::size_t> pair_slot_;
  std::shared_ptr<detail::ReducedCameraSystem> system_ =
      std::make_shared<detail::ReducedCameraSystem>();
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
  Solution sol;
  const std::size_t n_images = problem.image_count();
  const std::size_t n_points = problem.point_count();
  sol.poses.resize(n_images);
  for (std::size_t i = 0; i < n_images; ++i) {
    sol.poses[i] = problem.initial_pose(static_cast<std::uint32_t>(i));
  }
  sol.points_L.assign(n_points, Eigen::Vector3d::Zero());
  for (const auto& c : problem.control_points()) sol.points_L[c.point] = c.p_L;
  const bool has_mount = problem.has_mount();
  if (has_mount) sol.mount = problem.initial_mount();
  long n_global = has_mount ? 6 : 0;
  for (bool e : problem.interior_unknowns()) n_global += e ? 1 : 0;
  if (problem.has_sync_offset()) n_global += 1;
  for (const StripDrift& sd : problem.strip_drifts()) n_global += sd.drift ? 6 : 3;
  sol.n_unknowns = static_cast<long>(6 * n_images + 3 * n_points) + n_global;
  sol.n_observations =
      static_cast<long>(2 * problem.image_observations().size() + 6 * problem.pose_priors().size() +
                        6 * problem.navigation_observations().size());
  if (problem.mount_prior()) {
    for (int k = 0; k < 6; ++k) sol.n_observations += problem.mount_prior()->inv_sigma(k) > 0.0;
  }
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
  Globals globals;
  globals.io = problem.interior();
  globals.mount = problem.initial_mount();
  globals.sync_offset_s = problem.initial_sync_offset_s();
  globals.strips.assign(problem.strip_drifts().size(), Vector6d::Zero());
  Globals trial_globals = globals;
  double cost = engine.cost(poses, points, globals);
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
  const auto pivot_message = [&](long image) -> std::string {
    if (has_mount && image == static_cast<long>(n_images)) {
      return "the mount (boresight and lever arm): vanishing pivot in the reduced camera system "
             "(the "
             "block does not determine it: check the spread of headings and the control)";
    }
    if (problem.has_sync_offset() && image == static_cast<long>(n_images + 1)) {
      return "the sync offset: vanishing pivot (it is not separable from the lever arm when every "
             "strip is flown at the same speed: give a mount prior)";
    }
    if (image > static_cast<long>(n_images)) {
      const std::size_t s = static_cast<std::size_t>(image) - n_images - (has_mount ? 1 : 0) -
                            (problem.has_sync_offset() ? 1 : 0);
      if (s < problem.strip_drifts().size()) {
        return "strip drift " + problem.strip_drifts()[s].name +
               ": vanishing pivot (a strip shift is not separable from the lever arm's z: give a "
               "mount prior)";
      }
    }
    if (image >= static_cast<long>(engine.io_a_block_)) {
      return "the interior orientation: vanishing pivot (the block does not determine the "
             "self-calibration parameters: fewer of them, more control, or a lever-arm prior)";
    }
    if (image >= static_cast<long>(n_images)) {
      return "a global parameter block: vanishing pivot (not determined by the block)";
    }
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
    if (!engine.build(poses, points, globals, lambda)) {
      not_positive(engine.failure_.message);
      break;
    }
    info.seconds_schur = seconds_since(t0);
    const auto t1 = Clock::now();
    const long bad = engine.system_->factorize(&engine.u_diag_);
    info.seconds_factorize = seconds_since(t1);
    if (bad >= 0) {
      if (lambda == 0.0) {
        not_positive(pivot_message(bad));
        break;
      }
      lambda *= 10.0;
      continue;
    }
    const Eigen::VectorXd d_pose = engine.system_->solve(engine.g_pose_);
    engine.back_substitute(poses, points, globals, d_pose, &d_point);
    double max_pos = 0.0, max_ang = 0.0;
    for (std::size_t i = 0; i < n_images; ++i) {
      const Vector6d d = d_pose.segment<6>(static_cast<Eigen::Index>(6 * i));
      max_pos = std::max(max_pos, d.head<3>().lpNorm<Eigen::Infinity>());
      max_ang = std::max(max_ang, d.tail<3>().lpNorm<Eigen::Infinity>());
      trial_poses[i] = apply_increment(poses[i], d);
    }
    if (has_mount) {
      Eigen::Index at = static_cast<Eigen::Index>(6 * n_images);
      const Vector6d d = d_pose.segment<6>(at);
      max_pos = std::max(max_pos, d.head<3>().lpNorm<Eigen::Infinity>());
      max_ang = std::max(max_ang, d.tail<3>().lpNorm<Eigen::Infinity>());
      trial_globals.mount = apply_increment(globals.mount, d);
      at += 6;
      if (problem.has_sync_offset()) {
        // 1 ms of offset moves the positions by ~7 cm at 70 m/s: compared as 100 m/s x dt.
        max_pos = std::max(max_pos, 100.0 * std::abs(d_pose(at)));
        trial_globals.sync_offset_s = globals.sync_offset_s + d_pose(at);
        at += 6;
      }
      for (std::size_t k = 0; k < globals.strips.size(); ++k, at += 6) {
        const Vector6d ds = d_pose.segment<6>(at);
        max_pos = std::max(max_pos, ds.head<3>().lpNorm<Eigen::Infinity>());
        max_pos = std::max(max_pos, 100.0 * ds.tail<3>().lpNorm<Eigen::Infinity>());
        trial_globals.strips[k] = globals.strips[k] + ds;
      }
    }
    if (problem.has_interior_unknowns()) {
      const Eigen::Index at = 6 * static_cast<Eigen::Index>(engine.io_a_block_);
      const Vector6d da = d_pose.segment<6>(at), db = d_pose.segment<6>(at + 6);
      InteriorOrientation& io = trial_globals.io;
      io = globals.io;
      io.focal_mm += da(0);
      io.x0_mm += da(1);
      io.y0_mm += da(2);
      io.distortion.k1 += da(3);
      io.distortion.k2 += da(4);
      io.distortion.k3 += da(5);
      io.distortion.p1 += db(0);
      io.distortion.p2 += db(1);
      // The update's largest image displacement (mm, at 150 mm from the principal point), as a
      // ground distance at 1:10000 (m): 1e-5 mm of image is 0.1 mm on the ground.
      const double r = 150.0, r2 = r * r;
      const double image_mm =
          std::abs(da(1)) + std::abs(da(2)) + std::abs(da(0)) * r / globals.io.focal_mm +
          r * r2 * (std::abs(da(3)) + r2 * (std::abs(da(4)) + r2 * std::abs(da(5)))) +
          3.0 * r2 * (std::abs(db(0)) + std::abs(db(1)));
      max_pos = std::max(max_pos, 10.0 * image_mm);
    }
    for (std::size_t j = 0; j < n_points; ++j) {
      max_pos = std::max(max_pos, d_point[j].lpNorm<Eigen::Infinity>());
      trial_points[j] = points[j] + d_point[j];
    }
    const double trial_cost = engine.cost(trial_poses, trial_points, trial_globals);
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
      std::swap(globals, trial_globals);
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
  if (has_mount) sol.mount = globals.mount;
  if (problem.has_interior_unknowns()) sol.interior = globals.io;
  if (problem.has_sync_offset()) sol.sync_offset_s = globals.sync_offset_s;
  sol.strip_drift = globals.strips;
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
    r.evaluate<false>(globals.io, poses[obs[a].image], points[obs[a].point], obs[a].xy_mm, 1.0);
    sol.image_residuals_mm[a] = r.e;
  }
  for (const auto& c : problem.control_points()) {
    sol.control_residuals_m.push_back(points[c.point] - c.p_L);
  }
  for (const auto& p : problem.pose_priors()) {
    sol.pose_prior_residuals.push_back(pose_difference(p.observed, poses[p.image]));
  }
  for (const auto& n : problem.navigation_observations()) {
    Vector6d eps = navigation_error(n.fix, poses[n.image], globals.mount, false).eps;
    if (problem.has_sync_offset()) eps -= globals.sync_offset_s * n.rate;
    if (n.strip >= 0) {
      const Vector6d& sd = globals.strips[static_cast<std::size_t>(n.strip)];
      eps.head<3>() -= sd.head<3>() + n.strip_dt_s * sd.tail<3>();
    }
    sol.navigation_residuals.push_back(eps);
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
    if (!engine.build(poses, points, globals, 0.0)) {
      not_positive(engine.failure_.message);
      return sol;
    }
    const long bad = engine.system_->factorize(&engine.u_diag_);
    if (bad >= 0) {
      not_positive(pivot_message(bad));
      return sol;
    }
  }
  const double s2 = sol.redundancy > 0 ? sol.sigma0 * sol.sigma0 : 1.0;
  const auto n_rows = static_cast<Eigen::Index>(6 * engine.system_->blocks());
  if (options.keep_factor) {
    sol.pose_functional_covariance =
        std::make_shared<PoseFunctionalCovariance>(engine.system_, n_images, s2);
  }
  // Blocks of S^-1 with a global block among (i, k): from the selected inversion, or from the
  // solves S x = e_j for the global unknowns' columns j (compute_pose_covariance off).
  Eigen::MatrixXd global_columns;
  if (options.compute_pose_covariance) {
    engine.system_->compute_selected_inverse();
  } else {
    const Eigen::Index first = static_cast<Eigen::Index>(6 * n_images);
    global_columns.resize(n_rows, n_rows - first);
    Eigen::VectorXd e = Eigen::VectorXd::Zero(n_rows);
    for (Eigen::Index j = first; j < n_rows; ++j) {
      e[j] = 1.0;
      global_columns.col(j - first) = engine.system_->solve(e);
      e[j] = 0.0;
    }
  }
  const auto inverse_block = [&](std::uint32_t i, std::uint32_t k) -> Matrix6d {
    if (options.compute_pose_covariance) return engine.system_->inverse_block(i, k);
    return global_columns.block<6, 6>(6 * static_cast<Eigen::Index>(i),
                                      6 * static_cast<Eigen::Index>(k - n_images));
  };
  if (options.compute_pose_covariance) {
    sol.cov_pose.resize(n_images);
    for (std::size_t i = 0; i < n_images; ++i) {
      const auto ii = static_cast<std::uint32_t>(i);
      const Matrix6d c = engine.system_->inverse_block(ii, ii);
      sol.cov_pose[i] = s2 * 0.5 * (c + c.transpose());
    }
  }
  if (has_mount) {
    const auto m = static_cast<std::uint32_t>(n_images);
    const Matrix6d c = inverse_block(m, m);
    sol.cov_mount = s2 * 0.5 * (c + c.transpose());
    if (problem.has_sync_offset()) {
      sol.sigma_sync_offset_s = std::sqrt(s2 * inverse_block(m + 1, m + 1)(0, 0));
      sol.cov_mount_sync_offset = s2 * inverse_block(m, m + 1).col(0);
    }
    const std::uint32_t s0 = m + 1 + (problem.has_sync_offset() ? 1 : 0);
    for (std::size_t k = 0; k < problem.strip_drifts().size(); ++k) {
      const auto b = s0 + static_cast<std::uint32_t>(k);
      Matrix6d cs = inverse_block(b, b);
      cs = s2 * 0.5 * (cs + cs.transpose());
      if (!problem.strip_drifts()[k].drift) {
        cs.bottomRows<3>().setZero();
        cs.rightCols<3>().setZero();
      }
      sol.cov_strip_drift.push_back(cs);
    }
  }
  if (problem.has_interior_unknowns()) {
    const auto a = engine.io_a_block_;
    Eigen::Matrix<double, 12, 12> c;
    c.topLeftCorner<6, 6>() = inverse_block(a, a);
    c.topRightCorner<6, 6>() = inverse_block(a, a + 1);
    c.bottomLeftCorner<6, 6>() = c.topRightCorner<6, 6>().transpose();
    c.bottomRightCorner<6, 6>() = inverse_block(a + 1, a + 1);
    const std::array<int, 8> at{0, 1, 2, 3, 4, 5, 6, 7};
    for (int x = 0; x < 8; ++x) {
      for (int y = 0; y < 8; ++y) {
        const bool fixed = !problem.interior_unknowns()[static_cast<std::size_t>(x)] ||
                           !problem.interior_unknowns()[static_cast<std::size_t>(y)];
        sol.cov_interior(x, y) = fixed ? 0.0 : s2 * 0.5 * (c(at[x], at[y]) + c(at[y], at[x]));
      }
    }
    if (has_mount) {
      const auto m = static_cast<std::uint32_t>(n_images);
      Eigen::Matrix<double, 6, 12> cm;
      cm.leftCols<6>() = inverse_block(m, a);
      cm.rightCols<6>() = inverse_block(m, a + 1);
      for (int y = 0; y < 8; ++y) {
        sol.cov_mount_interior.col(y) = problem.interior_unknowns()[static_cast<std::size_t>(y)]
                                            ? Vector6d(s2 * cm.col(y))
                                            : Vector6d::Zero();
      }
    }
  }
  if (!options.compute_point_covariance || !options.compute_pose_covariance) return sol;
  // With Z the cofactor blocks (S^-1) of the blocks coupled with point j -- its images and, with
  // self-calibration, the two IO blocks -- and the point eliminated:
  //   Q_pp = V^-1 + V^-1 (sum_xy W_x^T Z_xy W_y) V^-1,   Q_(x) p = -(sum_y Z_xy W_y) V^-1.
  // Redundancy numbers of observation a (whitened Jacobian J_a = [J_c, J_io_a, J_io_b, J_p]):
  //   r_a = 1 - diag(J_a Q_a J_a^T), Q_a the joint cofactor of its blocks and point.
  sol.cov_point_L_m2.resize(n_points);
  sol.image_redundancy.assign(obs.size(), Eigen::Vector2d::Zero());
  sol.image_redundancy_matrix.assign(obs.size(), Eigen::Matrix2d::Zero());
  sol.image_cross_redundancy.clear();
  sol.control_redundancy.assign(problem.control_points().size(), Eigen::Vector3d::Zero());
  const bool self_cal = problem.has_interior_unknowns();
  std::vector<Matrix63> W, ZW;
  std::vector<Eigen::Matrix<double, 2, 6>> Jc, Jio_a, Jio_b;
  std::vector<Eigen::Matrix<double, 2, 3>> Jp;
  std::vector<std::uint32_t> blk;
  std::vector<std::size_t> index;
  std::vector<Matrix6d> Z;
  Eigen::Matrix<double, 2, 6> Ja, Jb;
  for (std::size_t j = 0; j < n_points; ++j) {
    W.clear();
    Jc.clear();
    Jio_a.clear();
    Jio_b.clear();
    Jp.clear();
    blk.clear();
    index.clear();
    Matrix63 Wa = Matrix63::Zero(), Wb = Matrix63::Zero();
    for (std::size_t b = engine.point_obs_start_[j]; b < engine.point_obs_start_[j + 1]; ++b) {
      const std::size_t a = engine.point_obs_[b];
      r.evaluate<true>(globals.io, lin_poses[obs[a].image], lin_points[j], obs[a].xy_mm,
                       engine.inv_sigma_[a], self_cal);
      W.push_back(r.J_pose.transpose() * r.J_point);
      Jc.push_back(r.J_pose);
      Jp.push_back(r.J_point);
      if (self_cal) {
        engine.split_io(r, &Ja, &Jb);
        Jio_a.push_back(Ja);
        Jio_b.push_back(Jb);
        Wa += Ja.transpose() * r.J_point;
        Wb += Jb.transpose() * r.J_point;
      }
      blk.push_back(obs[a].image);
      index.push_back(a);
    }
    const std::size_t k = index.size();  // observations; blocks 0..k-1 are their images
    if (self_cal) {
      blk.push_back(engine.io_a_block_);
      blk.push_back(engine.io_a_block_ + 1);
      W.push_back(Wa);
      W.push_back(Wb);
    }
    const std::size_t nb = blk.size();
    Z.resize(nb * nb);
    for (std::size_t x = 0; x < nb; ++x) {
      Z[x * nb + x] = engine.system_->inverse_block(blk[x], blk[x]);
      for (std::size_t y = x + 1; y < nb; ++y) {
        Z[x * nb + y] = engine.system_->inverse_block(blk[x], blk[y]);
        Z[y * nb + x] = Z[x * nb + y].transpose();
      }
    }
    ZW.assign(nb, Matrix63::Zero());
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (std::size_t x = 0; x < nb; ++x) {
      for (std::size_t y = 0; y < nb; ++y) ZW[x] += Z[x * nb + y] * W[y];
      M += W[x].transpose() * ZW[x];
    }
    const Eigen::Matrix3d& Vinv = engine.v_inv_[j];
    Eigen::Matrix3d Qp = Vinv + Vinv * M * Vinv;
    Qp = 0.5 * (Qp + Qp.transpose());
    sol.cov_point_L_m2[j] = s2 * Qp;
    for (std::size_t a = 0; a < k; ++a) {
      // Observation a's blocks: its image (block a), then the IO blocks (k, k + 1).
      std::size_t at[3] = {a, k, k + 1};
      const Eigen::Matrix<double, 2, 6>* J[3] = {&Jc[a], nullptr, nullptr};
      std::size_t n_at = 1;
      if (self_cal) {
        J[1] = &Jio_a[a];
        J[2] = &Jio_b[a];
        n_at = 3;
      }
      Eigen::Matrix2d q = Jp[a] * Qp * Jp[a].transpose();
      for (std::size_t x = 0; x < n_at; ++x) {
        const Eigen::Matrix2d cross = *J[x] * (-ZW[at[x]] * Vinv) * Jp[a].transpose();
        q += cross + cross.transpose();
        for (std::size_t y = 0; y < n_at; ++y) {
          q += *J[x] * Z[at[x] * nb + at[y]] * J[y]->transpose();
        }
      }
      q = 0.5 * (q + q.transpose());
      sol.image_redundancy_matrix[index[a]] = Eigen::Matrix2d::Identity() - q;
      sol.image_redundancy[index[a]] = Eigen::Vector2d::Ones() - q.diagonal();
    }
    if (options.compute_cross_redundancy) {
      // R_ab = -J_a Q_(ab) J_b^T (the observations are independent: no Q_ll term), with the
      // same blocks as q above: the point, image a's and b's poses and the IO.
      const std::size_t n_at = self_cal ? 3 : 1;
      const auto jac = [&](std::size_t a, std::size_t x) -> const Eigen::Matrix<double, 2, 6>& {
        return x == 0 ? Jc[a] : (x == 1 ? Jio_a[a] : Jio_b[a]);
      };
      const auto blk_of = [&](std::size_t a, std::size_t x) { return x == 0 ? a : k + x - 1; };
      for (std::size_t a = 0; a < k; ++a) {
        for (std::size_t b = a + 1; b < k; ++b) {
          Eigen::Matrix2d q = Jp[a] * Qp * Jp[b].transpose();
          for (std::size_t x = 0; x < n_at; ++x) {
            // Q_(x)p = -ZW[x] V^-1: pose/IO block x with the point.
            q += jac(a, x) * (-ZW[blk_of(a, x)] * Vinv) * Jp[b].transpose();
            q += Jp[a] * (-ZW[blk_of(b, x)] * Vinv).transpose() * jac(b, x).transpose();
            for (std::size_t y = 0; y < n_at; ++y) {
              q += jac(a, x) * Z[blk_of(a, x) * nb + blk_of(b, y)] * jac(b, y).transpose();
            }
          }
          sol.image_cross_redundancy.push_back(
              {static_cast<std::uint32_t>(index[a]), static_cast<std::uint32_t>(index[b]), -q});
        }
      }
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
        rp.J_pose * engine.system_->inverse_block(p.image, p.image) * rp.J_pose.transpose();
    sol.pose_prior_redundancy.push_back(Vector6d::Ones() - q.diagonal());
  }
  return sol;
}

}  // namespace georef::host::bundle
