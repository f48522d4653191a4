// How the georef command line ends on errors (docs/protocols.md, "Exit codes"): one line on
// stderr, "georef CMD: WHAT" (WHAT naming the file or option first), and exit 1 for an input
// file that cannot be read, 2 for any other usage error. CLI11's own codes (105, 106, 109, ...)
// and its second line ("Run with --help ...") never reach the user.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace georef::tools {

/// An input file that is missing, a folder or unreadable: exit 1. A CLI::ParseError that is not
/// a CLI::ValidationError, so that CLI11 lets it through unchanged (it would turn a
/// ValidationError into "OPTION: WHAT", exit 105).
class InputFileError : public CLI::ParseError {
 public:
  explicit InputFileError(std::string message);
};

/// Throws InputFileError ("PATH: no such file", "PATH: is a folder, expected a file", "PATH:
/// cannot be read: REASON") unless `path` is a readable file.
void require_input_file(const std::string& path);

/// The check for options and arguments that name a file to read (instead of CLI::ExistingFile).
CLI::Validator input_file();

/// Ends a failed parse: help and version as CLI11 prints them, a command's own exit code
/// (CLI::RuntimeError) as it is, anything else as one line with the exit code of the contract.
int finish_parse_error(const CLI::App& app, const CLI::ParseError& e);

}  // namespace georef::tools
