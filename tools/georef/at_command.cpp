#include "georef/at_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "georef/command_tail.hpp"
#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/data_snooping.hpp"
#include "georef/host/calibration/gross_errors.hpp"
#include "georef/host/calibration/methods.hpp"
#include "georef/host/calibration/report.hpp"
#include "georef/host/project/atomic_write.hpp"

namespace georef::tools {
namespace {

namespace hc = host::calibration;
namespace hp = host::project;

struct AtCommandOptions {
  std::string dir;
  std::string out;
  std::string strips;
  std::string images;
  std::string control;
  std::vector<double> boresight_deg;
  bool force = false;
  bool quiet = false;
  bool snoop = false;
  bool no_screening = false;
  double snoop_critical = hc::kDefaultCriticalW;  // given: implies snoop
  double snoop_alpha = 0.0;  // with snoop_alpha_given: implies snoop, sets the critical value
  bool snoop_alpha_given = false;
  bool snoop_critical_given = false;
  bool snoop_per_component = false;                                          // given: implies snoop
  double snoop_inseparable = hc::SnoopingOptions{}.inseparable_correlation;  // given: implies snoop
  int snoop_local_maxima_after = hc::SnoopingOptions{}.local_maxima_after;   // given: implies snoop
};

int run_at_command(const AtCommandOptions& o) {
  const char* me = "georef at";
  std::vector<int> strips;
  std::vector<std::string> images, control;
  core::CameraMount nominal;
  if (const auto rc = check_or_exit(me, 2, [&] {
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
        if (!std::isfinite(o.snoop_critical) || o.snoop_critical <= 0.0) {
          char value[32];
          std::snprintf(value, sizeof value, "%g", o.snoop_critical);
          throw hp::ProjectError(std::string("--snoop-critical: '") + value +
                                 "', expected a critical |w| > 0 (e.g. 3.29)");
        }
        if (!(o.snoop_inseparable > 0.0)) {
          char value[32];
          std::snprintf(value, sizeof value, "%g", o.snoop_inseparable);
          throw hp::ProjectError(
              std::string("--snoop-inseparable: '") + value +
              "', expected a correlation in (0, 1] (e.g. 0.99), or > 1 for never");
        }
        if (o.snoop_local_maxima_after < 0) {
          throw hp::ProjectError("--snoop-local-maxima-after: '" +
                                 std::to_string(o.snoop_local_maxima_after) +
                                 "', expected a number of rounds >= 0");
        }
        if (o.snoop_alpha_given && o.snoop_critical_given) {
          throw hp::ProjectError("--snoop-alpha and --snoop-critical: give one of them");
        }
        if (o.snoop_alpha_given && !(o.snoop_alpha > 0.0 && o.snoop_alpha < 1.0)) {
          char value[32];
          std::snprintf(value, sizeof value, "%g", o.snoop_alpha);
          throw hp::ProjectError(std::string("--snoop-alpha: '") + value +
                                 "', expected a probability in (0, 1) (e.g. 0.001)");
        }
      }))
    return *rc;
  bool selection_error = false;
  return run_or_exit(me, selection_error, [&] {
    const auto t0 = CommandClock::now();
    const hc::SelectedProject sp =
        hc::read_selected_project(o.dir, strips, images, control, &selection_error);
    const hp::Project& p = sp.selected;
    if (!o.quiet) {
      for (const std::string& w : p.warnings) std::printf("warning: %s\n", w.c_str());
    }
    hc::AtOptions at_options;
    at_options.nominal_mount = nominal;
    // No point covariances: eo.csv has the EO's sigmas; only data snooping uses the points' (and
    // asks for them itself).
    host::bundle::Options solver = hc::without_point_covariance();
    // With --snoop one line per AT run (below) instead of one per Gauss-Newton step.
    if (!o.quiet && !o.snoop) solver.on_iteration = iteration_progress(me, t0);
    hc::SnoopingOptions snooping;
    snooping.critical_w =
        o.snoop_alpha_given ? hc::critical_w_of_alpha(o.snoop_alpha) : o.snoop_critical;
    snooping.joint = !o.snoop_per_component;
    snooping.inseparable_correlation = o.snoop_inseparable;
    snooping.local_maxima_after = o.snoop_local_maxima_after;
    const auto progress = [&](const hc::SnoopingIteration& it) {
      if (o.quiet) return;
      std::fprintf(
          stderr,
          "%s: snooping %2d: sigma0 %.3f um, %zu tested, %zu untestable, %zu w > %.2f, max w "
          "%.2f (%s), %zu rejected, %.3f s (elapsed %.1f s)\n",
          me, it.iteration, it.sigma0_um, it.tested, it.untestable, it.above_critical,
          snooping.critical_w, it.max_abs_w, it.worst.c_str(), it.rejected, it.seconds,
          seconds(t0, CommandClock::now()));
      std::fflush(stderr);  // a large block's rounds take seconds: show them as they come
    };
    // Gross errors out first (docs/calibration.md, "Gross errors"): named on stderr, left out.
    hc::GrossErrorOptions gross;
    gross.enabled = !o.no_screening;
    hc::GrossErrorResult screened = hc::remove_gross_errors(p, at_options, solver, gross);
    for (const hp::LeftOutImagePoint& w : p.left_out) {
      print_warning(me, w.message);
    }
    for (const hc::GrossError& e : screened.removed) {
      print_warning(me, hc::describe(e));
    }
    std::optional<hc::SnoopingResult> snooped;
    std::optional<hc::AtResult> plain;
    if (o.snoop) {
      snooped.emplace(hc::snoop(screened.project, at_options, solver, snooping, progress));
    } else if (screened.clean_at) {
      plain.emplace(std::move(*screened.clean_at));
    } else {
      plain.emplace(hc::run_at(screened.project, at_options, solver));
    }
    const hc::AtResult& r = snooped ? snooped->at : *plain;
    // An AT that did not converge has no EO to hand on: say why, write nothing.
    if (r.solution.termination != host::bundle::Termination::kConverged) {
      throw std::runtime_error(std::string("the AT did not converge (") +
                               host::bundle::to_string(r.solution.termination) + "; " +
                               std::to_string(r.solution.iterations) + " iterations, sigma0 " +
                               hc::format_fixed(r.solution.sigma0_um, 1) +
                               " um): " + r.solution.message + "; nothing written (gross errors?)");
    }
    const auto t1 = CommandClock::now();
    const std::string out = o.out.empty() ? (std::filesystem::path(o.dir) / "at").string() : o.out;
    hp::write_folder_atomically(out, o.force, [&](const std::filesystem::path& tmp) {
      hp::write_eo_csv(tmp / "eo.csv", r.eo, hp::frame_note(p));
      hp::write_checkpoints_csv(tmp / "checkpoints.csv", r.checkpoints, hp::frame_note(p));
      hp::write_summary_json(tmp / "summary.json", r.summary);
      hc::write_gross_errors_csv(tmp / "gross_errors.csv", p.left_out, screened.removed);
      if (snooped) {
        hc::write_rejected_csv(tmp / "rejected.csv", snooped->rejections);
        hc::write_untestable_csv(tmp / "untestable.csv", snooped->untestable);
      }
    });
    for (const std::string& w : r.at.warnings) std::printf("warning: %s\n", w.c_str());
    if (snooped) {
      const auto inseparable =
          std::count_if(snooped->rejections.begin(), snooped->rejections.end(),
                        [](const hc::Rejection& x) { return !x.inseparable_from.empty(); });
      std::printf(
          "data snooping: %d rounds, rejected %zu image points (%ld as inseparable from another) "
          "and %zu control points (now check points), %zu directions untestable (r < %.2f), "
          "final max w %.2f%s\n",
          snooped->iterations, snooped->rejected_image_points, static_cast<long>(inseparable),
          snooped->rejected_control_points, snooped->untestable.size(), snooping.min_redundancy,
          snooped->max_abs_w, snooped->converged ? "" : " (stopped: iteration limit)");
    }
    if (!p.left_out.empty() || !screened.removed.empty()) {
      std::printf(
          "gross errors: %zu image points outside the format and %zu found by the robust "
          "first pass (%d reweighting rounds, robust scale %.2f um) left out\n",
          p.left_out.size(), screened.removed.size(), screened.rounds, screened.scale_um);
    }
    std::printf("AT: %s\n", r.solution.message.c_str());
    std::printf(
        "  %zu images, %zu image points, %zu control points, %zu check points; sigma0 %.3f um "
        "(redundancy %ld); %.3f s\n",
        r.summary.images, r.summary.image_points, r.summary.control_points, r.checkpoints.size(),
        r.solution.sigma0_um, r.solution.redundancy, seconds(t0, t1));
    if (!r.checkpoints.empty()) std::printf("%s", hc::format_summary_table(r.summary).c_str());
    print_written(out);
    return 0;
  });
}

}  // namespace

void add_at_command(CLI::App& app) {
  auto o = std::make_shared<AtCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "at",
      "Ground-controlled aerial triangulation of a project folder (docs/calibration.md): writes "
      "eo.csv, checkpoints.csv and summary.json into --out (with --snoop also rejected.csv and "
      "untestable.csv, docs/data-snooping.md). Exit 0 ok, 1 failure (bad input, rank "
      "deficiency, no convergence, write error), 2 usage.");
  cmd->add_option("DIR", o->dir, "the project folder")->required();
  cmd->add_option("--out,-o", o->out, "output folder (default DIR/at; must not exist or be empty)");
  cmd->add_option("--strips", o->strips, "only these strips, e.g. 1,3-5");
  cmd->add_option("--images", o->images, "only these images, e.g. 12,13,14");
  cmd->add_option("--control", o->control,
                  "these ground points are control, every other one check");
  cmd->add_option("--boresight-deg", o->boresight_deg,
                  "nominal boresight omega,phi,kappa for the initial poses (default 180,0,180)")
      ->delimiter(',');
  cmd->add_flag("--snoop", o->snoop,
                "data snooping: reject image points and control points by Baarda's test (joint "
                "chi-square per point), iterated; the results are the cleaned block's");
  CLI::Option* critical = cmd->add_option(
      "--snoop-critical", o->snoop_critical,
      "critical value as a 1-D |w| (default 3.35: alpha = erfc(w / sqrt 2) = 0.0008 per "
      "observation; 3.29 is Baarda's 0.001); implies --snoop");
  CLI::Option* alpha = cmd->add_option(
      "--snoop-alpha", o->snoop_alpha,
      "the false-alarm probability per observation, instead of --snoop-critical (0.001 is "
      "3.29); implies --snoop");
  CLI::Option* per_component =
      cmd->add_flag("--snoop-per-component", o->snoop_per_component,
                    "the w-test on each coordinate instead of the joint test; implies --snoop");
  CLI::Option* inseparable = cmd->add_option(
      "--snoop-inseparable", o->snoop_inseparable,
      "reject with an image point the other rays of its point whose tests see its blunder with "
      "this correlation or more (default 0.99; > 1: never): the test cannot tell them apart; "
      "implies --snoop");
  CLI::Option* local_maxima = cmd->add_option(
      "--snoop-local-maxima-after", o->snoop_local_maxima_after,
      "after this many rounds (default 30) also reject, in one round, every observation above "
      "critical that no more significant one shares an image or point with (large blocks: "
      "otherwise one round per observation near the critical value); implies --snoop");
  cmd->add_flag("--no-screening", o->no_screening,
                "keep image points the robust first pass finds to be gross errors (they are "
                "named and left out by default; docs/calibration.md)");
  cmd->add_flag("--force", o->force, "replace a non-empty --out folder");
  cmd->add_flag("--quiet,-q", o->quiet, "no per-iteration progress");
  cmd->callback([o, critical, alpha, per_component, inseparable, local_maxima]() {
    o->snoop_critical_given = critical->count() > 0;
    o->snoop_alpha_given = alpha->count() > 0;
    if (o->snoop_critical_given || o->snoop_alpha_given || per_component->count() > 0 ||
        inseparable->count() > 0 || local_maxima->count() > 0) {
      o->snoop = true;
    }
    throw CLI::RuntimeError(run_at_command(*o));
  });
}

}  // namespace georef::tools
