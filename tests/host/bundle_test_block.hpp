// Synthetic aerial blocks for the bundle tests and benchmark: a grid of strips of nadir images
// over undulating terrain, photo coordinates projected with camera_model.hpp, control points at
// the corners and along the edges. Defaults follow the seed's Pavia block: 2400 m above ground,
// f = 300 mm, 230 mm format, 60 % forward overlap.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "georef/core/rotation.hpp"
#include "georef/host/bundle/pose.hpp"
#include "georef/host/bundle/problem.hpp"
#include "georef/host/camera_model.hpp"

namespace georef::host::bundle::testing {

struct BlockSpec {
  int strips = 4;
  int images_per_strip = 6;
  double height_m = 2400.0;  ///< flying height above the mean terrain
  double focal_mm = 300.0;
  double format_mm = 230.0;
  double forward_overlap = 0.6;
  double side_overlap = 0.3;
  double point_spacing_m = 250.0;      ///< tie point grid
  double attitude_spread_deg = 1.0;    ///< true omega/phi spread around nadir (uniform +-)
  double image_sigma_um = 5.0;         ///< sigma given to the adjustment
  bool image_noise = false;            ///< add N(0, sigma) to the photo coordinates
  double control_sigma_m = 0.02;       ///< sigma of the control coordinates (east/north/up)
  bool control_noise = false;          ///< add N(0, sigma) to the control coordinates
  double control_spacing_bases = 2.0;  ///< control along the edges, every this many bases
  Distortion distortion;
  unsigned seed = 1;        ///< geometry (poses, point positions)
  unsigned noise_seed = 0;  ///< observation noise; 0: derived from seed
};

struct SimObservation {
  int image = 0;
  int point = 0;
  double x_mm = 0.0;
  double y_mm = 0.0;
};

struct Block {
  BlockSpec spec;
  InteriorOrientation io;
  std::vector<std::string> image_names;
  std::vector<Pose> truth_poses;
  std::vector<std::string> point_names;
  std::vector<Eigen::Vector3d> truth_points;
  std::vector<SimObservation> observations;
  std::vector<int> control;  ///< point indices
  std::vector<Eigen::Vector3d> control_observed;
};

inline double terrain_height_m(double x, double y) {
  constexpr double k2pi = 2.0 * std::numbers::pi;
  return 100.0 + 40.0 * std::sin(k2pi * x / 3000.0) * std::cos(k2pi * y / 2500.0) +
         15.0 * std::sin(k2pi * (x + y) / 1100.0);
}

inline Block make_block(const BlockSpec& spec) {
  Block b;
  b.spec = spec;
  b.io.focal_mm = spec.focal_mm;
  b.io.format_w_mm = b.io.format_h_mm = spec.format_mm;
  b.io.pixel_um = 14.0;
  b.io.distortion = spec.distortion;
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  // Noise from its own generator: the same geometry with different noise for a Monte Carlo.
  std::mt19937_64 noise_rng(spec.noise_seed != 0 ? spec.noise_seed : spec.seed + 7919u);

  const double footprint_m = spec.format_mm * 1e-3 * spec.height_m / (spec.focal_mm * 1e-3);
  const double base_m = (1.0 - spec.forward_overlap) * footprint_m;
  const double strip_m = (1.0 - spec.side_overlap) * footprint_m;
  const double spread = spec.attitude_spread_deg * std::numbers::pi / 180.0;
  for (int s = 0; s < spec.strips; ++s) {
    for (int k = 0; k < spec.images_per_strip; ++k) {
      // Strips flown alternately east and west (kappa 0 / 180 deg).
      const int kk = s % 2 == 0 ? k : spec.images_per_strip - 1 - k;
      const double x = kk * base_m, y = s * strip_m;
      Pose p;
      p.p_c_L = Eigen::Vector3d(x + 5.0 * uni(rng), y + 5.0 * uni(rng),
                                100.0 + spec.height_m + 10.0 * uni(rng));
      p.R_L_c = core::R_from_opk({spread * uni(rng), spread * uni(rng),
                                  (s % 2 == 0 ? 0.0 : std::numbers::pi) + spread * uni(rng)});
      b.image_names.push_back("img_" + std::to_string(s) + "_" + std::to_string(k));
      b.truth_poses.push_back(p);
    }
  }
  const double x_max = (spec.images_per_strip - 1) * base_m;
  const double y_max = (spec.strips - 1) * strip_m;

  // Candidate points: a grid over the covered area (half a footprint around the centres), and
  // the control targets at the corners and along the edges of the centres' rectangle.
  std::vector<Eigen::Vector3d> candidates;
  std::vector<bool> is_control;
  const double margin = 0.45 * footprint_m;
  for (double y = -margin; y <= y_max + margin; y += spec.point_spacing_m) {
    for (double x = -margin; x <= x_max + margin; x += spec.point_spacing_m) {
      const double xj = x + 0.3 * spec.point_spacing_m * uni(rng);
      const double yj = y + 0.3 * spec.point_spacing_m * uni(rng);
      candidates.emplace_back(xj, yj, terrain_height_m(xj, yj));
      is_control.push_back(false);
    }
  }
  const double step = spec.control_spacing_bases * base_m;
  const auto add_control = [&](double x, double y) {
    candidates.emplace_back(x, y, terrain_height_m(x, y));
    is_control.push_back(true);
  };
  const int nx = std::max(1, static_cast<int>(std::round(x_max / step)));
  const int ny = std::max(1, static_cast<int>(std::round(y_max / step)));
  for (int i = 0; i <= nx; ++i) {
    add_control(x_max * i / nx, 0.0);
    add_control(x_max * i / nx, y_max);
  }
  for (int i = 1; i < ny; ++i) {
    add_control(0.0, y_max * i / ny);
    add_control(x_max, y_max * i / ny);
  }

  const double half = 0.5 * spec.format_mm - 2.0;  // 2 mm fiducial margin
  int control_count = 0;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    std::vector<SimObservation> seen;
    for (std::size_t i = 0; i < b.truth_poses.size(); ++i) {
      const Pose& p = b.truth_poses[i];
      const Eigen::Vector3d v_c = p.R_L_c.transpose() * (candidates[c] - p.p_c_L);
      if (v_c.z() >= 0.0) continue;
      const Eigen::Vector2d xy = project_camera_point_mm(b.io, v_c);
      if (std::abs(xy.x()) > half || std::abs(xy.y()) > half) continue;
      seen.push_back({static_cast<int>(i), 0, xy.x(), xy.y()});
    }
    if (seen.size() < 2) continue;
    const int j = static_cast<int>(b.truth_points.size());
    b.truth_points.push_back(candidates[c]);
    b.point_names.push_back(is_control[c] ? "gcp_" + std::to_string(control_count++)
                                          : "tie_" + std::to_string(j));
    for (SimObservation& o : seen) {
      o.point = j;
      if (spec.image_noise) {
        o.x_mm += spec.image_sigma_um * 1e-3 * gauss(noise_rng);
        o.y_mm += spec.image_sigma_um * 1e-3 * gauss(noise_rng);
      }
      b.observations.push_back(o);
    }
    if (is_control[c]) {
      b.control.push_back(j);
      Eigen::Vector3d obs = candidates[c];
      if (spec.control_noise) {
        for (int k = 0; k < 3; ++k) obs[k] += spec.control_sigma_m * gauss(noise_rng);
      }
      b.control_observed.push_back(obs);
    }
  }
  return b;
}

/// The poses displaced by N(0, position_m) per axis and a random rotation of N(0, angle_rad) per
/// axis (right-multiplied, as the adjustment's increment).
inline std::vector<Pose> perturbed(const std::vector<Pose>& poses, double position_m,
                                   double angle_rad, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<Pose> out;
  for (const Pose& p : poses) {
    Vector6d d;
    for (int k = 0; k < 3; ++k) d[k] = position_m * gauss(rng);
    for (int k = 3; k < 6; ++k) d[k] = angle_rad * gauss(rng);
    out.push_back(apply_increment(p, d));
  }
  return out;
}

/// The adjustment problem of a block, started from the given poses.
inline Problem to_problem(const Block& b, const std::vector<Pose>& initial) {
  Problem problem(b.io);
  for (std::size_t i = 0; i < b.truth_poses.size(); ++i)
    problem.add_image(b.image_names[i], initial[i]);
  for (const SimObservation& o : b.observations) {
    problem.add_image_observation(b.image_names[o.image], b.point_names[o.point], o.x_mm, o.y_mm,
                                  b.spec.image_sigma_um);
  }
  for (std::size_t c = 0; c < b.control.size(); ++c) {
    problem.add_control_point(b.point_names[b.control[c]], b.control_observed[c],
                              b.spec.control_sigma_m, b.spec.control_sigma_m);
  }
  return problem;
}

}  // namespace georef::host::bundle::testing
