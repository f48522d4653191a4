// `georef calibrate DIR --method two-step`: the system calibration (boresight and lever arm) of a
// calibration project (docs/calibration.md): calibration.json, eo.csv, checkpoints.csv,
// summary.json and report.html into --out (default DIR/calibration).
#pragma once

#include <CLI/CLI.hpp>

namespace georef::tools {

/// Adds the `calibrate` subcommand to `app`.
void add_calibrate_command(CLI::App& app);

}  // namespace georef::tools
