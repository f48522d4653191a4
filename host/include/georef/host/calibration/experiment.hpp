// The seed's experiment on any data (docs/experiment.md): a plan (TOML) lists calibration blocks
// -- subsets of strips and of control points -- and the methods to run on each; every method runs
// on every block (methods.hpp), every calibration is evaluated on the check points of the WHOLE
// block (evaluate.hpp: the calibration applied to the navigation of every image, seed section 4),
// and the rows form one table like the seed's Table 9: sigma0 and RMS per kind of check point
// (AGCP X Y Z, NGCP X Y Z), plus the estimated lever arm and boresight.
//
// Roles: the whole block keeps ground_points.csv's roles (its check points are the evaluation's,
// the same for every row); a run's control points are chosen among ground_points.csv's control
// points (by list or by count), every other ground point is not control in that run's
// calibration.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/methods.hpp"
#include "georef/host/calibration/navigation_errors.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/results.hpp"

namespace georef::host::calibration {

/// A bad plan: one line, "FILE:LINE:COLUMN: what" (the plan's place), or "FILE: ..." when the
/// file cannot be read. Also a run's selection the project refuses (a strip not in nav.csv, a
/// control point not in ground_points.csv, too few control points for a count).
class PlanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How a run chooses its control points.
enum class ControlChoice {
  file,   ///< "all": ground_points.csv's control points (those in the selected strips count)
  list,   ///< the listed ground point ids
  count,  ///< that many of ground_points.csv's control points, spread (spread_control_points)
};

/// One [[run]] of the plan, with the plan's top-level defaults applied.
struct PlanRun {
  std::string name;         ///< unique within the plan, not empty
  std::string where;        ///< "FILE:LINE:COLUMN" of the [[run]] table (for run-time messages)
  std::vector<int> strips;  ///< nav.csv strip numbers (>= 1); empty: every image
  std::string strips_where;
  ControlChoice control = ControlChoice::file;
  std::vector<std::string> control_ids;  ///< ControlChoice::list
  std::size_t control_count = 0;         ///< ControlChoice::count, >= 1
  std::string control_where;
  std::vector<std::string> methods;  ///< known method names (method_names()), unique, >= 1
  /// Start of one-step, one-step-corr and two-step-corr: "two-step" (the two-step estimate of
  /// this run's block, the default), "nominal" (the nominal mount), or the name of an earlier run
  /// that has the method two-step (its two-step calibration; then two-step-full).
  std::string start = "two-step";
  std::string start_where;
  /// Navigation errors of the methods that weigh the navigation (sigma: E, N, U in m; roll,
  /// pitch, heading in rad) and T (s, > 0) of the -corr methods.
  NavigationErrorModel navigation;
  double correlation_time_s = 600.0;
  /// The attitude group's own T of the -corr methods (project.json's attitude_correlation_s);
  /// none: the attitude errors take correlation_time_s.
  std::optional<double> attitude_correlation_time_s;
};

struct Plan {
  std::string file;   ///< the name used in messages
  std::string text;   ///< the plan's text (written into the output folder)
  std::string title;  ///< free text; default "georef experiment"
  /// The AT's initial poses and the wrap of omega/kappa: nominal_boresight_deg (default
  /// (180, 0, 180) deg), lever arm 0.
  core::CameraMount nominal_mount;
  std::vector<PlanRun> runs;  ///< >= 1
};

/// Parses a plan (docs/experiment.md); `name` is the file name used in messages. PlanError with
/// FILE:LINE:COLUMN for a TOML syntax error, an unknown key, a wrong type or value, a duplicate
/// run name or method, an unknown method (the message lists the known ones), a bad start.
/// `project_navigation`: the project's own error model (project.json's `navigation`), the
/// defaults under the plan's keys: sigmas, row_sigmas, the correlation times (the two-step's
/// model and the -corr methods' T per group) and max_gap_s; a key of the plan wins over it.
Plan parse_plan(const std::string& text, const std::string& name,
                const project::NavigationSettings* project_navigation = nullptr);
/// Reads and parses `path` (PlanError "FILE: cannot open for reading").
Plan read_plan(const std::filesystem::path& path,
               const project::NavigationSettings* project_navigation = nullptr);

/// The `count` control points spread over the block of `selected`, deterministically.
/// Candidates: the ground points whose role in `selected` is control and that are seen in at
/// least 2 of its images. Targets, in order: the corners of the candidates' bounding box in L
/// (x east, y north) south-west, north-east, south-east, north-west, then its centre (so 1: the
/// centre; 2: a diagonal; 4: the corners; 5: corners and centre); each target takes the nearest
/// candidate not yet taken. Beyond 5, each next point is the candidate farthest from those
/// taken (horizontal distance). Ties go to the ground point listed first in ground_points.csv.
/// Returns ids in the order taken. CalibrationError when fewer than `count` candidates exist.
std::vector<std::string> spread_control_points(const project::Project& selected, std::size_t count);

/// One method of one run.
struct ExperimentRow {
  std::string method;
  bool ok = false;
  std::string error;               ///< one line when !ok (the row's numbers are then zero)
  std::size_t images = 0;          ///< images the method used
  std::size_t control_points = 0;  ///< control points the method used
  /// The table's sigma0 (um): the evaluation's (the forward intersections of the whole block's
  /// check points, as the seed's Tables 5, 9, 10); for "at" the AT's own.
  double sigma0_um = 0.0;
  double method_sigma0_um = 0.0;  ///< MethodRun::sigma0_um (of the method's own adjustment)
  /// Check-point statistics of the whole block's check points (per kind, then "all"): the
  /// evaluation's; for "at" the AT's own adjusted check points (those it contains).
  project::Summary summary;
  std::vector<project::CheckpointRow> checkpoints;
  std::optional<project::Calibration> calibration;  ///< nullopt for "at"
  std::string note;
  std::vector<std::string> warnings;
  double seconds = 0.0;  ///< the method and its evaluation (wall time)
};

struct ExperimentRun {
  std::string name;
  project::Project selected;         ///< the calibration block with the run's control roles
  std::vector<std::string> control;  ///< ids of the run's control points (candidates used)
  std::vector<std::string> warnings;
  std::vector<ExperimentRow> rows;  ///< one per method, in the plan's order
};

struct ExperimentResult {
  std::string title;
  std::string project;     ///< the project folder
  std::string frame_note;  ///< the frames of the coordinates (project.hpp's frame_note)
  std::string plan;        ///< the plan file
  std::size_t images = 0;
  /// The whole block's check points per kind (sorted by kind): the columns of the table.
  std::vector<std::pair<std::string, std::size_t>> check_kinds;
  std::vector<ExperimentRun> runs;
  /// Rows that failed.
  [[nodiscard]] std::size_t failures() const;
};

struct ExperimentOptions {
  /// Progress lines (one per run and per method), without newline; none when empty.
  std::function<void(const std::string& line)> progress;
  /// Of every adjustment (tolerances, iteration callback); no point covariances (methods.hpp).
  bundle::Options solver = without_point_covariance();
};

/// Resolves every run's selection against `full` (strips, then the control roles), before any
/// method runs. PlanError "FILE:LINE:COLUMN: run 'NAME': ..." for a selection the project
/// refuses.
std::vector<ExperimentRun> prepare_experiment(const Plan& plan, const project::Project& full);

/// Runs the plan on `full` (ground_points.csv's roles: its check points are the evaluation's).
/// PlanError from prepare_experiment before anything runs; a method that fails gives a row with
/// ok = false and its one-line error, and the experiment goes on.
ExperimentResult run_experiment(const Plan& plan, const project::Project& full,
                                const ExperimentOptions& options = {});

/// The table: Markdown (cm, like the seed), CSV (metres, shortest round-trip numbers), HTML (the
/// table, then each run's block plot and calibrations; self-contained like report.html).
std::string format_experiment_markdown(const ExperimentResult& result);
std::string format_experiment_csv(const ExperimentResult& result);
std::string format_experiment_html(const ExperimentResult& result);

/// The output folder, written atomically (write_folder_atomically; `force` replaces a non-empty
/// folder): table.md, table.csv, report.html, plan.toml (the plan's text), and per run and method
/// runs/NN-SLUG/METHOD/ with calibration.json (not for "at"), checkpoints.csv and summary.json.
void write_experiment(const std::filesystem::path& out, bool force, const ExperimentResult& result,
                      const Plan& plan);

/// The subfolder name of run `index` (0-based): "01-whole-block-35-gcp".
std::string run_folder_name(std::size_t index, const std::string& name);

}  // namespace georef::host::calibration
