// Pairs exposures (EO rows, in event order) with the image files the camera wrote
// (docs/tagging.md, "Pairing"). An alignment, not a zip: a pulse without a file (a skipped frame)
// and a file without a pulse (a test shot) are found and flagged, and the pairs after them stay
// right.
//
// - sequence: files in capture order (their time stamps, else their names) are paired with the
//   exposures in event order; the counts must agree.
// - time: the camera clock is mapped to the exposures' UTC as t_file = offset + (1 + drift) t_utc.
//   Candidate offsets come from a vote over the differences of files and exposures near each
//   other in order (every well-filled window is one: with the clock unknown to more than an
//   interval, every shift of the files gathers as many votes); each is refined by least squares
//   over the files nearest to their predicted times (drift only over a minute and more). The true
//   offset explains the stamps to their own precision, a wrong shift only to the irregularity of
//   the intervals: every candidate is aligned with a tolerance of 4 times the smallest robust
//   residual scale among them, a monotone pairing that minimises the squared residuals (in
//   tolerances) plus 1 for every unpaired exposure or file (a weighted longest chain, O(E log m)),
//   and the best alignment wins. No pair has a residual beyond that tolerance.
// - automatic: time when every file has a time stamp, else sequence.
#pragma once

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace georef::host::tagging {

enum class PairingMode { automatic, sequence, time };

struct PairingOptions {
  PairingMode mode = PairingMode::automatic;
  /// Largest |time residual| of a pair after the clock fit (s), the bound of the vote and of the
  /// alignment's own tolerance. Default: 0 = 0.4 of the median exposure interval, at least
  /// 0.6 s (cameras that stamp whole seconds only).
  double tolerance_s = 0.0;
};

struct PairingResult {
  PairingMode mode_used = PairingMode::sequence;
  /// For each exposure, the index of its file, or nullopt (a pulse without a file).
  std::vector<std::optional<std::size_t>> file_of_exposure;
  /// For each file, the index of its exposure, or nullopt (a file without a pulse).
  std::vector<std::optional<std::size_t>> exposure_of_file;
  double clock_offset_s = 0.0;   ///< camera clock - UTC at the first exposure (time mode)
  double clock_drift_ppm = 0.0;  ///< camera clock rate error (time mode)
  double residual_rms_s = 0.0;   ///< of the pairs (time mode)
  double tolerance_s = 0.0;      ///< the alignment's tolerance (time mode), <= the bound
  std::size_t pairs = 0;
};

class PairingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// exposure_utc_s: mid-exposure times (s since 1970, UTC), increasing (event order).
/// file_time_s: each file's capture time on the camera clock (s since 1970), nullopt when the file
/// has none; files are given in capture order (the caller sorts them). Throws PairingError when
/// the mode cannot work (sequence with different counts, time without time stamps, no agreeing
/// clock offset).
PairingResult pair_exposures(const std::vector<double>& exposure_utc_s,
                             const std::vector<std::optional<double>>& file_time_s,
                             const PairingOptions& options);

/// The same with causality (in flight, live_pairing.hpp): file j can only come from the first
/// exposures_before_file[j] exposures, those whose pulse came before the file appeared. With
/// regular intervals a shift of every file to the next exposure explains the time stamps as well
/// as the true pairs whenever the newest exposure's file has not come yet; this rules it out.
PairingResult pair_exposures(const std::vector<double>& exposure_utc_s,
                             const std::vector<std::optional<double>>& file_time_s,
                             const PairingOptions& options,
                             const std::vector<std::size_t>& exposures_before_file);

}  // namespace georef::host::tagging
