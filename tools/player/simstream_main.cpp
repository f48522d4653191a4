// georef-simstream: writes a simulated flight's on-board streams as a georefd recording, with the
// truth of every exposure (docs/player.md). Exit codes: 0 written, 1 error (one line on stderr).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "player/simstream.hpp"

int main(int argc, char** argv) {
  using georef::tools::player::SimstreamOptions;
  SimstreamOptions o;
  CLI::App app{
      "georef-simstream: a simulated flight's on-board streams (receiver bytes on port 0, camera "
      "edges on line 0, PPS edges on line 1, host times) as a georefd recording OUT/flight.grec, "
      "with OUT/truth.csv (true IMU state at every mid-exposure) and OUT/plan.json. Never "
      "overwrites.",
      "georef-simstream"};
  app.set_version_flag("--version", "georef-simstream 0.1.0");
  app.add_option("--protocol", o.protocol, "receiver: novatel (OEM7 binary) or applanix (POS)")
      ->check(CLI::IsMember({"novatel", "applanix"}))
      ->capture_default_str();
  app.add_option("--nav-rate-hz", o.nav_rate_hz, "navigation rate (must divide 1000)")
      ->capture_default_str();
  app.add_option("--baud", o.baud, "the receiver's serial line, bits/s (10 bits a byte)")
      ->capture_default_str();
  app.add_option("--begin-s", o.begin_s, "start of the span, s after the flight's start")
      ->capture_default_str();
  app.add_option("--duration-s", o.duration_s, "length of the span, s")->capture_default_str();
  app.add_option("--pulse-interval-s", o.pulse_interval_s, "camera pulse interval, s")
      ->capture_default_str();
  app.add_option("--camera-delay-ms", o.camera_delay_ms, "pulse to start of exposure, ms")
      ->capture_default_str();
  app.add_option("--exposure-ms", o.exposure_ms, "exposure time, ms")->capture_default_str();
  bool no_marks = false, no_pps = false;
  app.add_flag("--no-marks", no_marks, "no receiver event marks (MARK1TIME / Group 5)");
  app.add_flag("--no-pps", no_pps, "no PPS edges");
  app.add_option("--seed", o.seed, "seed of the host clock's edge jitter")->capture_default_str();
  app.add_option("--start-week", o.start_week, "GPS week of the flight's start")
      ->capture_default_str();
  app.add_option("--start-tow-s", o.start_tow_s,
                 "GPS seconds of week of the flight's start (near 604800: a week rollover)")
      ->capture_default_str();
  app.add_option("--out,-o", o.out_dir, "output directory (created if missing)")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  o.marks = !no_marks;
  o.pps = !no_pps;
  try {
    const auto r = georef::tools::player::run_simstream(o);
    std::printf(
        "wrote %s: %llu chunks, %llu bytes (line load %.2f), %llu camera edges, %llu PPS edges; "
        "%llu exposures in truth.csv\n",
        r.recording.c_str(), static_cast<unsigned long long>(r.chunks),
        static_cast<unsigned long long>(r.bytes), r.line_load,
        static_cast<unsigned long long>(r.camera_edges),
        static_cast<unsigned long long>(r.pps_edges), static_cast<unsigned long long>(r.exposures));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "georef-simstream: %s\n", e.what());
    return 1;
  }
  return 0;
}
