// What `georef at`, `georef calibrate` and `georef evaluate` share at their ends
// (docs/calibration.md): the one-line errors and warnings on stderr, the exit codes (0 ok; 1 a
// failure: bad input, no convergence, write error; 2 usage, including a selection the project
// refuses), the times, and the tail of the output ("-> OUT", the folder written).
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "georef/host/bundle/solver.hpp"
#include "georef/host/calibration/evaluate.hpp"
#include "georef/host/project/results.hpp"

namespace georef::tools {

using CommandClock = std::chrono::steady_clock;

/// "ME: WHAT" on stderr.
void print_error(const char* me, const std::string& what);
/// "ME: warning: WHAT" on stderr.
void print_warning(const char* me, const std::string& what);

/// Runs `check` (the options' checks, before anything is read): a ProjectError it throws is one
/// line "ME: WHAT" on stderr and gives `exit_code`; nullopt when it passed.
std::optional<int> check_or_exit(const char* me, int exit_code, const std::function<void()>& check);

/// Runs the command's `body` and returns its exit code; a ProjectError it throws is one line on
/// stderr and exit 2 when `selection_error` is then set (the project refused the selection),
/// else 1; any other exception one line and exit 1.
int run_or_exit(const char* me, const bool& selection_error, const std::function<int()>& body);

/// Seconds from `from` to `to`.
double seconds(CommandClock::time_point from, CommandClock::time_point to);

/// The progress line of each adjustment iteration, on stderr (stdout keeps the results), with
/// the time since `t0` (the command's start): "ME: iteration 3: cost ..., 12.3 s". Commands
/// install it unless -q.
std::function<void(const host::bundle::IterationInfo&)> iteration_progress(
    const char* me, CommandClock::time_point t0);

/// "-> OUT": the output folder written, the last line of a command that succeeded.
void print_written(const std::string& out);

/// The tail of calibrate and evaluate: the calibration, the evaluation on `images` images (its
/// check points, sigma0 and time), the check-point table, "-> OUT".
void print_evaluation_tail(const host::project::Calibration& calibration,
                           const host::calibration::Evaluation& evaluation, std::size_t images,
                           double evaluation_seconds, const std::string& out);

}  // namespace georef::tools
