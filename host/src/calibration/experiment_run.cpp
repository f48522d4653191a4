// The experiment's runs (experiment.hpp): the selections of the plan's runs against the project,
// then every method of every run and its evaluation on the whole block.
#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <set>

#include "experiment_internal.hpp"
#include "georef/host/calibration/evaluate.hpp"

namespace georef::host::calibration {

namespace hp = host::project;
using experiment_detail::fixed;
using experiment_detail::kind_stats;

namespace {

// --- selections ---------------------------------------------------------------------------------

// A ProjectError of a selection, "--strips: strip 3 is not in nav.csv", as the plan says it.
std::string selection_message(const std::string& message) {
  for (const char* prefix : {"--strips: ", "--control: ", "--images: "}) {
    if (message.rfind(prefix, 0) == 0) return message.substr(std::string(prefix).size());
  }
  return message;
}

using Clock = std::chrono::steady_clock;

// The AT's own check points restricted to the whole block's check points (the table compares
// the same points on every row), with their summary.
void at_rows(const hp::Project& full, const MethodRun& m, ExperimentRow& row) {
  std::set<std::string> check;
  for (const hp::GroundPoint& g : full.ground_points) {
    if (g.role == hp::Role::check) check.insert(g.id);
  }
  for (const hp::CheckpointRow& c : m.checkpoints) {
    if (check.count(c.point) != 0) row.checkpoints.push_back(c);
  }
  row.summary = m.summary ? *m.summary : hp::Summary{};
  row.summary.method = "at";
  row.summary.checkpoints = hp::checkpoint_statistics(row.checkpoints);
  row.sigma0_um = m.sigma0_um;
}

// The options of the run's methods; the start as the plan says (start_error: why an earlier
// run's two-step calibration cannot be the start, for the methods that need it).
MethodOptions method_options(const Plan& plan, const PlanRun& p, const ExperimentOptions& options,
                             const ExperimentResult& result, std::size_t k,
                             std::string& start_error) {
  MethodOptions mo;
  mo.nominal_mount = plan.nominal_mount;
  mo.navigation = p.navigation;
  mo.correlation_time_s = p.correlation_time_s;
  mo.attitude_correlation_time_s = p.attitude_correlation_time_s;
  mo.solver = options.solver;
  if (p.start == "nominal") {
    mo.start = plan.nominal_mount;
  } else if (p.start != "two-step") {
    // An earlier run's two-step calibration (two-step first, else two-step-full).
    for (std::size_t j = 0; j < k; ++j) {
      if (result.runs[j].name != p.start) continue;
      for (const char* m : {"two-step", "two-step-full"}) {
        for (const ExperimentRow& row : result.runs[j].rows) {
          if (!mo.start && row.method == m && row.ok && row.calibration) {
            mo.start = row.calibration->mount();
          }
        }
      }
    }
    if (!mo.start) {
      start_error =
          p.start_where + ": start: run '" + p.start + "' has no two-step calibration (it failed)";
    }
  }
  return mo;
}

// One method of a run and its evaluation on the whole block; a failure is the row's error.
ExperimentRow run_row(const std::string& method, const ExperimentRun& run, const hp::Project& full,
                      const MethodOptions& mo, MethodCache& cache, const std::string& start_error) {
  ExperimentRow row;
  row.method = method;
  const Clock::time_point t0 = Clock::now();
  try {
    const bool from_start =
        method == "one-step" || method == "one-step-corr" || method == "two-step-corr";
    if (from_start && !start_error.empty()) throw CalibrationError(start_error);
    const MethodRun m = run_method(method, run.selected, mo, &cache);
    row.images = m.images;
    row.control_points = m.control_points;
    row.method_sigma0_um = m.sigma0_um;
    row.note = m.note;
    row.warnings = m.warnings;
    if (m.calibration) {
      row.calibration = *m.calibration;
      row.calibration->project = full.folder.string();
      const Evaluation ev = evaluate(full, *row.calibration, method);
      row.summary = ev.summary;
      row.checkpoints = ev.checkpoints;
      row.sigma0_um = ev.sigma0_um;
      for (const std::string& w : ev.warnings) row.warnings.push_back(w);
    } else {
      at_rows(full, m, row);
    }
    row.ok = true;
  } catch (const std::exception& e) {
    row.ok = false;
    row.error = e.what();
  }
  row.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return row;
}

// The progress line of a row: sigma0, the RMS per kind of check point, the time; or the error.
std::string row_line(const ExperimentRow& row, const ExperimentResult& result) {
  if (!row.ok) return "  " + row.method + ": failed: " + row.error;
  std::string line = "  " + row.method + ": sigma0 " + fixed(row.sigma0_um, 2) + " um";
  for (const auto& [kind, n] : result.check_kinds) {
    if (const hp::AxisStatistics* a = kind_stats(row.summary, kind)) {
      line += ", " + kind + " " + fixed(a->rms_m[0] * 100, 1) + " " + fixed(a->rms_m[1] * 100, 1) +
              " " + fixed(a->rms_m[2] * 100, 1);
    }
  }
  line += " cm (" + fixed(row.seconds, 2) + " s)";
  return line;
}

}  // namespace

std::vector<std::string> spread_control_points(const hp::Project& selected, std::size_t count) {
  std::vector<std::size_t> candidates;  // ground point indices, ground_points.csv order
  for (std::size_t g = 0; g < selected.ground_points.size(); ++g) {
    const hp::GroundPoint& gp = selected.ground_points[g];
    if (gp.role != hp::Role::control) continue;
    const auto it = selected.point_index.find(gp.id);
    if (it == selected.point_index.end()) continue;
    if (selected.points[it->second].observations >= 2) candidates.push_back(g);
  }
  if (candidates.size() < count) {
    throw CalibrationError("control = " + std::to_string(count) + ", but only " +
                           std::to_string(candidates.size()) +
                           " control points of ground_points.csv are seen in 2 or more images "
                           "of the selected strips");
  }
  const auto xy = [&](std::size_t g) {
    return Eigen::Vector2d(selected.ground_points[g].p_L.x(), selected.ground_points[g].p_L.y());
  };
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (const std::size_t g : candidates) {
    lo = lo.cwiseMin(xy(g));
    hi = hi.cwiseMax(xy(g));
  }
  const std::vector<Eigen::Vector2d> targets{lo, hi, Eigen::Vector2d(hi.x(), lo.y()),
                                             Eigen::Vector2d(lo.x(), hi.y()), 0.5 * (lo + hi)};
  // Their order for a count below 5: the first `count` of (SW, NE, SE, NW) -- except that a
  // single point goes to the centre.
  std::vector<Eigen::Vector2d> wanted;
  if (count == 1) {
    wanted.push_back(targets[4]);
  } else {
    for (std::size_t k = 0; k < std::min<std::size_t>(count, 5); ++k) wanted.push_back(targets[k]);
  }
  std::vector<bool> taken(candidates.size(), false);
  std::vector<std::size_t> picked;
  for (const Eigen::Vector2d& t : wanted) {
    std::size_t best = candidates.size();
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (taken[c]) continue;
      const double d = (xy(candidates[c]) - t).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
    taken[best] = true;
    picked.push_back(best);
  }
  while (picked.size() < count) {  // farthest point from those taken
    std::size_t best = candidates.size();
    double best_d = -1.0;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (taken[c]) continue;
      double d = std::numeric_limits<double>::infinity();
      for (const std::size_t p : picked) {
        d = std::min(d, (xy(candidates[c]) - xy(candidates[p])).squaredNorm());
      }
      if (d > best_d) {
        best_d = d;
        best = c;
      }
    }
    taken[best] = true;
    picked.push_back(best);
  }
  std::vector<std::string> ids;
  for (const std::size_t p : picked) ids.push_back(selected.ground_points[candidates[p]].id);
  return ids;
}

std::size_t ExperimentResult::failures() const {
  std::size_t n = 0;
  for (const ExperimentRun& run : runs) {
    for (const ExperimentRow& row : run.rows) n += row.ok ? 0 : 1;
  }
  return n;
}

std::vector<ExperimentRun> prepare_experiment(const Plan& plan, const hp::Project& full) {
  std::vector<ExperimentRun> runs;
  for (const PlanRun& p : plan.runs) {
    ExperimentRun run;
    run.name = p.name;
    const std::string context = ": run '" + p.name + "': ";
    try {
      run.selected = p.strips.empty() ? full : hp::select_strips(full, p.strips);
    } catch (const hp::ProjectError& e) {
      throw PlanError(p.strips_where + context + "strips: " + selection_message(e.what()));
    }
    try {
      switch (p.control) {
        case ControlChoice::file:
          for (const hp::GroundPoint& g : run.selected.ground_points) {
            if (g.role != hp::Role::control) continue;
            const auto it = run.selected.point_index.find(g.id);
            if (it != run.selected.point_index.end() &&
                run.selected.points[it->second].observations > 0) {
              run.control.push_back(g.id);
            }
          }
          break;
        case ControlChoice::list:
          run.control = p.control_ids;
          break;
        case ControlChoice::count:
          run.control = spread_control_points(run.selected, p.control_count);
          break;
      }
      if (p.control != ControlChoice::file) {
        run.selected = hp::select_control(run.selected, run.control);
      }
    } catch (const hp::ProjectError& e) {
      throw PlanError(p.control_where + context + "control: " + selection_message(e.what()));
    } catch (const CalibrationError& e) {
      throw PlanError(p.control_where + context + e.what());
    }
    for (const std::string& id : run.control) {
      const auto it = full.point_index.find(id);
      if (it == full.point_index.end()) continue;
      const hp::Point& pt = full.points[it->second];
      if (!pt.is_tie() && full.ground_points[pt.ground].role == hp::Role::check) {
        run.warnings.push_back("control point '" + id +
                               "' is a check point of the whole block: the evaluation includes "
                               "a point this calibration used");
      }
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

ExperimentResult run_experiment(const Plan& plan, const hp::Project& full,
                                const ExperimentOptions& options) {
  ExperimentResult result;
  result.title = plan.title;
  result.project = full.folder.string();
  result.frame_note = hp::frame_note(full);
  result.plan = plan.file;
  result.images = full.images.size();
  std::map<std::string, std::size_t> kinds;
  for (const hp::GroundPoint& g : full.ground_points) {
    if (g.role == hp::Role::check) ++kinds[g.kind];
  }
  result.check_kinds.assign(kinds.begin(), kinds.end());
  result.runs = prepare_experiment(plan, full);
  const auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };

  for (std::size_t k = 0; k < plan.runs.size(); ++k) {
    const PlanRun& p = plan.runs[k];
    ExperimentRun& run = result.runs[k];
    say("run " + std::to_string(k + 1) + "/" + std::to_string(plan.runs.size()) + " '" + p.name +
        "': " + std::to_string(run.selected.images.size()) + " images, " +
        std::to_string(run.control.size()) + " control points");
    for (const std::string& w : run.warnings) say("  warning: " + w);

    std::string start_error;
    const MethodOptions mo = method_options(plan, p, options, result, k, start_error);
    MethodCache cache;
    for (const std::string& method : p.methods) {
      ExperimentRow row = run_row(method, run, full, mo, cache, start_error);
      say(row_line(row, result));
      run.rows.push_back(std::move(row));
    }
  }
  return result;
}

}  // namespace georef::host::calibration
