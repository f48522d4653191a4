// The aerial triangulation (AT) of a calibration project: the glue between a read project folder
// (georef_host_project) and the bundle adjustment (georef_host_bundle), and the AT's results in
// the project's result formats (eo.csv, checkpoints.csv, summary.json). See docs/calibration.md.
//
// The bundle problem built from a Project:
//  - every image that has image points, its initial pose from the navigation through core's chain
//    (core::camera_pose_local) with a nominal mount (boresight (180, 0, 180) deg, lever arm 0,
//    unless given): the AT needs only approximate starts;
//  - every image point with the camera's sigma_image_um (isotropic);
//  - control points (role control) as pseudo-observations of their surveyed p_L with their survey
//    sigmas (ground_points.csv sigma_en_m / sigma_u_m; kDefaultControlSigma* when not given);
//  - check points and tie points as unknowns: check points are NOT control in the AT, their
//    adjusted coordinates are compared with the surveyed ones afterwards;
//  - points that are not control and are seen in fewer than two images, and images without any
//    image point, are left out (with a warning line each): they carry no information.
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/host/bundle/problem.hpp"
#include "georef/host/bundle/solver.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/results.hpp"

namespace georef::host::calibration {

/// Every failure of this library that depends on the data (a rank defect, no convergence, too few
/// images): one line.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Survey sigmas used for a control point whose ground_points.csv row has none (metres): the
/// seed's GPS-surveyed targets (the simulator's AGCP noise).
inline constexpr double kDefaultControlSigmaEnM = 0.02;
inline constexpr double kDefaultControlSigmaUM = 0.02;

struct AtOptions {
  /// The mount used for the initial poses only (default: boresight (180, 0, 180) deg, lever 0).
  core::CameraMount nominal_mount;
  double default_control_sigma_en_m = kDefaultControlSigmaEnM;
  double default_control_sigma_u_m = kDefaultControlSigmaUM;
};

/// The bundle problem of a project and the index maps between the two.
struct AtProblem {
  explicit AtProblem(const InteriorOrientation& io) : problem(io) {}
  bundle::Problem problem;
  std::vector<std::size_t> project_image;  ///< bundle image index -> Project::images index
  std::vector<std::size_t> project_point;  ///< bundle point index -> Project::points index
  std::size_t image_points = 0;            ///< image observations used
  std::size_t control_points = 0;          ///< control pseudo-observations
  std::vector<std::string> warnings;       ///< images / points left out, one line each
};

/// Builds the AT problem of `project` (already selected). Throws CalibrationError when nothing is
/// left (no image with image points) and passes the bundle library's InputError on as
/// CalibrationError.
AtProblem build_at_problem(const project::Project& project, const AtOptions& options = {});

/// The initial pose of a project image from its navigation through core's chain and `mount`.
bundle::Pose navigation_pose(const project::Project& project, std::size_t image,
                             const core::CameraMountModel& mount);

struct AtResult {
  AtProblem at;
  bundle::Solution solution;
  std::vector<project::EoRow> eo;                   ///< adjusted EO with sigmas, bundle order
  std::vector<project::CheckpointRow> checkpoints;  ///< AT check points vs surveyed
  project::Summary summary;                         ///< method "at"
};

/// The result rows (EO with sigmas, AT check points, summary with method "at") of a solved problem.
/// Throws CalibrationError with the solver's one-line message when the solve failed.
AtResult at_result(const project::Project& project, AtProblem at, bundle::Solution solution);

/// Builds the problem, solves it (bundle::solve with `solver`), and fills the result rows. Throws
/// CalibrationError with the solver's one-line message (rank defects named by the diagnostics)
/// when the adjustment fails; eo/checkpoints are then not computed.
AtResult run_at(const project::Project& project, const AtOptions& options = {},
                const bundle::Options& solver = {});

/// A project read for a command: the whole block (with --control applied: the roles of the
/// evaluation) and the part selected for the adjustment (--strips, then --images).
struct SelectedProject {
  project::Project full;
  project::Project selected;
};
/// Reads `folder` (ProjectError from read_project, passed on) and applies the selections (empty:
/// none). Selection errors are ProjectErrors too; `selection_error` (when non-null) is set to true
/// when the error came from a selection rather than from the files.
SelectedProject read_selected_project(const std::filesystem::path& folder,
                                      const std::vector<int>& strips,
                                      const std::vector<std::string>& images,
                                      const std::vector<std::string>& control,
                                      bool* selection_error = nullptr);

/// One eo.csv row of a pose (geodetic via the project's frame); sigmas from `cov` when non-null.
project::EoRow eo_row(const project::Project& project, std::size_t image, const bundle::Pose& pose,
                      const bundle::Matrix6d* cov);

}  // namespace georef::host::calibration
