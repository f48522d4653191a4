// The linearisation of bundle::solve (solver_internal.hpp): the cost, the normal equations with
// the points eliminated (Schur complement) and the back-substitution of the points.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>
#include <string>

#include "solver_internal.hpp"

namespace georef::host::bundle::detail {

void Engine::split_io(const ImageObservationResidual& r, Eigen::Matrix<double, 2, 6>* Ja,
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

// The navigation errors of every navigation observation at (poses, mount).
void Engine::evaluate_navigation(const std::vector<Pose>& poses, const Mount& mount,
                                 bool jacobians) {
  const auto& nav = pb_.navigation_observations();
  nav_eval_.resize(nav.size());
  for (std::size_t k = 0; k < nav.size(); ++k) {
    nav_eval_[k] = navigation_error(nav[k].fix, poses[nav[k].image], mount, jacobians);
  }
}

// The whitened residual of navigation observation k (after evaluate_navigation), with its
// Jacobians when `jacobians`.
void Engine::navigation_residual(std::size_t k, const Globals& g, bool jacobians,
                                 NavigationResidual* r) const {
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

double Engine::cost(const State& state) {
  const std::vector<Pose>& poses = state.poses;
  const std::vector<Eigen::Vector3d>& points = state.points;
  const Globals& g = state.globals;
  const auto& obs = pb_.image_observations();
  double sum = 0.0;
  ImageObservationResidual r;
  for (std::size_t a = 0; a < obs.size(); ++a) {
    if (!r.evaluate<false>(g.io, poses[obs[a].image], points[obs[a].point], obs[a].xy_mm,
                           inv_sigma_[a])) {
      return std::numeric_limits<double>::infinity();
    }
    sum += r.e.squaredNorm();
  }
  ControlPointResidual rc;
  for (const auto& c : pb_.control_points()) {
    rc.evaluate(points[c.point], c.p_L, c.sqrt_weight);
    sum += rc.e.squaredNorm();
  }
  PosePriorResidual rp;
  for (const auto& p : pb_.pose_priors()) {
    rp.evaluate(poses[p.image], p.observed, p.sqrt_weight);
    sum += rp.e.squaredNorm();
  }
  if (!pb_.navigation_observations().empty()) {
    evaluate_navigation(poses, g.mount, false);
    NavigationResidual rn;
    for (std::size_t k = 0; k < nav_eval_.size(); ++k) {
      navigation_residual(k, g, false, &rn);
      sum += rn.e.squaredNorm();
    }
  }
  if (pb_.mount_prior()) {
    MountPriorResidual rm;
    rm.evaluate(g.mount, pb_.mount_prior()->observed, pb_.mount_prior()->inv_sigma);
    sum += rm.e.squaredNorm();
  }
  return sum;
}

bool Engine::build(const State& state, double lambda) {
  system_->set_zero();
  g_pose_.setZero(static_cast<Eigen::Index>(6 * n_blocks_));
  u_diag_.setZero(static_cast<Eigen::Index>(6 * n_blocks_));
  v_inv_.resize(n_points_);
  g_point_.resize(n_points_);
  accumulate_pose_priors(state.poses);
  accumulate_navigation(state.poses, state.globals);
  for (std::size_t j = 0; j < n_points_; ++j) {
    if (!eliminate_point(j, state, lambda)) return false;
  }
  damp_reduced_system(lambda);
  return true;
}

void Engine::accumulate_pose_priors(const std::vector<Pose>& poses) {
  PosePriorResidual rp;
  for (const auto& p : pb_.pose_priors()) {
    rp.evaluate(poses[p.image], p.observed, p.sqrt_weight);
    system_->block(system_->diagonal_slot(p.image)) += rp.J_pose.transpose() * rp.J_pose;
    u_diag_.segment<6>(6 * p.image) += rp.J_pose.colwise().squaredNorm().transpose();
    g_pose_.segment<6>(6 * p.image) -= rp.J_pose.transpose() * rp.e;
  }
}

// The normal equations of the navigation observations (every pair of the blocks each touches)
// and of the mount prior; the held components of the timing and strip blocks get a unit
// diagonal (their gradient is 0, so their increment stays 0).
void Engine::accumulate_navigation(const std::vector<Pose>& poses, const Globals& g) {
  if (!pb_.navigation_observations().empty()) accumulate_navigation_observations(poses, g);
  if (pb_.mount_prior()) accumulate_mount_prior(g);
  hold_fixed_components();
}

void Engine::accumulate_navigation_observations(const std::vector<Pose>& poses, const Globals& g) {
  const auto& nav = pb_.navigation_observations();
  evaluate_navigation(poses, g.mount, true);
  NavigationResidual r;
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

void Engine::accumulate_mount_prior(const Globals& g) {
  MountPriorResidual rm;
  rm.evaluate(g.mount, pb_.mount_prior()->observed, pb_.mount_prior()->inv_sigma);
  const Eigen::Index gm = 6 * static_cast<Eigen::Index>(mount_block_);
  system_->block(system_->diagonal_slot(mount_block_)) += rm.J_mount.transpose() * rm.J_mount;
  g_pose_.segment<6>(gm) -= rm.J_mount.transpose() * rm.e;
  u_diag_.segment<6>(gm) += rm.J_mount.colwise().squaredNorm().transpose();
}

void Engine::hold_fixed_components() {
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

// Point j's rays and control into the normal equations, then the point eliminated from them.
bool Engine::eliminate_point(std::size_t j, const State& state, double lambda) {
  PointNormals pn;
  if (!accumulate_point_rays(j, state, &pn)) return false;
  if (control_of_point_[j] >= 0) accumulate_point_control(j, state.points[j], &pn);
  pn.V.diagonal() *= 1.0 + lambda;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(pn.V);
  const Eigen::Vector3d ev = eig.eigenvalues();
  if (!(ev(0) > kPointPivotTolerance * ev(2))) {
    failure_ = {DiagnosticKind::kNotPositivePivot,
                "point " + pb_.point_name(static_cast<std::uint32_t>(j)) +
                    ": position not determined (vanishing pivot of its 3x3 block)"};
    return false;
  }
  // Constructed, not assigned: Eigen evaluates the product differently (last bits) in the two.
  const Eigen::Matrix3d Vinv =
      eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  v_inv_[j] = Vinv;
  g_point_[j] = pn.gp;
  schur_complement_point(j, Vinv, pn);
  return true;
}

// The image observations of point j: their images' diagonal blocks and gradients (and the IO
// blocks'), the point's V and gradient, and the W = J_pose^T J_point coupling them (W_).
bool Engine::accumulate_point_rays(std::size_t j, const State& state, PointNormals* pn) {
  const auto& obs = pb_.image_observations();
  const bool self_cal = pb_.has_interior_unknowns();
  const Eigen::Index ga = 6 * static_cast<Eigen::Index>(io_a_block_);
  const std::uint32_t iob = io_a_block_ + 1;
  const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
  const std::size_t m = b1 - b0;
  W_.resize(std::max(W_.size(), m));
  T_.resize(std::max(T_.size(), m));
  ImageObservationResidual r;
  Eigen::Matrix<double, 2, 6> Ja, Jb;
  for (std::size_t q = 0; q < m; ++q) {
    const std::size_t a = point_obs_[b0 + q];
    const ImageObservation& o = obs[a];
    if (!r.evaluate<true>(state.globals.io, state.poses[o.image], state.points[j], o.xy_mm,
                          inv_sigma_[a], self_cal)) {
      failure_ = {DiagnosticKind::kNotPositivePivot,
                  "point " + pb_.point_name(static_cast<std::uint32_t>(j)) + " lies behind image " +
                      pb_.image_name(o.image)};
      return false;
    }
    W_[q] = r.J_pose.transpose() * r.J_point;
    system_->block(system_->diagonal_slot(o.image)) += r.J_pose.transpose() * r.J_pose;
    u_diag_.segment<6>(6 * o.image) += r.J_pose.colwise().squaredNorm().transpose();
    g_pose_.segment<6>(6 * o.image) -= r.J_pose.transpose() * r.e;
    pn->V += r.J_point.transpose() * r.J_point;
    pn->gp -= r.J_point.transpose() * r.e;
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
      pn->Wa += Ja.transpose() * r.J_point;
      pn->Wb += Jb.transpose() * r.J_point;
    }
  }
  return true;
}

void Engine::accumulate_point_control(std::size_t j, const Eigen::Vector3d& point,
                                      PointNormals* pn) const {
  const ControlObservation& c = pb_.control_points()[control_of_point_[j]];
  ControlPointResidual rc;
  rc.evaluate(point, c.p_L, c.sqrt_weight);
  pn->V += rc.J_point.transpose() * rc.J_point;
  pn->gp -= rc.J_point.transpose() * rc.e;
}

// Schur complement: S -= W V^-1 W^T, g -= W V^-1 g_p.
void Engine::schur_complement_point(std::size_t j, const Eigen::Matrix3d& Vinv,
                                    const PointNormals& pn) {
  const auto& obs = pb_.image_observations();
  const std::size_t b0 = point_obs_start_[j], m = point_obs_start_[j + 1] - b0;
  const Eigen::Vector3d& gp = pn.gp;
  const std::size_t* slot = pair_slot_.data() + pair_slot_start_[j];
  for (std::size_t q = 0; q < m; ++q) {
    T_[q] = W_[q] * Vinv;
    const std::uint32_t iq = obs[point_obs_[b0 + q]].image;
    g_pose_.segment<6>(6 * iq) -= T_[q] * gp;
    system_->block(system_->diagonal_slot(iq)).noalias() -= T_[q] * W_[q].transpose();
  }
  if (pb_.has_interior_unknowns()) {
    const Eigen::Index ga = 6 * static_cast<Eigen::Index>(io_a_block_);
    const std::uint32_t iob = io_a_block_ + 1;
    const Matrix63 Ta = pn.Wa * Vinv, Tb = pn.Wb * Vinv;
    for (std::size_t q = 0; q < m; ++q) {
      const std::uint32_t iq = obs[point_obs_[b0 + q]].image;
      system_->block(io_slot_[iq].first).noalias() -= T_[q] * pn.Wa.transpose();
      system_->block(io_slot_[iq].second).noalias() -= T_[q] * pn.Wb.transpose();
    }
    system_->block(system_->diagonal_slot(io_a_block_)).noalias() -= Ta * pn.Wa.transpose();
    system_->block(io_ab_slot_).noalias() -= Ta * pn.Wb.transpose();
    system_->block(system_->diagonal_slot(iob)).noalias() -= Tb * pn.Wb.transpose();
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
void Engine::damp_reduced_system(double lambda) {
  if (!(lambda > 0.0)) return;
  for (std::size_t i = 0; i < n_blocks_; ++i) {
    Matrix6d& d = system_->block(system_->diagonal_slot(static_cast<std::uint32_t>(i)));
    d.diagonal() *= 1.0 + lambda;
  }
}

void Engine::back_substitute(const State& state, const Eigen::VectorXd& d_pose,
                             std::vector<Eigen::Vector3d>* d_point) {
  const auto& obs = pb_.image_observations();
  d_point->resize(n_points_);
  ImageObservationResidual r;
  const bool self_cal = pb_.has_interior_unknowns();
  const Eigen::Index ga = 6 * static_cast<Eigen::Index>(io_a_block_);
  Eigen::Matrix<double, 2, 6> Ja, Jb;
  for (std::size_t j = 0; j < n_points_; ++j) {
    Eigen::Vector3d rhs = g_point_[j];
    for (std::size_t b = point_obs_start_[j]; b < point_obs_start_[j + 1]; ++b) {
      const std::size_t a = point_obs_[b];
      r.evaluate<true>(state.globals.io, state.poses[obs[a].image], state.points[j], obs[a].xy_mm,
                       inv_sigma_[a], self_cal);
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

}  // namespace georef::host::bundle::detail
