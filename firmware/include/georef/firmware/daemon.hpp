// georefd's event loop: one thread, one poll() over every descriptor (receiver port, GPIO or
// edge-FIFO lines, PPS, the live feed's socket, signals), no busy waiting.
//
// Determinism (docs/georefd.md): every input goes into the recording with the host time at
// which it was read, and the pipeline's timer runs on a fixed grid that starts at the first
// record; before any input read at time t, every timer tick <= t is run. A replay of the
// recording (georef replay) re-creates exactly these calls, so its EO log is byte-identical.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "georef/firmware/daemon_config.hpp"

namespace georef::firmware {

struct DaemonOptions {
  /// Stop when the receiver input ends (a regular file, or a FIFO/pty whose writer left and
  /// cannot be reopened). Off: keep waiting (a real port comes back).
  bool exit_on_input_end = false;
  /// Print one status line to stderr every status_interval_s and on SIGUSR1 (always on).
  bool quiet = false;
};

class Daemon {
 public:
  Daemon(DaemonConfig config, DaemonOptions options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Opens outputs, recorder, inputs and signals; applies the real-time settings (a refusal is
  /// reported and the daemon goes on without). False with a one-line reason.
  bool start(std::string& error);
  /// Runs until SIGTERM/SIGINT (or the input's end, see DaemonOptions); drains: the events still
  /// waiting are resolved, the EO log and the recording are closed. Returns the exit code.
  int run();

  /// The status line (fix, clock, counters, drops, CPU time, latency) into `out`.
  std::size_t format_status(char* out, std::size_t capacity) const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace georef::firmware
