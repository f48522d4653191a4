#include "georef/host/tagging/live_pairing.hpp"

#include <algorithm>

namespace georef::host::tagging {

LivePairing::LivePairing(LivePairingOptions options)
    : options_(options), mode_(options.pairing.mode) {
  options_.window = std::max<std::size_t>(options_.window, 16);
}

std::optional<std::size_t> LivePairing::add_exposure(double utc_s,
                                                     std::optional<std::int64_t> pulse_host_ns) {
  if (!exposure_utc_s_.empty() && !(utc_s > exposure_utc_s_.back())) return std::nullopt;
  exposure_utc_s_.push_back(utc_s);
  // Kept non-decreasing (an unknown time takes its predecessor's) for the binary search below.
  const std::int64_t previous = pulse_host_ns_.empty() ? INT64_MIN : pulse_host_ns_.back();
  pulse_host_ns_.push_back(std::max(previous, pulse_host_ns.value_or(INT64_MIN)));
  file_of_exposure_.emplace_back();
  return exposure_utc_s_.size() - 1;
}

std::size_t LivePairing::add_file(std::optional<double> time_s,
                                  std::optional<std::int64_t> arrival_host_ns) {
  arrival_host_ns_.push_back(arrival_host_ns.value_or(INT64_MAX));
  if (mode_ == PairingMode::automatic) {
    mode_ = time_s ? PairingMode::time : PairingMode::sequence;
  }
  file_time_s_.push_back(time_s);
  exposure_of_file_.emplace_back();
  return file_time_s_.size() - 1;
}

std::vector<LiveChange> LivePairing::update(std::optional<std::int64_t> now_host_ns) {
  std::vector<LiveChange> changes;
  waiting_ = 0;
  next_settle_ns_ = INT64_MAX;
  const auto settled = [&](std::size_t f) {
    if (!now_host_ns || arrival_host_ns_[f] == INT64_MAX) return true;
    const bool ok = arrival_host_ns_[f] <= *now_host_ns - options_.settle_ns;
    if (!ok) {
      ++waiting_;
      next_settle_ns_ = std::min(next_settle_ns_, arrival_host_ns_[f] + options_.settle_ns);
    }
    return ok;
  };
  const std::size_t n_exposures = exposure_utc_s_.size();
  const std::size_t n_files = file_time_s_.size();
  const auto assign = [&](std::size_t file, std::optional<std::size_t> exposure) {
    const std::optional<std::size_t> before = exposure_of_file_[file];
    if (before == exposure) return;
    if (before) {
      ++repairs_;
      if (file_of_exposure_[*before] == file) file_of_exposure_[*before].reset();
    }
    exposure_of_file_[file] = exposure;
    if (exposure) file_of_exposure_[*exposure] = file;
    changes.push_back({file, exposure, before});
  };

  if (mode_ == PairingMode::sequence) {
    std::size_t f = first_file_;
    for (; f < n_files && f < n_exposures && settled(f); ++f) assign(f, f);
    first_file_ = f;
    first_exposure_ = first_file_;
    return changes;
  }
  if (mode_ != PairingMode::time) return changes;  // no file yet

  // What is in play: the window's files with a time stamp (in capture order, arrival order
  // breaking ties) that do not hold an exposure older than the window, and the window's
  // exposures that no file outside play holds. Pairs across the window's edge are frozen.
  const auto file_in_play = [&](std::size_t f) {
    return f >= first_file_ && file_time_s_[f] &&
           !(exposure_of_file_[f] && *exposure_of_file_[f] < first_exposure_);
  };
  std::vector<std::size_t> files;
  for (std::size_t f = first_file_; f < n_files; ++f) {
    if (file_in_play(f) && settled(f)) files.push_back(f);
  }
  std::stable_sort(files.begin(), files.end(), [&](std::size_t a, std::size_t b) {
    return *file_time_s_[a] < *file_time_s_[b];
  });
  std::vector<std::size_t> exposures;
  std::vector<double> te;
  std::vector<std::int64_t> pulses;
  for (std::size_t e = first_exposure_; e < n_exposures; ++e) {
    if (const auto holder = file_of_exposure_[e]; holder && !file_in_play(*holder)) continue;
    exposures.push_back(e);
    te.push_back(exposure_utc_s_[e]);
    pulses.push_back(pulse_host_ns_[e]);
  }
  if (te.empty() || files.empty()) {
    trim_window();
    return changes;
  }
  std::vector<std::optional<double>> tf;
  std::vector<std::size_t> exposures_before;
  tf.reserve(files.size());
  exposures_before.reserve(files.size());
  for (const std::size_t f : files) {
    tf.push_back(file_time_s_[f]);
    exposures_before.push_back(static_cast<std::size_t>(
        std::upper_bound(pulses.begin(), pulses.end(), arrival_host_ns_[f]) - pulses.begin()));
  }
  PairingOptions pairing = options_.pairing;
  pairing.mode = PairingMode::time;
  PairingResult r;
  try {
    r = pair_exposures(te, tf, pairing, exposures_before);
  } catch (const PairingError&) {
    trim_window();
    return changes;  // no agreeing clock yet: keep what was paired
  }
  last_ = r;
  // Unpair first what moved, then pair: an exposure is never held by two files.
  std::vector<std::optional<std::size_t>> now(files.size());
  for (std::size_t k = 0; k < files.size(); ++k) {
    if (r.exposure_of_file[k]) now[k] = exposures[*r.exposure_of_file[k]];
  }
  for (std::size_t k = 0; k < files.size(); ++k) {
    if (exposure_of_file_[files[k]] != now[k] && !now[k]) assign(files[k], std::nullopt);
  }
  for (std::size_t k = 0; k < files.size(); ++k) {
    if (!now[k] || exposure_of_file_[files[k]] == now[k]) continue;
    // The exposure's previous file (if any) lost it in this pairing: it is re-assigned in this
    // loop or was unpaired above; unpair it here in case its new pair comes later in the loop.
    if (const auto holder = file_of_exposure_[*now[k]]; holder && *holder != files[k]) {
      assign(*holder, std::nullopt);
    }
    assign(files[k], now[k]);
  }
  // A file re-paired in this update reports one change: its first and last state.
  std::vector<LiveChange> merged;
  for (const LiveChange& c : changes) {
    auto it = std::find_if(merged.begin(), merged.end(),
                           [&](const LiveChange& m) { return m.file == c.file; });
    if (it == merged.end()) {
      merged.push_back(c);
    } else {
      it->exposure = c.exposure;
    }
  }
  merged.erase(std::remove_if(merged.begin(), merged.end(),
                              [](const LiveChange& c) { return c.exposure == c.previously; }),
               merged.end());
  trim_window();
  return merged;
}

void LivePairing::trim_window() {
  const std::size_t w = options_.window;
  first_exposure_ =
      std::max(first_exposure_, exposure_utc_s_.size() > w ? exposure_utc_s_.size() - w : 0);
  first_file_ = std::max(first_file_, file_time_s_.size() > w ? file_time_s_.size() - w : 0);
}

std::optional<std::size_t> LivePairing::exposure_of_file(std::size_t file) const {
  return file < exposure_of_file_.size() ? exposure_of_file_[file] : std::nullopt;
}

std::optional<std::size_t> LivePairing::file_of_exposure(std::size_t exposure) const {
  return exposure < file_of_exposure_.size() ? file_of_exposure_[exposure] : std::nullopt;
}

LiveCounts LivePairing::counts() const {
  LiveCounts c;
  c.exposures = exposure_utc_s_.size();
  c.files = file_time_s_.size();
  c.repairs = repairs_;
  std::size_t last_paired_exposure = 0, last_paired_file = 0;
  bool any = false;
  for (std::size_t f = 0; f < c.files; ++f) {
    if (!exposure_of_file_[f]) continue;
    ++c.paired;
    any = true;
    last_paired_file = f;
    last_paired_exposure = std::max(last_paired_exposure, *exposure_of_file_[f]);
  }
  if (!any) {
    // Nothing paired yet: only files that can never pair are known to be without exposure.
    if (mode_ == PairingMode::time) {
      for (const auto& t : file_time_s_) c.files_without_exposure += t ? 0 : 1;
    }
    return c;
  }
  for (std::size_t e = 0; e < last_paired_exposure; ++e) {
    c.exposures_without_file += file_of_exposure_[e] ? 0 : 1;
  }
  for (std::size_t f = 0; f < c.files; ++f) {
    if (exposure_of_file_[f]) continue;
    const bool untimed = mode_ == PairingMode::time && !file_time_s_[f];
    if (untimed || f < last_paired_file) ++c.files_without_exposure;
  }
  return c;
}

}  // namespace georef::host::tagging
