// The clock model: host CLOCK_MONOTONIC readings (t_mono_ns) to GPS time, from PPS edges.
//
// Each PPS edge is stamped with the host clock and paired with the GPS second it marks. Over a
// sliding window of the most recent accepted pairs the model fits
//     t_gps - t_gps_ref = (t_mono - t_mono_ref) * (1 + drift) + offset
// relative to a reference pair, in int64 so that neither the 1.4e18 ns of GPS time nor an
// arbitrary monotonic origin costs precision (doubles only hold the small residual part). The fit
// is robust: a new pair is gated against the current line (a PPS edge paired with the wrong second,
// a late interrupt), and the line is refitted with residuals beyond a MAD-based threshold left out,
// iterated. When the clock really changes (a step of the GPS labels, a replay that restarts the
// host clock, an NTP slew of CLOCK_MONOTONIC) the rejected pairs agree among themselves; after
// `restart_after_rejections` of them in a row the window restarts from them (counted).
//
// Mapping a time outside the window extrapolates the line; how far, and how much that is worth,
// is in the status (holdover), holdover_exceeded and sigma_ns. map() is a few multiplications, no
// allocation: it runs for every camera event.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "georef/core/capacities.hpp"
#include "georef/core/config_check.hpp"
#include "georef/core/gps_time.hpp"
#include "georef/core/ring.hpp"

namespace georef::core {

enum class ClockStatus : std::uint8_t {
  kNone,      ///< no accepted pair: no mapping
  kCoarse,    ///< fewer than min_pairs_locked pairs in the fit (offset only with one pair)
  kLocked,    ///< fitted offset and drift, query within holdover_after_ns of the window
  kHoldover,  ///< query more than holdover_after_ns outside the window: free-running host clock
};
const char* to_string(ClockStatus status);

struct ClockModelConfig {
  /// Pairs the line is fitted over, [2, capacity::kClockWindowPairs]. 32 s of a 1 Hz PPS: the
  /// drift is then known to 0.011 ppm with +-1 us jitter, while a drift that wanders with
  /// temperature bends the line by only 98.5 s^2 times its rate of change (0.5 us for 3 ppm in
  /// ten minutes on a warming board; 64 pairs would make that four times as much).
  std::size_t window_pairs = 32;
  /// Pairs in the fit before the status is kLocked, [2, window_pairs]. 16: with +-1 us jitter the
  /// line then predicts up to 1.3 s ahead (the next pair's delivery) to 0.31 us (1-sigma), so a
  /// locked mapping stays within the jitter; with 8 pairs it would be 0.47 us.
  std::size_t min_pairs_locked = 16;
  /// Lower bound of the 1-sigma PPS timestamp jitter, ns, [1, 1e8]. Floors the robust scale of
  /// the outlier test (a clean PPS would otherwise reject everything) and is the sigma while the
  /// fit has too few pairs to measure it. 2 us: the order of kernel GPIO edge timestamping on an
  /// embedded board; a larger real jitter raises the MAD scale by itself.
  std::int64_t jitter_floor_ns = 2'000;
  /// Residual threshold in units of the robust scale max(1.4826 * MAD, jitter_floor_ns), (1, 100].
  /// 5: with the default floor a pair more than 10 us off the line is an outlier, far below the
  /// 1 s of a wrong-second pairing and well above the jitter.
  double outlier_factor = 5.0;
  /// Consecutive rejected pairs that agree among themselves (a line within the threshold and
  /// max_drift_ppm) after which the window restarts from them, [2, window_pairs]. 5 s of PPS:
  /// an isolated bad pairing never restarts, a real change is followed within seconds.
  std::size_t restart_after_rejections = 5;
  /// Query more than this past the last accepted PPS (or before the window) -> kHoldover, ns,
  /// (0, holdover_limit_ns]. 3 s: one missing pulse plus up to 1 s until its pair is delivered.
  std::int64_t holdover_after_ns = 3 * kNsPerSecond;
  /// Beyond this distance from the window the mapping is flagged holdover_exceeded (still
  /// returned), ns, >= holdover_after_ns. 60 s: a drift that wanders by holdover_drift_ppm
  /// costs at most 60 us there (4 mm at 70 m/s).
  std::int64_t holdover_limit_ns = 60 * kNsPerSecond;
  /// Largest believable |drift| of the host clock, ppm, (0, 1e5]. 500: crystal tolerance plus the
  /// 500 ppm NTP slew limit of CLOCK_MONOTONIC. Bounds the fitted drift, the gate of the second
  /// pair and the sigma of a one-pair (offset-only) mapping.
  double max_drift_ppm = 500.0;
  /// How far the drift may wander from the fitted value in holdover, ppm, [0, max_drift_ppm]:
  /// beyond holdover_after_ns outside the window it widens the gate for the next pair and makes
  /// sigma_ns grow linearly. 1 ppm: a few kelvin on an uncompensated crystal.
  double holdover_drift_ppm = 1.0;
};

/// One host time mapped to GPS time.
struct ClockMapping {
  GpsTime t_gps;  ///< mapped time (meaningful only when valid)
  ClockStatus status = ClockStatus::kNone;
  bool valid = false;              ///< false with no pairs, or a time too far to compute (overflow)
  bool holdover_exceeded = false;  ///< more than holdover_limit_ns outside the window
  DurationNs since_last_pps_ns = 0;  ///< t_mono - last accepted PPS edge, ns (negative before it)
  /// 1-sigma of the mapped time, ns: the fitted line's uncertainty at this time (from the residual
  /// scatter; with one pair max_drift_ppm times the distance to it), and in holdover
  /// holdover_drift_ppm times the time beyond holdover_after_ns (root sum square). The jitter of
  /// the query's own timestamp is not included.
  double sigma_ns = 0.0;
};

enum class PpsResult : std::uint8_t {
  kAccepted,            ///< in the window
  kRejectedOutlier,     ///< too far from the current line
  kRejectedOutOfOrder,  ///< t_mono or the GPS second not after the last accepted pair
  kRestarted,           ///< window reset after persistent disagreement; this pair is in the new one
};
const char* to_string(PpsResult result);

class ClockModel {
 public:
  /// Every add_pps() ends in exactly one of accepted, rejected_outlier, rejected_out_of_order
  /// and restarts (the pairs a restart takes over were counted as rejected when they came).
  struct Counters {
    std::uint64_t pps = 0;  ///< add_pps() calls
    std::uint64_t accepted = 0;
    std::uint64_t rejected_outlier = 0;
    std::uint64_t rejected_out_of_order = 0;
    std::uint64_t restarts = 0;
    std::uint64_t drift_clamped = 0;  ///< fits whose drift exceeded max_drift_ppm (clamped)
    std::uint64_t relabels = 0;       ///< forget_pairs() calls
  };

  /// Validates `config` and resets the model (state and counters).
  ConfigCheck configure(const ClockModelConfig& config);

  /// One PPS edge at host time `t_mono_ns` (CLOCK_MONOTONIC, ns) that marks GPS time
  /// `gps_second`. Cost: a refit of at most window_pairs pairs. Requires configure().
  PpsResult add_pps(std::int64_t t_mono_ns, GpsTime gps_second);

  /// GPS time of host time `t_mono_ns` (CLOCK_MONOTONIC, ns). Requires configure().
  [[nodiscard]] ClockMapping map(std::int64_t t_mono_ns) const;

  [[nodiscard]] const Counters& counters() const { return counters_; }
  /// Pairs in the window now, and how many of them the fit uses.
  [[nodiscard]] std::size_t window_size() const { return window_.size(); }
  [[nodiscard]] std::size_t fit_pairs() const { return fit_.n; }
  /// Fitted host drift (t_gps rate relative to t_mono, minus 1), ppm.
  [[nodiscard]] double drift_ppm() const { return fit_.drift * 1e6; }
  /// Scatter of the fit's pairs around the line (1-sigma; not below jitter_floor_ns while
  /// fewer than min_pairs_locked pairs are in the fit), ns.
  [[nodiscard]] double residual_sigma_ns() const { return fit_.sigma_ns; }

  /// Forgets all pairs and counters (keeps the configuration).
  void reset();
  /// Forgets all pairs but keeps the counters (Counters::relabels): the GPS labels they carry
  /// belong to a time line the receiver has left (its time jumped), so the next pair starts the
  /// fit afresh (kCoarse) instead of being rejected against the old line for
  /// restart_after_rejections seconds -- while edges were mapped onto the old line.
  void forget_pairs();

 private:
  struct Pair {
    std::int64_t t_mono_ns;
    std::int64_t t_gps_ns;
  };
  // The fitted line, relative to the anchor pair (the newest in the window):
  // t_gps = anchor_gps + dx + offset + drift * dx, dx = t_mono - anchor_mono.
  struct Fit {
    std::int64_t anchor_mono_ns = 0;
    std::int64_t anchor_gps_ns = 0;
    double offset_ns = 0.0;
    double drift = 0.0;
    std::size_t n = 0;               // pairs used (0: no fit)
    double mean_dx_ns = 0.0;         // of the pairs used
    double sxx = 0.0;                // sum of (dx - mean)^2 over the pairs used, ns^2
    double sigma_ns = 0.0;           // residual 1-sigma (>= jitter_floor_ns while coarse)
    double scale_ns = 0.0;           // robust scale of the outlier test, >= jitter_floor_ns
    std::int64_t first_mono_ns = 0;  // window span
    std::int64_t last_mono_ns = 0;
  };

  [[nodiscard]] const Pair& at(std::size_t i) const;  // i = 0 oldest
  void push(const Pair& pair);
  void refit();
  [[nodiscard]] bool predict(const Fit& fit, std::int64_t t_mono_ns, std::int64_t* t_gps_ns) const;
  [[nodiscard]] double line_sigma_ns(const Fit& fit, double dx_ns) const;
  [[nodiscard]] double wander_ns(std::int64_t outside_ns) const;
  PpsResult reject(const Pair& pair, PpsResult why);
  [[nodiscard]] bool candidates_agree() const;

  ClockModelConfig config_{};
  bool configured_ = false;
  Ring<Pair, capacity::kClockWindowPairs> window_;  // oldest first
  Fit fit_{};
  // Consecutive rejected pairs, in order: the seed of a restart.
  std::array<Pair, capacity::kClockWindowPairs> candidates_{};
  std::size_t candidate_count_ = 0;
  Counters counters_{};
};

}  // namespace georef::core
