// Pairing in flight (host/tagging/live_pairing.hpp): exposures and files arrive interleaved in
// host time, as georefd's [images] sees them, and the pairing is updated after each arrival.
// The truth is known by construction (which pulse made which file); at the end every file must
// have its own exposure, and the updates on the way must not rewrite tags again and again.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "georef/host/tagging/live_pairing.hpp"

namespace {

using georef::host::tagging::LiveCounts;
using georef::host::tagging::LivePairing;
using georef::host::tagging::LivePairingOptions;
using georef::host::tagging::PairingMode;

struct Flight {
  // By pulse: its UTC (s), its host time (ns); whether the camera wrote a file for it.
  std::vector<double> pulse_utc_s;
  std::vector<std::int64_t> pulse_host_ns;
  // The arrivals in host order: an EO record (exposure) or a file.
  struct Arrival {
    std::int64_t host_ns = 0;
    bool is_file = false;
    std::size_t pulse = 0;           // exposure: its pulse; file: the pulse that made it
    bool test_shot = false;          // a file no pulse made
    std::optional<double> camera_s;  // file: its time stamp
  };
  std::vector<Arrival> arrivals;
};

struct FlightSpec {
  std::size_t pulses = 300;
  double interval_s = 1.0;
  double interval_jitter_s = 0.0;  // uniform +-
  double clock_offset_s = 7203.25;
  double drift_ppm = 30.0;
  double eo_delay_s = 0.05;       // EO record after the pulse
  double file_delay_min_s = 0.3;  // file after the pulse
  double file_delay_max_s = 1.5;
  std::vector<std::size_t> skipped;  // pulses without a file
  std::vector<std::size_t> test_shots_after;
  double stamp_noise_s = 0.002;
  unsigned seed = 1;
};

Flight make_flight(const FlightSpec& spec) {
  Flight f;
  std::mt19937 rng(spec.seed);
  std::uniform_real_distribution<double> jitter(-spec.interval_jitter_s, spec.interval_jitter_s);
  std::uniform_real_distribution<double> file_delay(spec.file_delay_min_s, spec.file_delay_max_s);
  std::normal_distribution<double> stamp_noise(0.0, spec.stamp_noise_s);
  const double utc0 = 1.7e9;
  const std::int64_t host0 = 5'000'000'000;
  double t = 0.0;
  const auto camera_time = [&](double since_start_s) {
    return utc0 + since_start_s + spec.clock_offset_s + spec.drift_ppm * 1e-6 * since_start_s +
           stamp_noise(rng);
  };
  const auto host = [&](double since_start_s) {
    return host0 + static_cast<std::int64_t>(since_start_s * 1e9);
  };
  for (std::size_t p = 0; p < spec.pulses; ++p) {
    f.pulse_utc_s.push_back(utc0 + t);
    f.pulse_host_ns.push_back(host(t));
    f.arrivals.push_back({host(t + spec.eo_delay_s), false, p, false, std::nullopt});
    if (std::find(spec.skipped.begin(), spec.skipped.end(), p) == spec.skipped.end()) {
      f.arrivals.push_back({host(t + file_delay(rng)), true, p, false, camera_time(t)});
    }
    if (std::find(spec.test_shots_after.begin(), spec.test_shots_after.end(), p) !=
        spec.test_shots_after.end()) {
      const double shot = t + 0.4 * spec.interval_s;
      f.arrivals.push_back({host(shot + 0.3), true, p, true, camera_time(shot)});
    }
    t += spec.interval_s + jitter(rng);
  }
  std::stable_sort(f.arrivals.begin(), f.arrivals.end(),
                   [](const auto& a, const auto& b) { return a.host_ns < b.host_ns; });
  return f;
}

struct Outcome {
  std::size_t wrong = 0;     // files paired with another pulse, or test shots paired
  std::size_t unpaired = 0;  // real files left without their exposure
  std::size_t writes = 0;    // tag writes (changes to an exposure) over the flight
  LiveCounts counts;
};

// Feeds the arrivals one by one, updating after each (as the tagger does); `with_host_times`
// off plays a source without host times (marks), which loses the causality bound.
Outcome fly(const Flight& f, LivePairingOptions options, bool with_host_times = true) {
  LivePairing live(options);
  std::vector<std::size_t> exposure_pulse;
  std::vector<const Flight::Arrival*> file_arrival;
  Outcome out;
  for (const auto& a : f.arrivals) {
    if (a.is_file) {
      live.add_file(a.camera_s,
                    with_host_times ? std::optional<std::int64_t>(a.host_ns) : std::nullopt);
      file_arrival.push_back(&a);
    } else {
      EXPECT_TRUE(live.add_exposure(
          f.pulse_utc_s[a.pulse],
          with_host_times ? std::optional<std::int64_t>(f.pulse_host_ns[a.pulse]) : std::nullopt))
          << a.pulse;
      exposure_pulse.push_back(a.pulse);
    }
    for (const auto& change : live.update(a.host_ns)) out.writes += change.exposure ? 1 : 0;
  }
  for (const auto& change : live.update()) out.writes += change.exposure ? 1 : 0;  // the end
  for (std::size_t k = 0; k < file_arrival.size(); ++k) {
    const auto e = live.exposure_of_file(k);
    if (file_arrival[k]->test_shot) {
      out.wrong += e ? 1 : 0;
    } else if (!e) {
      ++out.unpaired;
    } else {
      out.wrong += exposure_pulse[*e] != file_arrival[k]->pulse ? 1 : 0;
    }
  }
  out.counts = live.counts();
  return out;
}

TEST(LivePairing, OffClockDriftingCameraWithSkippedFramesAndTestShots) {
  FlightSpec spec;
  spec.interval_jitter_s = 0.15;
  spec.skipped = {17, 18, 140, 299};
  spec.test_shots_after = {5, 200};
  const Flight f = make_flight(spec);
  const Outcome o = fly(f, {});
  EXPECT_EQ(o.wrong, 0u);
  EXPECT_EQ(o.unpaired, 0u);
  EXPECT_EQ(o.counts.paired, 296u);
  // 299's skip cannot be known (no later file): 3 of the 4.
  EXPECT_EQ(o.counts.exposures_without_file, 3u);
  EXPECT_EQ(o.counts.files_without_exposure, 2u);
  // Each file written once, but for a few of the first ones before the clock is known.
  EXPECT_LE(o.writes, 296u + 3u) << o.counts.repairs << " repairs";
}

TEST(LivePairing, RegularIntervalsFilesBeforeTheirEoAndCausality) {
  // A trigger at exact intervals and a camera that writes faster than the EO comes: every
  // shift of the files explains the stamps equally until the file comes; the pulse times keep
  // the pairing from moving files to exposures taken after them.
  FlightSpec spec;
  spec.pulses = 120;
  spec.eo_delay_s = 0.4;
  spec.file_delay_min_s = 0.1;
  spec.file_delay_max_s = 0.2;
  spec.drift_ppm = 0.0;
  spec.stamp_noise_s = 0.0005;
  spec.skipped = {30, 31, 77};
  spec.test_shots_after = {50};
  const Flight f = make_flight(spec);
  LivePairingOptions options;
  options.settle_ns = 1'000'000'000;  // the EO comes 0.4 s after the pulse
  const Outcome with = fly(f, options);
  EXPECT_EQ(with.wrong, 0u);
  EXPECT_EQ(with.unpaired, 0u);
  EXPECT_LE(with.counts.repairs, 2u);
  // Without the host times the end is right too (the alignment needs only the time stamps),
  // but tags are rewritten on the way: that is what the settling and the bound save.
  const Outcome without = fly(f, {}, false);
  EXPECT_EQ(without.wrong, 0u);
  EXPECT_EQ(without.unpaired, 0u);
  EXPECT_GT(without.counts.repairs, with.counts.repairs);
}

TEST(LivePairing, ALongFlightThroughASmallWindow) {
  FlightSpec spec;
  spec.pulses = 2000;
  spec.interval_s = 0.8;
  spec.interval_jitter_s = 0.1;
  spec.skipped = {3, 500, 501, 1500};
  spec.test_shots_after = {900, 1999};
  LivePairingOptions options;
  options.window = 100;
  const Outcome o = fly(make_flight(spec), options);
  EXPECT_EQ(o.wrong, 0u);
  EXPECT_EQ(o.unpaired, 0u);
  EXPECT_EQ(o.counts.paired, 1996u);
  EXPECT_EQ(o.counts.exposures_without_file, 4u);
  EXPECT_EQ(o.counts.files_without_exposure, 1u);  // 1999's test shot: nothing after it
}

TEST(LivePairing, SequenceWithoutTimeStamps) {
  LivePairing live({});
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(live.add_exposure(100.0 + i));
  for (int i = 0; i < 4; ++i) live.add_file(std::nullopt);
  EXPECT_EQ(live.mode(), PairingMode::sequence);
  EXPECT_EQ(live.update().size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(live.exposure_of_file(i), i);
  EXPECT_FALSE(live.file_of_exposure(4));
  live.add_file(std::nullopt);
  const auto changes = live.update();
  ASSERT_EQ(changes.size(), 1u);
  EXPECT_EQ(changes[0].file, 4u);
  EXPECT_EQ(changes[0].exposure, 4u);
  live.add_file(std::nullopt);  // a sixth file, no exposure for it (yet)
  EXPECT_TRUE(live.update().empty());
}

TEST(LivePairing, AFileWaitsUntilItSettlesAndSaysWhen) {
  LivePairingOptions options;
  options.settle_ns = 2'000'000'000;
  LivePairing live(options);
  ASSERT_TRUE(live.add_exposure(100.0, 1'000'000'000));
  live.add_file(7300.0, 1'300'000'000);  // the camera 2 h off, written 0.3 s after its pulse
  EXPECT_TRUE(live.update(2'000'000'000).empty());
  EXPECT_EQ(live.waiting(), 1u);
  EXPECT_EQ(live.next_settle_ns(), 3'300'000'000);
  EXPECT_TRUE(live.update(3'299'999'999).empty());
  const auto changes = live.update(3'300'000'000);
  ASSERT_EQ(changes.size(), 1u);
  EXPECT_EQ(changes[0].exposure, 0u);
  EXPECT_EQ(live.waiting(), 0u);
  EXPECT_EQ(live.next_settle_ns(), INT64_MAX);
}

TEST(LivePairing, AnExposureNotLaterThanThePreviousIsRefused) {
  LivePairing live({});
  EXPECT_EQ(live.add_exposure(10.0), 0u);
  EXPECT_FALSE(live.add_exposure(10.0));
  EXPECT_FALSE(live.add_exposure(9.0));
  EXPECT_EQ(live.add_exposure(11.0), 1u);
  EXPECT_EQ(live.counts().exposures, 2u);
}

}  // namespace
