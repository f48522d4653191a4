#include "georef/host/calibration/gross_errors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>
#include <unordered_set>

#include "georef/host/bundle/forward_intersection.hpp"
#include "georef/host/project/atomic_write.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

namespace {

// median(|v|) of a 2-D Gaussian residual with sigma per coordinate is sigma sqrt(2 ln 2).
constexpr double kRayleighMedian = 1.1774100225154747;

std::vector<double> residual_norms_um(const bundle::Solution& s) {
  std::vector<double> r;
  r.reserve(s.image_residuals_mm.size());
  for (const Eigen::Vector2d& v : s.image_residuals_mm) r.push_back(1000.0 * v.norm());
  return r;
}

double robust_scale_um(std::vector<double> r) {
  if (r.empty()) return 0.0;
  const auto mid = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
  std::nth_element(r.begin(), mid, r.end());
  return *mid / kRayleighMedian;
}

// The AT problem again with each image point's sigma scaled (sigma / sqrt(w)) and the poses and
// points of `from` as initial values. Images, observations and control are added in the order
// build_at_problem uses, so every index (image, point, observation) is the same as in `base`.
AtProblem reweighted(const AtProblem& base, const hp::Project& project, const AtOptions& options,
                     const std::vector<bundle::Pose>& poses,
                     const std::vector<Eigen::Vector3d>* points_L,
                     const std::vector<double>& sigma_scale) {
  const bundle::Problem& prev = base.problem;
  AtProblem at(prev.interior());
  at.project_image = base.project_image;
  at.project_point = base.project_point;
  at.image_points = base.image_points;
  at.control_points = base.control_points;
  try {
    for (std::uint32_t i = 0; i < prev.image_count(); ++i) {
      at.problem.add_image(prev.image_name(i), poses[i]);
    }
    const auto& obs = prev.image_observations();
    for (std::size_t k = 0; k < obs.size(); ++k) {
      const bundle::ImageObservation& o = obs[k];
      at.problem.add_image_observation(prev.image_name(o.image), prev.point_name(o.point),
                                       o.xy_mm.x(), o.xy_mm.y(),
                                       1000.0 * o.sigma_mm * sigma_scale[k]);
    }
    for (const bundle::ControlObservation& c : prev.control_points()) {
      const std::string& name = prev.point_name(c.point);
      const hp::GroundPoint& g =
          project.ground_points[project.points[project.point_index.at(name)].ground];
      at.problem.add_control_point(name, g.p_L,
                                   g.sigma_en_m.value_or(options.default_control_sigma_en_m),
                                   g.sigma_u_m.value_or(options.default_control_sigma_u_m));
    }
    if (points_L != nullptr) {
      for (std::uint32_t j = 0; j < prev.point_count(); ++j) {
        at.problem.set_point_initial(prev.point_name(j), (*points_L)[j]);
      }
    }
  } catch (const bundle::InputError& e) {
    throw CalibrationError(e.what());
  }
  return at;
}

// Each point's position from its rays with the poses held, robust to one bad ray: the
// intersection of all rays, and for a point of three rays or more each leave-one-out subset; a
// subset wins when its a posteriori sigma0 is below a quarter of the whole one's (a ray that
// explains most of the misfit). Why: a blunder of 100 mm (a ray 20 deg off) gives the whole
// intersection, and the least-squares point, a position that no reweighting moves away from in
// a few rounds (the good rays are the ones down-weighted there); from the subset's position the
// blunder is the one large residual. nullopt where no intersection succeeds (the solver then
// intersects the point itself).
std::vector<std::optional<Eigen::Vector3d>> robust_points(const AtProblem& at,
                                                          const std::vector<bundle::Pose>& poses) {
  const bundle::Problem& problem = at.problem;
  std::vector<std::vector<std::size_t>> rays_of(problem.point_count());
  const auto& obs = problem.image_observations();
  for (std::size_t k = 0; k < obs.size(); ++k) rays_of[obs[k].point].push_back(k);
  std::vector<std::optional<Eigen::Vector3d>> out(problem.point_count());
  std::vector<bundle::RayObservation> rays;
  for (std::uint32_t j = 0; j < problem.point_count(); ++j) {
    const auto& ks = rays_of[j];
    if (ks.size() < 2) continue;
    const auto intersect = [&](std::size_t skip) {
      rays.clear();
      for (std::size_t i = 0; i < ks.size(); ++i) {
        if (i == skip) continue;
        const bundle::ImageObservation& o = obs[ks[i]];
        rays.push_back({problem.image_name(o.image), poses[o.image], o.xy_mm.x(), o.xy_mm.y(),
                        1000.0 * o.sigma_mm});
      }
      return bundle::intersect_point(problem.interior(), problem.point_name(j), rays);
    };
    try {
      const bundle::Intersection all = intersect(ks.size());
      double best = all.ok() ? all.sigma0 : std::numeric_limits<double>::infinity();
      if (all.ok()) out[j] = all.p_L;
      for (std::size_t skip = 0; ks.size() >= 3 && skip < ks.size(); ++skip) {
        const bundle::Intersection sub = intersect(skip);
        if (sub.ok() && sub.sigma0 < 0.25 * best) {
          best = sub.sigma0;
          out[j] = sub.p_L;
        }
      }
    } catch (const bundle::InputError&) {
      // no start for this point: the solver intersects it
    }
  }
  return out;
}

// |computed - observed| (um) of every image point, from poses and points; a point without a
// position gives 0 (it cannot be judged yet).
std::vector<double> projection_residuals_um(const AtProblem& at,
                                            const std::vector<bundle::Pose>& poses,
                                            const std::vector<std::optional<Eigen::Vector3d>>& p) {
  const auto& obs = at.problem.image_observations();
  std::vector<double> r(obs.size(), 0.0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const bundle::ImageObservation& o = obs[k];
    if (!p[o.point]) continue;
    const bundle::Pose& pose = poses[o.image];
    const Eigen::Vector2d xy =
        project_mm(at.problem.interior(), pose.R_L_c, pose.p_c_L, *p[o.point]);
    if (xy.allFinite()) r[k] = 1000.0 * (xy - o.xy_mm).norm();
  }
  return r;
}

bool solved(const bundle::Solution& s) {
  return s.ok() || s.termination == bundle::Termination::kNoProgress;
}

}  // namespace

std::string describe(const GrossError& e) {
  char buf[400];
  if (!e.inseparable_from.empty()) {
    std::snprintf(buf, sizeof buf,
                  "image '%s' point '%s' at (%.3f, %.3f) mm: left out with the gross error of the "
                  "point's only other ray (image '%s'), which cannot be told from it",
                  e.image.c_str(), e.point.c_str(), e.x_mm, e.y_mm, e.inseparable_from.c_str());
    return buf;
  }
  std::snprintf(buf, sizeof buf,
                "image '%s' point '%s' at (%.3f, %.3f) mm: residual %.1f um = %.0f x the robust "
                "scale %.2f um: left out as a gross error",
                e.image.c_str(), e.point.c_str(), e.x_mm, e.y_mm, e.residual_um,
                e.scale_um > 0.0 ? e.residual_um / e.scale_um : 0.0, e.scale_um);
  return buf;
}

hp::Project without_gross_errors(const hp::Project& project,
                                 const std::vector<GrossError>& removed) {
  if (removed.empty()) return project;
  std::set<std::pair<std::string, std::string>> drop;
  for (const GrossError& e : removed) drop.emplace(e.image, e.point);
  hp::Project out = project;
  std::erase_if(out.image_points, [&](const hp::ImagePoint& ip) {
    return drop.count({out.images[ip.image].id, out.points[ip.point].id}) != 0;
  });
  hp::reindex(out);
  return out;
}

void write_gross_errors_csv(const std::filesystem::path& path,
                            const std::vector<hp::LeftOutImagePoint>& outside_format,
                            const std::vector<GrossError>& removed) {
  hp::AtomicFile f(path);
  f.printf("reason,image,point,x_mm,y_mm,residual_um,scale_um,inseparable_from\n");
  for (const hp::LeftOutImagePoint& e : outside_format) {
    f.printf("outside-format,%s,%s,%.4f,%.4f,,,\n", e.image.c_str(), e.point.c_str(), e.x_mm,
             e.y_mm);
  }
  for (const GrossError& e : removed) {
    f.printf("%s,%s,%s,%.4f,%.4f,%.2f,%.3f,%s\n",
             e.inseparable_from.empty() ? "robust-residual" : "inseparable", e.image.c_str(),
             e.point.c_str(), e.x_mm, e.y_mm, e.residual_um, e.scale_um,
             e.inseparable_from.c_str());
  }
  f.commit();
}

GrossErrorResult remove_gross_errors(const hp::Project& project, const AtOptions& at_options,
                                     const bundle::Options& solver,
                                     const GrossErrorOptions& options) {
  if (!(options.cut > 0.0) || !(options.cauchy_c > 0.0) || !(options.huber_k > 0.0) ||
      options.max_rounds < 1) {
    throw std::invalid_argument(
        "GrossErrorOptions: cut, huber_k and cauchy_c > 0, max_rounds >= 1");
  }
  GrossErrorResult out;
  out.project = project;
  AtProblem at = build_at_problem(project, at_options);
  bundle::Solution ls = bundle::solve(at.problem, solver);
  out.least_squares_converged = ls.termination == bundle::Termination::kConverged;
  const double sigma_prior_um = project.camera.sigma_image_um;
  if (!options.enabled) {
    if (ls.ok()) out.clean_at = at_result(project, std::move(at), std::move(ls));
    return out;
  }
  // A structural defect (rank, no initial values) is not a gross error: run_at names it later.
  if (ls.termination == bundle::Termination::kRankDeficient ||
      ls.termination == bundle::Termination::kInitialValues) {
    return out;
  }

  // The residuals to start from: the least-squares AT's when it came to an end, else those of
  // the navigation start with robustly intersected points (a blunder of centimetres can drive
  // least squares to a singular matrix: a point wandered off).
  std::vector<bundle::Pose> start_poses;
  std::vector<std::optional<Eigen::Vector3d>> start_points;
  std::vector<double> r;
  const bool from_ls = solved(ls);
  if (from_ls) {
    r = residual_norms_um(ls);
  } else {
    for (std::uint32_t i = 0; i < at.problem.image_count(); ++i) {
      start_poses.push_back(at.problem.initial_pose(i));
    }
    start_points = robust_points(at, start_poses);
    r = projection_residuals_um(at, start_poses, start_points);
  }
  double s = robust_scale_um(r);
  const auto cut_um = [&](double scale) { return options.cut * std::max(scale, sigma_prior_um); };
  out.scale_um = s;
  if (out.least_squares_converged &&
      std::all_of(r.begin(), r.end(), [&](double v) { return v <= cut_um(s); })) {
    out.clean_at = at_result(project, std::move(at), std::move(ls));
    return out;
  }

  // Reweighting rounds, from the least-squares solution when it converged, else from the
  // navigation start (a solution dragged by a blunder of metres is no better a start).
  bundle::Options cheap = solver;
  cheap.compute_covariance = false;
  cheap.compute_point_covariance = false;
  cheap.compute_pose_covariance = false;
  cheap.keep_factor = false;
  cheap.compute_cross_redundancy = false;
  const std::size_t n = at.problem.image_observations().size();
  std::vector<double> weight(n, 1.0);
  bundle::Solution current = std::move(ls);
  // Huber rounds first: its loss is convex, so the reweighting cannot settle in a solution that
  // some blunder has dragged (a Cauchy start from a least-squares solution pulled by a 150 mm
  // blunder turned an image by tens of mgon and cut 60 good points of it); then Cauchy rounds
  // from there, whose weights go to zero for the blunders.
  const int huber_rounds = options.max_rounds;
  const int cauchy_rounds = 3;
  for (int round = 1; round <= huber_rounds + cauchy_rounds; ++round) {
    const bool huber = round <= huber_rounds;
    const double scale_um = std::max(s, 1e-3);
    double largest_change = 0.0;
    std::vector<double> sigma_scale(n, 1.0);
    for (std::size_t k = 0; k < n; ++k) {
      double w = 1.0;
      if (huber) {
        const double k_s = options.huber_k * scale_um;
        w = r[k] <= k_s ? 1.0 : k_s / r[k];
      } else {
        const double q = r[k] / (options.cauchy_c * scale_um);
        w = 1.0 / (1.0 + q * q);
      }
      largest_change = std::max(largest_change, std::fabs(w - weight[k]));
      weight[k] = w;
      sigma_scale[k] = 1.0 / std::sqrt(w);
    }
    // Huber has settled: on to the Cauchy rounds.
    if (huber && round > 1 && largest_change < 0.01) round = huber_rounds;
    std::vector<bundle::Pose> poses;
    std::vector<Eigen::Vector3d> points;
    if (out.rounds > 0 || from_ls) {
      poses = current.poses;
      // The first round's points robust to a bad ray (see robust_points).
      if (out.rounds == 0) {
        const auto robust = robust_points(at, poses);
        points = current.points_L;
        for (std::size_t j = 0; j < points.size(); ++j) {
          if (robust[j]) points[j] = *robust[j];
        }
      } else {
        points = current.points_L;
      }
    } else {
      poses = start_poses;
    }
    AtProblem next =
        reweighted(at, project, at_options, poses, points.empty() ? nullptr : &points, sigma_scale);
    if (points.empty()) {
      for (std::uint32_t j = 0; j < at.problem.point_count(); ++j) {
        if (start_points[j])
          next.problem.set_point_initial(at.problem.point_name(j), *start_points[j]);
      }
    }
    bundle::Solution step = bundle::solve(next.problem, cheap);
    ++out.rounds;
    if (!solved(step)) break;  // keep the last good solution's residuals
    current = std::move(step);
    r = residual_norms_um(current);
    s = robust_scale_um(r);
  }
  out.scale_um = s;

  // The gross errors: beyond the cut in the robust solution. The other ray of a point seen in
  // two images goes with it: two rays have one redundancy between four coordinates, and which of
  // them is wrong cannot be told (the point would be left out of the AT anyway, with one ray).
  const auto& obs = at.problem.image_observations();
  std::vector<std::vector<std::size_t>> rays_of(at.problem.point_count());
  for (std::size_t k = 0; k < n; ++k) rays_of[obs[k].point].push_back(k);
  std::unordered_set<std::uint64_t> drop;
  std::vector<bool> taken(n, false);
  const auto take = [&](std::size_t k, const std::string& inseparable_from) {
    if (taken[k]) return;
    taken[k] = true;
    const bundle::ImageObservation& o = obs[k];
    GrossError e;
    e.image = at.problem.image_name(o.image);
    e.point = at.problem.point_name(o.point);
    e.x_mm = o.xy_mm.x();
    e.y_mm = o.xy_mm.y();
    e.residual_um = r[k];
    e.scale_um = std::max(s, sigma_prior_um);
    e.inseparable_from = inseparable_from;
    out.removed.push_back(std::move(e));
    drop.insert((static_cast<std::uint64_t>(at.project_image[o.image]) << 32) |
                at.project_point[o.point]);
  };
  for (std::size_t k = 0; k < n; ++k) {
    if (r[k] <= cut_um(s)) continue;
    take(k, {});
    const auto& rays = rays_of[obs[k].point];
    if (rays.size() == 2) {
      take(rays[0] == k ? rays[1] : rays[0], at.problem.image_name(obs[k].image));
    }
  }
  std::sort(out.removed.begin(), out.removed.end(),
            [](const GrossError& a, const GrossError& b) { return a.residual_um > b.residual_um; });
  if (!drop.empty()) {
    std::erase_if(out.project.image_points, [&](const hp::ImagePoint& ip) {
      return drop.count((static_cast<std::uint64_t>(ip.image) << 32) | ip.point) != 0;
    });
    hp::reindex(out.project);
  }
  return out;
}

}  // namespace georef::host::calibration
