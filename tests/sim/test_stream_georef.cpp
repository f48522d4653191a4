// End to end on the simulated calibration flight: byte stream -> DecoderSet (random chunks) ->
// NavAssembler -> Georeferencer, events from the receiver's marks or from host-clock edges with
// PPS, and the EO of every exposure against the truth camera pose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/decode/nav_assembler.hpp"
#include "georef/core/georeferencer.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "sim/stream_generator.hpp"
#include "support/truth.hpp"

namespace georef::sim {
namespace {

using core::DurationNs;
using core::GpsTime;
using core::kNsPerMillisecond;
using core::kNsPerSecond;
using core::decode::DecoderSet;
using core::decode::ProtocolSelection;

const GpsTime kStart =
    core::gps_time_from_week(2238, (86'400 + 9 * 3'600 + 12 * 60) * kNsPerSecond + 17'300'000);

struct CollectingSink : core::EoSink {
  std::vector<core::EoRecord> records;
  void on_eo(const core::EoRecord& record) override { records.push_back(record); }
};

core::GeoreferencerConfig config_for(const FlightPlan& flight, const StreamPlan& stream) {
  core::GeoreferencerConfig config;
  config.origin_lat_rad = core::deg_to_rad(flight.origin_lat_deg);
  config.origin_lon_rad = core::deg_to_rad(flight.origin_lon_deg);
  // The seed's mount (as tests/core/test_georeferencer.cpp).
  config.mount.boresight = core::OmegaPhiKappa{
      core::deg_to_rad(180.6665), core::deg_to_rad(-0.1365), core::deg_to_rad(179.9778)};
  config.mount.lever_b = Eigen::Vector3d(-0.187, -0.050, 0.275);
  config.camera_delay_ns = stream.camera_delay_ns;
  config.exposure_ns = stream.exposure_ns;
  return config;
}

// The decoded stream into the georeferencer, as the daemon wires it. With `use_marks` the
// receiver's event marks are the events; otherwise host edges (pushed by the caller) are, and
// each TIME / Group 3 of a whole second pairs the PPS edge before it with that second.
struct Pipeline : core::decode::RecordSink, core::decode::NavSampleSink {
  core::Georeferencer& georef;
  core::decode::NavAssembler assembler;
  bool use_marks = true;
  std::int64_t last_pps_host_ns = -1;
  std::size_t samples = 0, rejected = 0, marks = 0, pps_pairs = 0;

  explicit Pipeline(core::Georeferencer& g) : georef(g) {
    EXPECT_TRUE(assembler.configure(core::decode::NavAssemblerConfig{}).ok());
  }
  void on_nav(const core::decode::NavRecord& r) override { assembler.on_record(r, *this); }
  void on_sample(const core::NavSample& s) override {
    ++samples;
    if (georef.push_nav(s) != core::NavPushResult::kAccepted) ++rejected;
  }
  void on_event(const core::decode::EventMark& m) override {
    if (!use_marks) return;
    ASSERT_TRUE(m.time_valid);
    georef.push_mark(m.t_gps, core::EventSource::kMark1);
    ++marks;
  }
  void on_time(const core::decode::TimeFix& fix) override {
    if (use_marks || !fix.time_valid || fix.t_gps.ns % kNsPerSecond != 0) return;
    if (last_pps_host_ns < 0) return;
    georef.push_pps(last_pps_host_ns, fix.t_gps);
    last_pps_host_ns = -1;
    ++pps_pairs;
  }
  void finish() {
    assembler.flush(*this);
    georef.flush();
  }
};

void feed_chunk(DecoderSet& decoders, const StreamChunk& c, std::mt19937_64& rng,
                Pipeline& pipeline) {
  std::uniform_int_distribution<std::size_t> piece(1, 64);
  std::size_t at = 0;
  while (at < c.bytes.size()) {
    const std::size_t n = std::min(piece(rng), c.bytes.size() - at);
    decoders.feed(c.bytes.data() + at, n, pipeline);
    at += n;
  }
}

struct Worst {
  double position_m = 0.0, attitude_rad = 0.0, pulse_ns = 0.0;
};

// The truth camera at the true mid-exposure time, written out from the simulator's definition
// with hand-multiplied rotations and GeographicLib's frames (support/truth.hpp), none of core's.
void compare(const core::EoRecord& eo, GpsTime true_mid, const Flight& flight,
             const core::GeoreferencerConfig& config, Worst& worst) {
  const test::TruthFrame::Camera truth =
      test::TruthFrame(flight).camera(flight.at(true_mid), config.mount);
  worst.position_m = std::max(worst.position_m, (eo.p_c_L - truth.p_c_L).norm());
  worst.attitude_rad =
      std::max(worst.attitude_rad, core::rotation_angle_between(eo.R_L_c, truth.R_L_c));
}

struct Case {
  StreamProtocol protocol;
  int rate_hz;
  const char* name;
};

class StreamToEo : public ::testing::TestWithParam<Case> {};

TEST_P(StreamToEo, ReceiverMarksGiveTheTruthCameraPose) {
  const Case c = GetParam();
  FlightPlan fp;
  fp.start = kStart;
  const Flight flight(fp);
  StreamPlan plan;
  plan.protocol = c.protocol;
  plan.nav_rate_hz = c.rate_hz;
  plan.pulse_interval_ns = 1'700 * kNsPerMillisecond + 1;
  plan.novatel_insstdev = true;
  const SimulatedStreams s = simulate_streams(flight, plan);
  ASSERT_GT(s.pulses.size(), 300u);

  const core::GeoreferencerConfig config = config_for(fp, plan);
  CollectingSink eo;
  static core::Georeferencer georef;
  ASSERT_TRUE(georef.configure(config, eo).ok());
  Pipeline pipeline(georef);
  auto decoders = std::make_unique<DecoderSet>(c.protocol == StreamProtocol::kNovatel
                                                   ? ProtocolSelection::kNovatel
                                                   : ProtocolSelection::kApplanix);
  std::mt19937_64 rng(11);
  for (const StreamChunk& chunk : s.chunks) feed_chunk(*decoders, chunk, rng, pipeline);
  pipeline.finish();

  EXPECT_EQ(pipeline.samples, s.nav_times.size());
  EXPECT_EQ(pipeline.rejected, 0u);
  EXPECT_EQ(pipeline.assembler.counters().incomplete, 0u);
  EXPECT_EQ(pipeline.assembler.counters().out_of_order, 0u);
  EXPECT_EQ(pipeline.assembler.counters().without_time, 0u);
  EXPECT_EQ(pipeline.marks, s.pulses.size());
  ASSERT_EQ(eo.records.size(), s.pulses.size());
  Worst worst;
  for (std::size_t i = 0; i < eo.records.size(); ++i) {
    const core::EoRecord& r = eo.records[i];
    ASSERT_TRUE(r.has_pose()) << i;
    EXPECT_EQ(r.flags, 0u) << i;
    EXPECT_EQ(r.event_number, i + 1);
    EXPECT_EQ(r.source, core::EventSource::kMark1);
    EXPECT_EQ(r.t_pulse, s.pulses[i].t_pulse) << i;  // the mark's time, to the ns
    EXPECT_EQ(r.t_mid, s.pulses[i].t_mid) << i;
    EXPECT_TRUE(r.has_sigmas);
    compare(r, s.pulses[i].t_mid, flight, config, worst);
  }
  std::printf("%s: %zu exposures, max camera position error %.3g mm, attitude %.3g mgon\n", c.name,
              eo.records.size(), worst.position_m * 1e3, core::rad_to_mgon(worst.attitude_rad));
  EXPECT_LT(worst.position_m, 1e-3);
  EXPECT_LT(core::rad_to_mgon(worst.attitude_rad), 0.1);
  EXPECT_EQ(georef.counters().emitted_no_pose, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    SimulatedFlight, StreamToEo,
    ::testing::Values(Case{StreamProtocol::kNovatel, 200, "NovAtel INSPVAX 200 Hz"},
                      Case{StreamProtocol::kApplanix, 200, "Applanix Group 1 200 Hz"},
                      Case{StreamProtocol::kNovatel, 100, "NovAtel INSPVAX 100 Hz"},
                      Case{StreamProtocol::kApplanix, 100, "Applanix Group 1 100 Hz"}),
    [](const ::testing::TestParamInfo<Case>& param) {
      return std::string(param.param.protocol == StreamProtocol::kNovatel ? "Novatel"
                                                                          : "Applanix") +
             std::to_string(param.param.rate_hz) + "Hz";
    });

// Host-clock edges: camera pulses and PPS stamped by a host clock 25 ppm fast with +-1 us jitter,
// merged with the byte stream in host-time order; each TIME log pairs the PPS edge before it with
// its second. Once the clock model has locked (16 PPS), the pulse times are within the jitter
// and the camera within 2 us of motion.
TEST(StreamToEoHostEdges, PpsAndCameraEdgesThroughTheClockModel) {
  FlightPlan fp;
  fp.start = kStart;
  const Flight flight(fp);
  StreamPlan plan;
  plan.protocol = StreamProtocol::kNovatel;
  plan.end_s = 300.0;
  plan.receiver_marks = false;
  plan.first_pulse_ns = 20 * kNsPerSecond + 345'679;
  plan.pulse_interval_ns = 1'300 * kNsPerMillisecond + 7;
  const SimulatedStreams s = simulate_streams(flight, plan);

  const core::GeoreferencerConfig config = config_for(fp, plan);
  CollectingSink eo;
  static core::Georeferencer georef;
  ASSERT_TRUE(georef.configure(config, eo).ok());
  Pipeline pipeline(georef);
  pipeline.use_marks = false;
  auto decoders = std::make_unique<DecoderSet>(ProtocolSelection::kNovatelBinary);
  std::mt19937_64 rng(12);
  std::size_t next_edge = 0;
  for (const StreamChunk& chunk : s.chunks) {
    for (; next_edge < s.edges.size() && s.edges[next_edge].t_host_ns <= chunk.t_host_ns;
         ++next_edge) {
      const HostEdge& e = s.edges[next_edge];
      if (e.kind == EdgeKind::kPps) {
        pipeline.last_pps_host_ns = e.t_host_ns;
      } else {
        georef.push_edge(e.t_host_ns);
      }
    }
    feed_chunk(*decoders, chunk, rng, pipeline);
  }
  pipeline.finish();

  EXPECT_GE(pipeline.pps_pairs, 299u);
  ASSERT_EQ(eo.records.size(), s.pulses.size());
  Worst worst;
  for (std::size_t i = 0; i < eo.records.size(); ++i) {
    const core::EoRecord& r = eo.records[i];
    ASSERT_TRUE(r.has_pose()) << i;
    EXPECT_EQ(r.source, core::EventSource::kHostEdge);
    EXPECT_EQ(r.clock_status, core::ClockStatus::kLocked) << i;
    EXPECT_EQ(r.flags, 0u) << i;
    worst.pulse_ns =
        std::max(worst.pulse_ns, static_cast<double>(std::llabs(r.t_pulse - s.pulses[i].t_pulse)));
    compare(r, s.pulses[i].t_mid, flight, config, worst);
  }
  std::printf(
      "host edges: %zu exposures, worst pulse time error %.0f ns, camera %.3g mm, "
      "%.3g mgon\n",
      eo.records.size(), worst.pulse_ns, worst.position_m * 1e3,
      core::rad_to_mgon(worst.attitude_rad));
  // The edge's own +-1 us jitter plus the mapping's (within the jitter, the clock model's tests).
  EXPECT_LT(worst.pulse_ns, 2'000.0);
  EXPECT_LT(worst.position_m, 0.2e-3);  // 2 us at 70 m/s = 0.14 mm
  EXPECT_LT(core::rad_to_mgon(worst.attitude_rad), 0.1);
}

}  // namespace
}  // namespace georef::sim
