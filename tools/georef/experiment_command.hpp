// `georef experiment DIR --plan PLAN.toml`: the seed's experiment on any data (docs/experiment.md):
// every method of the plan on every calibration block of the plan, each calibration evaluated on
// the whole block's check points; table.md, table.csv, report.html and each run's calibrations
// into --out (default DIR/experiment).
#pragma once

#include <CLI/CLI.hpp>

namespace georef::tools {

/// Adds the `experiment` subcommand to `app`.
void add_experiment_command(CLI::App& app);

}  // namespace georef::tools
