// georef: the host command line: decode, replay and eo (the on-board data, a post-processed
// trajectory), and with the calibration built (GEOREF_CLI_CALIBRATION) simulate, at, calibrate,
// evaluate, experiment, montecarlo, import, export and tag.
#include <CLI/CLI.hpp>

#include "georef/cli_errors.hpp"
#include "georef/decode_command.hpp"
#include "georef/eo_command.hpp"
#include "georef/replay_command.hpp"
#if GEOREF_CLI_CALIBRATION
#include "georef/at_command.hpp"
#include "georef/calibrate_command.hpp"
#include "georef/evaluate_command.hpp"
#include "georef/experiment_command.hpp"
#include "georef/export_command.hpp"
#include "georef/import_command.hpp"
#include "georef/montecarlo_command.hpp"
#include "georef/simulate_command.hpp"
#include "georef/tag_command.hpp"
#endif

int main(int argc, char** argv) {
  CLI::App app{"georef: direct georeferencing for airborne cameras (host tools)", "georef"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "georef 0.1.0");
  georef::tools::add_decode_command(app);
  georef::tools::add_replay_command(app);
  georef::tools::add_eo_command(app);
#if GEOREF_CLI_CALIBRATION
  georef::tools::add_simulate_command(app);
  georef::tools::add_at_command(app);
  georef::tools::add_calibrate_command(app);
  georef::tools::add_evaluate_command(app);
  georef::tools::add_experiment_command(app);
  georef::tools::add_montecarlo_command(app);
  georef::tools::add_import_command(app);
  georef::tools::add_export_command(app);
  georef::tools::add_tag_command(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // The one place a parse error becomes a message and an exit code (docs/protocols.md).
    return georef::tools::finish_parse_error(app, e);
  }
  return 0;
}
