#include "georef/host/calibration/monte_carlo.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/two_step.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

namespace {

// The true state the runs perturb.
struct Truth {
  hp::Project project;  // navigation, image points and ground points all exact
  core::CameraMount mount;
  double misfit_m = 0.0;
};

// The navigation that `mount` implies for a camera pose: p_imu = p_c - R_L_b lever_b,
// R_L_b = R_L_c R_b_c^T, R_n_b = R_L_n(imu)^T R_L_b (R_L_n at the IMU's own position, so
// iterated once: the IMU is centimetres from the camera).
void set_navigation(hp::Image& image, const hp::Project& project, const bundle::Pose& pose,
                    const core::CameraMountModel& mount) {
  const Eigen::Matrix3d R_L_b = pose.R_L_c * mount.R_b_c().transpose();
  const Eigen::Vector3d p_imu_L = pose.p_c_L - R_L_b * mount.lever_b();
  image.imu = project.frame.geodetic_from_local(p_imu_L);
  const Eigen::Matrix3d R_n_b =
      project.frame.R_L_n(image.imu.lat_rad, image.imu.lon_rad).transpose() * R_L_b;
  image.rph = core::rph_from_R_n_b(R_n_b);
}

Truth make_truth(const hp::Project& project, const MonteCarloOptions& o) {
  Truth t;
  t.project = project;
  const AtResult at =
      run_at(project, method_at_options(o.method_options), method_at_solver(o.method_options));
  const TwoStepResult ts = two_step(project, at);
  t.mount = to_calibration(project, at, ts, o.method_options.nominal_mount.boresight).mount();
  core::CameraMountModel mount;
  if (!mount.configure(t.mount).ok()) throw CalibrationError("monte carlo: the two-step mount");
  const bundle::Solution& s = at.solution;
  const bundle::Problem& problem = at.at.problem;
  // Navigation from the AT's poses; images outside the AT keep theirs (they have no points).
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    hp::Image& image = t.project.images[at.at.project_image[i]];
    set_navigation(image, t.project, s.poses[i], mount);
    const bundle::Pose back = navigation_pose(t.project, at.at.project_image[i], mount);
    t.misfit_m = std::max(t.misfit_m, (back.p_c_L - s.poses[i].p_c_L).norm());
  }
  // Ground points at the AT's coordinates; image points the exact projections.
  for (std::size_t j = 0; j < s.points_L.size(); ++j) {
    const hp::Point& pt = t.project.points[at.at.project_point[j]];
    if (pt.ground == hp::Point::npos) continue;
    hp::GroundPoint& g = t.project.ground_points[pt.ground];
    g.p_L = s.points_L[j];
    g.position = t.project.frame.geodetic_from_local(g.p_L);
  }
  t.project.image_points.clear();
  const InteriorOrientation& io = problem.interior();
  for (const bundle::ImageObservation& obs : problem.image_observations()) {
    const bundle::Pose& pose = s.poses[obs.image];
    const Eigen::Vector2d xy = project_mm(io, pose.R_L_c, pose.p_c_L, s.points_L[obs.point]);
    t.project.image_points.push_back(hp::ImagePoint{
        at.at.project_image[obs.image], at.at.project_point[obs.point], xy.x(), xy.y()});
  }
  hp::reindex(t.project);
  return t;
}

// One run's project: the truth with noise (see the header).
hp::Project perturbed(const Truth& truth, const MonteCarloOptions& o, std::mt19937_64& rng) {
  std::normal_distribution<double> unit(0.0, 1.0);
  hp::Project p = truth.project;
  const double sigma_mm = 1e-3 * p.camera.sigma_image_um;
  for (hp::ImagePoint& ip : p.image_points) {
    ip.x_mm += sigma_mm * unit(rng);
    ip.y_mm += sigma_mm * unit(rng);
  }
  for (hp::GroundPoint& g : p.ground_points) {
    const double en = g.sigma_en_m.value_or(kDefaultControlSigmaEnM);
    const double u = g.sigma_u_m.value_or(kDefaultControlSigmaUM);
    g.p_L += Eigen::Vector3d(en * unit(rng), en * unit(rng), u * unit(rng));
    g.position = p.frame.geodetic_from_local(g.p_L);
  }
  std::vector<double> times;
  for (const hp::Image& im : p.images) times.push_back(im.time_s);
  const std::vector<ChainLink> links = navigation_chains(times, o.truth);
  std::vector<std::array<double, 6>> u(p.images.size());  // errors in sigmas, per image
  for (const ChainLink& link : links) {
    for (int c = 0; c < 6; ++c) {
      const double w = unit(rng);
      u[link.item][c] = link.previous == ChainLink::npos
                            ? w
                            : link.rho_of(c) * u[link.previous][c] + w / link.scale_of(c);
    }
  }
  for (std::size_t i = 0; i < p.images.size(); ++i) {
    hp::Image& im = p.images[i];
    const std::array<double, 6> sigma = navigation_sigma(im, o.truth);
    Eigen::Vector3d p_L = p.frame.local_from_geodetic(im.imu);
    p_L += Eigen::Vector3d(sigma[0] * u[i][0], sigma[1] * u[i][1], sigma[2] * u[i][2]);
    im.imu = p.frame.geodetic_from_local(p_L);
    im.rph.roll_rad += sigma[3] * u[i][3];
    im.rph.pitch_rad += sigma[4] * u[i][4];
    im.rph.heading_rad += sigma[5] * u[i][5];
  }
  return p;
}

}  // namespace

namespace {

MonteCarloNoiseRecovery noise_recovery(const std::vector<NoiseModelEstimate>& estimates,
                                       const NavigationErrorModel& truth) {
  MonteCarloNoiseRecovery r;
  r.runs = static_cast<int>(estimates.size());
  const double n = static_cast<double>(estimates.size());
  const auto group = [](const NoiseModelEstimate& e, int g) -> const NoiseGroupEstimate& {
    return g == 0 ? e.position : e.attitude;
  };
  for (int c = 0; c < 6; ++c) {
    const auto k = static_cast<std::size_t>(c);
    r.truth_sigma[k] = truth.sigma[k];
    double sum = 0.0, sum2 = 0.0, sum_sd = 0.0;
    int with_sd = 0;
    for (const NoiseModelEstimate& e : estimates) {
      const NoiseGroupEstimate& g = group(e, c / 3);
      const double s = g.sigma[static_cast<std::size_t>(c % 3)];
      sum += s, sum2 += s * s;
      const double sd = g.sigma_sd[static_cast<std::size_t>(c % 3)];
      if (std::isfinite(sd)) sum_sd += sd, ++with_sd;
    }
    r.mean_sigma[k] = sum / n;
    r.spread_sigma[k] = n > 1 ? std::sqrt(std::max(sum2 - sum * sum / n, 0.0) / (n - 1)) : 0.0;
    // Over the runs where it is determined (NaN where a sigma sat at ~0).
    r.mean_sigma_sd[k] = with_sd > 0 ? sum_sd / with_sd : std::numeric_limits<double>::quiet_NaN();
  }
  for (int g = 0; g < 2; ++g) {
    const auto k = static_cast<std::size_t>(g);
    r.truth_T_s[k] = truth.group_correlation_time_s(3 * g);
    std::vector<double> T;
    int covered = 0, rejected = 0;
    for (const NoiseModelEstimate& e : estimates) {
      const NoiseGroupEstimate& ge = group(e, g);
      T.push_back(ge.correlation_time_s);
      covered += ge.correlation_time_low_s <= r.truth_T_s[k] &&
                         r.truth_T_s[k] <= ge.correlation_time_high_s
                     ? 1
                     : 0;
      rejected += ge.p_white < 0.01 ? 1 : 0;
    }
    std::sort(T.begin(), T.end());
    const auto quantile = [&](double q) {
      return T[static_cast<std::size_t>(std::lround(q * static_cast<double>(T.size() - 1)))];
    };
    r.median_T_s[k] = quantile(0.5);
    r.low_quartile_T_s[k] = quantile(0.25);
    r.high_quartile_T_s[k] = quantile(0.75);
    r.T_interval_coverage[k] = covered / n;
    r.white_rejected[k] = rejected / n;
  }
  return r;
}

}  // namespace

MonteCarloResult monte_carlo(const hp::Project& project, const MonteCarloOptions& options,
                             const std::function<void(int, int)>& on_run) {
  if (options.runs < 2) throw CalibrationError("monte carlo: at least 2 runs");
  if (const std::string bad = check(options.truth); !bad.empty()) throw CalibrationError(bad);
  const Truth truth = make_truth(project, options);
  MonteCarloResult out;
  out.truth_misfit_m = truth.misfit_m;
  static const char* kNames[6] = {"boresight_omega", "boresight_phi", "boresight_kappa",
                                  "lever_x",         "lever_y",       "lever_z"};
  const std::array<double, 3> truth_opk_deg{core::rad_to_deg(truth.mount.boresight.omega_rad),
                                            core::rad_to_deg(truth.mount.boresight.phi_rad),
                                            core::rad_to_deg(truth.mount.boresight.kappa_rad)};
  std::array<double, 6> sum_e{}, sum_e2{}, sum_sigma{}, sum_z2{};
  std::array<int, 6> beyond{};
  std::mt19937_64 rng(options.seed);
  std::vector<NoiseModelEstimate> estimates;
  for (int run = 1; run <= options.runs; ++run) {
    const hp::Project p = perturbed(truth, options, rng);
    ++out.runs;
    MonteCarloRun& record = out.run_records.emplace_back();
    try {
      const MethodRun r = run_method(options.method, p, options.method_options);
      if (r.noise_model) estimates.push_back(*r.noise_model);
      record.noise_model = r.noise_model;
      if (!r.calibration || !r.not_converged.empty() || !r.calibration->boresight_sigma_mgon ||
          !r.calibration->lever_arm_sigma_m) {
        ++out.failed;
      } else {
        const hp::Calibration& c = *r.calibration;
        for (int k = 0; k < 6; ++k) {
          double e = 0.0, sigma = 0.0;
          if (k < 3) {
            // Within +-180 deg of the truth (omega and kappa near 180).
            double d = c.boresight_opk_deg[k] - truth_opk_deg[k];
            d -= 360.0 * std::round(d / 360.0);
            e = core::rad_to_mgon(core::deg_to_rad(d));
            sigma = (*c.boresight_sigma_mgon)[k];
          } else {
            e = c.lever_arm_m[k - 3] - truth.mount.lever_b[k - 3];
            sigma = (*c.lever_arm_sigma_m)[k - 3];
          }
          record.error[static_cast<std::size_t>(k)] = e;
          record.sigma[static_cast<std::size_t>(k)] = sigma;
          record.ok = true;
          sum_e[k] += e;
          sum_e2[k] += e * e;
          sum_sigma[k] += sigma;
          sum_z2[k] += sigma > 0.0 ? (e / sigma) * (e / sigma) : 0.0;
          beyond[k] += std::fabs(e) > 3.0 * sigma ? 1 : 0;
        }
      }
    } catch (const CalibrationError& e) {
      ++out.failed;
    }
    if (on_run) on_run(run, options.runs);
  }
  const int ok = out.runs - out.failed;
  for (int k = 0; k < 6; ++k) {
    MonteCarloParameter& m = out.parameters[k];
    m.name = kNames[k];
    m.unit = k < 3 ? "mgon" : "m";
    m.truth = k < 3 ? truth_opk_deg[k] : truth.mount.lever_b[k - 3];
    if (ok == 0) continue;
    m.mean_error = sum_e[k] / ok;
    m.rms_error = std::sqrt(sum_e2[k] / ok);
    m.mean_sigma = sum_sigma[k] / ok;
    m.ratio = m.mean_sigma > 0.0 ? m.rms_error / m.mean_sigma : 0.0;
    m.beyond_3_sigma = static_cast<double>(beyond[k]) / ok;
    m.rms_z = std::sqrt(sum_z2[k] / ok);
  }
  if (!estimates.empty()) out.noise_recovery = noise_recovery(estimates, options.truth);
  return out;
}

}  // namespace georef::host::calibration
