#include "georef/calibrate_command.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/evaluate.hpp"
#include "georef/host/calibration/report.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/atomic_write.hpp"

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
  bool force = false;
  bool quiet = false;
};

int run_calibrate(const CalibrateOptions& o) {
  const char* me = "georef calibrate";
  std::vector<int> strips;
  std::vector<std::string> images, control;
  core::CameraMount nominal;
  hc::TwoStepOptions ts;
  try {
    if (o.method != "two-step") {
      throw hp::ProjectError("--method: '" + o.method + "', expected two-step");
    }
    if (o.weights == "full") {
      ts.weights = hc::TwoStepWeights::full;
    } else if (o.weights != "diagonal") {
      throw hp::ProjectError("--weights: '" + o.weights + "', expected diagonal or full");
    }
    if (!o.strips.empty()) strips = hp::parse_strip_list(o.strips, "--strips");
    if (!o.images.empty()) images = hp::parse_id_list(o.images, "--images");
    if (!o.control.empty()) control = hp::parse_id_list(o.control, "--control");
    if (!o.boresight_deg.empty()) {
      if (o.boresight_deg.size() != 3) {
        throw hp::ProjectError("--boresight-deg: expected OMEGA,PHI,KAPPA in degrees");
      }
      nominal.boresight = {core::deg_to_rad(o.boresight_deg[0]),
                           core::deg_to_rad(o.boresight_deg[1]),
                           core::deg_to_rad(o.boresight_deg[2])};
    }
  } catch (const hp::ProjectError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 2;
  }
  bool selection_error = false;
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const hc::SelectedProject sp =
        hc::read_selected_project(o.dir, strips, images, control, &selection_error);
    if (!o.quiet) {
      for (const std::string& w : sp.selected.warnings) std::printf("warning: %s\n", w.c_str());
    }
    hc::AtOptions at_options;
    at_options.nominal_mount = nominal;
    host::bundle::Options solver;
    if (!o.quiet) {
      solver.on_iteration = [](const host::bundle::IterationInfo& it) {
        std::printf(
            "  AT iteration %2d: cost %.6g (%+.2e), max update %.3g m, %.3g mgon, lambda %g%s\n",
            it.iteration, it.cost, it.cost_change_rel, it.max_position_update_m,
            core::rad_to_mgon(it.max_angle_update_rad), it.lambda,
            it.accepted ? "" : " (rejected)");
      };
    }
    const hc::AtResult at = hc::run_at(sp.selected, at_options, solver);
    const auto t1 = std::chrono::steady_clock::now();
    const hc::TwoStepResult t = hc::two_step(sp.selected, at, ts);
    hp::Calibration cal = hc::to_calibration(sp.selected, at, t, nominal.boresight);
    cal.project = o.dir;
    const auto t2 = std::chrono::steady_clock::now();
    // The seed's test: the calibration applied to the navigation of the whole block.
    const hc::Evaluation ev = hc::evaluate(sp.full, cal, cal.method);
    const auto t3 = std::chrono::steady_clock::now();

    hc::ReportInput report;
    report.title = "georef calibrate: " + cal.method + " of " + o.dir;
    report.project = &sp.full;
    report.calibration = cal;
    report.summary = ev.summary;
    report.checkpoints = ev.checkpoints;
    report.two_step = &t;
    report.notes.push_back("AT: " + at.solution.message + "; sigma0 " +
                           hc::format_fixed(at.solution.sigma0_um, 2) + " um, " +
                           std::to_string(at.summary.images) + " images, " +
                           std::to_string(at.summary.control_points) + " control points.");
    report.notes.push_back(std::string("Two-step weights: ") + hc::to_string(t.weights) +
                           "; variance factors (lever x y z, rotation x y z): " +
                           hc::format_fixed(t.variance_factor[0], 2) + " " +
                           hc::format_fixed(t.variance_factor[1], 2) + " " +
                           hc::format_fixed(t.variance_factor[2], 2) + " " +
                           hc::format_fixed(t.variance_factor[3], 2) + " " +
                           hc::format_fixed(t.variance_factor[4], 2) + " " +
                           hc::format_fixed(t.variance_factor[5], 2) + ".");
    report.notes.push_back("Check points: the calibration applied to the navigation of all " +
                           std::to_string(sp.full.images.size()) +
                           " images, forward intersection.");
    for (const std::string& w : ev.warnings) report.notes.push_back("warning: " + w);

    const std::string out =
        o.out.empty() ? (std::filesystem::path(o.dir) / "calibration").string() : o.out;
    hp::write_folder_atomically(out, o.force, [&](const std::filesystem::path& tmp) {
      hp::write_calibration_json(tmp / "calibration.json", cal);
      hp::write_eo_csv(tmp / "eo.csv", at.eo);
      hp::write_checkpoints_csv(tmp / "checkpoints.csv", ev.checkpoints);
      hp::write_summary_json(tmp / "summary.json", ev.summary);
      hp::write_file_atomically(tmp / "report.html", hc::format_report_html(report));
    });
    for (const std::string& w : at.at.warnings) std::printf("warning: %s\n", w.c_str());
    for (const std::string& w : ev.warnings) std::printf("warning: %s\n", w.c_str());
    const auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::printf("AT: %s; sigma0 %.3f um; %zu images, %zu control points (%.3f s)\n",
                at.solution.message.c_str(), at.solution.sigma0_um, at.summary.images,
                at.summary.control_points, sec(t0, t1));
    std::printf("two-step (%s weights): %d iterations%s (%.3f s)\n", hc::to_string(t.weights),
                t.iterations, t.converged ? "" : " (not converged)", sec(t1, t2));
    std::printf("%s", hc::format_calibration_text(cal).c_str());
    std::printf("evaluation on %zu images, %zu check points: sigma0 %.3f um (%.3f s)\n",
                sp.full.images.size(), ev.checkpoints.size(), ev.sigma0_um, sec(t2, t3));
    std::printf("%s", hc::format_summary_table(ev.summary).c_str());
    std::printf("-> %s\n", out.c_str());
    return 0;
  } catch (const hp::ProjectError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return selection_error ? 2 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 1;
  }
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "System calibration (boresight and lever arm) of a project folder (docs/calibration.md): "
      "AT, two-step estimate, evaluation on the whole block; writes calibration.json, eo.csv, "
      "checkpoints.csv, summary.json and report.html into --out. Exit 0 ok, 1 failure, 2 usage.");
  cmd->add_option("DIR", o->dir, "the project folder")->required();
  cmd->add_option("--method", o->method, "two-step")->capture_default_str();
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
  cmd->add_flag("--force", o->force, "replace a non-empty --out folder");
  cmd->add_flag("--quiet,-q", o->quiet, "no per-iteration progress");
  cmd->callback([o]() { throw CLI::RuntimeError(run_calibrate(*o)); });
}

}  // namespace georef::tools
