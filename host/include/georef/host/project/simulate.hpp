// The calibration-flight simulator: a synthetic block in the project-folder format
// (docs/project-folder.md) with its truth (truth.json).
//
// The true IMU trajectory is analytic (straight strips flown at constant ground speed and
// ellipsoidal height with small lateral/vertical wander, roll, pitch and crab variations), so that
// the IMU state can be evaluated at any time (the synchronisation offset samples it at
// time + offset). The camera EO is derived from the true IMU pose through core's chain
// (core::camera_pose_local with the true mount), the image points through the shared camera model
// (camera_model.hpp). Deterministic for a seed: separate random streams for the geometry, the
// navigation errors, the image noise, the survey noise and the blunders, so that changing a noise
// setting never moves the block.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "georef/core/camera_mount.hpp"
#include "georef/core/local_frame.hpp"
#include "georef/host/project/project.hpp"

namespace georef::host::project {

/// The geometry of a block (a preset fills it).
struct BlockDesign {
  double origin_lat_deg = 45.19;  ///< L origin and block centre
  double origin_lon_deg = 9.16;
  double terrain_h_m = 80.0;         ///< mean ellipsoidal height of the terrain
  double terrain_amplitude_m = 9.0;  ///< the undulation is within +- this
  double scale = 8000.0;             ///< image scale number (1:scale) over the mean terrain
  double forward_overlap = 0.60;
  double side_overlap = 0.60;
  int ew_lines = 6;     ///< east-west lines, south to north
  int ew_repeated = 1;  ///< the first this many lines are flown twice (back and forth)
  int ew_images = 12;   ///< exposures per east-west strip
  int cross_lines = 2;  ///< north-south lines at the head and tail of the block
  bool cross_both_directions = true;  ///< each cross line flown forth first and back at the end
  int cross_images = 15;              ///< exposures per cross strip
  double field_w_m = 6000.0;  ///< the ground points' field (east-west), centred on the origin
  double field_h_m = 4500.0;  ///< (north-south)
  int tie_points = 466;
  int agcp = 154;
  int ngcp = 45;
  int control = 35;         ///< AGCP used as control, spread over the field
  double speed_mps = 70.0;  ///< ground speed
  double turn_s = 150.0;    ///< minimum time between the last exposure of a strip and the
                            ///< first of the next (a random 0..60 s is added)
  double wind_mps = 5.0;    ///< gives each strip its crab angle
  int gps_week = 1216;
  double start_time_s = 201600.0;  ///< GPS seconds of week of the first exposure
};

struct SimulationConfig {
  std::string preset = "pavia";
  std::uint64_t seed = 1;
  BlockDesign design;
  Camera camera;            ///< the (known) interior orientation written to camera.json
  core::CameraMount mount;  ///< the true calibration
  double image_sigma_um = 5.0;
  std::array<double, 3> nav_position_sigma_m{0.06, 0.06, 0.10};   ///< east, north, up
  std::array<double, 3> nav_attitude_sigma_mgon{8.0, 8.0, 10.0};  ///< roll, pitch, heading
  double nav_correlation_s = 600.0;  ///< T of the first-order Gauss-Markov errors
  /// The attitude errors' own T (s, > 0); 0: nav_correlation_s. GNSS positions and IMU attitude
  /// drift on different time scales (about 100 s and 300 s).
  double nav_attitude_correlation_s = 0.0;
  std::array<double, 3> gnss_bias_m{0.0, 0.0, 0.0};  ///< constant, east, north, up
  double blunder_fraction = 0.0;                     ///< of the image points, in [0, 1]
  std::array<double, 2> blunder_um{20.0, 100.0};     ///< size range of a blunder
  double sync_offset_ms = 0.0;  ///< the nav row of an exposure at t is the IMU state at t + offset
  std::array<double, 2> agcp_sigma_m{0.02, 0.02};  ///< survey noise (en, u) of AGCP
  std::array<double, 2> ngcp_sigma_m{0.05, 0.05};  ///< and of NGCP

  /// Zero image, navigation and survey noise (bias, blunders and offset stay as set).
  void make_noise_free();
};

/// The preset names: pavia, block2000, block10000.
std::vector<std::string> simulation_presets();
/// The configuration of a preset (seed's camera, mount and accuracies); ProjectError for an
/// unknown name.
SimulationConfig preset_config(const std::string& preset);
/// One-line error for an invalid configuration (negative sigma, fraction > 1, ...); empty if ok.
std::string check_config(const SimulationConfig& config);

enum class PointKind { tie, agcp, ngcp };
const char* to_string(PointKind kind);

struct SimStrip {
  int number = 0;        ///< 1.. in flight order (nav.csv's strip)
  bool cross = false;    ///< north-south cross strip
  int line = 0;          ///< line index (east-west from south, cross from west), 0-based
  char direction = 'E';  ///< of flight: E, W, N, S
  std::size_t first_image = 0;
  std::size_t images = 0;
  double crab_deg = 0.0;  ///< the strip's mean crab angle
};

struct SimImage {
  std::string id;
  int strip = 0;
  double time_s = 0.0;  ///< exposure (true) time, GPS seconds of week
  /// The true IMU state at time_s.
  core::Geodetic imu;
  Eigen::Vector3d imu_L = Eigen::Vector3d::Zero();
  core::RollPitchHeading rph;
  Eigen::Vector3d v_n_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_b_radps = Eigen::Vector3d::Zero();
  /// The true camera EO (core::camera_pose_local with the true mount).
  core::CameraPoseLocal camera;
  core::Geodetic camera_geodetic;
  core::OmegaPhiKappa camera_opk;
  /// The nav.csv row: the IMU state at time_s + sync offset, plus bias and nav_error.
  Image nav;
  /// The Gauss-Markov errors: east, north, up (m); roll, pitch, heading (rad).
  std::array<double, 6> nav_error{};
};

struct SimPoint {
  std::string id;
  PointKind kind = PointKind::tie;
  bool control = false;                           ///< ground points: control, else check
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();  ///< true
  core::Geodetic geodetic;                        ///< true
  core::Geodetic surveyed;                        ///< ground points: as in ground_points.csv
  std::array<double, 3> survey_error_enu_m{};
  double sigma_en_m = 0.0;
  double sigma_u_m = 0.0;
  std::size_t observations = 0;
};

struct SimObservation {
  std::uint32_t image = 0;
  std::uint32_t point = 0;
  double x_mm = 0.0;  ///< measured (truth + noise + blunder), as in image_points.csv
  double y_mm = 0.0;
  double x_true_mm = 0.0;  ///< projection of the true point with the true EO
  double y_true_mm = 0.0;
  bool blunder = false;
};

struct SimBlunder {
  std::uint32_t image = 0;
  std::uint32_t point = 0;
  double dx_um = 0.0;
  double dy_um = 0.0;
};

struct Simulation {
  SimulationConfig config;
  Origin origin;
  core::LocalFrame frame;
  core::CameraMountModel mount;
  double flying_height_m = 0.0;  ///< ellipsoidal height of the IMU track
  double base_m = 0.0;           ///< distance between exposures
  double line_spacing_m = 0.0;
  std::vector<SimStrip> strips;
  std::vector<SimImage> images;
  std::vector<SimPoint> points;              ///< ground points (AGCP, NGCP) first, then tie points
  std::vector<SimObservation> observations;  ///< sorted by image, then point
  std::vector<SimBlunder> blunders;

  [[nodiscard]] std::size_t count(PointKind kind) const;
  [[nodiscard]] std::size_t control_count() const;
};

/// Runs the simulation; ProjectError for an invalid configuration.
Simulation simulate(const SimulationConfig& config);

/// Writes camera.json, nav.csv, image_points.csv, ground_points.csv, project.json (the origin)
/// and truth.json into `out`, atomically as one folder (write_folder_atomically: a non-empty
/// `out` needs `force`). Returns each file's name and size in bytes.
std::vector<std::pair<std::string, std::uintmax_t>> write_simulation(
    const Simulation& simulation, const std::filesystem::path& out, bool force);

}  // namespace georef::host::project
