#include "georef/evaluate_command.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "georef/command_tail.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/evaluate.hpp"
#include "georef/host/calibration/report.hpp"
#include "georef/host/project/atomic_write.hpp"

namespace georef::tools {
namespace {

namespace hc = host::calibration;
namespace hp = host::project;

struct EvaluateOptions {
  std::string dir;
  std::string calibration;
  std::string out;
  std::string control;
  bool force = false;
};

int run_evaluate(const EvaluateOptions& o) {
  const char* me = "georef evaluate";
  std::vector<std::string> control;
  if (const auto rc = check_or_exit(me, 2, [&] {
        if (o.calibration.empty()) throw hp::ProjectError("--calibration FILE is required");
        if (!o.control.empty()) control = hp::parse_id_list(o.control, "--control");
      }))
    return *rc;
  bool selection_error = false;
  return run_or_exit(me, selection_error, [&] {
    const auto t0 = CommandClock::now();
    const hp::Calibration cal = hp::read_calibration_json(o.calibration);
    const hc::SelectedProject sp =
        hc::read_selected_project(o.dir, {}, {}, control, &selection_error);
    const std::string method = cal.method.empty() ? "evaluate" : cal.method;
    const hc::Evaluation ev = hc::evaluate(sp.full, cal, method);
    const auto t1 = CommandClock::now();

    hc::ReportInput report;
    report.title = "georef evaluate: " + o.calibration + " on " + o.dir;
    report.project = &sp.full;
    report.calibration = cal;
    report.summary = ev.summary;
    report.checkpoints = ev.checkpoints;
    report.notes.push_back("The calibration applied to the navigation of all " +
                           std::to_string(sp.full.images.size()) +
                           " images; check points by forward intersection; sigma0 " +
                           hc::format_fixed(ev.sigma0_um, 2) + " um.");
    for (const std::string& w : ev.warnings) report.notes.push_back("warning: " + w);
    const std::string out =
        o.out.empty() ? (std::filesystem::path(o.dir) / "evaluation").string() : o.out;
    hp::write_folder_atomically(out, o.force, [&](const std::filesystem::path& tmp) {
      hp::write_eo_csv(tmp / "eo.csv", ev.eo, hp::frame_note(sp.full));
      hp::write_checkpoints_csv(tmp / "checkpoints.csv", ev.checkpoints, hp::frame_note(sp.full));
      hp::write_summary_json(tmp / "summary.json", ev.summary);
      hp::write_file_atomically(tmp / "report.html", hc::format_report_html(report));
    });
    for (const std::string& w : ev.warnings) std::printf("warning: %s\n", w.c_str());
    print_evaluation_tail(cal, ev, sp.full.images.size(), seconds(t0, t1), out);
    return 0;
  });
}

}  // namespace

void add_evaluate_command(CLI::App& app) {
  auto o = std::make_shared<EvaluateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "evaluate",
      "Apply a calibration to the navigation of the whole block and forward-intersect the check "
      "points (docs/calibration.md): writes eo.csv, checkpoints.csv, summary.json and "
      "report.html into --out. Exit 0 ok, 1 failure, 2 usage.");
  cmd->add_option("DIR", o->dir, "the project folder")->required();
  cmd->add_option("--calibration,-c", o->calibration, "calibration.json (required)");
  cmd->add_option("--out,-o", o->out,
                  "output folder (default DIR/evaluation; must not exist or be empty)");
  cmd->add_option("--control", o->control,
                  "these ground points are control (not evaluated), every other one check");
  cmd->add_flag("--force", o->force, "replace a non-empty --out folder");
  cmd->callback([o]() { throw CLI::RuntimeError(run_evaluate(*o)); });
}

}  // namespace georef::tools
