#include "georef/command_tail.hpp"

#include <cstdio>
#include <exception>

#include "georef/core/units.hpp"
#include "georef/host/calibration/report.hpp"
#include "georef/host/project/project.hpp"

namespace georef::tools {

namespace hc = host::calibration;
namespace hp = host::project;

void print_error(const char* me, const std::string& what) {
  std::fprintf(stderr, "%s: %s\n", me, what.c_str());
}

void print_warning(const char* me, const std::string& what) {
  std::fprintf(stderr, "%s: warning: %s\n", me, what.c_str());
}

std::optional<int> check_or_exit(const char* me, int exit_code,
                                 const std::function<void()>& check) {
  try {
    check();
  } catch (const hp::ProjectError& e) {
    print_error(me, e.what());
    return exit_code;
  }
  return std::nullopt;
}

int run_or_exit(const char* me, const bool& selection_error, const std::function<int()>& body) {
  try {
    return body();
  } catch (const hp::ProjectError& e) {
    print_error(me, e.what());
    return selection_error ? 2 : 1;
  } catch (const std::exception& e) {
    print_error(me, e.what());
    return 1;
  }
}

double seconds(CommandClock::time_point from, CommandClock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

void print_written(const std::string& out) {
  std::printf("-> %s\n", out.c_str());
}

void print_evaluation_tail(const hp::Calibration& calibration, const hc::Evaluation& evaluation,
                           std::size_t images, double evaluation_seconds, const std::string& out) {
  std::printf("%s", hc::format_calibration_text(calibration).c_str());
  std::printf("evaluation on %zu images, %zu check points: sigma0 %.3f um (%.3f s)\n", images,
              evaluation.checkpoints.size(), evaluation.sigma0_um, evaluation_seconds);
  std::printf("%s", hc::format_summary_table(evaluation.summary).c_str());
  print_written(out);
}

std::function<void(const host::bundle::IterationInfo&)> iteration_progress(
    const char* me, CommandClock::time_point t0) {
  return [me, t0](const host::bundle::IterationInfo& it) {
    std::fprintf(stderr,
                 "%s: iteration %2d: cost %.6g (%+.2e), max update %.3g m, %.3g mgon, lambda %g%s; "
                 "%.3f s (elapsed %.1f s)\n",
                 me, it.iteration, it.cost, it.cost_change_rel, it.max_position_update_m,
                 core::rad_to_mgon(it.max_angle_update_rad), it.lambda,
                 it.accepted ? "" : " (rejected)", it.seconds, seconds(t0, CommandClock::now()));
    std::fflush(stderr);
  };
}

}  // namespace georef::tools
