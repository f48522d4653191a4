// The on-board pipeline fed like the daemon: simulated receiver bytes with their host arrival
// times, PPS and camera edges stamped by a drifting host clock, merged in host-time order. The PPS
// pairing, the clock model, the decoders, the assembler and the georeferencer together must give
// the true EO; the same inputs twice must give the same EO log, byte for byte.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "georef/core/units.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/firmware/pipeline.hpp"
#include "georef/firmware/recording_replay.hpp"
#include "georef/firmware/recording_writer.hpp"
#include "sim/flight.hpp"
#include "sim/novatel_encoder.hpp"
#include "sim/stream_generator.hpp"
#include "support/truth.hpp"

namespace georef::sim {
namespace {

using core::GpsTime;
using core::kNsPerMillisecond;
using core::kNsPerSecond;

struct RowSink : core::EoSink {
  std::vector<core::EoRecord> records;
  std::string text;
  void on_eo(const core::EoRecord& r) override {
    records.push_back(r);
    char row[1024];
    text.append(row, firmware::format_eo_csv_row(r, row, sizeof row));
    text.push_back('\n');
  }
};

firmware::PipelineConfig config_for(const Flight& flight, const StreamPlan& plan) {
  firmware::PipelineConfig config;
  config.protocol = core::decode::ProtocolSelection::kAuto;
  auto& g = config.georeferencer;
  g.origin_lat_rad = core::deg_to_rad(flight.plan().origin_lat_deg);
  g.origin_lon_rad = core::deg_to_rad(flight.plan().origin_lon_deg);
  g.mount.boresight = core::OmegaPhiKappa{core::deg_to_rad(180.6665), core::deg_to_rad(-0.1365),
                                          core::deg_to_rad(179.9778)};
  g.mount.lever_b = Eigen::Vector3d(-0.187, -0.050, 0.275);
  g.camera_delay_ns = plan.camera_delay_ns;
  g.exposure_ns = plan.exposure_ns;
  config.events_from_marks = plan.receiver_marks;
  return config;
}

// The flight both tests use (a fixed start, so that the bytes are a function of the plans) and
// its stream plan: pulses from 20 s (after the clock model has locked) every 1.3 s, off the grid.
FlightPlan flight_plan() {
  FlightPlan fp;
  fp.start = core::GpsTime::from_ns(1'400'000'000 * kNsPerSecond);
  return fp;
}

StreamPlan stream_plan(StreamProtocol protocol, bool marks, double end_s) {
  StreamPlan plan;
  plan.protocol = protocol;
  plan.end_s = end_s;
  plan.receiver_marks = marks;
  plan.first_pulse_ns = 20 * kNsPerSecond + 345'679;
  plan.pulse_interval_ns = 1'300 * kNsPerMillisecond + 7;
  return plan;
}

// The true camera at an exposure's mid-time: projection centre and R_L_c, with hand-multiplied
// rotations and GeographicLib's frames (support/truth.hpp), none of core's.
using TrueCamera = test::TruthFrame::Camera;

TrueCamera true_camera(const Flight& flight, const PulseTruth& pulse,
                       const firmware::PipelineConfig& config) {
  return test::TruthFrame(flight).camera(flight.at(pulse.t_mid), config.georeferencer.mount);
}

// Feeds bytes and edges in host-time order, with a 10 ms timer, as georefd's event loop does.
RowSink run(const SimulatedStreams& streams, const firmware::PipelineConfig& config,
            firmware::Pipeline& pipeline) {
  RowSink sink;
  EXPECT_TRUE(pipeline.configure(config, sink).ok());
  std::size_t c = 0, e = 0;
  std::int64_t next_timer = 0;
  while (c < streams.chunks.size() || e < streams.edges.size()) {
    const bool chunk_first =
        e == streams.edges.size() ||
        (c < streams.chunks.size() && streams.chunks[c].t_host_ns <= streams.edges[e].t_host_ns);
    const std::int64_t t = chunk_first ? streams.chunks[c].t_host_ns : streams.edges[e].t_host_ns;
    if (next_timer == 0) next_timer = t;
    while (next_timer <= t) {
      pipeline.on_timer(next_timer);
      next_timer += 10 * kNsPerMillisecond;
    }
    if (chunk_first) {
      const auto& chunk = streams.chunks[c++];
      pipeline.on_bytes(chunk.t_host_ns, chunk.bytes.data(), chunk.bytes.size());
    } else {
      const auto& edge = streams.edges[e++];
      if (edge.kind == EdgeKind::kPps) {
        pipeline.on_pps_edge(edge.t_host_ns);
      } else {
        pipeline.on_camera_edge(edge.t_host_ns);
      }
    }
  }
  pipeline.finish();
  return sink;
}

struct Case {
  StreamProtocol protocol;
  bool marks;
};

class PipelineStreams : public ::testing::TestWithParam<Case> {};

TEST_P(PipelineStreams, GivesTheTrueEoAndReplaysBitIdentically) {
  const Case c = GetParam();
  const Flight flight(flight_plan());
  const StreamPlan plan = stream_plan(c.protocol, c.marks, 240.0);
  const SimulatedStreams streams = simulate_streams(flight, plan);
  const firmware::PipelineConfig config = config_for(flight, plan);

  auto pipeline = std::make_unique<firmware::Pipeline>();
  const RowSink first = run(streams, config, *pipeline);
  ASSERT_EQ(first.records.size(), streams.pulses.size());
  // Only a PPS before the first navigation solution cannot be paired with its second.
  EXPECT_LE(pipeline->counters().pps_unpaired, 1u);
  EXPECT_EQ(pipeline->georeferencer().clock().counters().rejected_outlier, 0u);

  double worst_time_ns = 0.0, worst_p = 0.0, worst_a = 0.0;
  for (std::size_t i = 0; i < first.records.size(); ++i) {
    const core::EoRecord& eo = first.records[i];
    ASSERT_TRUE(eo.has_pose()) << i;
    EXPECT_EQ(eo.flags, 0u) << i;
    worst_time_ns = std::max(
        worst_time_ns, static_cast<double>(std::llabs(eo.t_pulse - streams.pulses[i].t_pulse)));
    const TrueCamera camera = true_camera(flight, streams.pulses[i], config);
    worst_p = std::max(worst_p, (eo.p_c_L - camera.p_c_L).norm());
    worst_a = std::max(worst_a, core::rotation_angle_between(eo.R_L_c, camera.R_L_c));
  }
  std::printf("%s, %s: %zu exposures, worst pulse time %.0f ns, camera %.4f mm, %.4f mgon\n",
              c.protocol == StreamProtocol::kNovatel ? "NovAtel" : "Applanix",
              c.marks ? "receiver marks" : "host edges", first.records.size(), worst_time_ns,
              worst_p * 1e3, core::rad_to_mgon(worst_a));
  if (c.marks) {
    EXPECT_EQ(worst_time_ns, 0.0);  // the marks carry the pulse time to the ns
    EXPECT_LT(worst_p, 1e-3);
  } else {
    // The clock model's mapping (< 1 us) plus the edge's own +-1 us jitter; 2 us at 70 m/s is
    // 0.14 mm.
    EXPECT_LT(worst_time_ns, 2'000.0);
    EXPECT_LT(worst_p, 0.2e-3);
  }
  EXPECT_LT(core::rad_to_mgon(worst_a), 0.1);

  // Replay: the same inputs through a fresh pipeline give the same EO log, byte for byte.
  auto again = std::make_unique<firmware::Pipeline>();
  const RowSink second = run(streams, config, *again);
  EXPECT_EQ(first.text, second.text);

  // Record the inputs as georefd does (camera line 0, PPS line 1), read the recording back and
  // replay it: the EO log is again the same, byte for byte.
  const std::string path = testing::TempDir() + "georef_pipeline_" +
                           std::to_string(static_cast<int>(c.protocol)) + (c.marks ? "m" : "e") +
                           std::to_string(::getpid()) + ".grec";
  {
    firmware::rec::RecordingWriter writer;
    firmware::rec::WriterOptions options;
    options.fsync = false;
    ASSERT_EQ(writer.open(path, options, 0, 0), firmware::rec::Status::kOk);
    std::size_t ci = 0, ei = 0;
    while (ci < streams.chunks.size() || ei < streams.edges.size()) {
      const bool chunk_first = ei == streams.edges.size() ||
                               (ci < streams.chunks.size() &&
                                streams.chunks[ci].t_host_ns <= streams.edges[ei].t_host_ns);
      if (chunk_first) {
        const auto& ch = streams.chunks[ci++];
        ASSERT_EQ(writer.append_bytes(0, ch.t_host_ns, ch.bytes.data(), ch.bytes.size()),
                  firmware::rec::Status::kOk);
      } else {
        const auto& e = streams.edges[ei++];
        firmware::rec::EdgeRecord edge;
        edge.line = e.kind == EdgeKind::kCamera ? 0 : 1;
        edge.t_kernel_ns = edge.t_source_ns = edge.t_read_ns = e.t_host_ns;
        ASSERT_EQ(writer.append_edge(edge), firmware::rec::Status::kOk);
      }
    }
    ASSERT_EQ(writer.close(0), firmware::rec::Status::kOk);
  }
  firmware::rec::RecordingReader reader;
  std::string error;
  ASSERT_TRUE(reader.open(path, &error)) << error;
  auto replayed = std::make_unique<firmware::Pipeline>();
  RowSink third;
  ASSERT_TRUE(replayed->configure(config, third).ok());
  const auto counts = firmware::replay_recording(reader, *replayed, firmware::RecordedLines{});
  EXPECT_EQ(counts.byte_records, streams.chunks.size());
  EXPECT_EQ(counts.edge_records, streams.edges.size());
  EXPECT_EQ(first.text, third.text);
  std::remove(path.c_str());
}

// The receiver's time jumps 3 s forward at 45 s and back at 75 s (StreamPlan::label_shift_ns),
// with the camera on a host line: its edges reach GPS time only through the clock model, whose PPS
// seconds are labelled from the receiver's time. At each jump the clock must start over on the
// new time line -- else, after the jump back, the old labels keep the mapping 3 s ahead and the
// edges are interpolated in the new samples 3 s (about 210 m) from where they were taken,
// unflagged. So every EO is either on the receiver's time line at its pulse and right, or
// flagged; the clock is locked again (and the EO unflagged) 16 PPS after each jump.
class PipelineTimeJumps : public ::testing::TestWithParam<StreamProtocol> {};

TEST_P(PipelineTimeJumps, HostEdgesFollowTheReceiversTimeLine) {
  const FlightPlan fp = flight_plan();
  const Flight flight(fp);
  StreamPlan plan = stream_plan(GetParam(), false, 110.0);
  const core::DurationNs shift_ns = 3 * kNsPerSecond;
  plan.label_shift_ns = shift_ns;
  plan.label_shift_begin_s = 45.0;
  plan.label_shift_end_s = 75.0;
  const SimulatedStreams streams = simulate_streams(flight, plan);
  const firmware::PipelineConfig config = config_for(flight, plan);
  auto pipeline = std::make_unique<firmware::Pipeline>();
  const RowSink sink = run(streams, config, *pipeline);
  ASSERT_EQ(sink.records.size(), streams.pulses.size());
  EXPECT_EQ(pipeline->counters().receiver_time_jumps_forward, 1u);
  EXPECT_EQ(pipeline->counters().receiver_time_jumps_back, 1u);
  EXPECT_EQ(pipeline->georeferencer().clock().counters().relabels, 2u);
  EXPECT_EQ(pipeline->georeferencer().history().counters().time_jumps_back, 1u);
  // The plausibility gate starts anew on the new time line: nothing refused, no jump of the
  // track (judged against the old line's last solution, the first solutions after the jump back
  // would look 210 m off).
  EXPECT_EQ(pipeline->counters().nav_implausible, 0u);
  EXPECT_EQ(pipeline->counters().nav_jumps_confirmed, 0u);
  EXPECT_EQ(pipeline->counters().nav_records_off_time_line, 0u);

  int unflagged = 0, coarse = 0, must_be_flagged = 0, must_be_clean = 0;
  for (std::size_t i = 0; i < sink.records.size(); ++i) {
    const core::EoRecord& eo = sink.records[i];
    const PulseTruth& pulse = streams.pulses[i];
    const double at_s = core::to_seconds(pulse.t_pulse - fp.start);
    SCOPED_TRACE("pulse at " + std::to_string(at_s) + " s, flags " + std::to_string(eo.flags));
    const bool shifted = at_s >= plan.label_shift_begin_s && at_s < plan.label_shift_end_s;
    // The clock is locked 16 pairs after the first PPS that follows a jump (~1 s): before that
    // the EO must be flagged, from 1.5 s after it clean; in between the pulse and the PPS decide.
    const double since_jump_s = at_s < 45.0 ? 1e9 : at_s < 75.0 ? at_s - 45.0 : at_s - 75.0;
    if (since_jump_s < 15.5) {
      EXPECT_NE(eo.flags, 0u);
      ++must_be_flagged;
    } else if (since_jump_s > 17.5) {
      EXPECT_EQ(eo.flags, 0u);
      ++must_be_clean;
    }
    if (eo.flags == 0) ++unflagged;
    if ((eo.flags & core::eo_flag::kClockCoarse) != 0) ++coarse;
    if (!eo.has_pose()) {
      EXPECT_NE(eo.flags, 0u);
      continue;
    }
    const core::GpsTime label = pulse.t_pulse + (shifted ? shift_ns : 0);
    const TrueCamera camera = true_camera(flight, pulse, config);
    const double dp = (eo.p_c_L - camera.p_c_L).norm();
    if (eo.flags == 0) {
      // As in the test above: the locked mapping and the edge's jitter, 2 us.
      EXPECT_LT(std::fabs(static_cast<double>(eo.t_pulse - label)), 2'000.0);
      EXPECT_LT(dp, 0.2e-3);
      EXPECT_LT(core::rad_to_mgon(core::rotation_angle_between(eo.R_L_c, camera.R_L_c)), 0.1);
    } else {
      // Flagged (coarse clock: offset from the first pairs, the 25 ppm host drift unknown for
      // up to 16 s, 0.4 ms): still on the right time line, centimetres, not 210 m.
      EXPECT_LT(std::fabs(static_cast<double>(eo.t_pulse - label)), 1e6);
      EXPECT_LT(dp, 0.1);
    }
  }
  EXPECT_GE(must_be_flagged, 20);
  EXPECT_GE(must_be_clean, 30);
  EXPECT_GE(unflagged, must_be_clean);
  EXPECT_GE(coarse, 20) << "after each jump, the clock starts over";
}

// A receiver whose solutions come 300 ms after their time of validity (within the 400 ms of
// max_nav_latency): the GPS time estimated at a PPS edge from the newest solution is then ~0.1 s
// short of the second, and only rounding to the nearest second (not truncation) pairs the edge
// with its own second. Every EO must still be the truth's to 0.2 mm.
TEST(PipelineLatency, ASolutionLate300MsStillPairsEachPpsWithItsOwnSecond) {
  const Flight flight(flight_plan());
  StreamPlan plan = stream_plan(StreamProtocol::kNovatel, false, 90.0);
  plan.nav_latency_ns = 300 * kNsPerMillisecond;
  const SimulatedStreams streams = simulate_streams(flight, plan);
  const firmware::PipelineConfig config = config_for(flight, plan);
  auto pipeline = std::make_unique<firmware::Pipeline>();
  const RowSink sink = run(streams, config, *pipeline);
  ASSERT_EQ(sink.records.size(), streams.pulses.size());
  EXPECT_EQ(pipeline->georeferencer().clock().counters().rejected_outlier, 0u);
  double worst_p = 0.0;
  std::size_t clean = 0;
  for (std::size_t i = 0; i < sink.records.size(); ++i) {
    const core::EoRecord& eo = sink.records[i];
    if (eo.flags != 0) continue;  // the clock's first seconds (coarse)
    ++clean;
    const TrueCamera camera = true_camera(flight, streams.pulses[i], config);
    worst_p = std::max(worst_p, (eo.p_c_L - camera.p_c_L).norm());
    EXPECT_LT(std::llabs(eo.t_pulse - streams.pulses[i].t_pulse), 2'000) << i;
  }
  EXPECT_GE(clean, sink.records.size() / 2);
  EXPECT_LT(worst_p, 0.2e-3);
}

// Frames that pass their CRC but carry a wrong value: the CRC is recomputed after the damage, as
// a corruption that the 32-bit CRC misses would leave it. Each damaged INSPVAX is the first
// solution after an exposure's mid-time, so that the exposure is interpolated across the hole it
// leaves. Offsets: the long header's week at 14 (ushort); INSPVAX's latitude at body + 8 and
// pitch at body + 68 (doubles; docs/protocols.md).
void damage_inspvax(StreamChunk& chunk, std::size_t offset, double delta) {
  ASSERT_EQ(chunk.message_id, novatel::id::kInspvax);
  std::vector<std::uint8_t>& b = chunk.bytes;
  ASSERT_GE(b.size(), offset + 8 + 4);
  double value = 0.0;
  std::memcpy(&value, &b[offset], 8);
  value += delta;
  std::memcpy(&b[offset], &value, 8);
}
void damage_week(StreamChunk& chunk, int weeks) {
  std::vector<std::uint8_t>& b = chunk.bytes;
  std::uint16_t week = 0;
  std::memcpy(&week, &b[14], 2);
  week = static_cast<std::uint16_t>(week + weeks);
  std::memcpy(&b[14], &week, 2);
}
void fix_crc(StreamChunk& chunk) {
  std::vector<std::uint8_t>& b = chunk.bytes;
  const std::uint32_t crc = novatel::crc32(b.data(), b.size() - 4);
  std::memcpy(&b[b.size() - 4], &crc, 4);
}

TEST(PipelineCorruption, SolutionsThatPassTheirCrcWithWrongValuesChangeNoPose) {
  const Flight flight(flight_plan());
  const StreamPlan plan = stream_plan(StreamProtocol::kNovatel, true, 80.0);
  SimulatedStreams streams = simulate_streams(flight, plan);
  const firmware::PipelineConfig config = config_for(flight, plan);
  // The first INSPVAX after the mid-exposure time of pulse `p`.
  const auto after_pulse = [&](std::size_t p) -> StreamChunk& {
    for (StreamChunk& c : streams.chunks) {
      if (c.message_id == novatel::id::kInspvax && c.t_valid > streams.pulses[p].t_mid) return c;
    }
    ADD_FAILURE() << "no solution after pulse " << p;
    return streams.chunks.front();
  };
  ASSERT_GE(streams.pulses.size(), 30u);
  constexpr std::size_t kBody = 28;
  const std::size_t latitude_at = 3, pitch_at = 9, week_ahead_at = 15, week_back_at = 21;
  damage_inspvax(after_pulse(latitude_at), kBody + 8, 0.6);  // 66.7 km north, status good
  fix_crc(after_pulse(latitude_at));
  damage_inspvax(after_pulse(pitch_at), kBody + 68, 1.0);  // 1 deg of pitch: 5.8 mm at the lens
  fix_crc(after_pulse(pitch_at));
  damage_week(after_pulse(week_ahead_at), 1);
  fix_crc(after_pulse(week_ahead_at));
  damage_week(after_pulse(week_back_at), -1);
  fix_crc(after_pulse(week_back_at));

  auto pipeline = std::make_unique<firmware::Pipeline>();
  const RowSink sink = run(streams, config, *pipeline);
  ASSERT_EQ(sink.records.size(), streams.pulses.size());
  const firmware::PipelineCounters& n = pipeline->counters();
  EXPECT_EQ(n.nav_implausible, 2u);
  EXPECT_EQ(n.nav_jumps_confirmed, 0u);
  EXPECT_EQ(n.nav_records_off_time_line, 2u);
  EXPECT_EQ(n.receiver_time_jumps_back, 0u) << "a corrupted week is not a jump";
  EXPECT_EQ(n.receiver_time_jumps_forward, 0u);
  EXPECT_EQ(pipeline->georeferencer().history().counters().time_jumps_back, 0u);
  double worst_p = 0.0, worst_a = 0.0;
  for (std::size_t i = 0; i < sink.records.size(); ++i) {
    const core::EoRecord& eo = sink.records[i];
    ASSERT_TRUE(eo.has_pose()) << i;
    const bool damaged =
        i == latitude_at || i == pitch_at || i == week_ahead_at || i == week_back_at;
    EXPECT_EQ(eo.flags, damaged ? core::eo_flag::kNavImplausible : 0u) << i;
    const TrueCamera camera = true_camera(flight, streams.pulses[i], config);
    worst_p = std::max(worst_p, (eo.p_c_L - camera.p_c_L).norm());
    worst_a = std::max(worst_a, core::rotation_angle_between(eo.R_L_c, camera.R_L_c));
  }
  // As the clean stream: interpolated over 10 ms instead of 5 ms where a solution was refused,
  // which the Hermite curve spans to well under a millimetre at 70 m/s in a turn.
  EXPECT_LT(worst_p, 1e-3);
  EXPECT_LT(core::rad_to_mgon(worst_a), 0.1);
  std::printf(
      "4 damaged solutions: worst camera %.4f mm, %.4f mgon; counters %llu implausible, "
      "%llu off the time line\n",
      worst_p * 1e3, core::rad_to_mgon(worst_a), static_cast<unsigned long long>(n.nav_implausible),
      static_cast<unsigned long long>(n.nav_records_off_time_line));
}

INSTANTIATE_TEST_SUITE_P(Protocols, PipelineTimeJumps,
                         ::testing::Values(StreamProtocol::kNovatel, StreamProtocol::kApplanix));

INSTANTIATE_TEST_SUITE_P(Protocols, PipelineStreams,
                         ::testing::Values(Case{StreamProtocol::kNovatel, false},
                                           Case{StreamProtocol::kNovatel, true},
                                           Case{StreamProtocol::kApplanix, false},
                                           Case{StreamProtocol::kApplanix, true}));

}  // namespace
}  // namespace georef::sim
