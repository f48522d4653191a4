// The set-up of bundle::solve (solver_internal.hpp): the parameter layout of the reduced camera
// system and its block pattern, the counts of unknowns and observations, the initial values.
#include <algorithm>
#include <cmath>
#include <string>

#include "georef/host/bundle/forward_intersection.hpp"
#include "solver_internal.hpp"

namespace georef::host::bundle::detail {

Engine::Engine(const Problem& problem) : pb_(problem) {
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
void Engine::build_pattern() {
  system_->set_pattern(pattern_rows());
  index_point_pair_slots();
  if (pb_.has_interior_unknowns()) index_interior_slots();
}

// Per block column k, the sorted block rows i <= k it holds (the diagonal included).
std::vector<std::vector<std::uint32_t>> Engine::pattern_rows() const {
  std::vector<std::vector<std::uint32_t>> rows(n_blocks_);
  for (std::size_t k = 0; k < n_blocks_; ++k) rows[k].push_back(static_cast<std::uint32_t>(k));
  if (pb_.has_interior_unknowns()) add_interior_rows(&rows);
  add_navigation_rows(&rows);
  add_point_pair_rows(&rows);
  for (auto& r : rows) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  return rows;
}

void Engine::add_interior_rows(std::vector<std::vector<std::uint32_t>>* rows) const {
  // Every image shares the interior orientation (two blocks).
  for (std::size_t k = 0; k < n_images_; ++k) {
    (*rows)[io_a_block_].push_back(static_cast<std::uint32_t>(k));
    (*rows)[io_a_block_ + 1].push_back(static_cast<std::uint32_t>(k));
  }
  (*rows)[io_a_block_ + 1].push_back(io_a_block_);
  if (pb_.has_mount()) {
    // Not coupled by any observation, but their joint covariance is reported (the focal
    // length against the lever arm's z): the pattern has to hold the blocks.
    (*rows)[io_a_block_].push_back(mount_block_);
    (*rows)[io_a_block_ + 1].push_back(mount_block_);
  }
}

void Engine::add_navigation_rows(std::vector<std::vector<std::uint32_t>>* rows) const {
  const auto& nav = pb_.navigation_observations();
  for (std::size_t k = 0; k < nav.size(); ++k) {
    std::uint32_t b[6];
    const int m = navigation_blocks(k, b);
    for (int x = 0; x < m; ++x) {
      for (int y = 0; y < m; ++y) {
        if (b[x] < b[y]) (*rows)[b[y]].push_back(b[x]);
      }
    }
  }
}

void Engine::add_point_pair_rows(std::vector<std::vector<std::uint32_t>>* rows) const {
  const auto& obs = pb_.image_observations();
  for (std::size_t j = 0; j < n_points_; ++j) {
    const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
    for (std::size_t a = b0; a < b1; ++a) {
      for (std::size_t b = a + 1; b < b1; ++b) {
        const std::uint32_t ia = obs[point_obs_[a]].image, ib = obs[point_obs_[b]].image;
        (*rows)[std::max(ia, ib)].push_back(std::min(ia, ib));
      }
    }
  }
}

// The slot of every pair of rays of each point, in the order the elimination visits them.
void Engine::index_point_pair_slots() {
  const auto& obs = pb_.image_observations();
  std::size_t pairs = 0;
  for (std::size_t j = 0; j < n_points_; ++j) {
    const std::size_t b0 = point_obs_start_[j], b1 = point_obs_start_[j + 1];
    pairs += (b1 - b0) * (b1 - b0 - (b1 > b0 ? 1 : 0)) / 2;
  }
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
}

void Engine::index_interior_slots() {
  io_ab_slot_ = system_->slot(io_a_block_, io_a_block_ + 1);
  io_slot_.resize(n_images_);
  for (std::size_t k = 0; k < n_images_; ++k) {
    const auto i = static_cast<std::uint32_t>(k);
    io_slot_[k] = {system_->slot(i, io_a_block_), system_->slot(i, io_a_block_ + 1)};
  }
}

int Engine::navigation_blocks(std::size_t k, std::uint32_t* b) const {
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

namespace {

// Unknowns: 6 per image, 3 per point and the global ones (held components not counted).
// Observations: 2 per image observation, the control ranks, 6 per pose prior and navigation
// observation, the constrained components of the mount prior.
void count_unknowns_and_observations(const Problem& problem, Solution* sol) {
  long n_global = problem.has_mount() ? 6 : 0;
  for (bool e : problem.interior_unknowns()) n_global += e ? 1 : 0;
  if (problem.has_sync_offset()) n_global += 1;
  for (const StripDrift& sd : problem.strip_drifts()) n_global += sd.drift ? 6 : 3;
  sol->n_unknowns =
      static_cast<long>(6 * problem.image_count() + 3 * problem.point_count()) + n_global;
  sol->n_observations =
      static_cast<long>(2 * problem.image_observations().size() + 6 * problem.pose_priors().size() +
                        6 * problem.navigation_observations().size());
  if (problem.mount_prior()) {
    for (int k = 0; k < 6; ++k) sol->n_observations += problem.mount_prior()->inv_sigma(k) > 0.0;
  }
  for (const auto& c : problem.control_points()) sol->n_observations += c.rank;
  sol->redundancy = sol->n_observations - sol->n_unknowns;
}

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

Solution initial_solution(const Problem& problem) {
  Solution sol;
  const std::size_t n_images = problem.image_count();
  sol.poses.resize(n_images);
  for (std::size_t i = 0; i < n_images; ++i) {
    sol.poses[i] = problem.initial_pose(static_cast<std::uint32_t>(i));
  }
  sol.points_L.assign(problem.point_count(), Eigen::Vector3d::Zero());
  for (const auto& c : problem.control_points()) sol.points_L[c.point] = c.p_L;
  if (problem.has_mount()) sol.mount = problem.initial_mount();
  count_unknowns_and_observations(problem, &sol);
  return sol;
}

bool check_start(const Problem& problem, const Options& options, Solution* sol,
                 std::vector<Eigen::Vector3d>* points) {
  sol->diagnostics = diagnose(problem);
  if (!sol->diagnostics.empty()) {
    sol->termination = Termination::kRankDeficient;
    sol->message = std::string(to_string(sol->termination)) + ": " + sol->diagnostics[0].message +
                   (sol->diagnostics.size() > 1
                        ? " (and " + std::to_string(sol->diagnostics.size() - 1) + " more)"
                        : "");
    return false;
  }
  if (!initial_points(problem, options, points, &sol->diagnostics)) {
    sol->termination = Termination::kInitialValues;
    sol->message = std::string(to_string(sol->termination)) + ": " + sol->diagnostics[0].message;
    return false;
  }
  sol->points_L = *points;
  if (problem.image_count() == 0) {
    sol->termination = Termination::kRankDeficient;
    sol->message = "no images";
    return false;
  }
  return true;
}

Iterations start_iterations(const Problem& problem, const std::vector<Pose>& poses,
                            std::vector<Eigen::Vector3d> points) {
  Iterations its;
  its.current.poses = poses;
  its.current.points = std::move(points);
  Globals& globals = its.current.globals;
  globals.io = problem.interior();
  globals.mount = problem.initial_mount();
  globals.sync_offset_s = problem.initial_sync_offset_s();
  globals.strips.assign(problem.strip_drifts().size(), Vector6d::Zero());
  its.trial.poses.resize(problem.image_count());
  its.trial.points.resize(problem.point_count());
  its.trial.globals = globals;
  return its;
}

}  // namespace georef::host::bundle::detail
