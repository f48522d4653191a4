// Benchmark of the bundle adjustment on synthetic blocks (bundle_test_block.hpp), against Ceres
// Solver (SPARSE_SCHUR, SuiteSparse) on the same observations and initial values.
//
//   bench_bundle [--images 144|2000|10000|N] [--no-ceres] [--no-covariance] [--smoke]
//
// Each solver runs in a forked child so that its peak memory (getrusage maxrss; it includes the
// block data both inherit) is its own. Prints time, iterations, maxrss, and the largest
// differences between the georef and Ceres estimates. --smoke: a small block, exit status 1 if
// the two solvers disagree by more than 1e-6 m / 1e-8 rad or georef does not converge.
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bundle_test_block.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/forward_intersection.hpp"
#include "georef/host/bundle/solver.hpp"

namespace gb = georef::host::bundle;
namespace gt = georef::host::bundle::testing;

namespace {

using Clock = std::chrono::steady_clock;

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double max_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

// What a child sends back through its pipe.
struct Result {
  double seconds = 0.0;  // wall, best of the repetitions
  double cpu = 0.0;      // CPU (user + system) of that repetition
  double seconds_covariance = 0.0;
  int iterations = 0;
  double rss_mb = 0.0;
  double cost = 0.0;
  int converged = 0;
  std::vector<double> poses;   // per image: p_c_L (3), R_L_c column-major (9)
  std::vector<double> points;  // per point: p_L (3)
};

void write_all(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w <= 0) _exit(3);
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

bool read_all(int fd, void* data, std::size_t n) {
  char* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = read(fd, p, n);
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

// Runs solve() `repeat` times in a child process and keeps the fastest (the machine is shared:
// the minimum is the least disturbed run).
template <typename F>
bool run_in_child(F&& solve, int repeat, std::size_t n_images, std::size_t n_points, Result* out) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    Result r;
    for (int k = 0; k < repeat; ++k) {
      const double c0 = cpu_seconds();
      Result t = solve();
      t.cpu = cpu_seconds() - c0;
      if (k == 0 || t.seconds < r.seconds) r = std::move(t);
    }
    r.rss_mb = max_rss_mb();
    const double head[7] = {r.seconds,
                            r.cpu,
                            static_cast<double>(r.iterations),
                            r.rss_mb,
                            r.cost,
                            static_cast<double>(r.converged),
                            r.seconds_covariance};
    write_all(fds[1], head, sizeof head);
    r.poses.resize(12 * n_images);
    r.points.resize(3 * n_points);
    write_all(fds[1], r.poses.data(), r.poses.size() * sizeof(double));
    write_all(fds[1], r.points.data(), r.points.size() * sizeof(double));
    close(fds[1]);
    std::fflush(stdout);
    _exit(0);
  }
  close(fds[1]);
  double head[7];
  bool ok = read_all(fds[0], head, sizeof head);
  out->poses.resize(12 * n_images);
  out->points.resize(3 * n_points);
  ok = ok && read_all(fds[0], out->poses.data(), out->poses.size() * sizeof(double));
  ok = ok && read_all(fds[0], out->points.data(), out->points.size() * sizeof(double));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  out->seconds = head[0];
  out->cpu = head[1];
  out->seconds_covariance = head[6];
  out->iterations = static_cast<int>(head[2]);
  out->rss_mb = head[3];
  out->cost = head[4];
  out->converged = static_cast<int>(head[5]);
  return ok && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void store_pose(const gb::Pose& p, double* out) {
  for (int k = 0; k < 3; ++k) out[k] = p.p_c_L[k];
  for (int k = 0; k < 9; ++k) out[3 + k] = p.R_L_c.data()[k];
}

gb::Pose load_pose(const double* in) {
  gb::Pose p;
  for (int k = 0; k < 3; ++k) p.p_c_L[k] = in[k];
  for (int k = 0; k < 9; ++k) p.R_L_c.data()[k] = in[3 + k];
  return p;
}

// Ceres: the same collinearity model (camera_model.hpp, Brown distortion), camera block
// [p_c_L (3), angle-axis of R_c_L (3)], residual whitened by the image sigma.
struct ReprojectionError {
  georef::host::InteriorOrientation io;
  double x_mm, y_mm, inv_sigma_mm;
  template <typename T>
  bool operator()(const T* camera, const T* point, T* residual) const {
    const T d[3] = {point[0] - camera[0], point[1] - camera[1], point[2] - camera[2]};
    T v[3];
    ceres::AngleAxisRotatePoint(camera + 3, d, v);
    const T u = -io.focal_mm * v[0] / v[2];
    const T w = -io.focal_mm * v[1] / v[2];
    const georef::host::Distortion& k = io.distortion;
    const T r2 = u * u + w * w;
    const T radial = r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    const T dx = u * radial + k.p1 * (r2 + 2.0 * u * u) + 2.0 * k.p2 * u * w;
    const T dy = w * radial + k.p2 * (r2 + 2.0 * w * w) + 2.0 * k.p1 * u * w;
    residual[0] = (io.x0_mm + u + dx - x_mm) * inv_sigma_mm;
    residual[1] = (io.y0_mm + w + dy - y_mm) * inv_sigma_mm;
    return true;
  }
};

struct ControlError {
  double p[3];
  double inv_sigma;
  template <typename T>
  bool operator()(const T* point, T* residual) const {
    for (int k = 0; k < 3; ++k) residual[k] = (point[k] - p[k]) * inv_sigma;
    return true;
  }
};

Result solve_ceres(const gt::Block& b, const std::vector<gb::Pose>& start,
                   const std::vector<Eigen::Vector3d>& start_points) {
  const auto t0 = Clock::now();
  std::vector<double> cameras(6 * start.size()), points(3 * start_points.size());
  for (std::size_t i = 0; i < start.size(); ++i) {
    const Eigen::Vector3d aa = gb::rotation_log(start[i].R_L_c.transpose());
    for (int k = 0; k < 3; ++k) {
      cameras[6 * i + k] = start[i].p_c_L[k];
      cameras[6 * i + 3 + k] = aa[k];
    }
  }
  for (std::size_t j = 0; j < start_points.size(); ++j) {
    for (int k = 0; k < 3; ++k) points[3 * j + k] = start_points[j][k];
  }
  ceres::Problem problem;
  const double inv_sigma = 1.0 / (b.spec.image_sigma_um * 1e-3);
  for (const gt::SimObservation& o : b.observations) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionError, 2, 6, 3>(
                                 new ReprojectionError{b.io, o.x_mm, o.y_mm, inv_sigma}),
                             nullptr, &cameras[6 * o.image], &points[3 * o.point]);
  }
  for (std::size_t c = 0; c < b.control.size(); ++c) {
    const Eigen::Vector3d& p = b.control_observed[c];
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ControlError, 3, 3>(new ControlError{
                                 {p.x(), p.y(), p.z()}, 1.0 / b.spec.control_sigma_m}),
                             nullptr, &points[3 * b.control[c]]);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_SCHUR;
  options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (std::size_t j = 0; j < start_points.size(); ++j)
    ordering->AddElementToGroup(&points[3 * j], 0);
  for (std::size_t i = 0; i < start.size(); ++i) ordering->AddElementToGroup(&cameras[6 * i], 1);
  options.linear_solver_ordering.reset(ordering);
  options.num_threads = 1;  // as georef: one thread
  options.max_num_iterations = 50;
  // Tight enough to agree with georef's stopping rule (updates < 1e-5 m).
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  Result r;
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.iterations = static_cast<int>(summary.iterations.size()) - 1;
  r.cost = 2.0 * summary.final_cost;  // Ceres reports 1/2 v^T P v
  r.converged = summary.termination_type == ceres::CONVERGENCE ? 1 : 0;
  r.poses.resize(12 * start.size());
  for (std::size_t i = 0; i < start.size(); ++i) {
    gb::Pose p;
    p.p_c_L = Eigen::Vector3d(cameras[6 * i], cameras[6 * i + 1], cameras[6 * i + 2]);
    p.R_L_c = gb::rotation_exp(
                  Eigen::Vector3d(cameras[6 * i + 3], cameras[6 * i + 4], cameras[6 * i + 5]))
                  .transpose();
    store_pose(p, &r.poses[12 * i]);
  }
  r.points = points;
  return r;
}

Result solve_georef(const gt::Block& b, const std::vector<gb::Pose>& start,
                    const std::vector<Eigen::Vector3d>& start_points, bool covariance, bool print) {
  const auto t0 = Clock::now();
  gb::Problem problem = gt::to_problem(b, start);
  for (std::size_t j = 0; j < start_points.size(); ++j) {
    problem.set_point_initial(b.point_names[j], start_points[j]);
  }
  gb::Options options;
  options.compute_covariance = covariance;
  double seconds_iterations = 0.0;
  options.on_iteration = [&](const gb::IterationInfo& it) {
    seconds_iterations += it.seconds;
    if (print) {
      std::printf(
          "    it %2d  cost %.6e  rel %+.2e  max dp %.2e m  max dtheta %.2e rad  %s %.3f s "
          "(schur %.3f, cholesky %.3f)\n",
          it.iteration, it.cost, it.cost_change_rel, it.max_position_update_m,
          it.max_angle_update_rad, it.accepted ? "accepted" : "rejected", it.seconds,
          it.seconds_schur, it.seconds_factorize);
    }
  };
  const gb::Solution s = gb::solve(problem, options);
  Result r;
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.iterations = s.iterations;
  r.cost = s.cost;
  r.converged = s.termination == gb::Termination::kConverged ? 1 : 0;
  if (print) {
    std::printf("    %s, redundancy %ld\n", s.message.c_str(), s.redundancy);
    if (covariance && !s.cov_pose.empty()) {
      const gb::EoSigmas e = s.eo_sigmas(s.poses.size() / 2);
      std::printf("    middle image sigmas: %.3f %.3f %.3f m, %.2f %.2f %.2f mgon\n",
                  e.sigma_p_c_L_m.x(), e.sigma_p_c_L_m.y(), e.sigma_p_c_L_m.z(), e.sigma_omega_mgon,
                  e.sigma_phi_mgon, e.sigma_kappa_mgon);
    }
  }
  r.seconds_covariance = covariance ? r.seconds - seconds_iterations : 0.0;
  r.poses.resize(12 * s.poses.size());
  for (std::size_t i = 0; i < s.poses.size(); ++i) store_pose(s.poses[i], &r.poses[12 * i]);
  for (const auto& p : s.points_L) r.points.insert(r.points.end(), p.data(), p.data() + 3);
  return r;
}

gt::BlockSpec spec_for(int images) {
  gt::BlockSpec spec;
  spec.side_overlap = 0.6;
  spec.image_noise = true;
  spec.control_noise = true;
  if (images <= 30) {
    spec.strips = 4;
    spec.images_per_strip = 6;
    spec.point_spacing_m = 250.0;
  } else if (images <= 200) {  // Pavia-like: 144 images
    spec.strips = 12;
    spec.images_per_strip = 12;
    spec.point_spacing_m = 330.0;
  } else {
    // Square-ish grids, ~100 observations per image (10,000 images: ~1M observations).
    spec.strips = static_cast<int>(std::lround(std::sqrt(images * 0.8)));
    spec.images_per_strip = (images + spec.strips - 1) / spec.strips;
    spec.point_spacing_m = 175.0;
  }
  return spec;
}

}  // namespace

int main(int argc, char** argv) {
  int images = 144;
  int repeat = 0;  // 0: 5 up to 200 images, else 1
  bool ceres_too = true, covariance = true, smoke = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--images" && a + 1 < argc) {
      images = std::atoi(argv[++a]);
    } else if (arg == "--repeat" && a + 1 < argc) {
      repeat = std::atoi(argv[++a]);
    } else if (arg == "--no-ceres") {
      ceres_too = false;
    } else if (arg == "--no-covariance") {
      covariance = false;
    } else if (arg == "--smoke") {
      smoke = true;
      images = 24;
    } else {
      std::fprintf(stderr,
                   "usage: bench_bundle [--images N] [--repeat R] [--no-ceres] [--no-covariance] "
                   "[--smoke]\n");
      return 2;
    }
  }
  if (repeat <= 0) repeat = images <= 200 ? 5 : 1;
  const auto t0 = Clock::now();
  const gt::BlockSpec spec = spec_for(images);
  const gt::Block b = gt::make_block(spec);
  // Start: navigation-like poses (1 m, 10 mgon off) and points intersected from them, the same
  // for both solvers.
  const auto start = gt::perturbed(b.truth_poses, 1.0, georef::core::mgon_to_rad(10.0), 42);
  std::vector<std::vector<gb::RayObservation>> rays(b.truth_points.size());
  for (const gt::SimObservation& o : b.observations) {
    rays[o.point].push_back({"", start[o.image], o.x_mm, o.y_mm, spec.image_sigma_um});
  }
  std::vector<Eigen::Vector3d> start_points(b.truth_points.size());
  for (std::size_t j = 0; j < rays.size(); ++j) {
    start_points[j] = gb::intersect_point(b.io, b.point_names[j], rays[j]).p_L;
  }
  std::printf(
      "block: %zu images (%d strips x %d), %zu points, %zu image observations, %zu control "
      "points; generated in %.2f s, rss %.0f MB\n",
      b.truth_poses.size(), spec.strips, spec.images_per_strip, b.truth_points.size(),
      b.observations.size(), b.control.size(),
      std::chrono::duration<double>(Clock::now() - t0).count(), max_rss_mb());

  const std::size_t n = b.truth_poses.size(), m = b.truth_points.size();
  Result at, full, cr;
  std::printf("georef AT (no covariances), best of %d:\n", repeat);
  if (!run_in_child([&] { return solve_georef(b, start, start_points, false, true); }, 1, n, m,
                    &at) ||
      !run_in_child([&] { return solve_georef(b, start, start_points, false, false); }, repeat, n,
                    m, &at)) {
    std::printf("georef child failed\n");
    return 1;
  }
  std::printf("  time %.3f s (cpu %.3f s), %d iterations, maxrss %.0f MB, cost %.6e\n", at.seconds,
              at.cpu, at.iterations, at.rss_mb, at.cost);
  if (covariance) {
    std::printf("georef AT + covariances (EO 6x6 of every image, 3x3 of every point):\n");
    if (!run_in_child([&] { return solve_georef(b, start, start_points, true, false); }, repeat, n,
                      m, &full)) {
      std::printf("georef child failed\n");
      return 1;
    }
    std::printf(
        "  time %.3f s (cpu %.3f s; covariances +%.3f s over the AT alone), maxrss %.0f MB\n",
        full.seconds, full.cpu, full.seconds - at.seconds, full.rss_mb);
  }
  bool agree = true;
  if (ceres_too) {
    std::printf("Ceres %s SPARSE_SCHUR (SuiteSparse), 1 thread:\n", CERES_VERSION_STRING);
    if (!run_in_child([&] { return solve_ceres(b, start, start_points); }, repeat, n, m, &cr)) {
      std::printf("ceres child failed\n");
      return 1;
    }
    std::printf("  time %.3f s (cpu %.3f s), %d iterations, maxrss %.0f MB, cost %.6e, %s\n",
                cr.seconds, cr.cpu, cr.iterations, cr.rss_mb, cr.cost,
                cr.converged ? "converged" : "NOT converged");
    double dpos = 0.0, dang = 0.0, dpt = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const gb::Vector6d d =
          gb::pose_difference(load_pose(&at.poses[12 * i]), load_pose(&cr.poses[12 * i]));
      dpos = std::max(dpos, d.head<3>().lpNorm<Eigen::Infinity>());
      dang = std::max(dang, d.tail<3>().lpNorm<Eigen::Infinity>());
    }
    for (std::size_t k = 0; k < 3 * m; ++k)
      dpt = std::max(dpt, std::abs(at.points[k] - cr.points[k]));
    std::printf(
        "max |georef - ceres|: projection centres %.2e m, attitudes %.2e rad, points %.2e m\n",
        dpos, dang, dpt);
    std::printf("speed-up (AT, no covariances): %.2fx wall, %.2fx cpu\n", cr.seconds / at.seconds,
                cr.cpu / at.cpu);
    agree = dpos < 1e-6 && dang < 1e-8 && dpt < 1e-6;
  }
  if (smoke && (!agree || !at.converged)) {
    std::printf("SMOKE FAILED\n");
    return 1;
  }
  return 0;
}
