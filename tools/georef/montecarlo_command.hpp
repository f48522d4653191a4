// `georef montecarlo DIR --method M --runs N`: the method run on noisy copies of the project's
// own geometry, the errors against the truth compared with the sigmas the method reports
// (host/calibration/monte_carlo.hpp, docs/calibration.md "georef montecarlo").
#pragma once

#include <CLI/CLI.hpp>

namespace georef::tools {

/// Adds the `montecarlo` subcommand to `app`.
void add_montecarlo_command(CLI::App& app);

}  // namespace georef::tools
