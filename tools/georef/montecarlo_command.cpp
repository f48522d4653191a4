#include "georef/montecarlo_command.hpp"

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

#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/monte_carlo.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/host/project/project.hpp"
#include "georef/project_navigation.hpp"

namespace georef::tools {
namespace {

namespace hc = host::calibration;
namespace hp = host::project;

struct MonteCarloCommandOptions {
  std::string dir;
  std::string method = "two-step";
  int runs = 30;
  std::uint64_t seed = 1;
  double truth_correlation_s = -1.0;           // < 0: project.json's, else 0 (white)
  double truth_attitude_correlation_s = -1.0;  // < 0: as truth_correlation_s
  double correlation_s = 0.0;
  double attitude_correlation_s = 0.0;
  std::vector<double> nav_position_sigma_m;
  std::vector<double> nav_attitude_sigma_mgon;
  std::string strips, images, control;
  std::string noise_model;  // empty: project.json's, else given
  std::string runs_csv;
  bool quiet = false;
};

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// project.json's `navigation` is the flight's error model: the truth's by default, and the
// method's unless the options say otherwise.
MonteCarloCommandOptions with_project_navigation(const MonteCarloCommandOptions& o,
                                                 const std::optional<hp::NavigationSettings>& nav) {
  MonteCarloCommandOptions e = o;
  if (e.noise_model.empty()) e.noise_model = nav && nav->noise_model ? *nav->noise_model : "given";
  if (!nav) {
    if (e.truth_correlation_s < 0.0) e.truth_correlation_s = 0.0;
    return e;
  }
  const double T_position = nav->position_correlation_s.value_or(0.0);
  const double T_attitude = nav->attitude_correlation_s.value_or(T_position);
  if (e.truth_correlation_s < 0.0) {
    e.truth_correlation_s = T_position;
    if (e.truth_attitude_correlation_s < 0.0) e.truth_attitude_correlation_s = T_attitude;
  }
  sigmas_from_project(*nav, e.nav_position_sigma_m, e.nav_attitude_sigma_mgon);
  const bool corr = e.method == "one-step-corr" || e.method == "two-step-corr" ||
                    e.method == "two-step" || e.method == "two-step-full";
  if (corr && e.noise_model == "given" && e.correlation_s == 0.0 &&
      e.attitude_correlation_s == 0.0 && T_position > 0.0) {
    e.correlation_s = T_position;
    if (T_attitude > 0.0) e.attitude_correlation_s = T_attitude;
  }
  return e;
}

hc::MonteCarloOptions options_of(const MonteCarloCommandOptions& o) {
  hc::MonteCarloOptions m;
  m.method = o.method;
  if (o.method == "at" || std::find(hc::method_names().begin(), hc::method_names().end(),
                                    o.method) == hc::method_names().end()) {
    throw UsageError("--method: '" + o.method +
                     "', expected two-step, two-step-full, one-step, one-step-corr or "
                     "two-step-corr");
  }
  if (o.runs < 2) throw UsageError("--runs: at least 2");
  if (!(o.truth_correlation_s >= 0.0) || !std::isfinite(o.truth_correlation_s)) {
    throw UsageError("--truth-correlation-s: expected T >= 0 (seconds)");
  }
  if (o.noise_model != "given" && o.noise_model != "estimate") {
    throw UsageError("--noise-model: '" + o.noise_model + "', expected given or estimate");
  }
  m.method_options.estimate_navigation = o.noise_model == "estimate";
  if (m.method_options.estimate_navigation &&
      (o.correlation_s != 0.0 || o.attitude_correlation_s != 0.0)) {
    throw UsageError(
        "--noise-model estimate fits the correlation times: drop --correlation-s and "
        "--attitude-correlation-s (the truth's are --truth-*)");
  }
  const bool two_step = o.method == "two-step" || o.method == "two-step-full";
  if (o.correlation_s != 0.0) {
    if (o.method == "one-step") {
      throw UsageError(
          "--correlation-s: one-step models the navigation errors as white; the truth's T is "
          "--truth-correlation-s");
    }
    if (!(o.correlation_s > 0.0)) throw UsageError("--correlation-s: expected T > 0 (seconds)");
    m.method_options.correlation_time_s = o.correlation_s;
    if (two_step) m.method_options.navigation.correlation_time_s = o.correlation_s;
  }
  // The sigmas: the truth's and the model's (one-step and the -corr methods weigh by them).
  if (!o.nav_position_sigma_m.empty()) {
    if (o.nav_position_sigma_m.size() != 3) throw UsageError("--nav-position-sigma-m: E,N,U");
    for (int k = 0; k < 3; ++k) m.truth.sigma[k] = o.nav_position_sigma_m[k];
  }
  if (!o.nav_attitude_sigma_mgon.empty()) {
    if (o.nav_attitude_sigma_mgon.size() != 3) throw UsageError("--nav-attitude-sigma-mgon: R,P,H");
    for (int k = 0; k < 3; ++k)
      m.truth.sigma[3 + k] = core::mgon_to_rad(o.nav_attitude_sigma_mgon[k]);
  }
  m.method_options.navigation.sigma = m.truth.sigma;
  m.truth.correlation_time_s = o.truth_correlation_s;
  if (o.truth_attitude_correlation_s >= 0.0) {
    m.truth.attitude_correlation_time_s = o.truth_attitude_correlation_s;
  }
  if (o.attitude_correlation_s != 0.0) {
    if (o.method == "one-step") {
      throw UsageError("--attitude-correlation-s: one-step models the navigation errors as white");
    }
    if (!(o.attitude_correlation_s > 0.0)) {
      throw UsageError("--attitude-correlation-s: expected T > 0 (seconds)");
    }
    m.method_options.attitude_correlation_time_s = o.attitude_correlation_s;
    if (two_step)
      m.method_options.navigation.attitude_correlation_time_s = o.attitude_correlation_s;
  }
  m.runs = o.runs;
  m.seed = o.seed;
  if (const std::string bad = hc::check(m.truth); !bad.empty()) throw UsageError(bad);
  return m;
}

// --runs-csv: one row per run (docs/calibration.md, "georef montecarlo").
void write_runs_csv(const std::string& path, const hc::MonteCarloResult& r) {
  std::string out =
      "run,ok,error_omega_mgon,error_phi_mgon,error_kappa_mgon,error_lever_x_m,error_lever_y_m,"
      "error_lever_z_m,sigma_omega_mgon,sigma_phi_mgon,sigma_kappa_mgon,sigma_lever_x_m,"
      "sigma_lever_y_m,sigma_lever_z_m,nav_sigma_east_m,nav_sigma_north_m,nav_sigma_up_m,"
      "nav_sigma_roll_mgon,nav_sigma_pitch_mgon,nav_sigma_heading_mgon,position_T_s,"
      "position_T_low_s,position_T_high_s,attitude_T_s,attitude_T_low_s,attitude_T_high_s\n";
  char buf[64];
  const auto add = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.9g", v);
    out += buf;
  };
  for (std::size_t i = 0; i < r.run_records.size(); ++i) {
    const hc::MonteCarloRun& run = r.run_records[i];
    out += std::to_string(i + 1) + (run.ok ? ",1" : ",0");
    for (double v : run.error) add(v);
    for (double v : run.sigma) add(v);
    if (run.noise_model) {
      const hc::NoiseModelEstimate& m = *run.noise_model;
      for (double v : m.position.sigma) add(v);
      for (double v : m.attitude.sigma) add(core::rad_to_mgon(v));
      for (const hc::NoiseGroupEstimate* g : {&m.position, &m.attitude}) {
        add(g->correlation_time_s);
        add(g->correlation_time_low_s);
        add(g->correlation_time_high_s);
      }
    } else {
      out += ",,,,,,,,,,,,";
    }
    out += "\n";
  }
  hp::write_file_atomically(path, out);
}

// --noise-model estimate: the estimated model against the truth's.
void print_noise_recovery(const hc::MonteCarloNoiseRecovery& n) {
  static const char* kNames[6] = {"east", "north", "up", "roll", "pitch", "heading"};
  std::printf("navigation model estimated in %d runs:\n", n.runs);
  std::printf("%-10s %10s %10s %10s %14s\n", "component", "truth", "mean", "spread",
              "mean reported");
  for (int c = 0; c < 6; ++c) {
    const bool angle = c >= 3;
    const double f = angle ? core::rad_to_mgon(1.0) : 100.0;
    std::printf("%-10s %10.2f %10.2f %10.2f %14.2f %s\n", kNames[c], f * n.truth_sigma[c],
                f * n.mean_sigma[c], f * n.spread_sigma[c], f * n.mean_sigma_sd[c],
                angle ? "mgon" : "cm");
  }
  for (int g = 0; g < 2; ++g) {
    std::printf(
        "T %-8s truth %.0f s, median %.0f s (quartiles %.0f-%.0f s), 95 %% interval holds the "
        "truth in %.0f %% of the runs, white rejected (p < 0.01) in %.0f %%\n",
        g == 0 ? "position" : "attitude", n.truth_T_s[g], n.median_T_s[g], n.low_quartile_T_s[g],
        n.high_quartile_T_s[g], 100.0 * n.T_interval_coverage[g], 100.0 * n.white_rejected[g]);
  }
}

int run_montecarlo(const MonteCarloCommandOptions& given) {
  const char* me = "georef montecarlo";
  MonteCarloCommandOptions o;
  try {
    o = with_project_navigation(
        given, hp::read_project_navigation(std::filesystem::path(given.dir) / "project.json"));
  } catch (const hp::ProjectError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 1;
  }
  try {
    const hc::MonteCarloOptions mo = options_of(o);
    std::vector<int> strips;
    std::vector<std::string> images, control;
    bool selection_error = false;
    try {
      if (!o.strips.empty()) strips = hp::parse_strip_list(o.strips, "--strips");
      if (!o.images.empty()) images = hp::parse_id_list(o.images, "--images");
      if (!o.control.empty()) control = hp::parse_id_list(o.control, "--control");
    } catch (const hp::ProjectError& e) {
      throw UsageError(e.what());
    }
    const hc::SelectedProject sp =
        hc::read_selected_project(o.dir, strips, images, control, &selection_error);
    const auto t0 = std::chrono::steady_clock::now();
    const hc::MonteCarloResult r = hc::monte_carlo(sp.selected, mo, [&](int run, int runs) {
      if (!o.quiet && (run % 10 == 0 || run == runs)) {
        std::fprintf(stderr, "  run %d of %d (%.1f s)\n", run, runs,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
    });
    char model[96];
    std::snprintf(model, sizeof model, "T = %.0f s (position), %.0f s (attitude; 0: white)",
                  mo.truth.group_correlation_time_s(0), mo.truth.group_correlation_time_s(3));
    std::printf("%s: %s on %s, %d runs (%d failed); navigation errors of the truth: %s\n", me,
                o.method.c_str(), o.dir.c_str(), r.runs, r.failed, model);
    std::printf("%-16s %14s %12s %12s %7s %15s %6s\n", "parameter", "truth", "RMS error",
                "mean sigma", "ratio", "beyond 3 sigma", "RMS z");
    double worst = 0.0;
    std::string worst_name;
    for (const hc::MonteCarloParameter& p : r.parameters) {
      const bool angle = p.unit == "mgon";
      std::printf("%-16s %10.*f %-3s %8.*f %-3s %8.*f %-3s %7.2f %13.1f %% %6.2f\n", p.name.c_str(),
                  angle ? 6 : 4, p.truth, angle ? "deg" : "m", angle ? 3 : 4, p.rms_error,
                  p.unit.c_str(), angle ? 3 : 4, p.mean_sigma, p.unit.c_str(), p.ratio,
                  100.0 * p.beyond_3_sigma, p.rms_z);
      const double off = std::max(p.ratio, p.ratio > 0.0 ? 1.0 / p.ratio : 0.0);
      if (off > worst) {
        worst = off;
        worst_name = p.name;
      }
    }
    if (r.noise_recovery) print_noise_recovery(*r.noise_recovery);
    if (!o.runs_csv.empty()) write_runs_csv(o.runs_csv, r);
    if (r.runs - r.failed < 2) throw std::runtime_error("fewer than 2 runs succeeded");
    // With N runs the ratio itself scatters by about 1 / sqrt(2 N).
    const double spread = 1.0 / std::sqrt(2.0 * (r.runs - r.failed));
    if (worst <= 1.25 + 2.0 * spread) {
      std::printf(
          "the reported sigmas are honest (ratios within 0.8-1.25, give or take %.2f for "
          "%d runs)\n",
          spread, r.runs - r.failed);
    } else {
      std::printf("the reported sigmas are NOT honest: %s is off by a factor %.2f\n",
                  worst_name.c_str(), worst);
    }
    return 0;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 1;
  }
}

}  // namespace

void add_montecarlo_command(CLI::App& app) {
  auto o = std::make_shared<MonteCarloCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "montecarlo",
      "Runs a calibration method on noisy copies of the project's own geometry (the AT as the "
      "truth, the two-step mount) and compares the errors with the sigmas the method reports: "
      "are they honest for this block and this noise model? docs/calibration.md. Exit 0 ok, 1 "
      "failure, 2 usage.");
  cmd->add_option("DIR", o->dir, "the project folder")->required();
  cmd->add_option("--method", o->method,
                  "two-step, two-step-full, one-step, one-step-corr or two-step-corr")
      ->capture_default_str();
  cmd->add_option("--runs", o->runs, "number of noisy copies (>= 2)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "random seed")->capture_default_str();
  cmd->add_option("--truth-correlation-s", o->truth_correlation_s,
                  "correlation time of the simulated navigation errors (s; 0: white; default: "
                  "project.json's navigation.position_correlation_s, else 0)");
  cmd->add_option("--truth-attitude-correlation-s", o->truth_attitude_correlation_s,
                  "the simulated attitude errors' own correlation time (s; default: "
                  "--truth-correlation-s)");
  cmd->add_option("--attitude-correlation-s", o->attitude_correlation_s,
                  "the model's attitude T (default: --correlation-s)");
  cmd->add_option("--correlation-s", o->correlation_s,
                  "the model's T: one-step-corr and two-step-corr (default 600 s), the two-step's "
                  "covariance (default 0)");
  cmd->add_option("--nav-position-sigma-m", o->nav_position_sigma_m,
                  "E,N,U sigmas of the navigation errors, where nav.csv has none (m)")
      ->delimiter(',');
  cmd->add_option("--nav-attitude-sigma-mgon", o->nav_attitude_sigma_mgon,
                  "roll,pitch,heading sigmas, where nav.csv has none (mgon)")
      ->delimiter(',');
  cmd->add_option("--noise-model", o->noise_model,
                  "given (the --nav-* sigmas and --correlation-s) or estimate: each run fits its "
                  "own model from its data (REML) and the recovered model is compared with the "
                  "truth's (default: project.json's navigation.noise_model, else given)");
  cmd->add_option("--runs-csv", o->runs_csv,
                  "write one row per run: errors, reported sigmas and the estimated model");
  cmd->add_option("--strips", o->strips, "only these strips, e.g. 1,3-5");
  cmd->add_option("--images", o->images, "only these images");
  cmd->add_option("--control", o->control, "these ground points are control, the rest check");
  cmd->add_flag("--quiet,-q", o->quiet, "no progress");
  cmd->callback([o]() { throw CLI::RuntimeError(run_montecarlo(*o)); });
}

}  // namespace georef::tools
