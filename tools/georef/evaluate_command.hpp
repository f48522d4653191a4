// `georef evaluate DIR --calibration FILE`: applies a calibration to the navigation of the whole
// block and forward-intersects the check points (the seed's test, docs/calibration.md):
// eo.csv, checkpoints.csv, summary.json and report.html into --out (default DIR/evaluation).
#pragma once

#include <CLI/CLI.hpp>

namespace georef::tools {

/// Adds the `evaluate` subcommand to `app`.
void add_evaluate_command(CLI::App& app);

}  // namespace georef::tools
