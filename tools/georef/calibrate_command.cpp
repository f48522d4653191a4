#include "georef/calibrate_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "georef/command_tail.hpp"
#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/correlation_check.hpp"
#include "georef/host/calibration/evaluate.hpp"
#include "georef/host/calibration/gross_errors.hpp"
#include "georef/host/calibration/methods.hpp"
#include "georef/host/calibration/plausibility.hpp"
#include "georef/host/calibration/report.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/project_navigation.hpp"

namespace georef::tools {
namespace {

namespace hc = host::calibration;
namespace hp = host::project;

struct CalibrateOptions {
  std::string dir;
  std::string out;
  std::string method = "two-step";
  std::string weights = "diagonal";
  std::string strips;
  std::string images;
  std::string control;
  std::vector<double> boresight_deg;
  std::vector<double> nav_position_sigma_m;
  std::vector<double> nav_attitude_sigma_mgon;
  bool no_row_sigmas = false;
  double correlation_s = 0.0;           // 0: not given (the -corr methods then take 600 s)
  double attitude_correlation_s = 0.0;  // 0: not given (the attitude group takes correlation_s)
  double max_gap_s = 0.0;               // 0: no gap limit
  bool sync_offset = false;
  std::string strip_drift = "none";
  std::vector<double> lever_prior_m;
  double lever_prior_sigma_m = 0.01;
  std::string start = "two-step";
  std::string self_calibrate;
  bool no_eo_sigmas = false;
  double max_lever_arm_m = hc::kDefaultMaxLeverArmM;
  double max_height_offset_m = hc::kDefaultMaxHeightOffsetM;
  bool no_plausibility = false;
  bool no_screening = false;
  std::string noise_model;  // empty: project.json's, else given
  bool force = false;
  bool quiet = false;
  bool project_correlation = false;  // correlation_s and attitude_correlation_s from project.json
};

// project.json's `navigation` (the flight's error model) fills what the command line left open.
// A correlation time there is a property of the data, not a request: with the one-step, which
// cannot use it, it becomes a warning (in `warnings`), not an error.
CalibrateOptions with_project_navigation(const CalibrateOptions& o,
                                         const std::optional<hp::NavigationSettings>& nav,
                                         std::vector<std::string>* warnings) {
  CalibrateOptions e = o;
  if (e.noise_model.empty()) e.noise_model = nav && nav->noise_model ? *nav->noise_model : "given";
  if (!nav) return e;
  const bool estimate = e.noise_model == "estimate";
  const bool has_model = nav->position_sigma_m || nav->attitude_sigma_mgon ||
                         nav->position_correlation_s || nav->attitude_correlation_s ||
                         (nav->row_sigmas && !*nav->row_sigmas);
  if (estimate) {
    if (has_model && o.noise_model.empty()) {
      throw hp::ProjectError(
          "project.json: 'navigation': noise_model \"estimate\" goes without sigmas and "
          "correlation times (it fits them)");
    }
    if (has_model) {
      warnings->push_back(
          "--noise-model estimate: the sigmas and correlation times of "
          "project.json's navigation are replaced by the estimate");
    }
    if (nav->max_gap_s && e.max_gap_s == 0.0) e.max_gap_s = *nav->max_gap_s;
    return e;
  }
  sigmas_from_project(*nav, e.nav_position_sigma_m, e.nav_attitude_sigma_mgon);
  if (!e.no_row_sigmas && nav->row_sigmas && !*nav->row_sigmas) e.no_row_sigmas = true;
  if (nav->max_gap_s && e.max_gap_s == 0.0) e.max_gap_s = *nav->max_gap_s;
  const double T_position = nav->position_correlation_s.value_or(0.0);
  const double T_attitude = nav->attitude_correlation_s.value_or(T_position);
  if (e.method == "one-step") {
    if (T_position > 0.0 || T_attitude > 0.0) {
      warnings->push_back(
          "project.json's navigation errors are correlated in time (T " +
          hc::format_fixed(T_position, 0) + " s position, " + hc::format_fixed(T_attitude, 0) +
          " s attitude); --method one-step takes them as white and its sigmas are too "
          "optimistic: use one-step-corr");
    }
    return e;
  }
  // 0 in the options means "not given"; a white group of project.json stays white.
  if (e.correlation_s == 0.0 && e.attitude_correlation_s == 0.0 &&
      (nav->position_correlation_s || nav->attitude_correlation_s)) {
    e.correlation_s = T_position;
    e.attitude_correlation_s = T_attitude;
    e.project_correlation = true;
  }
  return e;
}

// The method options of the command line; ProjectError (usage, exit 2) on a bad value.
hc::MethodOptions method_options(const CalibrateOptions& o, std::string* method) {
  hc::MethodOptions m;
  *method = o.method;
  if (o.method == "two-step" && o.weights == "full") {
    *method = "two-step-full";
  } else if (o.weights != "diagonal" && o.weights != "full") {
    throw hp::ProjectError("--weights: '" + o.weights + "', expected diagonal or full");
  }
  if (*method == "at" || std::find(hc::method_names().begin(), hc::method_names().end(), *method) ==
                             hc::method_names().end()) {
    throw hp::ProjectError("--method: '" + o.method +
                           "', expected two-step, one-step, one-step-corr or two-step-corr");
  }
  if (!o.boresight_deg.empty()) {
    if (o.boresight_deg.size() != 3) {
      throw hp::ProjectError("--boresight-deg: expected OMEGA,PHI,KAPPA in degrees");
    }
    m.nominal_mount.boresight = {core::deg_to_rad(o.boresight_deg[0]),
                                 core::deg_to_rad(o.boresight_deg[1]),
                                 core::deg_to_rad(o.boresight_deg[2])};
  }
  if (!o.nav_position_sigma_m.empty()) {
    if (o.nav_position_sigma_m.size() != 3) {
      throw hp::ProjectError("--nav-position-sigma-m: expected E,N,U in metres");
    }
    for (int k = 0; k < 3; ++k) m.navigation.sigma[k] = o.nav_position_sigma_m[k];
  }
  if (!o.nav_attitude_sigma_mgon.empty()) {
    if (o.nav_attitude_sigma_mgon.size() != 3) {
      throw hp::ProjectError("--nav-attitude-sigma-mgon: expected R,P,H in mgon");
    }
    for (int k = 0; k < 3; ++k) {
      m.navigation.sigma[3 + k] = core::mgon_to_rad(o.nav_attitude_sigma_mgon[k]);
    }
  }
  m.navigation.row_sigmas = !o.no_row_sigmas;
  if (o.max_gap_s < 0.0 || !std::isfinite(o.max_gap_s)) {
    throw hp::ProjectError("--max-gap-s: expected a number of seconds > 0");
  }
  if (o.max_gap_s > 0.0) m.navigation.max_gap_s = o.max_gap_s;
  if (const std::string bad = hc::check(m.navigation); !bad.empty()) {
    throw hp::ProjectError("navigation model: " + bad);
  }
  // An option a method cannot use is refused, never ignored. The one-step takes the navigation
  // errors as white; the two-step uses a correlation time for its covariance (the cross-image
  // terms), the -corr methods in their weights too.
  if (o.noise_model != "given" && o.noise_model != "estimate") {
    throw hp::ProjectError("--noise-model: '" + o.noise_model + "', expected given or estimate");
  }
  m.estimate_navigation = o.noise_model == "estimate";
  if (m.estimate_navigation &&
      (o.correlation_s != 0.0 || o.attitude_correlation_s != 0.0 ||
       !o.nav_position_sigma_m.empty() || !o.nav_attitude_sigma_mgon.empty() || o.no_row_sigmas)) {
    throw hp::ProjectError(
        "--noise-model estimate fits the sigmas and correlation times from the data: drop "
        "--correlation-s, --attitude-correlation-s, --nav-*-sigma* and --no-row-sigmas, or use "
        "--noise-model given");
  }
  for (const auto& [value, name] :
       {std::pair{o.correlation_s, "--correlation-s"},
        std::pair{o.attitude_correlation_s, "--attitude-correlation-s"}}) {
    if (value == 0.0 || o.project_correlation) continue;
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw hp::ProjectError(std::string(name) + ": expected T > 0 (seconds)");
    }
    if (*method == "one-step") {
      throw hp::ProjectError(std::string(name) +
                             ": --method one-step models the navigation errors as white; use "
                             "one-step-corr for a correlation time");
    }
  }
  m.correlation_time_s = o.correlation_s != 0.0 || o.project_correlation ? o.correlation_s : 600.0;
  if (o.attitude_correlation_s != 0.0 || o.project_correlation) {
    m.attitude_correlation_time_s = o.attitude_correlation_s;
  }
  // The two-step's model: white unless a T is given.
  if (*method == "two-step" || *method == "two-step-full") {
    m.navigation.correlation_time_s = o.correlation_s;
    if (o.attitude_correlation_s != 0.0 || o.project_correlation) {
      m.navigation.attitude_correlation_time_s = o.attitude_correlation_s;
    }
  }
  m.sync_offset = o.sync_offset;
  if (o.strip_drift == "shift") {
    m.strip_drift = hc::StripDrift::shift;
  } else if (o.strip_drift == "drift") {
    m.strip_drift = hc::StripDrift::shift_and_drift;
  } else if (o.strip_drift != "none") {
    throw hp::ProjectError("--strip-drift: '" + o.strip_drift + "', expected none, shift or drift");
  }
  if (!o.self_calibrate.empty()) {
    for (const std::string& name : hp::parse_id_list(o.self_calibrate, "--self-calibrate")) {
      const auto& names = hc::interior_parameter_names();
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) {
        throw hp::ProjectError("--self-calibrate: '" + name +
                               "', expected some of focal,x0,y0,k1,k2,k3,p1,p2");
      }
      m.self_calibration[static_cast<std::size_t>(it - names.begin())] = true;
    }
  }
  const bool further = o.sync_offset || o.strip_drift != "none" || !o.lever_prior_m.empty() ||
                       !o.self_calibrate.empty();
  if (further && *method != "one-step" && *method != "one-step-corr") {
    throw hp::ProjectError(
        "--sync-offset, --strip-drift, --lever-prior-m and --self-calibrate need --method "
        "one-step or one-step-corr");
  }
  if (o.no_eo_sigmas && (*method == "two-step" || *method == "two-step-full")) {
    throw hp::ProjectError(
        "--no-eo-sigmas: the two-step weights by the AT's EO covariances; use it with "
        "one-step, one-step-corr or two-step-corr");
  }
  if (!o.lever_prior_m.empty()) {
    if (o.lever_prior_m.size() != 3) {
      throw hp::ProjectError("--lever-prior-m: expected X,Y,Z in metres (body frame)");
    }
    m.lever_prior_b_m = Eigen::Vector3d(o.lever_prior_m[0], o.lever_prior_m[1], o.lever_prior_m[2]);
  }
  if (!(o.lever_prior_sigma_m > 0.0) || !std::isfinite(o.lever_prior_sigma_m)) {
    throw hp::ProjectError("--lever-prior-sigma-m: expected a sigma > 0 (metres)");
  }
  m.lever_prior_sigma_m = o.lever_prior_sigma_m;
  // The start of the mount methods (the seed's experiments start some from the nominal mount):
  // the two-step of the same selection, the nominal mount, or a calibration.json.
  if (o.start != "two-step") {
    if (*method == "two-step" || *method == "two-step-full") {
      throw hp::ProjectError(
          "--start: the two-step has no start (it is the closed-form first "
          "step); --start goes with one-step, one-step-corr and two-step-corr");
    }
    if (o.start == "nominal") {
      m.start = m.nominal_mount;
      if (m.lever_prior_b_m) m.start->lever_b = *m.lever_prior_b_m;
    } else {
      // A calibration.json (the minimal hand-written one will do): its mount.
      try {
        m.start = hp::read_calibration_json(o.start).mount();
      } catch (const hp::ProjectError& e) {
        throw hp::ProjectError(std::string("--start: ") + e.what() +
                               " (expected two-step, nominal or a calibration.json)");
      }
    }
  }
  if (!(o.max_lever_arm_m > 0.0) || !std::isfinite(o.max_lever_arm_m)) {
    throw hp::ProjectError("--max-lever-arm-m: expected a length > 0 (metres)");
  }
  if (!(o.max_height_offset_m > 0.0) || !std::isfinite(o.max_height_offset_m)) {
    throw hp::ProjectError("--max-height-offset-m: expected a height > 0 (metres)");
  }
  return m;
}

// The failure of a plausibility check: one line, how to go on anyway, and exit 1 (nothing is
// written: the checks run before write_folder_atomically).
class ImplausibleInput : public std::runtime_error {
 public:
  explicit ImplausibleInput(const std::string& why, const char* option)
      : std::runtime_error(why + " [" + option + " or --no-plausibility to go on]") {}
};

// Before the method: the control heights against the direct EO's intersections. The direct EO is
// the navigation with the mount the adjustment starts from (the nominal boresight; the lever
// prior when one is given, else 0).
void check_heights(const hc::SelectedProject& sp, const hc::MethodOptions& mo, double bound_m) {
  core::CameraMount direct = mo.nominal_mount;
  if (mo.lever_prior_b_m) direct.lever_b = *mo.lever_prior_b_m;
  const hc::HeightCheck check = hc::check_control_heights(sp.selected, direct);
  if (const std::string why = hc::height_check_error(check, bound_m); !why.empty()) {
    throw ImplausibleInput(why, "--max-height-offset-m");
  }
}

void check_lever_arm(const hp::Calibration& cal, double bound_m) {
  const Eigen::Vector3d lever(cal.lever_arm_m[0], cal.lever_arm_m[1], cal.lever_arm_m[2]);
  if (const std::string why = hc::lever_arm_error(lever, bound_m); !why.empty()) {
    throw ImplausibleInput(why, "--max-lever-arm-m");
  }
}

int run_calibrate(const CalibrateOptions& given) {
  const char* me = "georef calibrate";
  std::vector<int> strips;
  std::vector<std::string> images, control;
  std::string method;
  hc::MethodOptions mo;
  std::vector<std::string> model_warnings;
  CalibrateOptions o;
  if (const auto rc = check_or_exit(me, 1, [&] {
        o = with_project_navigation(
            given, hp::read_project_navigation(std::filesystem::path(given.dir) / "project.json"),
            &model_warnings);
      }))
    return *rc;
  if (const auto rc = check_or_exit(me, 2, [&] {
        mo = method_options(o, &method);
        mo.solver.compute_pose_covariance = !o.no_eo_sigmas;
        if (!o.strips.empty()) strips = hp::parse_strip_list(o.strips, "--strips");
        if (!o.images.empty()) images = hp::parse_id_list(o.images, "--images");
        if (!o.control.empty()) control = hp::parse_id_list(o.control, "--control");
      }))
    return *rc;
  bool selection_error = false;
  return run_or_exit(me, selection_error, [&] {
    const auto t0 = CommandClock::now();
    const hc::SelectedProject sp =
        hc::read_selected_project(o.dir, strips, images, control, &selection_error);
    for (const std::string& w : sp.selected.warnings) {
      print_warning(me, w);
    }
    for (const std::string& w : model_warnings) {
      print_warning(me, w);
    }
    if (!o.quiet) mo.solver.on_iteration = iteration_progress(me, t0);
    if (!o.quiet) {
      // The estimate's profile of the correlation times (minutes on large blocks): on stderr,
      // with its elapsed time, so that stdout keeps the results.
      mo.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    }
    if (o.no_plausibility) {
      print_warning(me, "--no-plausibility: the control heights and the lever arm are not checked");
    } else {
      check_heights(sp, mo, o.max_height_offset_m);
    }
    // Gross errors out first (docs/calibration.md, "Gross errors"): named on stderr, left out of
    // the selection and of the whole block (the evaluation's forward intersections); the clean
    // AT is the methods' own, reused.
    hc::GrossErrorOptions gross;
    gross.enabled = !o.no_screening;
    hc::GrossErrorResult screened = hc::remove_gross_errors(sp.selected, hc::method_at_options(mo),
                                                            hc::method_at_solver(mo), gross);
    for (const hp::LeftOutImagePoint& w : sp.selected.left_out) {
      print_warning(me, w.message);
    }
    for (const hc::GrossError& e : screened.removed) {
      print_warning(me, hc::describe(e));
    }
    hc::MethodCache cache;
    cache.release_at_after_start = true;  // one method: its AT goes once the start is known
    if (screened.clean_at)
      cache.at = std::make_shared<const hc::AtResult>(std::move(*screened.clean_at));
    const hp::Project full = hc::without_gross_errors(sp.full, screened.removed);
    const hc::MethodRun run = hc::run_method(method, screened.project, mo, &cache);
    // A result that did not converge is no calibration a daemon may load: nothing is written.
    if (!run.not_converged.empty()) {
      throw std::runtime_error(run.not_converged +
                               "; no calibration written (gross errors? georef at --snoop finds "
                               "them)");
    }
    if (!o.no_plausibility) check_lever_arm(*run.calibration, o.max_lever_arm_m);
    hp::Calibration cal = *run.calibration;
    cal.project = o.dir;
    const auto t1 = CommandClock::now();
    // The seed's test: the calibration applied to the navigation of the whole block.
    const hc::Evaluation ev = hc::evaluate(full, cal, cal.method);
    const auto t2 = CommandClock::now();

    hc::ReportInput report;
    report.title = "georef calibrate: " + cal.method + " of " + o.dir;
    report.project = &full;
    report.calibration = cal;
    report.summary = ev.summary;
    report.checkpoints = ev.checkpoints;
    report.two_step = run.two_step.get();
    report.notes.push_back(run.note + ".");
    if (!sp.selected.left_out.empty() || !screened.removed.empty()) {
      report.warnings.push_back(
          "Gross errors left out: " + std::to_string(sp.selected.left_out.size()) +
          " image points outside the format, " + std::to_string(screened.removed.size()) +
          " found by the robust first pass (gross_errors.csv lists them).");
    }
    // Checks that warn (docs/calibration.md): the methods that take the navigation errors as
    // white get the autocorrelation test of the two-step's discrepancies (for the one-step, those
    // of its start). A two-step run with correlation times (given or estimated) does not take
    // them as white: its covariance has the cross-image terms, and the warning would be wrong.
    const bool white_model =
        !cal.navigation_model || (cal.navigation_model->correlation_time_s == 0.0 &&
                                  cal.navigation_model->attitude_correlation_time_s == 0.0);
    if (method == "one-step" ||
        ((method == "two-step" || method == "two-step-full") && white_model)) {
      const hc::TwoStepResult* ts = run.two_step ? run.two_step.get() : cache.two_step.get();
      if (ts != nullptr) {
        const hc::CorrelationCheck check =
            hc::check_navigation_correlation(screened.project, *ts, method);
        if (check.correlated) {
          print_warning(me, check.warning);
          report.warnings.push_back(check.warning);
        }
      }
    }
    if (run.two_step) {
      const hc::TwoStepResult& t = *run.two_step;
      report.notes.push_back(std::string("Two-step weights: ") + hc::to_string(t.weights) +
                             "; covariance " + hc::to_string(t.covariance) +
                             (t.covariance == hc::TwoStepCovariance::propagated
                                  ? " (the AT's joint EO covariance, cross-image terms "
                                    "included, and the navigation's sigmas)"
                                  : "") +
                             "; variance factors (lever x y z, rotation x y z): " +
                             hc::format_fixed(t.variance_factor[0], 2) + " " +
                             hc::format_fixed(t.variance_factor[1], 2) + " " +
                             hc::format_fixed(t.variance_factor[2], 2) + " " +
                             hc::format_fixed(t.variance_factor[3], 2) + " " +
                             hc::format_fixed(t.variance_factor[4], 2) + " " +
                             hc::format_fixed(t.variance_factor[5], 2) + ".");
    }
    report.notes.push_back("Check points: the calibration applied to the navigation of all " +
                           std::to_string(sp.full.images.size()) +
                           " images, forward intersection.");
    for (const std::string& w : model_warnings) report.warnings.push_back(w);
    if (run.noise_model) {
      report.notes.push_back(
          "Navigation error model estimated from the data (REML, "
          "docs/calibration.md): " +
          hc::describe(*run.noise_model) + ".");
    }
    // Variance factors far from 1: the navigation model does not match the discrepancies.
    for (const std::string& w : hc::variance_factor_warnings(run)) {
      print_warning(me, w);
      report.warnings.push_back(w);
    }
    for (const std::string& w : run.warnings) report.notes.push_back("warning: " + w);
    for (const std::string& w : ev.warnings) report.notes.push_back("warning: " + w);

    const std::string out =
        o.out.empty() ? (std::filesystem::path(o.dir) / "calibration").string() : o.out;
    hp::write_folder_atomically(out, o.force, [&](const std::filesystem::path& tmp) {
      hp::write_calibration_json(tmp / "calibration.json", cal);
      hp::write_eo_csv(tmp / "eo.csv", run.at->eo, hp::frame_note(sp.full));
      hp::write_checkpoints_csv(tmp / "checkpoints.csv", ev.checkpoints, hp::frame_note(sp.full));
      hp::write_summary_json(tmp / "summary.json", ev.summary);
      hc::write_gross_errors_csv(tmp / "gross_errors.csv", sp.selected.left_out, screened.removed);
      hp::write_file_atomically(tmp / "report.html", hc::format_report_html(report));
    });
    // Warnings go to stderr, also with -q (which silences progress only).
    for (const std::string& w : run.warnings) print_warning(me, w);
    for (const std::string& w : ev.warnings) print_warning(me, w);
    if (run.noise_model) {
      std::printf("navigation model estimated: %s\n", hc::describe(*run.noise_model).c_str());
    }
    std::printf("%s (%.3f s)\n", run.note.c_str(), seconds(t0, t1));
    print_evaluation_tail(cal, ev, sp.full.images.size(), seconds(t1, t2), out);
    return 0;
  });
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "System calibration (boresight and lever arm) of a project folder (docs/calibration.md): "
      "the method on the selection, evaluation on the whole block; writes calibration.json, "
      "eo.csv, "
      "checkpoints.csv, summary.json and report.html into --out. Exit 0 ok, 1 failure, 2 usage.");
  cmd->add_option("DIR", o->dir, "the project folder")->required();
  cmd->add_option("--method", o->method,
                  "two-step (seed 2.3), one-step (seed 2.4), one-step-corr (one-step with "
                  "time-correlated navigation errors) or two-step-corr (seed 2.5, whole block)")
      ->capture_default_str();
  cmd->add_option("--weights", o->weights,
                  "two-step weights: diagonal (the seed's, EO correlations neglected) or full "
                  "(the AT's 6x6 EO covariances)")
      ->capture_default_str();
  cmd->add_option("--out,-o", o->out,
                  "output folder (default DIR/calibration; must not exist or be empty)");
  cmd->add_option("--strips", o->strips, "calibrate on these strips only, e.g. 1,3-5");
  cmd->add_option("--images", o->images, "calibrate on these images only");
  cmd->add_option("--control", o->control,
                  "these ground points are control, every other one check");
  cmd->add_option(
         "--boresight-deg", o->boresight_deg,
         "nominal boresight omega,phi,kappa for the AT's initial poses (default 180,0,180)")
      ->delimiter(',');
  cmd->add_option("--nav-position-sigma-m", o->nav_position_sigma_m,
                  "navigation position sigmas E,N,U (m) where nav.csv has none (default "
                  "0.06,0.06,0.10)")
      ->delimiter(',');
  cmd->add_option("--nav-attitude-sigma-mgon", o->nav_attitude_sigma_mgon,
                  "navigation roll,pitch,heading sigmas (mgon) where nav.csv has none (default "
                  "8,8,10)")
      ->delimiter(',');
  cmd->add_flag("--no-row-sigmas", o->no_row_sigmas,
                "ignore nav.csv's per-row sigmas, use the --nav-* sigmas for every image");
  cmd->add_option("--correlation-s", o->correlation_s,
                  "T (s) of the navigation errors' correlation exp(-dt/T): the weights of "
                  "one-step-corr and two-step-corr (default 600), the covariance of the "
                  "two-step (default 0, white); refused with one-step")
      ->capture_default_str();
  cmd->add_option("--attitude-correlation-s", o->attitude_correlation_s,
                  "the attitude errors' own T (s; IMU attitude drifts slower than GNSS positions, "
                  "e.g. --correlation-s 100 "
                  "--attitude-correlation-s 300); default: --correlation-s");
  cmd->add_option("--noise-model", o->noise_model,
                  "given (nav.csv's sigmas, the --nav-* options, --correlation-s) or estimate: "
                  "fit each group's sigmas and correlation time from the AT-minus-navigation "
                  "discrepancies (REML) and run the method with them (default: project.json's "
                  "navigation.noise_model, else given)");
  cmd->add_option("--max-gap-s", o->max_gap_s,
                  "images further apart (s) are separate recordings, uncorrelated (default: none)");
  cmd->add_flag("--sync-offset", o->sync_offset,
                "one-step: estimate the exposure/navigation time offset (needs the velocity and "
                "angular-rate columns of nav.csv)");
  cmd->add_option("--strip-drift", o->strip_drift,
                  "one-step: GNSS errors per strip: none, shift (3 per strip) or drift (shift + "
                  "drift, 6 per strip)")
      ->capture_default_str();
  cmd->add_option("--start", o->start,
                  "where one-step, one-step-corr and two-step-corr start: two-step (the two-step "
                  "estimate of the same selection), nominal (--boresight-deg, the lever arm 0 or "
                  "--lever-prior-m) or a calibration.json")
      ->capture_default_str();
  cmd->add_option("--lever-prior-m", o->lever_prior_m,
                  "one-step: a measured lever arm X,Y,Z (m, body frame) as a pseudo-observation")
      ->delimiter(',');
  cmd->add_option("--lever-prior-sigma-m", o->lever_prior_sigma_m, "its sigma (m, per axis)")
      ->capture_default_str();
  cmd->add_option("--self-calibrate", o->self_calibrate,
                  "one-step: estimate these interior parameters too, e.g. focal,x0,y0 (of "
                  "focal,x0,y0,k1,k2,k3,p1,p2); reported in calibration.json's parameters with "
                  "the focal / lever-z correlation");
  cmd->add_flag("--no-eo-sigmas", o->no_eo_sigmas,
                "one-step methods and two-step-corr: no per-image EO covariances of the final "
                "adjustment (eo.csv without sigmas); the "
                "calibration's covariance then comes from a few solves with the factor instead "
                "of the selected inversion of the whole system (faster on large blocks)");
  cmd->add_option("--max-height-offset-m", o->max_height_offset_m,
                  "plausibility: stop before the adjustment when the median of (surveyed - "
                  "intersected) height of the control points, intersected with the navigation "
                  "and the nominal mount, exceeds this (a vertical datum mismatch)")
      ->capture_default_str();
  cmd->add_option("--max-lever-arm-m", o->max_lever_arm_m,
                  "plausibility: stop when the estimated lever arm is longer than this")
      ->capture_default_str();
  cmd->add_flag("--no-screening", o->no_screening,
                "keep image points the robust first pass finds to be gross errors (they are "
                "named and left out by default; docs/calibration.md)");
  cmd->add_flag("--no-plausibility", o->no_plausibility,
                "skip both plausibility checks (a warning is printed)");
  cmd->add_flag("--force", o->force, "replace a non-empty --out folder");
  cmd->add_flag("--quiet,-q", o->quiet, "no per-iteration progress");
  cmd->callback([o]() { throw CLI::RuntimeError(run_calibrate(*o)); });
}

}  // namespace georef::tools
