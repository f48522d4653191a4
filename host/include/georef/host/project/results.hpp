// The results of a calibration (docs/project-folder.md): calibration.json, eo.csv,
// checkpoints.csv, summary.json. Plain structs in, files out, written atomically; and the reader
// of calibration.json (georefd and `georef evaluate` read the same file).
//
// Units in the structs are the files' units (degrees, mgon, metres, um), since these structs are
// the file boundary.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "georef/core/camera_mount.hpp"

namespace georef::host::project {

inline constexpr const char* kCalibrationFormat = "georef-calibration";
inline constexpr int kCalibrationVersion = 1;

/// A further estimated parameter (time offset, strip drift, interior orientation, ...).
struct EstimatedParameter {
  std::string name;  ///< e.g. "sync_offset", "drift_e_strip_3", "focal"
  double value = 0.0;
  std::optional<double> sigma;  ///< same unit as value; absent when not known
  std::string unit;             ///< e.g. "ms", "m", "mm"
};

/// calibration.json.
/// The navigation error model a calibration method weighted the navigation with (what
/// calibration.json records under "navigation_model").
struct NavigationModelRecord {
  /// East, north, up (m) and roll, pitch, heading (mgon) 1-sigma; absent when the method does
  /// not use fixed sigmas (the two-step: the AT's covariance and nav.csv's own columns).
  std::optional<std::array<double, 3>> position_sigma_m;
  std::optional<std::array<double, 3>> attitude_sigma_mgon;
  bool row_sigmas = true;           ///< nav.csv's own sigma columns replace them where present
  double correlation_time_s = 0.0;  ///< T of exp(-dt/T) of the position errors; 0 = white
  double attitude_correlation_time_s = 0.0;  ///< the attitude errors' T
  /// "given" (nav.csv, options, defaults) or "estimated" (`--noise-model estimate`).
  std::string source = "given";
};

struct Calibration {
  std::string method;  ///< "two-step", "one-step", "two-step-correlated", ...
  std::array<double, 3> boresight_opk_deg{180.0, 0.0, 180.0};  ///< omega, phi, kappa of R_b_c
  std::optional<std::array<double, 3>> boresight_sigma_mgon;
  std::array<double, 3> lever_arm_m{0.0, 0.0, 0.0};  ///< lever_b, body frame
  std::optional<std::array<double, 3>> lever_arm_sigma_m;
  std::vector<EstimatedParameter> parameters;
  std::optional<double> sigma0_um;
  /// A posteriori / a priori of the method's own adjustment (unitless), where it is not the
  /// sigma0 of image observations (two-step-corr adjusts discrepancies only).
  std::optional<double> variance_factor;
  std::optional<NavigationModelRecord> navigation_model;
  /// Correlation matrix of the calibration parameters, row-major, size names^2; the names
  /// normally start with boresight_omega, boresight_phi, boresight_kappa, lever_x, lever_y,
  /// lever_z, then the further parameters' names.
  std::vector<std::string> correlation_names;
  std::vector<double> correlation;
  /// What was used.
  std::vector<std::string> images;
  std::vector<int> strips;
  std::vector<std::string> control_points;
  std::optional<int> iterations;
  std::optional<bool> converged;
  /// The project's local frame origin (degrees), for reference.
  std::optional<std::array<double, 2>> origin_lat_lon_deg;
  std::string project;  ///< the project folder, free text
  std::string created_by = "georef 0.1.0";

  /// The mount for core (radians).
  [[nodiscard]] core::CameraMount mount() const;
};

/// Serialises (pretty-printed JSON, one key per line, trailing newline).
std::string format_calibration_json(const Calibration& c);
/// Writes atomically; throws WriteError.
void write_calibration_json(const std::filesystem::path& path, const Calibration& c);
/// Parses; throws ProjectError "file: 'key': expected ..." (one line). Accepts what
/// write_calibration_json writes, and the minimal hand-written file (boresight_opk_deg and
/// lever_arm_m only; format and version, when present, must be georef-calibration and 1).
Calibration parse_calibration_json(const std::string& text, const std::string& name);
Calibration read_calibration_json(const std::filesystem::path& path);

/// One eo.csv row: a camera's exterior orientation in L and geodetic.
struct EoRow {
  std::string image;
  double time_s = 0.0;
  std::array<double, 3> p_c_L_m{};                      ///< x_L_m, y_L_m, z_L_m
  double lat_deg = 0.0, lon_deg = 0.0, h_m = 0.0;       ///< cam_lat_deg, cam_lon_deg, cam_h_m
  std::array<double, 3> opk_deg{};                      ///< omega, phi, kappa of R_L_c
  std::optional<std::array<double, 3>> sigma_p_m;       ///< sigma_x_m, sigma_y_m, sigma_z_m
  std::optional<std::array<double, 3>> sigma_opk_mgon;  ///< sigma_omega_mgon, ...
  std::optional<int> strip;
};
const char* eo_csv_header();
/// `frame_note`, when not empty, is written as a "# " comment line before the header (the
/// frames of the coordinates: project.hpp's frame_note()).
void write_eo_csv(const std::filesystem::path& path, const std::vector<EoRow>& rows,
                  const std::string& frame_note = {});

/// One checkpoints.csv row, coordinates in L (metres).
struct CheckpointRow {
  std::string point;
  std::string kind;
  std::array<double, 3> reference_L_m{};                   ///< the surveyed point
  std::array<double, 3> estimated_L_m{};                   ///< forward intersection
  int images = 0;                                          ///< rays used
  [[nodiscard]] std::array<double, 3> difference() const;  ///< estimated - reference
};
const char* checkpoints_csv_header();
void write_checkpoints_csv(const std::filesystem::path& path,
                           const std::vector<CheckpointRow>& rows,
                           const std::string& frame_note = {});

/// Statistics of the differences of one kind of check point (or "all").
struct AxisStatistics {
  std::string kind;
  std::size_t count = 0;
  std::array<double, 3> rms_m{};   ///< sqrt(mean(d^2)) per axis
  std::array<double, 3> mean_m{};  ///< the systematic part
  std::array<double, 3> std_m{};   ///< the random part: sqrt(sum((d - mean)^2) / (n - 1))
};
/// Per kind (sorted by name) then "all".
std::vector<AxisStatistics> checkpoint_statistics(const std::vector<CheckpointRow>& rows);

/// summary.json.
struct Summary {
  std::string method;
  std::optional<double> sigma0_um;
  std::vector<AxisStatistics> checkpoints;
  std::size_t images = 0;
  std::size_t image_points = 0;
  std::size_t control_points = 0;
};
std::string format_summary_json(const Summary& s);
void write_summary_json(const std::filesystem::path& path, const Summary& s);

/// Everything `georef calibrate` writes; write_results_folder writes it all atomically as one
/// folder (nothing appears under `out` on failure; `force` replaces a non-empty folder).
struct Results {
  Calibration calibration;
  std::vector<EoRow> eo;
  std::vector<CheckpointRow> checkpoints;
  Summary summary;
};
void write_results_folder(const std::filesystem::path& out, const Results& results, bool force);

}  // namespace georef::host::project
