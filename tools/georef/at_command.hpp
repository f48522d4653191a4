// `georef at DIR`: the ground-controlled aerial triangulation of a calibration project
// (docs/calibration.md): eo.csv, checkpoints.csv and summary.json into --out (default DIR/at).
#pragma once

#include <CLI/CLI.hpp>

namespace georef::tools {

/// Adds the `at` subcommand to `app`.
void add_at_command(CLI::App& app);

}  // namespace georef::tools
