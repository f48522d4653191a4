// Decoder throughput on the real captures of ../shared/fixtures: MB/s and messages/s per protocol.
// Each fixture is repeated to about 8 MB so that one iteration is long enough to time.
// The gpsd comparison (whole-process, same files, records printed) is scripts/bench-decode.py.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "georef/core/decode/decoder_set.hpp"

namespace {

using georef::core::decode::DecoderSet;
using georef::core::decode::ProtocolSelection;

std::filesystem::path fixtures() {
  if (const char* env = std::getenv("GEOREF_FIXTURES")) return env;
  return std::filesystem::path(GEOREF_SOURCE_DIR) / ".." / "shared" / "fixtures";
}

std::vector<std::uint8_t> repeated(const std::string& relative) {
  std::ifstream in(fixtures() / relative, std::ios::binary);
  const std::vector<std::uint8_t> once(std::istreambuf_iterator<char>(in), {});
  std::vector<std::uint8_t> out;
  if (once.empty()) return out;
  while (out.size() < 8u << 20) out.insert(out.end(), once.begin(), once.end());
  return out;
}

struct Count : georef::core::decode::RecordSink {
  std::uint64_t n = 0;
  void on_nav(const georef::core::decode::NavRecord&) override { ++n; }
  void on_time(const georef::core::decode::TimeFix&) override { ++n; }
  void on_event(const georef::core::decode::EventMark&) override { ++n; }
};

void decode(benchmark::State& state, ProtocolSelection selection, const char* file) {
  const std::vector<std::uint8_t> bytes = repeated(file);
  if (bytes.empty()) {
    state.SkipWithError("fixture not found (../shared/fixtures)");
    return;
  }
  std::uint64_t frames = 0;
  for (auto _ : state) {
    auto set = std::make_unique<DecoderSet>(selection);
    Count sink;
    // 4 KiB chunks, as a serial read loop delivers them.
    for (std::size_t at = 0; at < bytes.size(); at += 4096) {
      set->feed(bytes.data() + at, std::min<std::size_t>(4096, bytes.size() - at), sink);
    }
    frames = 0;
    for (std::size_t i = 0; i < set->decoders().size(); ++i) {
      frames += set->decoders().decoder(i).counters().frames_accepted;
    }
    benchmark::DoNotOptimize(sink.n);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(decode, applanix, ProtocolSelection::kApplanix,
                  "applanix/clearpath_basic_data_smoke.udp5600.bin");
BENCHMARK_CAPTURE(decode, novatel_ins1, ProtocolSelection::kNovatelBinary, "novatel/oem7_ins1.gps");
BENCHMARK_CAPTURE(decode, novatel_ins2, ProtocolSelection::kNovatelBinary, "novatel/oem7_ins2.gps");
BENCHMARK_CAPTURE(decode, ubx_m8l, ProtocolSelection::kUbx, "ublox/gpsd_ublox-neo-m8l.log");
BENCHMARK_CAPTURE(decode, ubx_sf, ProtocolSelection::kUbx,
                  "ublox/pyubx2_pygpsdata-SF-calibration.log");
BENCHMARK_CAPTURE(decode, nmea_rst39, ProtocolSelection::kNmea, "nmea/gpsd_rst39.log");
BENCHMARK_CAPTURE(decode, nmea_skytraq, ProtocolSelection::kNmea,
                  "nmea/gpsd_skytraq-PX1172RH_DS.log");
BENCHMARK_CAPTURE(decode, auto_novatel, ProtocolSelection::kAuto, "novatel/oem7_ins1.gps");

}  // namespace

BENCHMARK_MAIN();
