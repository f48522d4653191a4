// The covariances of bundle::solve (solver_internal.hpp): S^-1 blocks by selected inversion of
// the undamped factor, the global blocks' covariances, the point covariances and the redundancy
// numbers.
#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "solver_internal.hpp"

namespace georef::host::bundle::detail {

namespace {

// Blocks of S^-1 with a global block among (i, k): from the selected inversion, or from the
// solves S x = e_j for the global unknowns' columns j (compute_pose_covariance off).
class GlobalInverseBlocks {
 public:
  GlobalInverseBlocks(ReducedCameraSystem* system, std::size_t n_images, bool selected_inversion)
      : system_(*system), n_images_(n_images), selected_inversion_(selected_inversion) {
    if (selected_inversion_) {
      system_.compute_selected_inverse();
      return;
    }
    const auto n_rows = static_cast<Eigen::Index>(6 * system_.blocks());
    const Eigen::Index first = static_cast<Eigen::Index>(6 * n_images);
    global_columns_.resize(n_rows, n_rows - first);
    Eigen::VectorXd e = Eigen::VectorXd::Zero(n_rows);
    for (Eigen::Index j = first; j < n_rows; ++j) {
      e[j] = 1.0;
      global_columns_.col(j - first) = system_.solve(e);
      e[j] = 0.0;
    }
  }

  [[nodiscard]] Matrix6d operator()(std::uint32_t i, std::uint32_t k) const {
    if (selected_inversion_) return system_.inverse_block(i, k);
    return global_columns_.block<6, 6>(6 * static_cast<Eigen::Index>(i),
                                       6 * static_cast<Eigen::Index>(k - n_images_));
  }

 private:
  ReducedCameraSystem& system_;
  std::size_t n_images_;
  bool selected_inversion_;
  Eigen::MatrixXd global_columns_;
};

// The mount's, the sync offset's and the strip drifts' covariances.
void mount_covariances(const Problem& problem, const GlobalInverseBlocks& inverse_block, double s2,
                       Solution* sol) {
  const auto m = static_cast<std::uint32_t>(problem.image_count());
  const Matrix6d c = inverse_block(m, m);
  sol->cov_mount = s2 * 0.5 * (c + c.transpose());
  if (problem.has_sync_offset()) {
    sol->sigma_sync_offset_s = std::sqrt(s2 * inverse_block(m + 1, m + 1)(0, 0));
    sol->cov_mount_sync_offset = s2 * inverse_block(m, m + 1).col(0);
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
    sol->cov_strip_drift.push_back(cs);
  }
}

// The interior orientation's 8x8 (the fixed parameters' rows and columns 0), and its covariance
// with the mount.
void interior_covariances(const Problem& problem, const Engine& engine,
                          const GlobalInverseBlocks& inverse_block, double s2, Solution* sol) {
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
      sol->cov_interior(x, y) = fixed ? 0.0 : s2 * 0.5 * (c(at[x], at[y]) + c(at[y], at[x]));
    }
  }
  if (problem.has_mount()) {
    const auto m = static_cast<std::uint32_t>(problem.image_count());
    Eigen::Matrix<double, 6, 12> cm;
    cm.leftCols<6>() = inverse_block(m, a);
    cm.rightCols<6>() = inverse_block(m, a + 1);
    for (int y = 0; y < 8; ++y) {
      sol->cov_mount_interior.col(y) = problem.interior_unknowns()[static_cast<std::size_t>(y)]
                                           ? Vector6d(s2 * cm.col(y))
                                           : Vector6d::Zero();
    }
  }
}

// With Z the cofactor blocks (S^-1) of the blocks coupled with point j -- its images and, with
// self-calibration, the two IO blocks -- and the point eliminated:
//   Q_pp = V^-1 + V^-1 (sum_xy W_x^T Z_xy W_y) V^-1,   Q_(x) p = -(sum_y Z_xy W_y) V^-1.
// Redundancy numbers of observation a (whitened Jacobian J_a = [J_c, J_io_a, J_io_b, J_p]):
//   r_a = 1 - diag(J_a Q_a J_a^T), Q_a the joint cofactor of its blocks and point.
class PointCofactor {
 public:
  PointCofactor(const Problem& problem, const Engine& engine, const std::vector<Pose>& lin_poses,
                const std::vector<Eigen::Vector3d>& lin_points, const InteriorOrientation& io)
      : problem_(problem),
        engine_(engine),
        lin_poses_(lin_poses),
        lin_points_(lin_points),
        io_(io),
        self_cal_(problem.has_interior_unknowns()) {}

  // Point j's linearisation and cofactor blocks; returns Q_pp.
  Eigen::Matrix3d compute(std::size_t j) {
    linearize_point(j);
    gather_cofactor_blocks();
    return point_cofactor(j);
  }
  // Redundancy numbers of point j's image observations (after compute(j)).
  void image_redundancy(std::size_t j, const Eigen::Matrix3d& Qp, Solution* sol) const;
  // Cross-redundancy blocks between point j's rays (after compute(j)).
  void cross_redundancy(std::size_t j, const Eigen::Matrix3d& Qp, Solution* sol) const;

 private:
  void linearize_point(std::size_t j);
  void gather_cofactor_blocks();
  Eigen::Matrix3d point_cofactor(std::size_t j);

  const Problem& problem_;
  const Engine& engine_;
  const std::vector<Pose>& lin_poses_;
  const std::vector<Eigen::Vector3d>& lin_points_;
  const InteriorOrientation& io_;
  const bool self_cal_;
  // Of the current point: per observation its W, Jacobians and index; the blocks coupled with it
  // (its images 0..k-1, then the IO blocks k, k + 1), their Z (nb x nb) and ZW = sum_y Z_xy W_y.
  std::vector<Matrix63> W, ZW;
  std::vector<Eigen::Matrix<double, 2, 6>> Jc, Jio_a, Jio_b;
  std::vector<Eigen::Matrix<double, 2, 3>> Jp;
  std::vector<std::uint32_t> blk;
  std::vector<std::size_t> index;
  std::vector<Matrix6d> Z;
  std::size_t k = 0, nb = 0;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
};

void PointCofactor::linearize_point(std::size_t j) {
  const auto& obs = problem_.image_observations();
  W.clear();
  Jc.clear();
  Jio_a.clear();
  Jio_b.clear();
  Jp.clear();
  blk.clear();
  index.clear();
  Matrix63 Wa = Matrix63::Zero(), Wb = Matrix63::Zero();
  ImageObservationResidual r;
  Eigen::Matrix<double, 2, 6> Ja, Jb;
  for (std::size_t b = engine_.point_obs_start_[j]; b < engine_.point_obs_start_[j + 1]; ++b) {
    const std::size_t a = engine_.point_obs_[b];
    r.evaluate<true>(io_, lin_poses_[obs[a].image], lin_points_[j], obs[a].xy_mm,
                     engine_.inv_sigma_[a], self_cal_);
    W.push_back(r.J_pose.transpose() * r.J_point);
    Jc.push_back(r.J_pose);
    Jp.push_back(r.J_point);
    if (self_cal_) {
      engine_.split_io(r, &Ja, &Jb);
      Jio_a.push_back(Ja);
      Jio_b.push_back(Jb);
      Wa += Ja.transpose() * r.J_point;
      Wb += Jb.transpose() * r.J_point;
    }
    blk.push_back(obs[a].image);
    index.push_back(a);
  }
  k = index.size();  // observations; blocks 0..k-1 are their images
  if (self_cal_) {
    blk.push_back(engine_.io_a_block_);
    blk.push_back(engine_.io_a_block_ + 1);
    W.push_back(Wa);
    W.push_back(Wb);
  }
  nb = blk.size();
}

void PointCofactor::gather_cofactor_blocks() {
  const ReducedCameraSystem& system = *engine_.system_;
  Z.resize(nb * nb);
  for (std::size_t x = 0; x < nb; ++x) {
    Z[x * nb + x] = system.inverse_block(blk[x], blk[x]);
    for (std::size_t y = x + 1; y < nb; ++y) {
      Z[x * nb + y] = system.inverse_block(blk[x], blk[y]);
      Z[y * nb + x] = Z[x * nb + y].transpose();
    }
  }
  ZW.assign(nb, Matrix63::Zero());
  M = Eigen::Matrix3d::Zero();
  for (std::size_t x = 0; x < nb; ++x) {
    for (std::size_t y = 0; y < nb; ++y) ZW[x] += Z[x * nb + y] * W[y];
    M += W[x].transpose() * ZW[x];
  }
}

Eigen::Matrix3d PointCofactor::point_cofactor(std::size_t j) {
  const Eigen::Matrix3d& Vinv = engine_.v_inv_[j];
  Eigen::Matrix3d Qp = Vinv + Vinv * M * Vinv;
  Qp = 0.5 * (Qp + Qp.transpose());
  return Qp;
}

void PointCofactor::image_redundancy(std::size_t j, const Eigen::Matrix3d& Qp,
                                     Solution* sol) const {
  const Eigen::Matrix3d& Vinv = engine_.v_inv_[j];
  for (std::size_t a = 0; a < k; ++a) {
    // Observation a's blocks: its image (block a), then the IO blocks (k, k + 1).
    std::size_t at[3] = {a, k, k + 1};
    const Eigen::Matrix<double, 2, 6>* J[3] = {&Jc[a], nullptr, nullptr};
    std::size_t n_at = 1;
    if (self_cal_) {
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
    sol->image_redundancy_matrix[index[a]] = Eigen::Matrix2d::Identity() - q;
    sol->image_redundancy[index[a]] = Eigen::Vector2d::Ones() - q.diagonal();
  }
}

void PointCofactor::cross_redundancy(std::size_t j, const Eigen::Matrix3d& Qp,
                                     Solution* sol) const {
  // R_ab = -J_a Q_(ab) J_b^T (the observations are independent: no Q_ll term), with the
  // same blocks as q above: the point, image a's and b's poses and the IO.
  const Eigen::Matrix3d& Vinv = engine_.v_inv_[j];
  const std::size_t n_at = self_cal_ ? 3 : 1;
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
      sol->image_cross_redundancy.push_back(
          {static_cast<std::uint32_t>(index[a]), static_cast<std::uint32_t>(index[b]), -q});
    }
  }
}

// The control redundancy of point j from its cofactor Q_pp.
void control_redundancy(const Problem& problem, const Engine& engine, std::size_t j,
                        const Eigen::Matrix3d& Qp, Solution* sol) {
  const ControlObservation& c = problem.control_points()[engine.control_of_point_[j]];
  const Eigen::Matrix3d q = c.sqrt_weight * Qp * c.sqrt_weight.transpose();
  Eigen::Vector3d red = Eigen::Vector3d::Ones() - q.diagonal();
  for (int d = 0; d < 3; ++d) {
    if (c.sqrt_weight.row(d).isZero()) red[d] = 0.0;  // a free axis is no observation
  }
  sol->control_redundancy[engine.control_of_point_[j]] = red;
}

// Every point's covariance and the redundancy numbers of the image observations, the control and
// the pose priors.
void point_covariances(const Problem& problem, const Options& options, const Engine& engine,
                       const std::vector<Pose>& lin_poses,
                       const std::vector<Eigen::Vector3d>& lin_points,
                       const InteriorOrientation& io, double s2, Solution* sol) {
  const std::size_t n_observations = problem.image_observations().size();
  sol->cov_point_L_m2.resize(problem.point_count());
  sol->image_redundancy.assign(n_observations, Eigen::Vector2d::Zero());
  sol->image_redundancy_matrix.assign(n_observations, Eigen::Matrix2d::Zero());
  sol->image_cross_redundancy.clear();
  sol->control_redundancy.assign(problem.control_points().size(), Eigen::Vector3d::Zero());
  PointCofactor cofactor(problem, engine, lin_poses, lin_points, io);
  for (std::size_t j = 0; j < problem.point_count(); ++j) {
    const Eigen::Matrix3d Qp = cofactor.compute(j);
    sol->cov_point_L_m2[j] = s2 * Qp;
    cofactor.image_redundancy(j, Qp, sol);
    if (options.compute_cross_redundancy) cofactor.cross_redundancy(j, Qp, sol);
    if (engine.control_of_point_[j] >= 0) control_redundancy(problem, engine, j, Qp, sol);
  }
  PosePriorResidual rp;
  for (const auto& p : problem.pose_priors()) {
    rp.evaluate(lin_poses[p.image], p.observed, p.sqrt_weight);
    const Matrix6d q =
        rp.J_pose * engine.system_->inverse_block(p.image, p.image) * rp.J_pose.transpose();
    sol->pose_prior_redundancy.push_back(Vector6d::Ones() - q.diagonal());
  }
}

}  // namespace

void compute_covariances(const Problem& problem, const Options& options, Engine* engine,
                         const Iterations& its, Solution* sol) {
  // Covariances: S^-1 blocks by selected inversion of the undamped factor at the solution (or at
  // the state one converged step before it, see factor_reusable). The interior orientation is
  // the solution's either way.
  const State& lin = its.factor_reusable ? its.trial : its.current;
  if (!its.factor_reusable) {
    if (!engine->build(its.current, 0.0)) {
      fail_not_positive(engine->failure_.message, sol);
      return;
    }
    const long bad = engine->system_->factorize(&engine->u_diag_);
    if (bad >= 0) {
      fail_not_positive(pivot_message(problem, *engine, bad), sol);
      return;
    }
  }
  const std::size_t n_images = problem.image_count();
  const double s2 = sol->redundancy > 0 ? sol->sigma0 * sol->sigma0 : 1.0;
  if (options.keep_factor) {
    sol->pose_functional_covariance =
        std::make_shared<PoseFunctionalCovariance>(engine->system_, n_images, s2);
  }
  // The selected inversion overwrites the factor; a kept factor (pose functionals) is
  // factorised again at its first solve.
  const GlobalInverseBlocks inverse_block(engine->system_.get(), n_images,
                                          options.compute_pose_covariance);
  if (options.compute_pose_covariance) {
    sol->cov_pose.resize(n_images);
    for (std::size_t i = 0; i < n_images; ++i) {
      const auto ii = static_cast<std::uint32_t>(i);
      const Matrix6d c = engine->system_->inverse_block(ii, ii);
      sol->cov_pose[i] = s2 * 0.5 * (c + c.transpose());
    }
  }
  if (problem.has_mount()) mount_covariances(problem, inverse_block, s2, sol);
  if (problem.has_interior_unknowns()) {
    interior_covariances(problem, *engine, inverse_block, s2, sol);
  }
  if (!options.compute_point_covariance || !options.compute_pose_covariance) return;
  point_covariances(problem, options, *engine, lin.poses, lin.points, its.current.globals.io, s2,
                    sol);
}

}  // namespace georef::host::bundle::detail
