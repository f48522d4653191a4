// Child processes for the daemon's end-to-end tests: spawn with arguments and output files,
// signal, wait with a deadline. POSIX only; no shell.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace georef::test {

class Process {
 public:
  Process() = default;
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      wait_for(10.0);
    }
  }

  /// Starts `args[0]` with stdout and stderr into `log_path` (appended). False if it could not.
  bool start(const std::vector<std::string>& args, const std::string& log_path) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    done_ = false;
    return rc == 0;
  }

  bool signal(int sig) const { return pid_ > 0 && !done_ && ::kill(pid_, sig) == 0; }

  /// Waits up to `seconds`; true when the process has ended (status in exit_code()).
  bool wait_for(double seconds) {
    if (done_) return true;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (;;) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        done_ = true;
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return true;
      }
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  [[nodiscard]] int exit_code() const { return exit_code_; }
  [[nodiscard]] pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool done_ = true;
  int exit_code_ = -1;
};

/// Runs to completion (with a deadline); returns the exit code, or -1 on timeout.
inline int run(const std::vector<std::string>& args, const std::string& log_path,
               double timeout_s = 120.0) {
  Process p;
  if (!p.start(args, log_path)) return -1;
  if (!p.wait_for(timeout_s)) return -1;
  return p.exit_code();
}

}  // namespace georef::test
