// The results of bundle::solve (solver_internal.hpp): the estimates, sigma0 and the residuals.
#include <cmath>
#include <string>

#include "solver_internal.hpp"

namespace georef::host::bundle::detail {

void store_estimates(const Problem& problem, const Iterations& its, Solution* sol) {
  const State& state = its.current;
  sol->poses = state.poses;
  sol->points_L = state.points;
  if (problem.has_mount()) sol->mount = state.globals.mount;
  if (problem.has_interior_unknowns()) sol->interior = state.globals.io;
  if (problem.has_sync_offset()) sol->sync_offset_s = state.globals.sync_offset_s;
  sol->strip_drift = state.globals.strips;
  sol->cost = its.cost;
  sol->sigma0 =
      sol->redundancy > 0 ? std::sqrt(its.cost / static_cast<double>(sol->redundancy)) : 0.0;
  {
    double sum = 0.0;
    for (const auto& o : problem.image_observations()) sum += o.sigma_mm * o.sigma_mm;
    const auto n = static_cast<double>(problem.image_observations().size());
    sol->sigma0_um = n > 0 ? sol->sigma0 * std::sqrt(sum / n) * 1e3 : 0.0;
  }
  sol->message = std::string(to_string(sol->termination)) + " after " +
                 std::to_string(sol->iterations) + " iterations, sigma0 " +
                 std::to_string(sol->sigma0_um) + " um";
}

// Residuals v = computed - observed.
void store_residuals(const Problem& problem, const State& state, Solution* sol) {
  const Globals& globals = state.globals;
  const auto& obs = problem.image_observations();
  sol->image_residuals_mm.resize(obs.size());
  ImageObservationResidual r;
  // Every point is in front of its cameras at a state of finite cost: evaluate() writes e each
  // time (zeroed for the compiler's sake, which cannot know that).
  r.e.setZero();
  for (std::size_t a = 0; a < obs.size(); ++a) {
    r.evaluate<false>(globals.io, state.poses[obs[a].image], state.points[obs[a].point],
                      obs[a].xy_mm, 1.0);
    sol->image_residuals_mm[a] = r.e;
  }
  for (const auto& c : problem.control_points()) {
    sol->control_residuals_m.push_back(state.points[c.point] - c.p_L);
  }
  for (const auto& p : problem.pose_priors()) {
    sol->pose_prior_residuals.push_back(pose_difference(p.observed, state.poses[p.image]));
  }
  for (const auto& n : problem.navigation_observations()) {
    Vector6d eps = navigation_error(n.fix, state.poses[n.image], globals.mount, false).eps;
    if (problem.has_sync_offset()) eps -= globals.sync_offset_s * n.rate;
    if (n.strip >= 0) {
      const Vector6d& sd = globals.strips[static_cast<std::size_t>(n.strip)];
      eps.head<3>() -= sd.head<3>() + n.strip_dt_s * sd.tail<3>();
    }
    sol->navigation_residuals.push_back(eps);
  }
}

}  // namespace georef::host::bundle::detail
