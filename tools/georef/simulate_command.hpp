// `georef simulate --preset pavia --out DIR`: writes a synthetic calibration flight as a project
// folder (docs/project-folder.md) with its truth (truth.json).
#pragma once

#include <CLI/CLI.hpp>

namespace georef::tools {

/// Adds the `simulate` subcommand to `app`.
void add_simulate_command(CLI::App& app);

}  // namespace georef::tools
