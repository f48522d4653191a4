#include "georef/cli_errors.hpp"

#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

namespace georef::tools {
namespace {

// CLI11's messages start with a capital ("The following argument was not expected: --x") and
// some span lines; the contract's are one line in lower case, like the commands' own.
std::string one_line(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  // "The following ..." and "A subcommand ..." but not "SRC is required".
  if (!text.empty() && std::isupper(static_cast<unsigned char>(text[0])) != 0 &&
      (text.size() == 1 || std::isupper(static_cast<unsigned char>(text[1])) == 0)) {
    text[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(text[0])));
  }
  return text;
}

// "georef" and the subcommand the error belongs to (none when it came before one was chosen).
std::string command_name(const CLI::App& app) {
  std::string name = "georef";
  for (const CLI::App* sub : app.get_subcommands()) name += " " + sub->get_name();
  return name;
}

// CLI11 reports "georef nosuch" (or "georef -x") as a missing subcommand: name the word it did
// not know instead.
std::string unknown_command(const CLI::App& app) {
  if (!app.get_subcommands().empty() || app.remaining().empty()) return {};
  const std::string word = app.remaining().front();
  if (word.empty()) return {};
  if (word[0] == '-') return word + ": unknown option";
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({})) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  return word + ": unknown command; expected one of " + names;
}

}  // namespace

InputFileError::InputFileError(std::string message)
    : CLI::ParseError("InputFileError", std::move(message), 1) {}

void require_input_file(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) throw InputFileError(path + ": no such file");
  if (std::filesystem::is_directory(status)) {
    throw InputFileError(path + ": is a folder, expected a file");
  }
  if (::access(path.c_str(), R_OK) != 0) {
    throw InputFileError(path + ": cannot be read: " + std::strerror(errno));
  }
}

CLI::Validator input_file() {
  return CLI::Validator(
      [](std::string& path) {
        require_input_file(path);
        return std::string();
      },
      "FILE");
}

int finish_parse_error(const CLI::App& app, const CLI::ParseError& e) {
  if (e.get_exit_code() == 0 || e.get_name() == "RuntimeError") return app.exit(e);
  std::string what = unknown_command(app);
  if (what.empty()) what = one_line(e.what());
  std::fprintf(stderr, "%s: %s\n", command_name(app).c_str(), what.c_str());
  return e.get_name() == "InputFileError" ? 1 : 2;
}

}  // namespace georef::tools
