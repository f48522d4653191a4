// The iterations of bundle::solve (solver_internal.hpp): Gauss-Newton with a Levenberg-Marquardt
// fallback, one function per step.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "solver_internal.hpp"

namespace georef::host::bundle::detail {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

enum class Linearization {
  kFactorized,
  kRetryDamped,  // a vanishing pivot with damping on: retry with more
  kFailed,       // sol says why
};

// One step: the increments of the reduced system's blocks and of the points.
struct Step {
  Eigen::VectorXd d_pose;
  std::vector<Eigen::Vector3d> d_point;
};

// The largest update of a step, over every position-like and angle-like unknown.
struct UpdateSize {
  double position_m = 0.0;
  double angle_rad = 0.0;
};

// Linearises at its.current and factorises the reduced system.
Linearization linearize_and_factorize(const Problem& problem, Engine* engine, const Iterations& its,
                                      Clock::time_point t0, IterationInfo* info, Solution* sol) {
  if (!engine->build(its.current, its.lambda)) {
    fail_not_positive(engine->failure_.message, sol);
    return Linearization::kFailed;
  }
  info->seconds_schur = seconds_since(t0);
  const auto t1 = Clock::now();
  const long bad = engine->system_->factorize(&engine->u_diag_);
  info->seconds_factorize = seconds_since(t1);
  if (bad < 0) return Linearization::kFactorized;
  if (its.lambda == 0.0) {
    fail_not_positive(pivot_message(problem, *engine, bad), sol);
    return Linearization::kFailed;
  }
  return Linearization::kRetryDamped;
}

// Solves the factorised reduced system for the blocks' increments, then the points'.
void solve_step(Engine* engine, const State& current, Step* step) {
  step->d_pose = engine->system_->solve(engine->g_pose_);
  engine->back_substitute(current, step->d_pose, &step->d_point);
}

void apply_pose_increments(const Step& step, const State& current, State* trial, UpdateSize* size) {
  for (std::size_t i = 0; i < current.poses.size(); ++i) {
    const Vector6d d = step.d_pose.segment<6>(static_cast<Eigen::Index>(6 * i));
    size->position_m = std::max(size->position_m, d.head<3>().lpNorm<Eigen::Infinity>());
    size->angle_rad = std::max(size->angle_rad, d.tail<3>().lpNorm<Eigen::Infinity>());
    trial->poses[i] = apply_increment(current.poses[i], d);
  }
}

// The mount, the sync offset and the strip drifts (the blocks after the images).
void apply_global_increments(const Problem& problem, const Step& step, const State& current,
                             State* trial, UpdateSize* size) {
  const Eigen::VectorXd& d_pose = step.d_pose;
  Eigen::Index at = static_cast<Eigen::Index>(6 * current.poses.size());
  const Vector6d d = d_pose.segment<6>(at);
  size->position_m = std::max(size->position_m, d.head<3>().lpNorm<Eigen::Infinity>());
  size->angle_rad = std::max(size->angle_rad, d.tail<3>().lpNorm<Eigen::Infinity>());
  trial->globals.mount = apply_increment(current.globals.mount, d);
  at += 6;
  if (problem.has_sync_offset()) {
    // 1 ms of offset moves the positions by ~7 cm at 70 m/s: compared as 100 m/s x dt.
    size->position_m = std::max(size->position_m, 100.0 * std::abs(d_pose(at)));
    trial->globals.sync_offset_s = current.globals.sync_offset_s + d_pose(at);
    at += 6;
  }
  for (std::size_t k = 0; k < current.globals.strips.size(); ++k, at += 6) {
    const Vector6d ds = d_pose.segment<6>(at);
    size->position_m = std::max(size->position_m, ds.head<3>().lpNorm<Eigen::Infinity>());
    size->position_m = std::max(size->position_m, 100.0 * ds.tail<3>().lpNorm<Eigen::Infinity>());
    trial->globals.strips[k] = current.globals.strips[k] + ds;
  }
}

void apply_interior_increment(const Engine& engine, const Step& step, const State& current,
                              State* trial, UpdateSize* size) {
  const Eigen::Index at = 6 * static_cast<Eigen::Index>(engine.io_a_block_);
  const Vector6d da = step.d_pose.segment<6>(at), db = step.d_pose.segment<6>(at + 6);
  InteriorOrientation& io = trial->globals.io;
  io = current.globals.io;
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
      std::abs(da(1)) + std::abs(da(2)) + std::abs(da(0)) * r / current.globals.io.focal_mm +
      r * r2 * (std::abs(da(3)) + r2 * (std::abs(da(4)) + r2 * std::abs(da(5)))) +
      3.0 * r2 * (std::abs(db(0)) + std::abs(db(1)));
  size->position_m = std::max(size->position_m, 10.0 * image_mm);
}

// The trial state current + step, and the step's largest update.
UpdateSize apply_step(const Problem& problem, const Engine& engine, const Step& step,
                      const State& current, State* trial) {
  UpdateSize size;
  apply_pose_increments(step, current, trial, &size);
  if (problem.has_mount()) apply_global_increments(problem, step, current, trial, &size);
  if (problem.has_interior_unknowns()) {
    apply_interior_increment(engine, step, current, trial, &size);
  }
  for (std::size_t j = 0; j < current.points.size(); ++j) {
    size.position_m = std::max(size.position_m, step.d_point[j].lpNorm<Eigen::Infinity>());
    trial->points[j] = current.points[j] + step.d_point[j];
  }
  return size;
}

// The convergence test: an accepted step whose largest update is below both tolerances and
// whose cost decrease is below cost_rel_tol * cost (+ the floor, for exact data).
bool is_small_step(const Options& options, const UpdateSize& size) {
  return size.position_m < options.position_tol_m && size.angle_rad < options.angle_tol_rad;
}
bool is_small_cost_change(const Options& options, double cost, double trial_cost,
                          double cost_floor) {
  return std::abs(cost - trial_cost) <= options.cost_rel_tol * cost + cost_floor;
}

// Moves to the trial state, towards Gauss-Newton; true when converged.
bool accept_step(const Options& options, double cost_floor, double trial_cost,
                 const UpdateSize& size, IterationInfo* info, Iterations* its, Solution* sol) {
  info->accepted = true;
  info->cost = trial_cost;
  info->cost_change_rel = its->cost > 0.0 ? (its->cost - trial_cost) / its->cost : 0.0;
  const bool small_step = is_small_step(options, size);
  const bool small_change = is_small_cost_change(options, its->cost, trial_cost, cost_floor);
  std::swap(its->current, its->trial);
  its->cost = trial_cost;
  its->factor_reusable = its->lambda == 0.0 && small_step;
  if (its->lambda > 0.0) its->lambda = its->lambda < 1e-7 ? 0.0 : its->lambda / 10.0;
  if (small_step && small_change) {
    sol->termination = Termination::kConverged;
    return true;
  }
  return false;
}

// Stays at the current state with more damping; true when damping is exhausted.
bool reject_step(const Options& options, IterationInfo* info, Iterations* its, Solution* sol) {
  info->accepted = false;
  info->cost = its->cost;
  its->factor_reusable = false;
  its->lambda = its->lambda == 0.0 ? options.initial_lambda : its->lambda * 10.0;
  if (its->lambda > 1e8) {
    sol->termination = Termination::kNoProgress;
    return true;
  }
  return false;
}

// Accepts a step that does not raise the cost beyond rounding, else rejects it; true when the
// iterations are done.
bool accept_or_reject(const Options& options, double cost_floor, double trial_cost,
                      const UpdateSize& size, IterationInfo* info, Iterations* its, Solution* sol) {
  info->max_position_update_m = size.position_m;
  info->max_angle_update_rad = size.angle_rad;
  const bool finite_step = std::isfinite(size.position_m) && std::isfinite(size.angle_rad);
  if (finite_step && trial_cost <= its->cost * (1.0 + 1e-12) + cost_floor) {
    return accept_step(options, cost_floor, trial_cost, size, info, its, sol);
  }
  return reject_step(options, info, its, sol);
}

}  // namespace

void fail_not_positive(const std::string& message, Solution* sol) {
  sol->termination = Termination::kNotPositiveDefinite;
  sol->diagnostics.push_back({DiagnosticKind::kNotPositivePivot, message});
  sol->message = std::string(to_string(sol->termination)) + ": " + message;
}

std::string pivot_message(const Problem& problem, const Engine& engine, long block) {
  const std::size_t n_images = problem.image_count();
  const bool has_mount = problem.has_mount();
  if (has_mount && block == static_cast<long>(n_images)) {
    return "the mount (boresight and lever arm): vanishing pivot in the reduced camera system "
           "(the "
           "block does not determine it: check the spread of headings and the control)";
  }
  if (problem.has_sync_offset() && block == static_cast<long>(n_images + 1)) {
    return "the sync offset: vanishing pivot (it is not separable from the lever arm when every "
           "strip is flown at the same speed: give a mount prior)";
  }
  if (block > static_cast<long>(n_images)) {
    const std::size_t s = static_cast<std::size_t>(block) - n_images - (has_mount ? 1 : 0) -
                          (problem.has_sync_offset() ? 1 : 0);
    if (s < problem.strip_drifts().size()) {
      return "strip drift " + problem.strip_drifts()[s].name +
             ": vanishing pivot (a strip shift is not separable from the lever arm's z: give a "
             "mount prior)";
    }
  }
  if (block >= static_cast<long>(engine.io_a_block_)) {
    return "the interior orientation: vanishing pivot (the block does not determine the "
           "self-calibration parameters: fewer of them, more control, or a lever-arm prior)";
  }
  if (block >= static_cast<long>(n_images)) {
    return "a global parameter block: vanishing pivot (not determined by the block)";
  }
  return "image " + problem.image_name(static_cast<std::uint32_t>(block)) +
         ": vanishing pivot in the reduced camera system (its EO is not determined: check its "
         "points and the datum)";
}

bool iterate(const Problem& problem, const Options& options, Engine* engine, Iterations* its,
             Solution* sol) {
  const double cost_floor = 1e-12 * static_cast<double>(std::max<long>(sol->n_observations, 1));
  sol->termination = Termination::kMaxIterations;
  Step step;
  bool done = false;
  for (int it = 1; it <= options.max_iterations && !done; ++it) {
    const auto t0 = Clock::now();
    IterationInfo info;
    info.iteration = it;
    info.lambda = its->lambda;
    const Linearization lin = linearize_and_factorize(problem, engine, *its, t0, &info, sol);
    if (lin == Linearization::kFailed) break;
    if (lin == Linearization::kRetryDamped) {
      its->lambda *= 10.0;
      continue;
    }
    solve_step(engine, its->current, &step);
    const UpdateSize size = apply_step(problem, *engine, step, its->current, &its->trial);
    const double trial_cost = engine->cost(its->trial);
    done = accept_or_reject(options, cost_floor, trial_cost, size, &info, its, sol);
    sol->iterations = it;
    info.seconds = seconds_since(t0);
    if (options.on_iteration) options.on_iteration(info);
  }
  return sol->termination != Termination::kNotPositiveDefinite;
}

}  // namespace georef::host::bundle::detail
