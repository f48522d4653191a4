// georefd: the on-board daemon (docs/georefd.md). One configuration file; runs until SIGTERM.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "georef/firmware/daemon.hpp"
#include "georef/firmware/daemon_config.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "georefd: real-time exterior orientation of every exposure from a GNSS/INS stream and "
      "camera pulses, with a crash-safe recording of every input (docs/georefd.md)",
      "georefd"};
  std::string config_path = "/etc/georef/georefd.toml";
  bool check_only = false;
  georef::firmware::DaemonOptions options;
  app.add_option("-c,--config", config_path, "configuration file (TOML)")->capture_default_str();
  app.add_flag("--check-config", check_only, "validate the configuration and exit (0: valid)");
  app.add_flag("--exit-on-input-end", options.exit_on_input_end,
               "stop when the receiver input ends (a file; tests)");
  app.add_flag("-q,--quiet", options.quiet, "no periodic status lines (SIGUSR1 still prints one)");
  app.set_version_flag("--version", "georefd 0.1.0");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  const georef::firmware::ConfigResult loaded = georef::firmware::load_daemon_config(config_path);
  if (!loaded.config) {
    std::fprintf(stderr, "georefd: %s\n", loaded.error.c_str());
    return 2;
  }
  if (check_only) {
    std::printf("%s: valid\n", config_path.c_str());
    return 0;
  }
  georef::firmware::Daemon daemon(*loaded.config, options);
  std::string error;
  if (!daemon.start(error)) {
    std::fprintf(stderr, "georefd: %s\n", error.c_str());
    return 1;
  }
  return daemon.run();
}
