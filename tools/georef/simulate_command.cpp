#include "georef/simulate_command.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "georef/host/project/atomic_write.hpp"
#include "georef/host/project/simulate.hpp"

namespace georef::tools {
namespace {

namespace hp = host::project;

struct SimulateOptions {
  std::string preset = "pavia";
  std::string out;
  std::uint64_t seed = 1;
  double image_sigma_um = -1.0;  // < 0: the preset's
  std::vector<double> nav_position_sigma_m;
  std::vector<double> nav_attitude_sigma_mgon;
  double nav_correlation_s = -1.0;
  double nav_attitude_correlation_s = 0.0;
  std::vector<double> gnss_bias_m;
  double blunders = 0.0;
  std::vector<double> blunder_um;
  double sync_offset_ms = 0.0;
  bool noise_free = false;
  bool force = false;
};

struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::array<double, 3> triple(const std::vector<double>& v, const char* option, const char* what) {
  if (v.size() != 3) throw Usage(std::string(option) + ": expected " + what);
  return {v[0], v[1], v[2]};
}

std::string human_bytes(std::uintmax_t n) {
  char buf[32];
  if (n >= 10u * 1024u * 1024u) {
    std::snprintf(buf, sizeof buf, "%.1f MB", static_cast<double>(n) / (1024.0 * 1024.0));
  } else if (n >= 10u * 1024u) {
    std::snprintf(buf, sizeof buf, "%.1f kB", static_cast<double>(n) / 1024.0);
  } else {
    std::snprintf(buf, sizeof buf, "%ju B", n);
  }
  return buf;
}

int run_simulate(const SimulateOptions& o) {
  hp::SimulationConfig config;
  try {
    if (o.out.empty()) throw Usage("--out DIR is required");
    config = hp::preset_config(o.preset);
    config.seed = o.seed;
    if (o.image_sigma_um >= 0.0) config.image_sigma_um = o.image_sigma_um;
    if (!o.nav_position_sigma_m.empty()) {
      config.nav_position_sigma_m =
          triple(o.nav_position_sigma_m, "--nav-position-sigma-m", "E,N,U in metres");
    }
    if (!o.nav_attitude_sigma_mgon.empty()) {
      config.nav_attitude_sigma_mgon =
          triple(o.nav_attitude_sigma_mgon, "--nav-attitude-sigma-mgon", "R,P,H in mgon");
    }
    if (o.nav_correlation_s >= 0.0) config.nav_correlation_s = o.nav_correlation_s;
    config.nav_attitude_correlation_s = o.nav_attitude_correlation_s;
    if (!o.gnss_bias_m.empty()) {
      config.gnss_bias_m = triple(o.gnss_bias_m, "--gnss-bias-m", "E,N,U in metres");
    }
    config.blunder_fraction = o.blunders;
    if (!o.blunder_um.empty()) {
      if (o.blunder_um.size() != 2) throw Usage("--blunder-um: expected MIN,MAX in um");
      config.blunder_um = {o.blunder_um[0], o.blunder_um[1]};
    }
    config.sync_offset_ms = o.sync_offset_ms;
    if (o.noise_free) config.make_noise_free();
    if (const std::string e = hp::check_config(config); !e.empty()) throw Usage(e);
  } catch (const hp::ProjectError& e) {
    std::fprintf(stderr, "georef simulate: %s\n", e.what());
    return 2;
  } catch (const Usage& e) {
    std::fprintf(stderr, "georef simulate: %s\n", e.what());
    return 2;
  }

  try {
    const auto start = std::chrono::steady_clock::now();
    const hp::Simulation sim = hp::simulate(config);
    const auto simulated = std::chrono::steady_clock::now();
    const auto sizes = hp::write_simulation(sim, o.out, o.force);
    const auto written = std::chrono::steady_clock::now();
    const auto seconds = [](auto a, auto b) {
      return std::chrono::duration<double>(b - a).count();
    };
    std::uintmax_t total = 0;
    for (const auto& s : sizes) total += s.second;
    std::printf(
        "simulated %s (seed %llu): %zu images in %zu strips, %zu tie points, %zu AGCP + %zu NGCP "
        "(%zu control), %zu image points (%zu blunders)\n",
        config.preset.c_str(), static_cast<unsigned long long>(config.seed), sim.images.size(),
        sim.strips.size(), sim.count(hp::PointKind::tie), sim.count(hp::PointKind::agcp),
        sim.count(hp::PointKind::ngcp), sim.control_count(), sim.observations.size(),
        sim.blunders.size());
    std::printf(
        "  noise: image %g um, nav E/N/U %g/%g/%g m, R/P/H %g/%g/%g mgon, T %g s; bias %g/%g/%g m; "
        "sync offset %g ms\n",
        config.image_sigma_um, config.nav_position_sigma_m[0], config.nav_position_sigma_m[1],
        config.nav_position_sigma_m[2], config.nav_attitude_sigma_mgon[0],
        config.nav_attitude_sigma_mgon[1], config.nav_attitude_sigma_mgon[2],
        config.nav_correlation_s, config.gnss_bias_m[0], config.gnss_bias_m[1],
        config.gnss_bias_m[2], config.sync_offset_ms);
    for (const auto& s : sizes) {
      std::printf("  %-18s %10s\n", s.first.c_str(), human_bytes(s.second).c_str());
    }
    std::printf("-> %s (%s; simulated in %.2f s, written in %.2f s)\n", o.out.c_str(),
                human_bytes(total).c_str(), seconds(start, simulated), seconds(simulated, written));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "georef simulate: %s\n", e.what());
    return 1;
  }
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Write a synthetic calibration flight as a project folder (camera.json, nav.csv, "
      "image_points.csv, ground_points.csv, project.json) with its truth (truth.json); see "
      "docs/project-folder.md. Presets: pavia (the seed's 144-image block), block2000, "
      "block10000. Exit 0 ok, 1 failure, 2 usage.");
  cmd->add_option("--preset", o->preset, "pavia | block2000 | block10000")->capture_default_str();
  cmd->add_option("--out,-o", o->out,
                  "output folder (required; must not exist or be empty, see --force)");
  cmd->add_option("--seed", o->seed, "random seed (same seed, same block)")->capture_default_str();
  cmd->add_option("--image-sigma-um", o->image_sigma_um,
                  "image point noise, um per coordinate (default 5)");
  cmd->add_option("--nav-position-sigma-m", o->nav_position_sigma_m,
                  "navigation position errors E,N,U, m (default 0.06,0.06,0.10)")
      ->delimiter(',');
  cmd->add_option("--nav-attitude-sigma-mgon", o->nav_attitude_sigma_mgon,
                  "navigation attitude errors roll,pitch,heading, mgon (default 8,8,10)")
      ->delimiter(',');
  cmd->add_option("--nav-correlation-s", o->nav_correlation_s,
                  "correlation time T of the navigation errors, s (default 600); the position "
                  "errors' when --nav-attitude-correlation-s is given");
  cmd->add_option("--nav-attitude-correlation-s", o->nav_attitude_correlation_s,
                  "the attitude errors' own T, s (default: --nav-correlation-s)");
  cmd->add_option("--gnss-bias-m", o->gnss_bias_m, "constant GNSS position bias E,N,U, m")
      ->delimiter(',');
  cmd->add_option("--blunders", o->blunders, "fraction of image points with a blunder (0..1)");
  cmd->add_option("--blunder-um", o->blunder_um, "blunder size range MIN,MAX, um (default 20,100)")
      ->delimiter(',');
  cmd->add_option(
      "--sync-offset-ms", o->sync_offset_ms,
      "synchronisation offset: the nav row of an exposure at t is the IMU at t + offset");
  cmd->add_flag("--noise-free", o->noise_free,
                "no image, navigation or survey noise (bias, blunders, offset as given)");
  cmd->add_flag("--force", o->force, "replace a non-empty --out folder");
  cmd->callback([o]() { throw CLI::RuntimeError(run_simulate(*o)); });
}

}  // namespace georef::tools
