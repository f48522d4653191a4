// Benchmark of the one-step calibration (calibration/one_step.hpp) on the simulator's presets,
// against Ceres Solver (SPARSE_SCHUR, SuiteSparse, autodiff) on the same problem in the same run.
//
//   bench_one_step [--preset pavia|block2000|block10000] [--start perturbed|two-step]
//                  [--repeat R] [--no-ceres] [--no-corr] [--ceres-function-tolerance X]
//                  [--smoke]
//
// The block: the preset's simulation (default noise: 5 um image points, 2 cm control, navigation
// 6/6/10 cm and 8/8/10 mgon with T = 600 s), turned into a Project in memory
// (test_calibration_common.hpp). The start: the true mount 20/-15/30 mgon and (30, -20, 25) cm off
// (default), or the two-step estimate of the same block (computed in a child beforehand, not
// timed). Both solvers get the same start.
//
// georef: hc::one_step as `georef calibrate --method one-step --no-eo-sigmas` runs it
// (uncorrelated navigation, the mount's covariance by solves with the factor, no EO or point
// covariances), timed from the Project to the estimate (building the bundle problem and the
// initial points included); also with every EO's covariance (selected inversion, as plain
// `georef calibrate` for eo.csv's sigmas), without any covariance ("adjustment only"), and
// one-step-corr (T = 600 s, georef only).
//
// Ceres: the same bundle::Problem, built in the Ceres child exactly as one_step.cpp builds it
// (build_at_problem with the start as nominal mount, the mount, one navigation observation per
// image), its initial point coordinates taken from bundle::solve with max_iterations = 0 (the
// coordinates the georef solver starts from; not counted in Ceres' time), and the problem's
// observations, weights and initial values copied into a ceres::Problem:
//  - per image a block [p_c_L (3), dtheta (3)], R_L_c = R_L_c0 exp([dtheta]x) (dtheta starts at 0;
//    an angle-axis increment on the initial attitude, as georef's own increment),
//  - per point a block p_L (3),
//  - the mount block [lever_b (3), dphi (3)], R_b_c = R_b_c0 exp([dphi]x),
//  - residuals: reprojection (camera_model.hpp, distortion included) / sigma; control points
//    whitened by the problem's sqrt_weight; navigation eps (bundle/navigation.hpp) / sigma.
// Points are eliminated first (ordering group 0), one thread, function tolerance 1e-13 and
// parameter tolerance 1e-12 so that Ceres converges at least as far as georef. Ceres' time runs
// from the Project to the estimate as well.
//
// Each solver runs in a forked child so that its peak memory (getrusage maxrss; it includes the
// Project both inherit from the parent) is its own. --smoke: pavia, one repetition, exit status 1
// if georef does not converge, the two initial costs differ (not the same problem), or the
// estimates differ by more than 1e-6 m / 1e-8 rad.
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/navigation.hpp"
#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/mount_estimate.hpp"
#include "georef/host/calibration/navigation_errors.hpp"
#include "georef/host/calibration/one_step.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/simulate.hpp"
#include "test_calibration_common.hpp"

namespace gb = georef::host::bundle;
namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace core = georef::core;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

// Current resident set (MB), /proc/self/statm.
double rss_now_mb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0.0;
  long pages = 0, resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &pages, &resident);
  std::fclose(f);
  return n == 2 ? static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
                      (1024.0 * 1024.0)
                : 0.0;
}

double max_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

// What a child sends back through its pipe.
struct Result {
  double seconds = 0.0;        // wall, Project -> estimate, best of the repetitions
  double cpu = 0.0;            // CPU (user + system) of that repetition
  double seconds_solve = 0.0;  // georef: its iterations alone; Ceres: ceres::Solve()
  int iterations = 0;
  double rss_mb = 0.0;
  double initial_cost = 0.0;  // v^T P v at the start
  double cost = 0.0;          // at the estimate
  int converged = 0;
  std::vector<double> mount;   // lever_b (3), R_b_c column-major (9)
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

// Runs solve(k) for k = 0 .. repeat-1 in a child process and keeps the fastest (the machine is
// shared: the minimum is the least disturbed run). A child that throws reports it and fails.
template <typename F>
bool run_in_child(F&& solve, int repeat, Result* out) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    Result r;
    try {
      for (int k = 0; k < repeat; ++k) {
        const double c0 = cpu_seconds();
        Result t = solve(k);
        t.cpu = cpu_seconds() - c0;
        if (k == 0 || t.seconds < r.seconds) r = std::move(t);
      }
    } catch (const std::exception& e) {
      std::printf("  child failed: %s\n", e.what());
      std::fflush(stdout);
      _exit(4);
    }
    r.rss_mb = max_rss_mb();
    const double head[11] = {r.seconds,
                             r.cpu,
                             r.seconds_solve,
                             static_cast<double>(r.iterations),
                             r.rss_mb,
                             r.initial_cost,
                             r.cost,
                             static_cast<double>(r.converged),
                             static_cast<double>(r.mount.size()),
                             static_cast<double>(r.poses.size()),
                             static_cast<double>(r.points.size())};
    write_all(fds[1], head, sizeof head);
    write_all(fds[1], r.mount.data(), r.mount.size() * sizeof(double));
    write_all(fds[1], r.poses.data(), r.poses.size() * sizeof(double));
    write_all(fds[1], r.points.data(), r.points.size() * sizeof(double));
    close(fds[1]);
    std::fflush(stdout);
    _exit(0);
  }
  close(fds[1]);
  double head[11];
  bool ok = read_all(fds[0], head, sizeof head);
  if (ok) {
    out->seconds = head[0];
    out->cpu = head[1];
    out->seconds_solve = head[2];
    out->iterations = static_cast<int>(head[3]);
    out->rss_mb = head[4];
    out->initial_cost = head[5];
    out->cost = head[6];
    out->converged = static_cast<int>(head[7]);
    out->mount.resize(static_cast<std::size_t>(head[8]));
    out->poses.resize(static_cast<std::size_t>(head[9]));
    out->points.resize(static_cast<std::size_t>(head[10]));
    ok = read_all(fds[0], out->mount.data(), out->mount.size() * sizeof(double)) &&
         read_all(fds[0], out->poses.data(), out->poses.size() * sizeof(double)) &&
         read_all(fds[0], out->points.data(), out->points.size() * sizeof(double));
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return ok && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void store(const Eigen::Vector3d& p, const Eigen::Matrix3d& R, std::vector<double>* out) {
  out->insert(out->end(), p.data(), p.data() + 3);
  out->insert(out->end(), R.data(), R.data() + 9);
}

gb::Pose load_pose(const double* in) {
  gb::Pose p;
  for (int k = 0; k < 3; ++k) p.p_c_L[k] = in[k];
  for (int k = 0; k < 9; ++k) p.R_L_c.data()[k] = in[3 + k];
  return p;
}

// ---------------------------------------------------------------------------------------------
// georef

// What georef computes besides the estimate.
enum class Covariance {
  none,         // the adjustment only: the same work as Ceres
  calibration,  // the mount's covariance by solves (georef calibrate --no-eo-sigmas)
  all,          // and every EO's 6x6 by selected inversion (eo.csv's sigmas)
};

hc::OneStepOptions one_step_options(double correlation_time_s, Covariance covariance) {
  hc::OneStepOptions o;
  o.navigation.correlation_time_s = correlation_time_s;
  o.solver.compute_covariance = covariance != Covariance::none;
  o.solver.compute_pose_covariance = covariance == Covariance::all;
  o.solver.compute_point_covariance = false;
  return o;
}

Result solve_georef(const hp::Project& project, const core::CameraMount& start,
                    double correlation_time_s, Covariance covariance, bool print) {
  hc::OneStepOptions o = one_step_options(correlation_time_s, covariance);
  double seconds_iterations = 0.0, initial_cost = -1.0;
  o.solver.on_iteration = [&](const gb::IterationInfo& it) {
    seconds_iterations += it.seconds;
    if (initial_cost < 0.0) {
      // A rejected step reports the cost before it; an accepted one the cost after it.
      initial_cost = it.accepted ? it.cost / (1.0 - it.cost_change_rel) : it.cost;
    }
    if (print) {
      std::printf(
          "    it %2d  cost %.9e  rel %+.2e  max dp %.2e m  max dtheta %.2e rad  %s %.3f s "
          "(schur %.3f, cholesky %.3f)\n",
          it.iteration, it.cost, it.cost_change_rel, it.max_position_update_m,
          it.max_angle_update_rad, it.accepted ? "accepted" : "rejected", it.seconds,
          it.seconds_schur, it.seconds_factorize);
    }
  };
  const auto t0 = Clock::now();
  const hc::OneStepResult r = hc::one_step(project, start, o);
  Result out;
  out.seconds = seconds_since(t0);
  out.seconds_solve = seconds_iterations;
  const gb::Solution& s = r.at.solution;
  out.iterations = s.iterations;
  out.initial_cost = initial_cost;
  out.cost = s.cost;
  out.converged = s.termination == gb::Termination::kConverged ? 1 : 0;
  if (print) {
    std::printf("    %s, redundancy %ld\n", s.message.c_str(), s.redundancy);
    if (covariance != Covariance::none) {
      std::printf("    mount sigmas: boresight %.3f %.3f %.3f mgon, lever %.2f %.2f %.2f cm\n",
                  core::rad_to_mgon(r.estimate.sigma[0]), core::rad_to_mgon(r.estimate.sigma[1]),
                  core::rad_to_mgon(r.estimate.sigma[2]), 100.0 * r.estimate.sigma[3],
                  100.0 * r.estimate.sigma[4], 100.0 * r.estimate.sigma[5]);
    }
  }
  store(s.mount->lever_b, s.mount->R_b_c, &out.mount);
  out.poses.reserve(12 * s.poses.size());
  for (const gb::Pose& p : s.poses) store(p.p_c_L, p.R_L_c, &out.poses);
  out.points.reserve(3 * s.points_L.size());
  for (const auto& p : s.points_L) out.points.insert(out.points.end(), p.data(), p.data() + 3);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Ceres

// The scalar part of a double or a Jet (for the heading wrap, which is piecewise constant).
inline double scalar(double x) {
  return x;
}
template <typename T, int N>
double scalar(const ceres::Jet<T, N>& x) {
  return x.a;
}

// a - 2 pi round(a / 2 pi): into [-pi, pi], derivative 1.
template <typename T>
T wrap_pi(const T& a) {
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  return a - kTwoPi * std::round(scalar(a) / kTwoPi);
}

template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// R0 exp([w]x).
template <typename T>
Mat3<T> rotate_right(const double* R0_colmajor, const T* w) {
  Mat3<T> E;
  ceres::AngleAxisToRotationMatrix(w, ceres::ColumnMajorAdapter3x3(E.data()));
  const Eigen::Map<const Eigen::Matrix3d> R0(R0_colmajor);
  return R0.cast<T>() * E;
}

// Image observation: ((x0 + u + dx, y0 + v + dy) - xy_obs) / sigma with v_c = R_L_c^T (p_L - p_c),
// R_L_c = R0 exp([dtheta]x), so v_c = exp(-[dtheta]x) (R0^T (p_L - p_c)).
struct ReprojectionError {
  const georef::host::InteriorOrientation* io;
  const double* R0;  // R_L_c0 of the image, column-major
  double x_mm, y_mm, inv_sigma_mm;
  template <typename T>
  bool operator()(const T* camera, const T* point, T* residual) const {
    const Eigen::Map<const Eigen::Matrix3d> R(R0);
    const Vec3<T> d(point[0] - camera[0], point[1] - camera[1], point[2] - camera[2]);
    const Vec3<T> w = R.transpose().cast<T>() * d;
    const T minus[3] = {-camera[3], -camera[4], -camera[5]};
    T v[3];
    ceres::AngleAxisRotatePoint(minus, w.data(), v);
    const T u = -io->focal_mm * v[0] / v[2];
    const T s = -io->focal_mm * v[1] / v[2];
    const georef::host::Distortion& k = io->distortion;
    const T r2 = u * u + s * s;
    const T radial = r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    const T dx = u * radial + k.p1 * (r2 + 2.0 * u * u) + 2.0 * k.p2 * u * s;
    const T dy = s * radial + k.p2 * (r2 + 2.0 * s * s) + 2.0 * k.p1 * u * s;
    residual[0] = (io->x0_mm + u + dx - x_mm) * inv_sigma_mm;
    residual[1] = (io->y0_mm + s + dy - y_mm) * inv_sigma_mm;
    return true;
  }
};

// Control point: sqrt_weight (p_L - p_obs).
struct ControlError {
  Eigen::Matrix3d W;
  Eigen::Vector3d p;
  template <typename T>
  bool operator()(const T* point, T* residual) const {
    const Vec3<T> d(point[0] - p[0], point[1] - p[1], point[2] - p[2]);
    const Vec3<T> e = W.cast<T>() * d;
    for (int k = 0; k < 3; ++k) residual[k] = e[k];
    return true;
  }
};

// Navigation observation (bundle/navigation.hpp), uncorrelated:
//   R_L_b = R_L_c R_b_c^T, R_n_b = R_L_n^T R_L_b, p_imu = p_c - R_L_b lever_b,
//   eps = [p_imu_obs - p_imu; wrap(rph_obs - rph(R_n_b))],  residual = eps / sigma.
struct NavigationError {
  const double* R0_camera;  // R_L_c0 of the image
  const double* R0_mount;   // R_b_c0
  Eigen::Matrix3d R_L_n;
  Eigen::Vector3d p_imu_L;
  double rph[3];
  double inv_sigma[6];
  template <typename T>
  bool operator()(const T* camera, const T* mount, T* residual) const {
    using std::atan2;
    using std::sqrt;
    const Mat3<T> R_L_c = rotate_right(R0_camera, camera + 3);
    const Mat3<T> R_b_c = rotate_right(R0_mount, mount + 3);
    const Mat3<T> R_L_b = R_L_c * R_b_c.transpose();
    const Vec3<T> lever(mount[0], mount[1], mount[2]);
    const Vec3<T> p_c(camera[0], camera[1], camera[2]);
    const Vec3<T> p_imu = p_c - R_L_b * lever;
    for (int k = 0; k < 3; ++k) residual[k] = (p_imu_L[k] - p_imu[k]) * inv_sigma[k];
    const Mat3<T> R = R_L_n.transpose().cast<T>() * R_L_b;  // R_n_b
    // R_n_b = Rz(h) Ry(p) Rx(r) (core/rotation.hpp); cos(pitch) > 0 away from the lock.
    const T pitch = atan2(-R(2, 0), sqrt(R(0, 0) * R(0, 0) + R(1, 0) * R(1, 0)));
    const T roll = atan2(R(2, 1), R(2, 2));
    const T heading = atan2(R(1, 0), R(0, 0));
    residual[3] = wrap_pi(rph[0] - roll) * inv_sigma[3];
    residual[4] = wrap_pi(rph[1] - pitch) * inv_sigma[4];
    residual[5] = wrap_pi(rph[2] - heading) * inv_sigma[5];
    return true;
  }
};

// The bundle problem of the one-step, exactly as one_step.cpp builds it (uncorrelated navigation).
hc::AtProblem one_step_problem(const hp::Project& project, const core::CameraMount& start) {
  hc::AtOptions at_options;
  at_options.nominal_mount = start;
  hc::AtProblem at = hc::build_at_problem(project, at_options);
  const hc::NavigationErrorModel model;  // correlation_time_s = 0: one-step
  std::vector<double> times_s;
  for (const std::size_t pi : at.project_image) times_s.push_back(project.images[pi].time_s);
  const std::vector<hc::ChainLink> links = hc::navigation_chains(times_s, model);
  at.problem.add_mount(hc::to_bundle_mount(start));
  for (const hc::ChainLink& link : links) {
    const std::size_t pi = at.project_image[link.item];
    const hp::Image& im = project.images[pi];
    gb::NavigationFix fix;
    fix.p_imu_L = project.imu_L(pi);
    fix.rph = im.rph;
    fix.R_L_n = project.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad);
    const std::array<double, 6> sigma = hc::navigation_sigma(im, model);
    at.problem.add_navigation_observation(im.id, fix, Eigen::Map<const gb::Vector6d>(sigma.data()));
  }
  return at;
}

Result solve_ceres(const hp::Project& project, const core::CameraMount& start, double ftol,
                   bool print) {
  const auto t0 = Clock::now();
  double seconds_not_counted = 0.0;
  // R_L_c0 per image, R_b_c0, the io: referenced by the cost functions.
  std::vector<double> R0;
  Eigen::Matrix3d R0_mount;
  georef::host::InteriorOrientation io;
  std::vector<double> cameras, points, mount(6);
  double initial_cost_georef = 0.0, seconds_build = 0.0, seconds_ceres_problem = 0.0;
  ceres::Problem problem;
  {
    hc::AtProblem at = one_step_problem(project, start);
    seconds_build = seconds_since(t0);
    const gb::Problem& pb = at.problem;
    // The initial point coordinates the georef solver starts from (and its initial cost).
    const auto ti = Clock::now();
    gb::Options zero;
    zero.max_iterations = 0;
    zero.compute_covariance = false;
    const gb::Solution s0 = gb::solve(pb, zero);
    seconds_not_counted = seconds_since(ti);
    if (s0.points_L.size() != pb.point_count() || !s0.diagnostics.empty()) {
      throw std::runtime_error("initial values: " + s0.message);
    }
    initial_cost_georef = s0.cost;
    const auto tc = Clock::now();

    io = pb.interior();
    const std::size_t n = pb.image_count(), m = pb.point_count();
    R0.resize(9 * n);
    cameras.assign(6 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const gb::Pose& p = pb.initial_pose(static_cast<std::uint32_t>(i));
      for (int k = 0; k < 3; ++k) cameras[6 * i + k] = p.p_c_L[k];
      std::copy(p.R_L_c.data(), p.R_L_c.data() + 9, &R0[9 * i]);
    }
    points.resize(3 * m);
    for (std::size_t j = 0; j < m; ++j) {
      for (int k = 0; k < 3; ++k) points[3 * j + k] = s0.points_L[j][k];
    }
    const gb::Mount& m0 = pb.initial_mount();
    for (int k = 0; k < 3; ++k) mount[k] = m0.lever_b[k];
    R0_mount = m0.R_b_c;

    for (const gb::ImageObservation& o : pb.image_observations()) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ReprojectionError, 2, 6, 3>(new ReprojectionError{
              &io, &R0[9 * o.image], o.xy_mm.x(), o.xy_mm.y(), 1.0 / o.sigma_mm}),
          nullptr, &cameras[6 * o.image], &points[3 * o.point]);
    }
    for (const gb::ControlObservation& c : pb.control_points()) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ControlError, 3, 3>(
                                   new ControlError{c.sqrt_weight, c.p_L}),
                               nullptr, &points[3 * c.point]);
    }
    for (const gb::NavigationObservation& nv : pb.navigation_observations()) {
      if (nv.previous >= 0) throw std::runtime_error("correlated navigation: not modelled here");
      auto* f =
          new NavigationError{&R0[9 * nv.image],
                              R0_mount.data(),
                              nv.fix.R_L_n,
                              nv.fix.p_imu_L,
                              {nv.fix.rph.roll_rad, nv.fix.rph.pitch_rad, nv.fix.rph.heading_rad},
                              {}};
      for (int k = 0; k < 6; ++k) f->inv_sigma[k] = nv.inv_sigma[k];
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<NavigationError, 6, 6, 6>(f),
                               nullptr, &cameras[6 * nv.image], mount.data());
    }
    seconds_ceres_problem = seconds_since(tc);
  }  // the georef problem is gone: Ceres holds its own copy of everything it needs
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_SCHUR;
  options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  auto* ordering = new ceres::ParameterBlockOrdering;
  const std::size_t n = cameras.size() / 6, m = points.size() / 3;
  for (std::size_t j = 0; j < m; ++j) ordering->AddElementToGroup(&points[3 * j], 0);
  for (std::size_t i = 0; i < n; ++i) ordering->AddElementToGroup(&cameras[6 * i], 1);
  ordering->AddElementToGroup(mount.data(), 1);
  options.linear_solver_ordering.reset(ordering);
  options.num_threads = 1;  // as georef: one thread
  options.max_num_iterations = 50;
  // Tight enough to converge at least as far as georef's stopping rule (updates < 1e-4 m,
  // 1e-7 rad; in practice its last step is ~1e-6 m).
  options.function_tolerance = ftol;
  options.parameter_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  Result r;
  r.seconds = seconds_since(t0) - seconds_not_counted;
  r.seconds_solve = summary.total_time_in_seconds;
  r.iterations = static_cast<int>(summary.iterations.size()) - 1;
  r.initial_cost = 2.0 * summary.initial_cost;  // Ceres reports 1/2 v^T P v
  r.cost = 2.0 * summary.final_cost;
  r.converged = summary.termination_type == ceres::CONVERGENCE ? 1 : 0;
  if (print) {
    std::printf("    %s\n", summary.message.c_str());
    std::printf(
        "    bundle::Problem as one_step builds it %.3f s; its initial points (solve with 0 "
        "iterations, not counted) %.3f s; ceres::Problem from it %.3f s\n",
        seconds_build, seconds_not_counted, seconds_ceres_problem);
    std::printf(
        "    initial cost: Ceres %.12e, georef's problem %.12e (rel. diff %.1e); Solve() %.3f s "
        "(preprocessor %.3f, residuals %.3f, jacobians %.3f, linear solver %.3f)\n",
        r.initial_cost, initial_cost_georef,
        std::abs(r.initial_cost - initial_cost_georef) / initial_cost_georef,
        summary.total_time_in_seconds, summary.preprocessor_time_in_seconds,
        summary.residual_evaluation_time_in_seconds, summary.jacobian_evaluation_time_in_seconds,
        summary.linear_solver_time_in_seconds);
  }
  const Eigen::Vector3d lever(mount[0], mount[1], mount[2]);
  store(lever, R0_mount * gb::rotation_exp(Eigen::Vector3d(mount[3], mount[4], mount[5])),
        &r.mount);
  r.poses.reserve(12 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Map<const Eigen::Matrix3d> R(&R0[9 * i]);
    const Eigen::Vector3d p(cameras[6 * i], cameras[6 * i + 1], cameras[6 * i + 2]);
    const Eigen::Vector3d w(cameras[6 * i + 3], cameras[6 * i + 4], cameras[6 * i + 5]);
    store(p, R * gb::rotation_exp(w), &r.poses);
  }
  r.points = points;
  return r;
}

// ---------------------------------------------------------------------------------------------

core::CameraMount perturbed(core::CameraMount m) {
  m.boresight.omega_rad += core::mgon_to_rad(20.0);
  m.boresight.phi_rad -= core::mgon_to_rad(15.0);
  m.boresight.kappa_rad += core::mgon_to_rad(30.0);
  m.lever_b += Eigen::Vector3d(0.3, -0.2, 0.25);
  return m;
}

// The two-step estimate (AT + diagonal weights) of the block, computed in a child (its memory
// must not inflate the parent's, which the solvers' children inherit).
bool two_step_start(const hp::Project& project, core::CameraMount* start) {
  Result r;
  const bool ok = run_in_child(
      [&](int) {
        gb::Options so;
        so.compute_point_covariance = false;
        const hc::AtResult at = hc::run_at(project, {}, so);
        const hc::TwoStepResult ts = hc::two_step(project, at);
        const core::CameraMount m = hc::to_calibration(project, at, ts).mount();
        Result out;
        out.mount = {m.boresight.omega_rad, m.boresight.phi_rad, m.boresight.kappa_rad,
                     m.lever_b.x(),         m.lever_b.y(),       m.lever_b.z()};
        return out;
      },
      1, &r);
  if (!ok || r.mount.size() != 6) return false;
  start->boresight = {r.mount[0], r.mount[1], r.mount[2]};
  start->lever_b = Eigen::Vector3d(r.mount[3], r.mount[4], r.mount[5]);
  return true;
}

// The mount of a Result: the increment from `from` to `to` (lever m, rotation rad).
gb::Vector6d mount_difference(const std::vector<double>& from, const std::vector<double>& to) {
  const gb::Pose a = load_pose(from.data()), b = load_pose(to.data());
  return gb::pose_difference(a, b);
}

void print_result(const char* what, const Result& r) {
  std::printf(
      "  %s: time %.3f s (cpu %.3f s; solve %.3f s), %d iterations, maxrss %.0f MB, cost "
      "%.9e, %s\n",
      what, r.seconds, r.cpu, r.seconds_solve, r.iterations, r.rss_mb, r.cost,
      r.converged ? "converged" : "NOT converged");
}

// The estimated mount against the simulation's truth (lever mm, boresight increment mgon).
void print_vs_truth(const Result& r, const core::CameraMount& truth) {
  const gb::Mount t = hc::to_bundle_mount(truth);
  const gb::Pose e = load_pose(r.mount.data());
  const Eigen::Vector3d dphi = gb::rotation_log(t.R_b_c.transpose() * e.R_L_c);
  std::printf(
      "  estimate - truth: lever (%.1f, %.1f, %.1f) mm, boresight (%.3f, %.3f, %.3f) mgon\n",
      1e3 * (e.p_c_L.x() - t.lever_b.x()), 1e3 * (e.p_c_L.y() - t.lever_b.y()),
      1e3 * (e.p_c_L.z() - t.lever_b.z()), core::rad_to_mgon(dphi.x()), core::rad_to_mgon(dphi.y()),
      core::rad_to_mgon(dphi.z()));
}

}  // namespace

int main(int argc, char** argv) {
  std::string preset = "pavia", start_kind = "perturbed";
  int repeat = 0;  // 0: 5 for pavia, else 1
  // Ceres' function tolerance. 1e-12 (bench_bundle's) lets it stop before a last step of ~1e-5 m
  // (pavia from the two-step start: points 7e-6 m from georef's); 1e-13 makes it converge as far
  // as georef (2e-8 m) on every preset and start tried, at most one iteration more.
  double ceres_ftol = 1e-13;
  bool ceres_too = true, corr = true, smoke = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--preset" && a + 1 < argc) {
      preset = argv[++a];
    } else if (arg == "--start" && a + 1 < argc) {
      start_kind = argv[++a];
    } else if (arg == "--repeat" && a + 1 < argc) {
      repeat = std::atoi(argv[++a]);
    } else if (arg == "--ceres-function-tolerance" && a + 1 < argc) {
      ceres_ftol = std::atof(argv[++a]);
    } else if (arg == "--no-ceres") {
      ceres_too = false;
    } else if (arg == "--no-corr") {
      corr = false;
    } else if (arg == "--smoke") {
      smoke = true;
    } else {
      std::fprintf(stderr,
                   "usage: bench_one_step [--preset pavia|block2000|block10000] "
                   "[--start perturbed|two-step] [--repeat R] [--no-ceres] [--no-corr] "
                   "[--ceres-function-tolerance X] [--smoke]\n");
      return 2;
    }
  }
  if (start_kind != "perturbed" && start_kind != "two-step") {
    std::fprintf(stderr, "bench_one_step: --start perturbed|two-step\n");
    return 2;
  }
  if (smoke) {
    preset = "pavia";
    repeat = 1;
    ceres_too = true;
    corr = false;
  }
  if (repeat <= 0) repeat = preset == "pavia" ? 5 : 1;

  // The block: the Simulation is dropped once the Project is built (the children inherit only the
  // Project).
  const auto t0 = Clock::now();
  hp::Project project;
  core::CameraMount truth;
  double correlation_s = 0.0;
  try {
    const hp::Simulation sim = hp::simulate(hp::preset_config(preset));
    project = hc::testing::project_from_simulation(sim);
    truth = sim.config.mount;
    correlation_s = sim.config.nav_correlation_s;
    std::printf(
        "preset %s: %zu images, %zu points (%zu control), %zu image observations; simulated in "
        "%.2f s, rss %.0f MB\n",
        preset.c_str(), sim.images.size(), sim.points.size(), sim.control_count(),
        sim.observations.size(), seconds_since(t0), max_rss_mb());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_one_step: %s\n", e.what());
    return 2;
  }

  std::printf("parent rss now %.0f MB (the Project: every child inherits it)\n", rss_now_mb());

  core::CameraMount start = perturbed(truth);
  if (start_kind == "two-step") {
    const auto ts0 = Clock::now();
    if (!two_step_start(project, &start)) {
      std::printf("two-step child failed\n");
      return 1;
    }
    std::printf("start: the two-step estimate (%.2f s, not timed below)\n", seconds_since(ts0));
  } else {
    std::printf("start: the true mount + (20, -15, 30) mgon, (30, -20, 25) cm\n");
  }
  {
    const gb::Mount s = hc::to_bundle_mount(start), t = hc::to_bundle_mount(truth);
    const Eigen::Vector3d dphi = gb::rotation_log(t.R_b_c.transpose() * s.R_b_c);
    std::printf("  start - truth: lever (%.1f, %.1f, %.1f) cm, boresight (%.2f, %.2f, %.2f) mgon\n",
                100.0 * (s.lever_b.x() - t.lever_b.x()), 100.0 * (s.lever_b.y() - t.lever_b.y()),
                100.0 * (s.lever_b.z() - t.lever_b.z()), core::rad_to_mgon(dphi.x()),
                core::rad_to_mgon(dphi.y()), core::rad_to_mgon(dphi.z()));
  }

  Result g, ga, gn, gc, cr;
  std::printf("georef one-step (the mount's covariance, by solves), best of %d:\n", repeat);
  if (!run_in_child(
          [&](int k) { return solve_georef(project, start, 0.0, Covariance::calibration, k == 0); },
          repeat, &g)) {
    std::printf("georef child failed\n");
    return 1;
  }
  print_result("georef one-step", g);
  print_vs_truth(g, truth);
  if (!smoke) {
    std::printf("georef one-step with every EO covariance (selected inversion), best of %d:\n",
                repeat);
    if (!run_in_child(
            [&](int) { return solve_georef(project, start, 0.0, Covariance::all, false); }, repeat,
            &ga)) {
      std::printf("georef child failed\n");
      return 1;
    }
    print_result("georef one-step, all EO covariances", ga);
    std::printf("georef one-step, adjustment only (no covariances), best of %d:\n", repeat);
    if (!run_in_child(
            [&](int) { return solve_georef(project, start, 0.0, Covariance::none, false); }, repeat,
            &gn)) {
      std::printf("georef child failed\n");
      return 1;
    }
    print_result("georef one-step, no covariances", gn);
  }
  if (corr) {
    const double T = correlation_s > 0.0 ? correlation_s : 600.0;
    std::printf("georef one-step-corr (T = %.0f s, the mount's covariance), best of %d:\n", T,
                repeat);
    if (!run_in_child(
            [&](int k) { return solve_georef(project, start, T, Covariance::calibration, k == 0); },
            repeat, &gc)) {
      std::printf("georef child failed\n");
      return 1;
    }
    print_result("georef one-step-corr", gc);
    print_vs_truth(gc, truth);
  }

  bool agree = true;
  if (ceres_too) {
    std::printf("Ceres %s SPARSE_SCHUR (SuiteSparse), autodiff, 1 thread, best of %d:\n",
                CERES_VERSION_STRING, repeat);
    if (!run_in_child([&](int k) { return solve_ceres(project, start, ceres_ftol, k == 0); },
                      repeat, &cr)) {
      std::printf("ceres child failed\n");
      return 1;
    }
    print_result("Ceres", cr);
    if (cr.poses.size() != g.poses.size() || cr.points.size() != g.points.size()) {
      std::printf("the two problems differ in size\n");
      return 1;
    }
    const gb::Vector6d dm = mount_difference(g.mount, cr.mount);
    double dpos = 0.0, dang = 0.0, dpt = 0.0;
    for (std::size_t i = 0; i < g.poses.size() / 12; ++i) {
      const gb::Vector6d d =
          gb::pose_difference(load_pose(&g.poses[12 * i]), load_pose(&cr.poses[12 * i]));
      dpos = std::max(dpos, d.head<3>().lpNorm<Eigen::Infinity>());
      dang = std::max(dang, d.tail<3>().lpNorm<Eigen::Infinity>());
    }
    for (std::size_t k = 0; k < g.points.size(); ++k) {
      dpt = std::max(dpt, std::abs(g.points[k] - cr.points[k]));
    }
    const double dlever = dm.head<3>().lpNorm<Eigen::Infinity>();
    const double dbore = dm.tail<3>().lpNorm<Eigen::Infinity>();
    const double dcost0 = std::abs(g.initial_cost - cr.initial_cost) / cr.initial_cost;
    std::printf("initial cost: georef %.12e, Ceres %.12e (rel. diff %.1e)\n", g.initial_cost,
                cr.initial_cost, dcost0);
    std::printf("final cost: georef %.12e, Ceres %.12e (rel. diff %.1e)\n", g.cost, cr.cost,
                std::abs(g.cost - cr.cost) / cr.cost);
    std::printf(
        "max |georef - ceres|: mount lever %.2e m, boresight %.2e rad; projection centres %.2e m, "
        "attitudes %.2e rad, points %.2e m\n",
        dlever, dbore, dpos, dang, dpt);
    std::printf(
        "speed-up (Project -> estimate, georef with the mount's covariance): %.2fx wall, "
        "%.2fx cpu\n",
        cr.seconds / g.seconds, cr.cpu / g.cpu);
    if (!smoke) {
      std::printf("speed-up (georef with every EO covariance): %.2fx wall, %.2fx cpu\n",
                  cr.seconds / ga.seconds, cr.cpu / ga.cpu);
      std::printf("speed-up (georef without covariances): %.2fx wall, %.2fx cpu\n",
                  cr.seconds / gn.seconds, cr.cpu / gn.cpu);
    }
    // 1e-6 m / 1e-8 rad: 1e-4 .. 1e-6 of the sigmas (lever ~1 cm, boresight ~1 mgon = 1.6e-5 rad,
    // projection centres ~3 cm); both solvers stop after steps of ~1e-6 m, so their estimates
    // agree to about that. The initial costs must agree to rounding: the same problem.
    agree =
        dlever < 1e-6 && dbore < 1e-8 && dpos < 1e-6 && dang < 1e-8 && dpt < 1e-6 && dcost0 < 1e-9;
  }
  if (smoke && (!agree || !g.converged)) {
    std::printf("SMOKE FAILED\n");
    return 1;
  }
  return 0;
}
