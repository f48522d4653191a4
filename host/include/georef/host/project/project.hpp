// The calibration project folder (docs/project-folder.md): its model, the reader and
// validator, and the selections of the seed's experiments (--strips, --images, --control).
//
// Units inside the model are SI (radians, metres, seconds) as everywhere in georef; degrees, mgon
// and um appear only in the files. Every error is a ProjectError whose message is one line naming
// the file (and line and column where there is one).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "georef/core/geodetic.hpp"
#include "georef/core/local_frame.hpp"
#include "georef/core/rotation.hpp"
#include "georef/host/camera_model.hpp"

namespace georef::host::project {

class ProjectError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The image noise assumed when camera.json has no sigma_image_um.
inline constexpr double kDefaultSigmaImageUm = 5.0;

/// camera.json.
struct Camera {
  InteriorOrientation io;
  double sigma_image_um = kDefaultSigmaImageUm;  ///< a priori sigma of one photo coordinate
};

/// nav.csv's optional sigmas (all six or none in a row), SI.
struct NavSigmas {
  double north_m = 0.0;
  double east_m = 0.0;
  double down_m = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double heading_rad = 0.0;
};

/// One nav.csv row: the GNSS/INS solution of the IMU reference point at an exposure.
struct Image {
  std::string id;              ///< `image`
  double time_s = 0.0;         ///< GPS seconds of week
  core::Geodetic imu;          ///< lat, lon (rad), ellipsoidal height (m)
  core::RollPitchHeading rph;  ///< radians
  int strip = 0;               ///< `strip` (>= 1), 0 when nav.csv has no strip column
  std::optional<NavSigmas> sigmas;
  std::optional<Eigen::Vector3d> v_n_mps;        ///< NED velocity (vn, ve, vd)
  std::optional<Eigen::Vector3d> omega_b_radps;  ///< body rates (wx, wy, wz)
  std::size_t line = 0;                          ///< line in nav.csv
};

enum class Role { control, check };
const char* to_string(Role role);

/// One ground_points.csv row.
struct GroundPoint {
  std::string id;
  core::Geodetic position;                        ///< as surveyed
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();  ///< the same in the project's frame L
  std::string kind;                               ///< free text (AGCP, NGCP, ...)
  Role role = Role::check;
  std::optional<double> sigma_en_m;  ///< survey sigma, east and north
  std::optional<double> sigma_u_m;   ///< survey sigma, up
  std::size_t line = 0;
};

/// Every point of the project: the ground points (ground_points.csv order) then the tie points
/// (points of image_points.csv not in ground_points.csv, in order of first appearance).
struct Point {
  std::string id;
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::size_t ground = npos;     ///< index into Project::ground_points, npos for a tie point
  std::size_t observations = 0;  ///< number of image points
  [[nodiscard]] bool is_tie() const { return ground == npos; }
};

/// One image_points.csv row, by index.
struct ImagePoint {
  std::size_t image = 0;  ///< index into Project::images
  std::size_t point = 0;  ///< index into Project::points
  double x_mm = 0.0;
  double y_mm = 0.0;
};

/// Where the local frame's origin came from.
enum class OriginSource { project_json, ground_points_mean, nav_mean };
const char* to_string(OriginSource source);

struct Origin {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  OriginSource source = OriginSource::ground_points_mean;
};

/// project.json's coordinate reference system (docs/interchange.md): the CRS of
/// ground_points.csv's x, y, z columns and the default CRS of `georef export`. Anything PROJ
/// understands (host/interchange/crs.hpp); a geoid grid by path where proj-data lacks the
/// vertical datum's (relative paths are relative to the project folder).
struct ProjectCrs {
  std::string definition;                           ///< e.g. "EPSG:32632+5773"
  std::optional<std::filesystem::path> geoid_grid;  ///< resolved against the project folder
  std::string description;                          ///< Crs::describe(), for messages and files
};

/// project.json's optional `navigation` object: the navigation error model of the flight
/// (docs/project-folder.md, docs/calibration.md). Each key is optional; `georef calibrate` and
/// `georef montecarlo` take them unless their own options say otherwise.
struct NavigationSettings {
  std::optional<std::array<double, 3>> position_sigma_m;     ///< east, north, up (m, > 0)
  std::optional<std::array<double, 3>> attitude_sigma_mgon;  ///< roll, pitch, heading (> 0)
  std::optional<bool> row_sigmas;  ///< nav.csv's own sigma columns replace them (default true)
  std::optional<double> position_correlation_s;  ///< T of the position errors (s, >= 0; 0 white)
  std::optional<double> attitude_correlation_s;  ///< T of the attitude errors (s, >= 0)
  std::optional<double> max_gap_s;  ///< images further apart are separate recordings (s, > 0)
  std::optional<std::string> noise_model;  ///< "given" or "estimate"
};

/// An image point of image_points.csv that the project does not use.
struct LeftOutImagePoint {
  std::string image;
  std::string point;
  double x_mm = 0.0;
  double y_mm = 0.0;
  /// One line: "image_points.csv:LINE: point 'P' in image 'I' at (x, y) mm lies outside the
  /// W x H mm format of camera.json: left out".
  std::string message;
};

struct Project {
  std::filesystem::path folder;
  Camera camera;
  Origin origin;
  core::LocalFrame frame;         ///< configured at `origin`, h = 0
  std::optional<ProjectCrs> crs;  ///< project.json's `crs`, when given
  std::vector<Image> images;
  std::vector<GroundPoint> ground_points;
  std::vector<Point> points;
  std::vector<ImagePoint> image_points;
  /// Things that are legal but probably not meant (an image without image points, a tie point in
  /// fewer than two images, a ground point in no image), one line each.
  std::vector<std::string> warnings;
  /// Image points left out when the project was read: a measurement outside the image cannot
  /// have been made in it (docs/calibration.md, "Gross errors"). Selections keep the list.
  std::vector<LeftOutImagePoint> left_out;

  std::unordered_map<std::string, std::size_t> image_index;  ///< image id -> images
  std::unordered_map<std::string, std::size_t> point_index;  ///< point id -> points

  [[nodiscard]] std::size_t tie_point_count() const;
  [[nodiscard]] std::size_t control_point_count() const;
  [[nodiscard]] std::size_t check_point_count() const;
  /// Strip numbers present, ascending (empty when nav.csv has no strip column).
  [[nodiscard]] std::vector<int> strips() const;
  /// The IMU position of an image in L.
  [[nodiscard]] Eigen::Vector3d imu_L(std::size_t image) const;
};

/// Readers of the single files (exposed for tests and tools). `name` is the path used in
/// messages.
Camera read_camera_json(const std::filesystem::path& path);
std::vector<Image> read_nav_csv(const std::filesystem::path& path);
std::vector<GroundPoint> read_ground_points_csv(const std::filesystem::path& path);
/// project.json's optional origin; nullopt when the file does not exist.
std::optional<Origin> read_project_json(const std::filesystem::path& path);
/// project.json's optional `crs` (string) and `geoid_grid` (path); nullopt when the file or the
/// key does not exist. The CRS is validated (PROJ); ProjectError names the file and the key.
std::optional<ProjectCrs> read_project_crs(const std::filesystem::path& path);
/// project.json's optional `navigation`; nullopt when the file or the key does not exist.
/// ProjectError names the file and the key of a bad value (`navigation.position_sigma_m`: ...).
std::optional<NavigationSettings> read_project_navigation(const std::filesystem::path& path);
/// ground_points.csv with either lat_deg, lon_deg, h_m (WGS84, ellipsoidal) or x, y, z in `crs`
/// (its heights orthometric when the CRS has a vertical datum).
std::vector<GroundPoint> read_ground_points_csv(const std::filesystem::path& path,
                                                const std::optional<ProjectCrs>& crs);

/// The comment line that names the frames of the coordinates in eo.csv and checkpoints.csv:
/// L at its origin, and WGS 84 for the geodetic columns (without the leading "# ").
std::string frame_note(const Project& project);

/// The local frame origin rule: project.json's `origin` if given, else the mean latitude and
/// longitude of the ground points, else the mean of the nav.csv positions; height 0.
Origin choose_origin(const std::optional<Origin>& from_project_json,
                     const std::vector<GroundPoint>& ground_points,
                     const std::vector<Image>& images);

/// Reads and validates a whole project folder: camera.json, nav.csv, image_points.csv,
/// ground_points.csv (optional: without it every point is a tie point) and project.json
/// (optional). Throws ProjectError.
Project read_project(const std::filesystem::path& folder);

/// Rebuilds the points, indices, observation counts and warnings of a project whose images,
/// ground points and image points changed (selections use it). Image points must already refer
/// to valid indices.
void reindex(Project& project);

/// Selections (pure: they return a new project). The frame and its origin never change.
/// Keeps the images of the given strips and their image points; tie points seen by no kept image
/// disappear, ground points stay (a check point outside the kept images is still a check point of
/// the whole block). ProjectError if a strip is not in nav.csv or nav.csv has no strip column.
Project select_strips(const Project& project, const std::vector<int>& strips);
/// The same by image ids. ProjectError for an unknown image.
Project select_images(const Project& project, const std::vector<std::string>& images);
/// The listed ground points become control points, every other ground point a check point.
/// ProjectError for an id that is not a ground point.
Project select_control(const Project& project, const std::vector<std::string>& control);

/// Parses the command-line lists "1,2,5-7" (strips) and "a,b,c" (ids). ProjectError naming
/// `option` on a malformed list.
std::vector<int> parse_strip_list(const std::string& text, const std::string& option);
std::vector<std::string> parse_id_list(const std::string& text, const std::string& option);

}  // namespace georef::host::project
