// The platform's cost of waking up: a loop that does nothing but what georefd's event loop does
// per wake-up -- a ppoll that times out, then one non-blocking read of an empty pipe -- N times a
// second, and its own CPU time (getrusage, user + system). On a VM a wake-up costs far more than
// the system call itself (the idle vCPU halts and is woken), which bounds from below the share of
// a core any daemon with that many wake-ups can reach (docs/performance.md, "georefd").
// Usage: bench_wakeup_floor [WAKEUPS_PER_S ...] [--seconds S]   (default 5 10 20, 10 s each)
#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> rates;
  int seconds = 10;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
      seconds = std::atoi(argv[++i]);
    } else if (std::atoi(argv[i]) > 0) {
      rates.push_back(std::atoi(argv[i]));
    } else {
      std::fprintf(stderr, "bench_wakeup_floor: '%s': expected a rate (1/s) or --seconds S\n",
                   argv[i]);
      return 2;
    }
  }
  if (rates.empty()) rates = {5, 10, 20};
  if (seconds < 1) seconds = 1;
  int p[2];
  if (pipe(p) != 0 || fcntl(p[0], F_SETFL, O_NONBLOCK) != 0) return 1;
  char buf[4096];
  for (const int rate : rates) {
    const double cpu0 = cpu_seconds();
    const long period_ns = 1'000'000'000L / rate;
    pollfd fd{p[0], POLLIN, 0};
    for (long i = 0; i < static_cast<long>(rate) * seconds; ++i) {
      const timespec timeout{0, period_ns};
      ppoll(&fd, 1, &timeout, nullptr);
      if (read(p[0], buf, sizeof buf) > 0) return 1;  // nothing ever writes
    }
    const double cpu = cpu_seconds() - cpu0;
    std::printf("%3d wake-ups/s for %d s: cpu %.4f s = %.3f %% of a core, %.1f us per wake-up\n",
                rate, seconds, cpu, 100.0 * cpu / seconds,
                1e6 * cpu / (static_cast<double>(rate) * seconds));
  }
  return 0;
}
