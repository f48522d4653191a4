#include "georef/experiment_command.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/experiment.hpp"
#include "georef/host/project/atomic_write.hpp"

namespace georef::tools {
namespace {

namespace hc = host::calibration;
namespace hp = host::project;

struct ExperimentCommandOptions {
  std::string dir;
  std::string plan;
  std::string out;
  bool force = false;
  bool quiet = false;
};

int run_experiment_command(const ExperimentCommandOptions& o) {
  const char* me = "georef experiment";
  // project.json's navigation (the flight's error model) is the plan's default, as it is the
  // options' default in calibrate; the plan's keys win.
  std::optional<hp::NavigationSettings> navigation;
  try {
    navigation = hp::read_project_navigation(std::filesystem::path(o.dir) / "project.json");
  } catch (const hp::ProjectError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 1;
  }
  hc::Plan plan;
  try {
    if (o.plan.empty()) throw hc::PlanError("--plan FILE is required");
    plan = hc::read_plan(o.plan, navigation ? &*navigation : nullptr);
  } catch (const hc::PlanError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 2;
  }
  if (navigation && navigation->noise_model && *navigation->noise_model == "estimate") {
    std::fprintf(stderr,
                 "%s: warning: project.json's navigation noise_model \"estimate\" is not used: "
                 "an experiment runs the plan's (or project.json's given) model\n",
                 me);
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const hp::Project full = hp::read_project(o.dir);
    hc::ExperimentOptions options;
    if (!o.quiet) {
      options.progress = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      };
    }
    hc::ExperimentResult result;
    try {
      result = hc::run_experiment(plan, full, options);
    } catch (const hc::PlanError& e) {  // a selection the project refuses: usage
      std::fprintf(stderr, "%s: %s\n", me, e.what());
      return 2;
    }
    const std::string out =
        o.out.empty() ? (std::filesystem::path(o.dir) / "experiment").string() : o.out;
    hc::write_experiment(out, o.force, result, plan);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s", hc::format_experiment_markdown(result).c_str());
    std::printf("-> %s (%.2f s)\n", out.c_str(), seconds);
    if (const std::size_t failed = result.failures(); failed > 0) {
      std::size_t rows = 0;
      for (const hc::ExperimentRun& r : result.runs) rows += r.rows.size();
      std::fprintf(stderr, "%s: %zu of %zu method runs failed (see %s/table.md)\n", me, failed,
                   rows, out.c_str());
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 1;
  }
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto o = std::make_shared<ExperimentCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "experiment",
      "The seed's experiment (docs/experiment.md): every method of the plan on every "
      "calibration block of the plan (subsets of strips and control points), each calibration "
      "evaluated on the whole block's check points; writes table.md, table.csv, report.html and "
      "runs/*/METHOD/calibration.json into --out. Exit 0 ok, 1 failure (a method failed: the "
      "table is still written; bad input; write error), 2 usage (bad plan or selection).");
  cmd->add_option("DIR", o->dir, "the project folder")->required();
  cmd->add_option("--plan,-p", o->plan, "the plan (TOML, e.g. data/plans/pavia-seed.toml)");
  cmd->add_option("--out,-o", o->out,
                  "output folder (default DIR/experiment; must not exist or be empty)");
  cmd->add_flag("--force", o->force, "replace a non-empty --out folder");
  cmd->add_flag("--quiet,-q", o->quiet, "no progress lines per run and method");
  cmd->callback([o]() { throw CLI::RuntimeError(run_experiment_command(*o)); });
}

}  // namespace georef::tools
