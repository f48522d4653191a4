// Benchmark of two-step-corr alone (calibration/two_step_corr.hpp) on 144, 10,000 and 100,000
// images: its cost must grow linearly with the number of images (block-tridiagonal normal matrix
// with the mount as a dense border).
//
//   bench_two_step_corr [--images N ...] [--repeat R] [--seed S]
//
// No real AT: a synthetic survey flown in flights of 40 east-west strips of up to 100 exposures
// (70 m/s, an exposure every 10.5 s, 150 s turns; flights a day apart), the same area each
// flight. The AT's EO is the true camera pose plus noise of its own diagonal covariance (3 cm,
// 3 cm, 5 cm; 2, 2, 1 mgon), the navigation the true IMU state plus first-order Gauss-Markov
// errors (T = 600 s; 6, 6, 10 cm; 8, 8, 10 mgon). The solve starts from a mount 20 mgon and
// 10 cm off. Prints wall and CPU time of the two_step_corr call (best of --repeat, default 3; one
// run at > 50,000 images), wall time per image, the part spent in the solver's iterations and in
// their Cholesky factorisations, iterations, sigma0 and the estimate's error in sigmas.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/two_step_corr.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace gb = georef::host::bundle;
namespace core = georef::core;

namespace {

using Clock = std::chrono::steady_clock;

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

struct Block {
  hp::Project project;
  hc::AtResult at;
  core::CameraMount truth;
};

Block make_block(std::size_t n, std::uint64_t seed) {
  georef::host::InteriorOrientation io;
  io.focal_mm = 300.0;
  io.format_w_mm = 230.0;
  io.format_h_mm = 230.0;
  io.pixel_um = 14.0;
  Block b{hp::Project{}, hc::AtResult{hc::AtProblem(io), {}, {}, {}, {}}, {}};
  hp::Project& p = b.project;
  p.camera.io = io;
  p.origin = hp::Origin{45.19, 9.16, hp::OriginSource::project_json};
  (void)p.frame.configure(core::deg_to_rad(45.19), core::deg_to_rad(9.16));
  b.truth.boresight = {core::deg_to_rad(180.6665), core::deg_to_rad(-0.1365),
                       core::deg_to_rad(179.9778)};
  b.truth.lever_b = Eigen::Vector3d(-0.187, -0.050, 0.275);
  core::CameraMountModel mount;
  (void)mount.configure(b.truth);

  const std::size_t per_strip = n < 1000 ? 12 : 100;  // 144 images: 12 strips of 12
  const std::size_t strips_per_flight = 40;
  const double base_m = 736.0, spacing_m = 736.0, h_m = 2480.0, dt_s = 10.5, turn_s = 150.0;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double nav_sigma[6] = {
      0.06, 0.06, 0.10, core::mgon_to_rad(8.0), core::mgon_to_rad(8.0), core::mgon_to_rad(10.0)};
  const double at_sigma[6] = {
      0.03, 0.03, 0.05, core::mgon_to_rad(2.0), core::mgon_to_rad(2.0), core::mgon_to_rad(1.0)};
  const double T_s = 600.0;
  double e[6] = {};
  double t = 201600.0, t_prev = t;
  gb::Solution& s = b.at.solution;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t strip = i / per_strip, k = i % per_strip;
    const std::size_t line = strip % strips_per_flight;
    if (i > 0) {
      if (k != 0) {
        t += dt_s;
      } else if (line != 0) {
        t += turn_s;
      } else {
        t += 86400.0;  // the next flight
      }
    }
    const bool east = line % 2 == 0;
    const double along = (static_cast<double>(k) - 0.5 * static_cast<double>(per_strip)) * base_m;
    const Eigen::Vector3d imu_L(
        east ? along : -along,
        (static_cast<double>(line) - 0.5 * static_cast<double>(strips_per_flight)) * spacing_m,
        h_m);
    hp::Image im;
    im.id = "img" + std::to_string(i);
    im.time_s = t;
    im.strip = static_cast<int>(strip + 1);
    im.imu = p.frame.geodetic_from_local(imu_L);
    const core::RollPitchHeading rph{0.01 * std::sin(0.1 * static_cast<double>(i)),
                                     0.02 + 0.005 * std::cos(0.07 * static_cast<double>(i)),
                                     east ? core::kPi / 2 + 0.03 : 3 * core::kPi / 2 - 0.03};
    const core::CameraPoseLocal cam =
        core::camera_pose_local(p.frame, im.imu, core::R_n_b_from_rph(rph), mount);
    // Navigation errors: Gauss-Markov along the whole recording.
    const double rho = i == 0 ? 0.0 : std::exp(-(t - t_prev) / T_s);
    for (int c = 0; c < 6; ++c) {
      e[c] = rho * e[c] + std::sqrt(1.0 - rho * rho) * nav_sigma[c] * normal(rng);
    }
    t_prev = t;
    const Eigen::Vector3d nav_L = imu_L + Eigen::Vector3d(e[0], e[1], e[2]);
    im.imu = p.frame.geodetic_from_local(nav_L);
    im.rph = {rph.roll_rad + e[3], rph.pitch_rad + e[4], rph.heading_rad + e[5]};
    p.images.push_back(im);
    // The AT's EO: the truth plus noise of its (diagonal) covariance.
    gb::Vector6d d;
    gb::Matrix6d C = gb::Matrix6d::Zero();
    for (int c = 0; c < 6; ++c) {
      d[c] = at_sigma[c] * normal(rng);
      C(c, c) = at_sigma[c] * at_sigma[c];
    }
    s.poses.push_back(gb::apply_increment(gb::Pose{cam.p_c_L, cam.R_L_c}, d));
    s.cov_pose.push_back(C);
    b.at.at.project_image.push_back(i);
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes;
  int repeat = 3;
  std::uint64_t seed = 42;
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--images") == 0 && a + 1 < argc) {
      sizes.push_back(static_cast<std::size_t>(std::strtoul(argv[++a], nullptr, 10)));
    } else if (std::strcmp(argv[a], "--seed") == 0 && a + 1 < argc) {
      seed = std::strtoull(argv[++a], nullptr, 10);
    } else if (std::strcmp(argv[a], "--repeat") == 0 && a + 1 < argc) {
      repeat = std::atoi(argv[++a]);
    } else {
      std::fprintf(stderr, "usage: bench_two_step_corr [--images N ...] [--repeat R] [--seed S]\n");
      return 2;
    }
  }
  if (sizes.empty()) sizes = {144, 10000, 100000};
  std::printf("%9s %7s %9s %9s %9s %9s %9s %4s %6s  %s\n", "images", "chains", "wall s", "cpu s",
              "us/image", "iter. s", "chol. s", "it.", "sigma0",
              "error / sigma (lever x y z, dphi x y z)");
  for (const std::size_t n : sizes) {
    const Block b = make_block(n, seed);
    core::CameraMount start = b.truth;
    start.boresight.omega_rad += core::mgon_to_rad(20.0);
    start.boresight.kappa_rad -= core::mgon_to_rad(20.0);
    start.lever_b += Eigen::Vector3d(0.1, -0.1, 0.1);
    hc::TwoStepCorrOptions o;
    o.navigation.correlation_time_s = 600.0;
    o.navigation.max_gap_s = 3600.0;  // flights a day apart are separate recordings
    double best_wall = 1e300, best_cpu = 1e300, best_iter = 0.0, best_chol = 0.0;
    // The solver's own account of its iterations (the rest: building the problem, diagnosis,
    // ordering and symbolic analysis, covariances).
    double iter_s = 0.0, chol_s = 0.0;
    o.solver.on_iteration = [&](const gb::IterationInfo& info) {
      iter_s += info.seconds;
      chol_s += info.seconds_factorize;
    };
    hc::TwoStepCorrResult r;
    const int runs = n > 50000 ? 1 : repeat;
    for (int k = 0; k < runs; ++k) {
      iter_s = chol_s = 0.0;
      const double c0 = cpu_seconds();
      const auto t0 = Clock::now();
      r = hc::two_step_corr(b.project, b.at, start, o);
      const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
      if (wall < best_wall) {
        best_wall = wall;
        best_iter = iter_s;
        best_chol = chol_s;
      }
      best_cpu = std::min(best_cpu, cpu_seconds() - c0);
    }
    const gb::Mount t = hc::to_bundle_mount(b.truth);
    gb::Vector6d d;
    d.head<3>() = r.estimate.mount.lever_b - t.lever_b;
    d.tail<3>() = gb::rotation_log(t.R_b_c.transpose() * r.estimate.mount.R_b_c);
    std::printf("%9zu %7zu %9.4f %9.4f %9.2f %9.4f %9.4f %4d %6.3f ", n, r.chains, best_wall,
                best_cpu, 1e6 * best_wall / static_cast<double>(n), best_iter, best_chol,
                r.estimate.iterations, r.estimate.sigma0);
    for (int k = 0; k < 6; ++k) std::printf(" %+.2f", d[k] / std::sqrt(r.estimate.cov(k, k)));
    std::printf("\n");
    std::fflush(stdout);
  }
  return 0;
}
