// The pieces of bundle::solve (solver.cpp), private to the library. They are kept apart the way
// Ceres keeps Problem, Solver and Covariance apart:
//  - set-up (solver_setup.cpp): the parameter layout of the reduced camera system, its block
//    pattern, the counts of unknowns and observations, the initial values;
//  - linearisation (solver_linearize.cpp): the cost, the normal equations with the points
//    eliminated (Schur complement), the back-substitution of the points;
//  - iteration (solver_iteration.cpp): Gauss-Newton with a Levenberg-Marquardt fallback, one
//    function per step (linearise and factorise, solve the step, accept or reject it, the
//    convergence test);
//  - results (solver_results.cpp): the estimates, sigma0 and the residuals;
//  - covariances (solver_covariance.cpp): S^-1 blocks by selected inversion of the factor, the
//    point covariances and the redundancy numbers.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "georef/host/bundle/diagnostics.hpp"
#include "georef/host/bundle/navigation.hpp"
#include "georef/host/bundle/pose.hpp"
#include "georef/host/bundle/problem.hpp"
#include "georef/host/bundle/solver.hpp"
#include "reduced_system.hpp"
#include "residuals.hpp"

namespace georef::host::bundle::detail {

using Matrix63 = Eigen::Matrix<double, 6, 3>;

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

// The estimates at one point of the iterations.
struct State {
  std::vector<Pose> poses;
  std::vector<Eigen::Vector3d> points;
  Globals globals;
};

// What stopped a linearisation (Engine::build).
struct Failure {
  DiagnosticKind kind;
  std::string message;
};

// The problem laid out for the reduced camera system: the block of each parameter, the
// observations grouped by point, the slots of S the linearisation adds to, and the normal
// equations of the last linearisation (read by the iterations and the covariances).
class Engine {
 public:
  // Set-up (solver_setup.cpp).
  explicit Engine(const Problem& problem);
  // Block pattern of S and the slots every point and the interior orientation add to.
  void build_pattern();

  // Linearisation (solver_linearize.cpp).
  // Cost v^T P v at the state; +inf if a point falls behind a camera.
  double cost(const State& state);
  // Normal equations with the points eliminated, Marquardt damping lambda * diag(N).
  // Returns false (with failure_) on a point behind a camera or a vanishing point pivot.
  bool build(const State& state, double lambda);
  // Back-substitution of the points: dp_j = V^-1 (g_p - sum W^T dc).
  void back_substitute(const State& state, const Eigen::VectorXd& d_pose,
                       std::vector<Eigen::Vector3d>* d_point);
  // The interior-orientation Jacobian of an image residual split into the two IO blocks, the
  // columns of the parameters that stay fixed zeroed: held by their unit diagonal alone (with
  // their columns, a "fixed" k1 with a whitened derivative ~1e8 would be as free as the others).
  void split_io(const ImageObservationResidual& r, Eigen::Matrix<double, 2, 6>* Ja,
                Eigen::Matrix<double, 2, 6>* Jb) const;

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
  std::shared_ptr<ReducedCameraSystem> system_ = std::make_shared<ReducedCameraSystem>();
  Eigen::VectorXd g_pose_, u_diag_;
  std::vector<Eigen::Matrix3d> v_inv_;
  std::vector<Eigen::Vector3d> g_point_;
  std::vector<Matrix63> W_, T_;
  Failure failure_{DiagnosticKind::kNotPositivePivot, ""};

 private:
  // The normal equations of one point before its elimination: its 3x3 block V, its gradient, and
  // with self-calibration the IO blocks' W (the images' W are in W_).
  struct PointNormals {
    Eigen::Matrix3d V = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gp = Eigen::Vector3d::Zero();
    Matrix63 Wa = Matrix63::Zero(), Wb = Matrix63::Zero();
  };

  // Set-up.
  std::vector<std::vector<std::uint32_t>> pattern_rows() const;
  void add_interior_rows(std::vector<std::vector<std::uint32_t>>* rows) const;
  void add_navigation_rows(std::vector<std::vector<std::uint32_t>>* rows) const;
  void add_point_pair_rows(std::vector<std::vector<std::uint32_t>>* rows) const;
  void index_point_pair_slots();
  void index_interior_slots();
  // The blocks navigation observation k touches (as in NavigationResidual), into b; their count.
  int navigation_blocks(std::size_t k, std::uint32_t* b) const;

  // Linearisation.
  void evaluate_navigation(const std::vector<Pose>& poses, const Mount& mount, bool jacobians);
  void navigation_residual(std::size_t k, const Globals& g, bool jacobians,
                           NavigationResidual* r) const;
  void accumulate_pose_priors(const std::vector<Pose>& poses);
  void accumulate_navigation(const std::vector<Pose>& poses, const Globals& g);
  void accumulate_navigation_observations(const std::vector<Pose>& poses, const Globals& g);
  void accumulate_mount_prior(const Globals& g);
  void hold_fixed_components();
  bool eliminate_point(std::size_t j, const State& state, double lambda);
  bool accumulate_point_rays(std::size_t j, const State& state, PointNormals* pn);
  void accumulate_point_control(std::size_t j, const Eigen::Vector3d& point,
                                PointNormals* pn) const;
  void schur_complement_point(std::size_t j, const Eigen::Matrix3d& Vinv, const PointNormals& pn);
  void damp_reduced_system(double lambda);
};

// The iterations' state: the estimates, the trial state of a step, the damping.
struct Iterations {
  State current;
  // The trial state of the last step; after an accepted step (the two swapped), the state
  // before it.
  State trial;
  double cost = 0.0;
  double lambda = 0.0;
  // The factor in engine.system_ is undamped and belongs to the state before the last accepted
  // step: the covariances may reuse it (the step is below the tolerances, so the Jacobians differ
  // by ~step / distance ~ 1e-8 relative).
  bool factor_reusable = false;
};

// Set-up (solver_setup.cpp).
// The initial poses and control coordinates, and the counts of unknowns and observations.
Solution initial_solution(const Problem& problem);
// diagnose(), the initial point coordinates (into points and sol->points_L) and the images;
// false (sol says why) when the adjustment cannot start.
bool check_start(const Problem& problem, const Options& options, Solution* sol,
                 std::vector<Eigen::Vector3d>* points);
// The iterations at the initial values (cost not yet evaluated).
Iterations start_iterations(const Problem& problem, const std::vector<Pose>& poses,
                            std::vector<Eigen::Vector3d> points);

// Iteration (solver_iteration.cpp).
// Runs the iterations from its->current; false when a vanishing pivot stopped them (sol says
// why: kNotPositiveDefinite).
bool iterate(const Problem& problem, const Options& options, Engine* engine, Iterations* its,
             Solution* sol);
// Marks the solution as stopped by a vanishing pivot.
void fail_not_positive(const std::string& message, Solution* sol);
// The message for a vanishing pivot of block `block` of the reduced system.
std::string pivot_message(const Problem& problem, const Engine& engine, long block);

// Results (solver_results.cpp): the estimates, cost, sigma0 and message; the residuals.
void store_estimates(const Problem& problem, const Iterations& its, Solution* sol);
void store_residuals(const Problem& problem, const State& state, Solution* sol);

// Covariances (solver_covariance.cpp), the redundancy numbers with the point covariances.
void compute_covariances(const Problem& problem, const Options& options, Engine* engine,
                         const Iterations& its, Solution* sol);

}  // namespace georef::host::bundle::detail
