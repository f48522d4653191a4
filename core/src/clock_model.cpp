#include "georef/core/clock_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "georef/core/contract.hpp"

namespace georef::core {
namespace {

constexpr double kMadToSigma = 1.4826;  // MAD of a normal distribution to its sigma
constexpr int kMaxFitIterations = 5;    // the inlier set settles in one or two
constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();

// a - b, saturated instead of overflowing (times far apart are far apart either way).
std::int64_t saturating_sub(std::int64_t a, std::int64_t b) {
  std::int64_t d = 0;
  if (__builtin_sub_overflow(a, b, &d)) return a > b ? kInt64Max : -kInt64Max;
  return d;
}

// Least squares y = offset + drift * dx over the pairs with use[i]; dx, y in ns relative to an
// anchor pair. Centred sums: dx spans up to a window of seconds (1e11 ns), y microseconds.
struct Line {
  double offset = 0.0;
  double drift = 0.0;
  double mean_dx = 0.0;
  double sxx = 0.0;
  double ssr = 0.0;  // sum of squared residuals of the pairs used
  std::size_t n = 0;
};

Line fit_line(const double* dx, const double* y, const bool* use, std::size_t count) {
  Line line;
  double sum_dx = 0.0;
  double sum_y = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    if (!use[i]) continue;
    sum_dx += dx[i];
    sum_y += y[i];
    ++line.n;
  }
  if (line.n == 0) return line;
  const double n = static_cast<double>(line.n);
  line.mean_dx = sum_dx / n;
  const double mean_y = sum_y / n;
  double sxy = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    if (!use[i]) continue;
    const double u = dx[i] - line.mean_dx;
    line.sxx += u * u;
    sxy += u * (y[i] - mean_y);
  }
  line.drift = line.sxx > 0.0 ? sxy / line.sxx : 0.0;
  line.offset = mean_y - line.drift * line.mean_dx;
  return line;
}

void set_ssr(Line* line, const double* dx, const double* y, const bool* use, std::size_t count) {
  line->ssr = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    if (!use[i]) continue;
    const double r = y[i] - (line->offset + line->drift * dx[i]);
    line->ssr += r * r;
  }
}

}  // namespace

const char* to_string(ClockStatus status) {
  switch (status) {
    case ClockStatus::kNone:
      return "none";
    case ClockStatus::kCoarse:
      return "coarse";
    case ClockStatus::kLocked:
      return "locked";
    case ClockStatus::kHoldover:
      return "holdover";
  }
  return "unknown";
}

const char* to_string(PpsResult result) {
  switch (result) {
    case PpsResult::kAccepted:
      return "accepted";
    case PpsResult::kRejectedOutlier:
      return "rejected-outlier";
    case PpsResult::kRejectedOutOfOrder:
      return "rejected-out-of-order";
    case PpsResult::kRestarted:
      return "restarted";
  }
  return "unknown";
}

ConfigCheck ClockModel::configure(const ClockModelConfig& config) {
  const ClockModelConfig& c = config;
  if (c.window_pairs < 2 || c.window_pairs > capacity::kClockWindowPairs) {
    return ConfigCheck::invalid("clock.window_pairs", ">= 2 and <= capacity::kClockWindowPairs");
  }
  if (c.min_pairs_locked < 2 || c.min_pairs_locked > c.window_pairs) {
    return ConfigCheck::invalid("clock.min_pairs_locked", ">= 2 and <= window_pairs");
  }
  if (c.jitter_floor_ns < 1 || c.jitter_floor_ns > 100'000'000) {
    return ConfigCheck::invalid("clock.jitter_floor_ns", ">= 1 and <= 1e8 (100 ms)");
  }
  if (!(c.outlier_factor > 1.0 && c.outlier_factor <= 100.0)) {
    return ConfigCheck::invalid("clock.outlier_factor", "> 1 and <= 100");
  }
  if (c.restart_after_rejections < 2 || c.restart_after_rejections > c.window_pairs) {
    return ConfigCheck::invalid("clock.restart_after_rejections", ">= 2 and <= window_pairs");
  }
  if (c.holdover_after_ns <= 0) return ConfigCheck::invalid("clock.holdover_after_ns", "> 0");
  if (c.holdover_limit_ns < c.holdover_after_ns) {
    return ConfigCheck::invalid("clock.holdover_limit_ns", ">= holdover_after_ns");
  }
  if (!(c.max_drift_ppm > 0.0 && c.max_drift_ppm <= 1e5)) {
    return ConfigCheck::invalid("clock.max_drift_ppm", "> 0 and <= 1e5");
  }
  if (!(c.holdover_drift_ppm >= 0.0 && c.holdover_drift_ppm <= c.max_drift_ppm)) {
    return ConfigCheck::invalid("clock.holdover_drift_ppm", ">= 0 and <= max_drift_ppm");
  }
  config_ = config;
  configured_ = true;
  reset();
  return ConfigCheck::valid();
}

void ClockModel::reset() {
  window_.clear();
  fit_ = Fit{};
  candidate_count_ = 0;
  counters_ = Counters{};
}

void ClockModel::forget_pairs() {
  GEOREF_EXPECTS(configured_);
  window_.clear();
  fit_ = Fit{};
  candidate_count_ = 0;
  ++counters_.relabels;
}

const ClockModel::Pair& ClockModel::at(std::size_t i) const {
  return window_[i];
}

void ClockModel::push(const Pair& pair) {
  window_.push_back_evicting(pair, config_.window_pairs);
}

void ClockModel::refit() {
  const Pair& anchor = at(window_.size() - 1);
  const double floor_ns = static_cast<double>(config_.jitter_floor_ns);
  Fit fit;
  fit.anchor_mono_ns = anchor.t_mono_ns;
  fit.anchor_gps_ns = anchor.t_gps_ns;
  fit.first_mono_ns = at(0).t_mono_ns;
  fit.last_mono_ns = anchor.t_mono_ns;
  fit.sigma_ns = floor_ns;
  fit.scale_ns = floor_ns;
  fit.n = 1;
  if (window_.size() == 1) {  // offset only: the anchor itself, drift assumed 0
    fit_ = fit;
    return;
  }
  // Integer differences first: exact, and small enough for a double to hold to the ns.
  std::array<double, capacity::kClockWindowPairs> dx{};
  std::array<double, capacity::kClockWindowPairs> y{};
  std::array<bool, capacity::kClockWindowPairs> use{};
  for (std::size_t i = 0; i < window_.size(); ++i) {
    const std::int64_t d_mono = at(i).t_mono_ns - anchor.t_mono_ns;
    dx[i] = static_cast<double>(d_mono);
    y[i] = static_cast<double>((at(i).t_gps_ns - anchor.t_gps_ns) - d_mono);
    use[i] = true;
  }
  Line line = fit_line(dx.data(), y.data(), use.data(), window_.size());
  double scale = floor_ns;
  for (int iteration = 0; iteration < kMaxFitIterations; ++iteration) {
    // Robust scale: the median absolute residual of all pairs, so outliers cannot inflate it.
    std::array<double, capacity::kClockWindowPairs> abs_r{};
    for (std::size_t i = 0; i < window_.size(); ++i) {
      abs_r[i] = std::fabs(y[i] - (line.offset + line.drift * dx[i]));
    }
    std::array<double, capacity::kClockWindowPairs> sorted = abs_r;
    const std::size_t mid = window_.size() / 2;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid),
                     sorted.begin() + static_cast<std::ptrdiff_t>(window_.size()));
    scale = std::max(kMadToSigma * sorted[mid], floor_ns);
    const double threshold = config_.outlier_factor * scale;
    std::array<bool, capacity::kClockWindowPairs> next{};
    std::size_t kept = 0;
    for (std::size_t i = 0; i < window_.size(); ++i) {
      next[i] = abs_r[i] <= threshold;
      kept += next[i] ? 1 : 0;
    }
    if (kept < 2 || next == use) break;
    use = next;
    line = fit_line(dx.data(), y.data(), use.data(), window_.size());
  }
  const double max_drift = config_.max_drift_ppm * 1e-6;
  if (std::fabs(line.drift) > max_drift) {
    // Impossible for a real clock: keep the line through the centroid with the bounded slope.
    const double mean_y = line.offset + line.drift * line.mean_dx;
    line.drift = std::clamp(line.drift, -max_drift, max_drift);
    line.offset = mean_y - line.drift * line.mean_dx;
    ++counters_.drift_clamped;
  }
  set_ssr(&line, dx.data(), y.data(), use.data(), window_.size());
  fit.offset_ns = line.offset;
  fit.drift = line.drift;
  fit.n = line.n;
  fit.mean_dx_ns = line.mean_dx;
  fit.sxx = line.sxx;
  fit.scale_ns = scale;
  // Below min_pairs_locked the scatter is too poorly known to go under the floor.
  const double measured =
      line.n > 2 ? std::sqrt(line.ssr / static_cast<double>(line.n - 2)) : floor_ns;
  fit.sigma_ns = line.n < config_.min_pairs_locked ? std::max(measured, floor_ns) : measured;
  fit_ = fit;
}

bool ClockModel::predict(const Fit& fit, std::int64_t t_mono_ns, std::int64_t* t_gps_ns) const {
  std::int64_t dx = 0;
  if (__builtin_sub_overflow(t_mono_ns, fit.anchor_mono_ns, &dx)) return false;
  const double correction = fit.offset_ns + fit.drift * static_cast<double>(dx);
  if (!(std::fabs(correction) < 4e18)) return false;
  std::int64_t t = 0;
  if (__builtin_add_overflow(fit.anchor_gps_ns, dx, &t)) return false;
  return !__builtin_add_overflow(t, static_cast<std::int64_t>(std::llround(correction)), t_gps_ns);
}

double ClockModel::line_sigma_ns(const Fit& fit, double dx_ns) const {
  if (fit.n < 2) {  // offset only: the unknown drift may be anything up to the bound
    const double drift_ns = config_.max_drift_ppm * 1e-6 * dx_ns;
    return std::sqrt(fit.sigma_ns * fit.sigma_ns + drift_ns * drift_ns);
  }
  const double u = dx_ns - fit.mean_dx_ns;
  return fit.sigma_ns * std::sqrt(1.0 / static_cast<double>(fit.n) + u * u / fit.sxx);
}

double ClockModel::wander_ns(std::int64_t outside_ns) const {
  // Within holdover_after_ns the fitted drift holds (a crystal wanders by ppb in seconds, which
  // the line's own sigma covers); beyond it the drift may be off by holdover_drift_ppm.
  const std::int64_t beyond =
      std::max(saturating_sub(outside_ns, config_.holdover_after_ns), std::int64_t{0});
  return config_.holdover_drift_ppm * 1e-6 * static_cast<double>(beyond);
}

PpsResult ClockModel::add_pps(std::int64_t t_mono_ns, GpsTime gps_second) {
  GEOREF_EXPECTS(configured_);
  ++counters_.pps;
  const Pair pair{t_mono_ns, gps_second.ns};
  if (window_.size() == 0) {
    push(pair);
    refit();
    ++counters_.accepted;
    return PpsResult::kAccepted;
  }
  const Pair& last = at(window_.size() - 1);
  if (pair.t_mono_ns <= last.t_mono_ns || pair.t_gps_ns <= last.t_gps_ns) {
    return reject(pair, PpsResult::kRejectedOutOfOrder);
  }
  std::int64_t predicted = 0;
  if (!predict(fit_, pair.t_mono_ns, &predicted)) return reject(pair, PpsResult::kRejectedOutlier);
  const double residual = static_cast<double>(saturating_sub(pair.t_gps_ns, predicted));
  const double line =
      line_sigma_ns(fit_, static_cast<double>(pair.t_mono_ns - fit_.anchor_mono_ns));
  const double gate =
      config_.outlier_factor * std::sqrt(fit_.scale_ns * fit_.scale_ns + line * line) +
      wander_ns(saturating_sub(pair.t_mono_ns, last.t_mono_ns));
  if (std::fabs(residual) > gate) return reject(pair, PpsResult::kRejectedOutlier);
  push(pair);
  refit();
  candidate_count_ = 0;
  ++counters_.accepted;
  return PpsResult::kAccepted;
}

PpsResult ClockModel::reject(const Pair& pair, PpsResult why) {
  // Only an unbroken, ordered run of rejections can be a new clock.
  if (candidate_count_ > 0) {
    const Pair& previous = candidates_[candidate_count_ - 1];
    if (pair.t_mono_ns <= previous.t_mono_ns || pair.t_gps_ns <= previous.t_gps_ns) {
      candidate_count_ = 0;
    }
  }
  if (candidate_count_ == config_.restart_after_rejections) {
    std::copy(candidates_.begin() + 1,
              candidates_.begin() + static_cast<std::ptrdiff_t>(candidate_count_),
              candidates_.begin());
    --candidate_count_;
  }
  candidates_[candidate_count_++] = pair;
  if (candidate_count_ == config_.restart_after_rejections && candidates_agree()) {
    window_.clear();
    for (std::size_t i = 0; i < candidate_count_; ++i) window_.push_back(candidates_[i]);
    candidate_count_ = 0;
    refit();
    ++counters_.restarts;
    return PpsResult::kRestarted;
  }
  if (why == PpsResult::kRejectedOutOfOrder) {
    ++counters_.rejected_out_of_order;
  } else {
    ++counters_.rejected_outlier;
  }
  return why;
}

bool ClockModel::candidates_agree() const {
  const Pair& anchor = candidates_[candidate_count_ - 1];
  std::array<double, capacity::kClockWindowPairs> dx{};
  std::array<double, capacity::kClockWindowPairs> y{};
  std::array<bool, capacity::kClockWindowPairs> use{};
  for (std::size_t i = 0; i < candidate_count_; ++i) {
    const std::int64_t d_mono = candidates_[i].t_mono_ns - anchor.t_mono_ns;
    dx[i] = static_cast<double>(d_mono);
    y[i] = static_cast<double>(
        saturating_sub(saturating_sub(candidates_[i].t_gps_ns, anchor.t_gps_ns), d_mono));
    use[i] = true;
  }
  const Line line = fit_line(dx.data(), y.data(), use.data(), candidate_count_);
  if (std::fabs(line.drift) > config_.max_drift_ppm * 1e-6) return false;
  // The jitter of the PPS does not change with the clock: the window's scale still applies.
  const double threshold = config_.outlier_factor * fit_.scale_ns;
  for (std::size_t i = 0; i < candidate_count_; ++i) {
    if (std::fabs(y[i] - (line.offset + line.drift * dx[i])) > threshold) return false;
  }
  return true;
}

ClockMapping ClockModel::map(std::int64_t t_mono_ns) const {
  GEOREF_EXPECTS(configured_);
  ClockMapping m;
  if (fit_.n == 0) return m;
  m.since_last_pps_ns = saturating_sub(t_mono_ns, fit_.last_mono_ns);
  // Distance outside the window's span, on either side.
  const std::int64_t outside = std::max(
      {m.since_last_pps_ns, saturating_sub(fit_.first_mono_ns, t_mono_ns), std::int64_t{0}});
  m.status = outside > config_.holdover_after_ns ? ClockStatus::kHoldover
             : fit_.n < config_.min_pairs_locked ? ClockStatus::kCoarse
                                                 : ClockStatus::kLocked;
  m.holdover_exceeded = outside > config_.holdover_limit_ns;
  std::int64_t t_gps_ns = 0;
  m.valid = predict(fit_, t_mono_ns, &t_gps_ns);
  m.t_gps = GpsTime::from_ns(t_gps_ns);
  const double line =
      line_sigma_ns(fit_, static_cast<double>(saturating_sub(t_mono_ns, fit_.anchor_mono_ns)));
  const double wander = wander_ns(outside);
  m.sigma_ns = std::sqrt(line * line + wander * wander);
  return m;
}

}  // namespace georef::core
