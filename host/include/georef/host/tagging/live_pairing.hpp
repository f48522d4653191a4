// Pairing in flight (docs/tagging.md, "In flight"): exposures and image files arrive one at a
// time, and a file's exposure may only become clear later (a skipped frame is a skipped frame
// only once the next file has come). After each batch of arrivals update() runs the batch
// pairing (pairing.hpp) again over a window of the most recent exposures and files and reports
// every file whose exposure changed, so that the caller writes (or rewrites) its tags. At the
// end of a flight the pairs are those of the batch pairing of the last `window` exposures and
// files; pairs that left the window stay as they were then.
//
// - time: as pair_exposures in time mode, over the window (files sorted by their time stamps);
//   a file without a time stamp is never paired.
// - sequence: the k-th file that arrived goes with the k-th exposure (no alignment is possible
//   without time stamps: a skipped frame shifts every later pair, which the counts show).
// - automatic: time if the first file has a time stamp, else sequence; fixed from then on.
//
// Indices are global: the n-th exposure added is exposure n - 1, likewise for files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "georef/host/tagging/pairing.hpp"

namespace georef::host::tagging {

struct LivePairingOptions {
  PairingOptions pairing;
  /// Exposures (and files) re-paired at each update: the most recent this many. At least 16.
  /// 300 is 5 minutes at one image a second: a clock fit (drift included) over that span, and an
  /// update of ~6 ms (docs/performance.md, "Host: tagging"; the cost grows as window^1.6).
  std::size_t window = 300;
  /// A file takes part only this long after it appeared (ns of host time, see update()): long
  /// enough for the EO of its own exposure to have come (georefd: the georeferencer's max_wait
  /// and a margin). Until then an exposure's file that came before its EO would be paired with
  /// the previous exposure as well as with its own, and tags rewritten back and forth.
  std::int64_t settle_ns = 0;
};

/// A file whose exposure changed in an update: newly paired, re-paired, or unpaired again.
struct LiveChange {
  std::size_t file = 0;
  std::optional<std::size_t> exposure;    ///< now
  std::optional<std::size_t> previously;  ///< before this update
};

struct LiveCounts {
  std::size_t exposures = 0;
  std::size_t files = 0;
  std::size_t paired = 0;
  /// Exposures without a file that a later exposure's file shows to be skipped frames.
  std::size_t exposures_without_file = 0;
  /// Files without an exposure that a later paired file shows to be extra (test shots), and
  /// files without a time stamp in time mode.
  std::size_t files_without_exposure = 0;
  std::size_t repairs = 0;  ///< pairs that an update changed after they had been made
};

class LivePairing {
 public:
  explicit LivePairing(LivePairingOptions options);

  /// An exposure's mid-exposure time (s since 1970, UTC) and, when known, the host time of its
  /// pulse (ns, CLOCK_MONOTONIC). Times must increase: an exposure not later than the previous
  /// one is refused (nullopt) and takes no index.
  std::optional<std::size_t> add_exposure(double utc_s,
                                          std::optional<std::int64_t> pulse_host_ns = {});
  /// A file's capture time on the camera clock (s since 1970), nullopt when it has none, and
  /// when known the host time at which it appeared (ns, the same clock as the pulses): a file is
  /// never paired with an exposure whose pulse came after it.
  std::size_t add_file(std::optional<double> time_s,
                       std::optional<std::int64_t> arrival_host_ns = {});

  /// Pairs the window again; the files whose exposure changed. Never throws: when the window
  /// cannot be paired (no clock offset agrees yet) the pairs stay as they were. `now_host_ns`:
  /// the host time now (files younger than settle_ns wait); nullopt at the end of a flight
  /// (every file takes part).
  std::vector<LiveChange> update(std::optional<std::int64_t> now_host_ns = std::nullopt);
  /// Files that the last update left out because they were too young: update again later.
  [[nodiscard]] std::size_t waiting() const { return waiting_; }
  /// When the first of them settles (host ns): no update is worth running before (INT64_MAX
  /// when none waits).
  [[nodiscard]] std::int64_t next_settle_ns() const { return next_settle_ns_; }

  [[nodiscard]] std::optional<std::size_t> exposure_of_file(std::size_t file) const;
  [[nodiscard]] std::optional<std::size_t> file_of_exposure(std::size_t exposure) const;
  [[nodiscard]] LiveCounts counts() const;
  /// The pairing mode in use (automatic until the first file decides it).
  [[nodiscard]] PairingMode mode() const { return mode_; }
  /// The last successful time pairing of the window (clock offset, drift, residuals).
  [[nodiscard]] const PairingResult& last_time_pairing() const { return last_; }

 private:
  void trim_window();

  LivePairingOptions options_;
  PairingMode mode_;
  std::vector<double> exposure_utc_s_;
  std::vector<std::int64_t> pulse_host_ns_;  // INT64_MIN where unknown (then never a bound)
  std::vector<std::optional<double>> file_time_s_;
  std::vector<std::int64_t> arrival_host_ns_;  // INT64_MAX where unknown
  std::vector<std::optional<std::size_t>> file_of_exposure_;
  std::vector<std::optional<std::size_t>> exposure_of_file_;
  std::size_t first_exposure_ = 0;  // the window: exposures [first_exposure_, end)
  std::size_t first_file_ = 0;      // and files [first_file_, end)
  std::size_t repairs_ = 0;
  std::size_t waiting_ = 0;
  std::int64_t next_settle_ns_ = INT64_MAX;
  PairingResult last_;
};

}  // namespace georef::host::tagging
