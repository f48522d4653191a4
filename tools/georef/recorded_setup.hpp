// The setup georefd recorded at its start (docs/recording.md: the configuration and calibration
// blobs come before any input). `georef replay RECORDING` runs a recording with exactly what the
// daemon ran with; `georef eo --events RECORDING` replays it the same way for its event times.
#pragma once

#include <optional>
#include <string>

#include "georef/firmware/daemon_config.hpp"

namespace georef::tools {

/// True when `path` starts with the recording's file magic ("\x89GREC\r\n\x1a"); false for any
/// other file, one shorter than the magic, or one that cannot be opened.
bool is_recording(const std::string& path);

/// The georefd configuration recorded in `path`, parsed as the daemon parsed it; the calibration
/// file it names comes from the recorded calibration blob, never from the disk of the machine
/// replaying. Only the records before the first input record are read. std::nullopt when there
/// is no configuration blob (a recording not written by georefd). Throws std::runtime_error (one
/// line, "path: ...") when the recording cannot be opened or its configuration is refused.
std::optional<firmware::DaemonConfig> recorded_daemon_config(const std::string& path);

}  // namespace georef::tools
