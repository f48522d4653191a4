// Benchmarks of the on-board core: ns per navigation sample ingested, ns per EO produced (local
// frame + geodetic, and with a map grid), and the bytes of core state. Figures go to
// docs/performance.md.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "georef/core/georeferencer.hpp"
#include "georef/core/nav_plausibility.hpp"
#include "georef/core/units.hpp"
#include "sim/flight.hpp"

namespace {

using namespace georef;
using core::GpsTime;
using core::kNsPerSecond;

constexpr core::DurationNs kStep = 5'000'000;  // 200 Hz
const GpsTime kStart = GpsTime::from_ns(1'400'000'000 * kNsPerSecond);

struct CountingSink : core::EoSink {
  std::uint64_t records = 0;
  double checksum = 0.0;
  void on_eo(const core::EoRecord& record) override {
    ++records;
    checksum += record.p_c_L.x();
  }
};

// Ten minutes of 200 Hz navigation from the simulator, computed once.
const std::vector<core::NavSample>& flight_samples() {
  static const std::vector<core::NavSample> samples = [] {
    sim::FlightPlan plan;
    plan.start = kStart;
    plan.duration_s = 600.0;
    const sim::Flight flight(plan);
    std::vector<core::NavSample> out;
    for (std::int64_t k = 0; k < static_cast<std::int64_t>(plan.duration_s * 200.0); ++k) {
      out.push_back(flight.nav_sample(kStart + k * kStep));
    }
    return out;
  }();
  return samples;
}

core::GeoreferencerConfig bench_config(bool grid) {
  core::GeoreferencerConfig config;
  config.origin_lat_rad = core::deg_to_rad(45.2);
  config.origin_lon_rad = core::deg_to_rad(9.15);
  config.mount.lever_b = Eigen::Vector3d(-0.2, -0.05, 0.27);
  config.exposure_ns = 2'000'000;
  config.grid_enabled = grid;
  return config;
}

// Cost of one navigation sample: plausibility, geodetic -> ECEF, attitude -> quaternion, ring.
void BM_NavSampleIngest(benchmark::State& state) {
  const auto& samples = flight_samples();
  auto georef = std::make_unique<core::Georeferencer>();
  CountingSink sink;
  georef->configure(bench_config(false), sink);
  std::size_t i = 0;
  std::int64_t lap = 0;
  for (auto _ : state) {
    core::NavSample s = samples[i];
    s.t_gps += lap * 600 * kNsPerSecond;  // keep time increasing across laps
    benchmark::DoNotOptimize(georef->push_nav(s));
    if (++i == samples.size()) {
      i = 0;
      ++lap;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_NavSampleIngest);

// Cost of the plausibility gate per solution (the pipeline runs it before NavSampleIngest): the
// solution to ECEF and R_G_b, the four tests against the reference with its predicted turn.
void BM_PlausibilityGate(benchmark::State& state) {
  const auto& samples = flight_samples();
  core::NavPlausibilityGate gate;
  gate.configure(core::PlausibilityLimits{});
  std::size_t i = 0;
  std::int64_t lap = 0;
  for (auto _ : state) {
    core::NavSample s = samples[i];
    s.t_gps += lap * 600 * kNsPerSecond;
    benchmark::DoNotOptimize(gate.push(s));
    if (++i == samples.size()) {
      i = 0;
      ++lap;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["held"] = static_cast<double>(gate.counters().held);
}
BENCHMARK(BM_PlausibilityGate);

// Cost of one EO: a receiver mark inside the full history -> search, Hermite + slerp, chain,
// IMU and camera geodetic, optionally the grid projection and grid-referred attitude.
void eo_benchmark(benchmark::State& state, bool grid) {
  const auto& samples = flight_samples();
  auto georef = std::make_unique<core::Georeferencer>();
  CountingSink sink;
  georef->configure(bench_config(grid), sink);
  const std::size_t n = core::NavHistory::kCapacity;
  for (std::size_t k = 0; k < n; ++k) georef->push_nav(samples[k]);
  const GpsTime first = samples[0].t_gps;
  std::int64_t k = 0;
  for (auto _ : state) {
    // Marks spread over the history at sub-sample offsets, always bracketed: emitted at once.
    const GpsTime t = first + (k % static_cast<std::int64_t>(n - 2)) * kStep + 1'234'567;
    benchmark::DoNotOptimize(georef->push_mark(t));
    ++k;
  }
  benchmark::DoNotOptimize(sink.checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["state_bytes"] = static_cast<double>(sizeof(core::Georeferencer));
}
void BM_EoLocalAndGeodetic(benchmark::State& state) {
  eo_benchmark(state, false);
}
void BM_EoWithGrid(benchmark::State& state) {
  eo_benchmark(state, true);
}
BENCHMARK(BM_EoLocalAndGeodetic);
BENCHMARK(BM_EoWithGrid);

// Cost of mapping one host-clock edge through a locked clock model.
void BM_ClockMap(benchmark::State& state) {
  core::ClockModel clock;
  clock.configure(core::ClockModelConfig{});
  for (std::int64_t s = 0; s < 40; ++s) {
    clock.add_pps(1'000'000'000 + s * 1'000'020'000, kStart + s * kNsPerSecond);
  }
  std::int64_t t = 1'000'000'000 + std::int64_t{39} * 1'000'020'000;
  for (auto _ : state) {
    benchmark::DoNotOptimize(clock.map(t));
    t += 1'000;
  }
}
BENCHMARK(BM_ClockMap);

// The core's state: printed once as counters of a no-op benchmark.
void BM_CoreStateSize(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(state.iterations());
  state.counters["Georeferencer_bytes"] = static_cast<double>(sizeof(core::Georeferencer));
  state.counters["NavHistory_bytes"] = static_cast<double>(sizeof(core::NavHistory));
  state.counters["ClockModel_bytes"] = static_cast<double>(sizeof(core::ClockModel));
}
BENCHMARK(BM_CoreStateSize)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
