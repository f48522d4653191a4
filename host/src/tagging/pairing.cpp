#include "georef/host/tagging/pairing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace georef::host::tagging {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", s);
  return buf;
}

PairingResult pair_in_sequence(std::size_t n, std::size_t m) {
  if (n != m) {
    throw PairingError("pairing in sequence needs as many image files as exposures (" +
                       std::to_string(m) + " files, " + std::to_string(n) +
                       " exposures): skipped frames or extra files need --match time");
  }
  PairingResult r;
  r.mode_used = PairingMode::sequence;
  r.file_of_exposure.resize(n);
  r.exposure_of_file.resize(m);
  for (std::size_t i = 0; i < n; ++i) {
    r.file_of_exposure[i] = i;
    r.exposure_of_file[i] = i;
  }
  r.pairs = n;
  return r;
}

// The clock model t_file = te + a + b (te - te0).
struct Clock {
  double te0 = 0.0;
  double a = 0.0;
  double b = 0.0;
  [[nodiscard]] double predict(double te) const { return te + a + b * (te - te0); }
};

// Candidate clock offsets: the differences of files and exposures near each other in order
// (within `reach` places of the file's proportional position), sorted; every window of width
// 2 tol that holds many of them is a candidate (its median), the fullest first, up to one per
// place of reach and none within tol of a fuller one. A camera clock unknown to more than an
// interval makes every shift of the files look alike in such a vote: the true offset is one of
// the candidates, and the alignment's residuals tell which.
std::vector<double> candidate_offsets(const std::vector<double>& te, const std::vector<double>& tf,
                                      double tol) {
  const std::size_t n = te.size();
  const std::size_t m = tf.size();
  const std::size_t reach = std::max<std::size_t>(30, (n > m ? n - m : m - n) + 20);
  std::vector<double> diffs;
  diffs.reserve(m * (2 * reach + 1));
  for (std::size_t j = 0; j < m; ++j) {
    const double place =
        m > 1 ? static_cast<double>(j) * static_cast<double>(n - 1) / static_cast<double>(m - 1)
              : 0.0;
    const auto centre = static_cast<std::size_t>(std::llround(place));
    const std::size_t lo = centre > reach ? centre - reach : 0;
    const std::size_t hi = std::min(n, centre + reach + 1);
    for (std::size_t i = lo; i < hi; ++i) diffs.push_back(tf[j] - te[i]);
  }
  std::sort(diffs.begin(), diffs.end());
  struct Window {
    std::size_t lo, count;
  };
  std::vector<Window> windows;
  for (std::size_t lo = 0, hi = 0; lo < diffs.size(); ++lo) {
    while (hi < diffs.size() && diffs[hi] - diffs[lo] <= 2.0 * tol) ++hi;
    windows.push_back({lo, hi - lo});
  }
  std::stable_sort(windows.begin(), windows.end(),
                   [](const Window& x, const Window& y) { return x.count > y.count; });
  std::vector<double> offsets;
  for (const Window& w : windows) {
    if (offsets.size() >= 2 * reach + 1) break;
    const auto first = diffs.begin() + static_cast<std::ptrdiff_t>(w.lo);
    const double offset =
        median(std::vector<double>(first, first + static_cast<std::ptrdiff_t>(w.count)));
    if (std::none_of(offsets.begin(), offsets.end(),
                     [&](double o) { return std::fabs(o - offset) < tol; })) {
      offsets.push_back(offset);
    }
  }
  return offsets;
}

// Least-squares offset and drift of the files nearest to each predicted time.
Clock refine_clock(const std::vector<double>& te, const std::vector<double>& tf, Clock clock,
                   double tol) {
  for (int iteration = 0; iteration < 3; ++iteration) {
    double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (double t : te) {
      const double p = clock.predict(t);
      const auto it = std::lower_bound(tf.begin(), tf.end(), p - tol);
      if (it == tf.end() || *it > p + tol) continue;
      const double x = t - clock.te0;
      const double y = *it - t;
      s1 += 1;
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
    }
    if (s1 < 1) break;
    const double var_x = sxx / s1 - (sx / s1) * (sx / s1);
    // Drift only over a span long enough to show it (a minute and more, three pairs and more).
    if (s1 >= 3 && var_x > 900.0) {
      clock.b = (sxy / s1 - (sx / s1) * (sy / s1)) / var_x;
      clock.a = sy / s1 - clock.b * sx / s1;
    } else {
      clock.b = 0.0;
      clock.a = sy / s1;
    }
  }
  return clock;
}

// The robust scale (1.4826 MAD) of the residuals of the files nearest to their predicted times,
// within tol; infinity with fewer than 3.
double residual_scale(const std::vector<double>& te, const std::vector<double>& tf,
                      const Clock& clock, double tol) {
  std::vector<double> abs_r;
  for (double t : te) {
    const double p = clock.predict(t);
    auto it = std::lower_bound(tf.begin(), tf.end(), p - tol);
    double nearest = std::numeric_limits<double>::infinity();
    for (; it != tf.end() && *it <= p + tol; ++it) nearest = std::min(nearest, std::fabs(*it - p));
    if (std::isfinite(nearest)) abs_r.push_back(nearest);
  }
  if (abs_r.size() < 3) return std::numeric_limits<double>::infinity();
  return 1.4826 * median(abs_r);
}

struct Alignment {
  double score = -1.0;                                     // summed weights of the pairs
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // (exposure, file), increasing
};

// The candidate pairs (|residual| <= tol) and their weights 2 - (r / tol)^2 (> 1): the alignment
// that maximises the summed weight of non-crossing pairs is the one of least cost (squared
// residuals plus 1 for every element left unpaired).
Alignment align(const std::vector<double>& te, const std::vector<double>& tf, const Clock& clock,
                double tol, const std::vector<std::size_t>* exposures_before_file) {
  struct Edge {
    std::size_t i, j;
    double weight;
  };
  std::vector<Edge> edges;
  for (std::size_t i = 0; i < te.size(); ++i) {
    const double p = clock.predict(te[i]);
    for (auto it = std::lower_bound(tf.begin(), tf.end(), p - tol);
         it != tf.end() && *it <= p + tol; ++it) {
      const auto j = static_cast<std::size_t>(it - tf.begin());
      if (exposures_before_file != nullptr && i >= (*exposures_before_file)[j]) continue;
      const double q = (*it - p) / tol;
      edges.push_back({i, j, 2.0 - q * q});
    }
  }
  Alignment out;
  if (edges.empty()) return out;
  // Weighted longest increasing chain (i and j both strictly increasing): edges by i, and within
  // one i by decreasing j so that two edges of one exposure never chain; a Fenwick tree over j
  // holds the best chain ending below each j.
  std::sort(edges.begin(), edges.end(),
            [](const Edge& x, const Edge& y) { return x.i != y.i ? x.i < y.i : x.j > y.j; });
  const std::size_t m = tf.size();
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<double> tree_value(m + 1, 0.0);
  std::vector<std::size_t> tree_edge(m + 1, kNone);
  std::vector<double> best(edges.size());
  std::vector<std::size_t> previous(edges.size(), kNone);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    double prefix = 0.0;
    std::size_t from = kNone;
    for (std::size_t k = edges[e].j; k > 0; k -= k & (~k + 1)) {  // files 0 .. j-1
      if (tree_edge[k] != kNone && tree_value[k] > prefix) {
        prefix = tree_value[k];
        from = tree_edge[k];
      }
    }
    best[e] = prefix + edges[e].weight;
    previous[e] = from;
    for (std::size_t k = edges[e].j + 1; k <= m; k += k & (~k + 1)) {
      if (tree_edge[k] == kNone || best[e] > tree_value[k]) {
        tree_value[k] = best[e];
        tree_edge[k] = e;
      }
    }
  }
  std::size_t last = 0;
  for (std::size_t e = 1; e < edges.size(); ++e) {
    if (best[e] > best[last]) last = e;
  }
  out.score = best[last];
  for (std::size_t e = last; e != kNone; e = previous[e])
    out.pairs.emplace_back(edges[e].i, edges[e].j);
  std::reverse(out.pairs.begin(), out.pairs.end());
  return out;
}

PairingResult pair_in_time(const std::vector<double>& te, const std::vector<double>& tf,
                           double tolerance_s,
                           const std::vector<std::size_t>* exposures_before_file) {
  const std::size_t n = te.size();
  const std::size_t m = tf.size();
  PairingResult r;
  r.mode_used = PairingMode::time;
  r.file_of_exposure.assign(n, std::nullopt);
  r.exposure_of_file.assign(m, std::nullopt);
  if (n == 0 || m == 0) return r;
  double tol = tolerance_s;
  if (tol <= 0.0) {
    std::vector<double> intervals;
    for (std::size_t i = 1; i < n; ++i) intervals.push_back(te[i] - te[i - 1]);
    tol = std::max(0.6, intervals.empty() ? 0.6 : 0.4 * median(intervals));
  }
  r.tolerance_s = tol;
  // Every candidate offset, refined to its clock. The true one explains the time stamps to
  // their own precision (10 ms with sub-seconds, 0.3 s for whole seconds), a wrong shift only to
  // the irregularity of the intervals: the alignments are made with a tolerance of 4 times the
  // smallest residual scale among the candidates (within [0.05 s, tol]), and the best wins.
  std::vector<Clock> clocks;
  double smallest_scale = std::numeric_limits<double>::infinity();
  for (const double offset : candidate_offsets(te, tf, tol)) {
    Clock clock;
    clock.te0 = te.front();
    clock.a = offset;
    clock = refine_clock(te, tf, clock, tol);
    // Offsets that refine to the same clock need no second alignment.
    if (std::any_of(clocks.begin(), clocks.end(),
                    [&](const Clock& c) { return std::fabs(c.a - clock.a) < 1e-6; })) {
      continue;
    }
    clocks.push_back(clock);
    smallest_scale = std::min(smallest_scale, residual_scale(te, tf, clock, tol));
  }
  const double tau =
      std::isfinite(smallest_scale) ? std::clamp(4.0 * smallest_scale, 0.05, tol) : tol;
  r.tolerance_s = tau;
  Alignment best;
  Clock best_clock;
  for (const Clock& clock : clocks) {
    Alignment a = align(te, tf, clock, tau, exposures_before_file);
    if (a.score > best.score) {
      best = std::move(a);
      best_clock = clock;
    }
  }
  if (best.pairs.empty()) {
    throw PairingError(
        "no clock offset makes the image time stamps agree with the exposures "
        "(tolerance " +
        seconds_text(tau) + "): wrong images, or --match sequence");
  }
  double sum_r2 = 0.0;
  for (const auto& [i, j] : best.pairs) {
    r.file_of_exposure[i] = j;
    r.exposure_of_file[j] = i;
    const double res = tf[j] - best_clock.predict(te[i]);
    sum_r2 += res * res;
  }
  r.pairs = best.pairs.size();
  r.clock_offset_s = best_clock.a;
  r.clock_drift_ppm = best_clock.b * 1e6;
  r.residual_rms_s = std::sqrt(sum_r2 / static_cast<double>(r.pairs));
  return r;
}

}  // namespace

namespace {

PairingResult pair(const std::vector<double>& exposure_utc_s,
                   const std::vector<std::optional<double>>& file_time_s,
                   const PairingOptions& options,
                   const std::vector<std::size_t>* exposures_before_file) {
  for (std::size_t i = 1; i < exposure_utc_s.size(); ++i) {
    if (!(exposure_utc_s[i] > exposure_utc_s[i - 1])) {
      throw PairingError("exposure " + std::to_string(i + 1) +
                         ": times must increase (the EO in event order)");
    }
  }
  const bool all_timed = std::all_of(file_time_s.begin(), file_time_s.end(),
                                     [](const std::optional<double>& t) { return t.has_value(); });
  PairingMode mode = options.mode;
  if (mode == PairingMode::automatic) {
    mode = all_timed && !file_time_s.empty() ? PairingMode::time : PairingMode::sequence;
  }
  if (mode == PairingMode::sequence)
    return pair_in_sequence(exposure_utc_s.size(), file_time_s.size());
  if (!all_timed) {
    throw PairingError(
        "pairing in time needs a capture time (EXIF DateTimeOriginal) in every image");
  }
  std::vector<double> tf;
  tf.reserve(file_time_s.size());
  for (const auto& t : file_time_s) tf.push_back(*t);
  if (!std::is_sorted(tf.begin(), tf.end())) {
    throw PairingError("image files must be given in capture-time order");
  }
  return pair_in_time(exposure_utc_s, tf, options.tolerance_s, exposures_before_file);
}

}  // namespace

PairingResult pair_exposures(const std::vector<double>& exposure_utc_s,
                             const std::vector<std::optional<double>>& file_time_s,
                             const PairingOptions& options) {
  return pair(exposure_utc_s, file_time_s, options, nullptr);
}

PairingResult pair_exposures(const std::vector<double>& exposure_utc_s,
                             const std::vector<std::optional<double>>& file_time_s,
                             const PairingOptions& options,
                             const std::vector<std::size_t>& exposures_before_file) {
  if (exposures_before_file.size() != file_time_s.size()) {
    throw PairingError("exposures_before_file: one count per file expected");
  }
  return pair(exposure_utc_s, file_time_s, options, &exposures_before_file);
}

}  // namespace georef::host::tagging
