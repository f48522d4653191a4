// Applanix POS $GRP/$MSG decoder: the real POS LV 110 capture of Clearpath (every frame, values
// of the Clearpath smoke test, Group 3 week and GPS - UTC), chunking, hand-built frames for what
// the capture lacks (events, UTC time, week rollover, invalid values, broken frames), and the
// shared corruption suite.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "georef/core/decode/applanix_decoder.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "support/decoder_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::core::decode {
namespace {

using test::CapturingSink;
using Bytes = std::vector<std::uint8_t>;

constexpr const char* kStream = "applanix/clearpath_basic_data_smoke.udp5600.bin";

GpsTime week_seconds(std::int32_t week, double sow) {
  return gps_time_from_week_seconds(week, sow).value();
}

CapturingSink decode_all(const Bytes& bytes, ApplanixDecoder& d) {
  CapturingSink sink;
  d.feed(bytes.data(), bytes.size(), sink);
  return sink;
}

// ---- frame walker and builder, written independently of the decoder ----------------------

// Splits a clean stream by the byte-count field (no checks: the fixture is known good).
std::vector<std::pair<std::string, Bytes>> split_frames(const Bytes& s) {
  std::vector<std::pair<std::string, Bytes>> frames;
  for (std::size_t at = 0; at + 8 <= s.size();) {
    const std::size_t total = 8u + (s[at + 6] | (s[at + 7] << 8));
    const std::string key = std::string(s.begin() + static_cast<std::ptrdiff_t>(at),
                                        s.begin() + static_cast<std::ptrdiff_t>(at + 4)) +
                            " " + std::to_string(s[at + 4] | (s[at + 5] << 8));
    frames.emplace_back(key, Bytes(s.begin() + static_cast<std::ptrdiff_t>(at),
                                   s.begin() + static_cast<std::ptrdiff_t>(at + total)));
    at += total;
  }
  return frames;
}

struct Writer {
  Bytes b;
  void u8(std::uint8_t v) { b.push_back(v); }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    u16(static_cast<std::uint16_t>(v));
    u16(static_cast<std::uint16_t>(v >> 16));
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void f64(double v) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    u32(static_cast<std::uint32_t>(bits));
    u32(static_cast<std::uint32_t>(bits >> 32));
  }
  // ICD Table 3. `types`: Time 1 type in bits 0-3, Time 2 type in bits 4-7.
  void time_fields(double t1, double t2, std::uint8_t types) {
    f64(t1);
    f64(t2);
    f64(0.0);
    u8(types);
    u8(1);  // POS distance
  }
};

// Header, `body` (time fields + data), zero pad to a multiple of 4, checksum making the 16-bit
// word sum zero, "$#". `count_delta` falsifies the byte count (for malformed frames).
Bytes frame(const char* start, std::uint16_t id, const Bytes& body, int count_delta = 0) {
  const std::size_t pad = (4 - (8 + body.size() + 4) % 4) % 4;
  const std::size_t total = 8 + body.size() + pad + 4;
  Writer w;
  for (int i = 0; i < 4; ++i) w.u8(static_cast<std::uint8_t>(start[i]));
  w.u16(id);
  w.u16(static_cast<std::uint16_t>(static_cast<int>(total) - 8 + count_delta));
  w.b.insert(w.b.end(), body.begin(), body.end());
  for (std::size_t i = 0; i < pad; ++i) w.u8(0);
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < w.b.size(); i += 2) sum += w.b[i] | (w.b[i + 1] << 8);
  sum += '$' | ('#' << 8);
  w.u16(static_cast<std::uint16_t>(0x10000u - (sum & 0xFFFFu)));
  w.u8('$');
  w.u8('#');
  return w.b;
}

constexpr std::uint8_t kGps = 0x01;    // Time 1 GPS, Time 2 POS (as the capture)
constexpr std::uint8_t kPos = 0x00;    // both POS time (before GNSS lock)
constexpr std::uint8_t kUtc = 0x02;    // Time 1 UTC, Time 2 POS
constexpr std::uint8_t kT2Gps = 0x10;  // Time 1 POS, Time 2 GPS

struct Group1 {
  double lat = 45.5, lon = 9.25, alt = 312.5;
  float vn = 60.0f, ve = -2.5f, vd = 0.25f;
  double roll = 1.5, pitch = -2.25, heading = 271.125;
  std::uint8_t alignment = 0;
};

Bytes group1(double t, std::uint8_t types, const Group1& g = {}, int count_delta = 0) {
  Writer w;
  w.time_fields(t, 1000.0, types);
  w.f64(g.lat);
  w.f64(g.lon);
  w.f64(g.alt);
  w.f32(g.vn);
  w.f32(g.ve);
  w.f32(g.vd);
  w.f64(g.roll);
  w.f64(g.pitch);
  w.f64(g.heading);
  w.f64(0.0);                               // wander angle
  for (int i = 0; i < 8; ++i) w.f32(0.0f);  // track, speed, 3 rates, 3 accelerations
  w.u8(g.alignment);
  return frame("$GRP", 1, w.b, count_delta);
}

Bytes group3(double t, std::uint8_t types, std::uint32_t week, double gps_minus_utc) {
  Writer w;
  w.time_fields(t, 1000.0, types);
  w.u8(2);    // solution status
  w.u8(1);    // SVs
  w.u16(20);  // one channel
  w.u16(12);
  w.u16(11);
  w.f32(180.0f);
  w.f32(45.0f);
  w.f32(40.0f);
  w.f32(35.0f);
  w.f32(0.9f);  // HDOP, VDOP, DGPS latency
  w.f32(1.2f);
  w.f32(0.0f);
  w.u16(0xFFFF);  // DGPS ref id
  w.u32(week);
  w.f64(gps_minus_utc);
  w.f32(0.1f);
  w.f32(-34.5f);
  w.u16(16);
  w.u32(0xFFFFFFFF);
  return frame("$GRP", 3, w.b);
}

Bytes event(std::uint16_t group, double t1, std::uint8_t types, std::uint32_t pulse,
            double t2 = 2000.0) {
  Writer w;
  w.time_fields(t1, t2, types);
  w.u32(pulse);
  return frame("$GRP", group, w.b);
}

Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// ---- the real capture -----------------------------------------------------------------------

TEST(ApplanixFixture, DecodesEveryFrameWithoutAChecksumFailure) {
  REQUIRE_FIXTURE(bytes, kStream);
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(bytes, d);
  const DecoderCounters& c = d.counters();
  // The fixture README says "2,937 frames"; the stream holds 2,973 (82 + 9 x 80 + 2 x 73 +
  // 25 x 81, counted by split_frames below): a transposition in the README.
  EXPECT_EQ(c.frames_accepted, 2973u);
  EXPECT_EQ(c.checksum_failures, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.oversize, 0u);
  EXPECT_EQ(c.bytes_skipped, 0u);
  EXPECT_EQ(c.resyncs, 0u);
  EXPECT_EQ(c.out_of_order_times, 0u);
  EXPECT_EQ(c.bytes_in_frames, bytes.size());
  EXPECT_EQ(d.buffered(), 0u);
  EXPECT_EQ(c.unknown_messages, 2973u - 82u - 80u - 80u);
  EXPECT_EQ(sink.navs.size(), 82u + 80u);  // Group 1 and Group 2
  EXPECT_EQ(sink.times.size(), 80u);       // Group 3
  EXPECT_TRUE(sink.events.empty());        // the capture has no Group 5/6
  EXPECT_TRUE(sink.notes.empty());
  test::expect_counters_add_up(d, sink.all.size());
}

TEST(ApplanixFixture, FrameCountsPerType) {
  REQUIRE_FIXTURE(bytes, kStream);
  // README: $GRP 1 (82), 2, 3, 4, 7, 8, 10, 12, 13, 21, 99, 20000 and $MSG 20..93.
  std::map<std::string, int> expected = {{"$GRP 1", 82},  {"$GRP 2", 80},  {"$GRP 3", 80},
                                         {"$GRP 4", 80},  {"$GRP 7", 80},  {"$GRP 8", 80},
                                         {"$GRP 10", 80}, {"$GRP 12", 73}, {"$GRP 13", 73},
                                         {"$GRP 21", 80}, {"$GRP 99", 80}, {"$GRP 20000", 80}};
  for (int id : {20, 21, 22, 23, 24, 30, 32, 33, 34, 35, 36, 37, 38,
                 39, 41, 50, 51, 52, 53, 56, 61, 62, 91, 92, 93}) {
    expected["$MSG " + std::to_string(id)] = 81;
  }
  const auto frames = split_frames(bytes);
  std::map<std::string, int> got;
  for (const auto& [key, f] : frames) ++got[key];
  EXPECT_EQ(got, expected);

  // Fed one frame at a time, each is accepted, and known / unknown as the decoder documents.
  ApplanixDecoder d;
  CapturingSink sink;
  std::map<std::string, int> records, unknown;
  for (const auto& [key, f] : frames) {
    const DecoderCounters before = d.counters();
    d.feed(f.data(), f.size(), sink);
    ASSERT_EQ(d.counters().frames_accepted, before.frames_accepted + 1) << key;
    records[key] += static_cast<int>(d.counters().records - before.records);
    unknown[key] += static_cast<int>(d.counters().unknown_messages - before.unknown_messages);
  }
  for (const auto& [key, n] : expected) {
    const bool decoded = key == "$GRP 1" || key == "$GRP 2" || key == "$GRP 3";
    EXPECT_EQ(records[key], decoded ? n : 0) << key;
    EXPECT_EQ(unknown[key], decoded ? 0 : n) << key;
  }
}

TEST(ApplanixFixture, LastGroup1IsWhatTheClearpathSmokeTestAsserts) {
  REQUIRE_FIXTURE(bytes, kStream);
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(bytes, d);
  const NavRecord* last = nullptr;
  for (const NavRecord& r : sink.navs) {
    if (r.message_id == 1) last = &r;
  }
  ASSERT_NE(last, nullptr);
  // applanix_bridge/test/basic_data_smoke.py: lat 44.2449408681, lon -76.5096210157 (10
  // decimals), roll 2.04550977266 (11), pitch 1.3181307736 (10), heading 20.812475085 (9), in
  // degrees. Tolerance: half a unit of the last printed digit.
  EXPECT_NEAR(last->position.lat_rad, deg_to_rad(44.2449408681), deg_to_rad(0.5e-10));
  EXPECT_NEAR(last->position.lon_rad, deg_to_rad(-76.5096210157), deg_to_rad(0.5e-10));
  EXPECT_NEAR(last->attitude.roll_rad, deg_to_rad(2.04550977266), deg_to_rad(0.5e-11));
  EXPECT_NEAR(last->attitude.pitch_rad, deg_to_rad(1.3181307736), deg_to_rad(0.5e-10));
  EXPECT_NEAR(last->attitude.heading_rad, deg_to_rad(20.812475085), deg_to_rad(0.5e-9));
  // Not asserted by Clearpath; cross-checked with an independent Python struct decode
  // ('<dddfffddd' at offset 34, as rolker/posmv): altitude, NED velocity (floats, exact).
  EXPECT_DOUBLE_EQ(last->position.h_ell_m, 72.79633115808275);
  EXPECT_EQ(last->v_n_mps.x(), static_cast<double>(0.41688886284828186f));
  EXPECT_EQ(last->v_n_mps.y(), static_cast<double>(0.2506512403488159f));
  EXPECT_EQ(last->v_n_mps.z(), static_cast<double>(-0.27953463792800903f));
  EXPECT_EQ(last->fields, nav_field::kPosition | nav_field::kVelocity | nav_field::kAttitude |
                              nav_field::kStatus);
  // Alignment status 4 (GC CHI 1) in every Group 1 of the capture; consistent with the
  // Clearpath diagnostics test (Group 10 FULL_NAVIGATION_SOLUTION = 0).
  EXPECT_EQ(last->receiver_status, 4u);
  EXPECT_EQ(last->status, NavStatus::kAligning);
  // Time 1 is GPS seconds of week (time types 0x01), the week from Group 3.
  ASSERT_TRUE(last->time_valid);
  EXPECT_EQ(last->t_gps, week_seconds(1694, 152182.60424703034));
}

TEST(ApplanixFixture, Group3GivesWeek1694AndGpsMinusUtc15) {
  REQUIRE_FIXTURE(bytes, kStream);
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(bytes, d);
  ASSERT_EQ(sink.times.size(), 80u);
  for (const TimeFix& f : sink.times) {
    EXPECT_EQ(f.message_id, 3u);
    ASSERT_TRUE(f.time_valid);
    EXPECT_EQ(to_week_time(f.t_gps).week, 1694);
    EXPECT_TRUE(f.utc_offset_valid);
    EXPECT_EQ(f.gps_minus_utc_s, 15);  // correct for June 2012
  }
  EXPECT_EQ(sink.times.front().t_gps, week_seconds(1694, 152103.11210100589));
  EXPECT_EQ(sink.times.back().t_gps, week_seconds(1694, 152182.11437800576));
  EXPECT_TRUE(d.week_known());
  EXPECT_TRUE(d.utc_offset_known());
}

TEST(ApplanixFixture, Group1BeforeTheFirstGroup3HasNoTimeUnlessAWeekIsConfigured) {
  REQUIRE_FIXTURE(bytes, kStream);
  ApplanixDecoder plain;
  const CapturingSink a = decode_all(bytes, plain);
  ASSERT_EQ(a.navs.front().message_id, 1u);  // the stream starts 4, 7, 1, 10, 99, 20000, 3
  EXPECT_FALSE(a.navs.front().time_valid);
  for (std::size_t i = 1; i < a.navs.size(); ++i) EXPECT_TRUE(a.navs[i].time_valid) << i;

  ApplanixDecoder configured(ApplanixDecoderConfig{1694});
  const CapturingSink b = decode_all(bytes, configured);
  ASSERT_TRUE(b.navs.front().time_valid);
  EXPECT_EQ(b.navs.front().t_gps, week_seconds(1694, 152103.23947301257));
  ASSERT_EQ(a.navs.size(), b.navs.size());
  for (std::size_t i = 1; i < a.navs.size(); ++i) {
    EXPECT_EQ(test::signature(a.navs[i]), test::signature(b.navs[i]));
  }
}

TEST(ApplanixFixture, Group2IsSigmasOnly) {
  REQUIRE_FIXTURE(bytes, kStream);
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(bytes, d);
  const NavRecord* last = nullptr;
  for (const NavRecord& r : sink.navs) {
    if (r.message_id == 2) last = &r;
  }
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->fields,
            nav_field::kPositionSigma | nav_field::kVelocitySigma | nav_field::kAttitudeSigma);
  ASSERT_TRUE(last->time_valid);
  EXPECT_EQ(last->t_gps, week_seconds(1694, 152182.8148900409));
  // Independent Python decode ('<12f' at offset 34, as rolker/posmv) of the last Group 2.
  EXPECT_FLOAT_EQ(last->sigmas.north_m, 20.667160034179688f);
  EXPECT_FLOAT_EQ(last->sigmas.east_m, 17.3415584564209f);
  EXPECT_FLOAT_EQ(last->sigmas.down_m, 25.364818572998047f);
  EXPECT_FLOAT_EQ(last->sigmas.vn_mps, 3.3864693641662598f);
  EXPECT_FLOAT_EQ(last->sigmas.ve_mps, 1.3689608573913574f);
  EXPECT_FLOAT_EQ(last->sigmas.vd_mps, 0.31377166509628296f);
  EXPECT_FLOAT_EQ(last->sigmas.roll_rad, static_cast<float>(deg_to_rad(1.162558674812317)));
  EXPECT_FLOAT_EQ(last->sigmas.pitch_rad, static_cast<float>(deg_to_rad(1.162558674812317)));
  EXPECT_FLOAT_EQ(last->sigmas.heading_rad, static_cast<float>(deg_to_rad(55.0)));
}

TEST(ApplanixFixture, ByteByByteAndRandomChunksGiveTheSameRecords) {
  REQUIRE_FIXTURE(bytes, kStream);
  ApplanixDecoder whole;
  const CapturingSink reference = decode_all(bytes, whole);
  std::mt19937_64 rng(1694);
  for (std::size_t max_chunk :
       {std::size_t{1}, std::size_t{3}, std::size_t{200}, std::size_t{5000}}) {
    ApplanixDecoder d;
    CapturingSink sink;
    test::feed_in_chunks(d, bytes, sink, rng, max_chunk);
    EXPECT_EQ(sink.all, reference.all) << "max chunk " << max_chunk;
    test::expect_counters_add_up(d, sink.all.size());
    EXPECT_EQ(d.counters().frames_accepted, whole.counters().frames_accepted);
  }
}

TEST(ApplanixFixture, CorruptionSuite) {
  REQUIRE_FIXTURE(bytes, kStream);
  // With the week configured: otherwise a Group 3 destroyed by corruption leaves the good
  // frames after it without a week until the next Group 3 (time_valid false), records that differ
  // from the clean run although no corrupted frame was accepted.
  test::run_corruption_suite(
      [] { return std::make_unique<ApplanixDecoder>(ApplanixDecoderConfig{1694}); }, bytes);
}

// ---- hand-built frames ------------------------------------------------------------------------

TEST(ApplanixFrames, TheTestBuilderReproducesARealFrame) {
  REQUIRE_FIXTURE(bytes, kStream);
  // Rebuild the first Group 2 from its time fields and data (Table 6: data end at 82, pad 2):
  // the builder's pad, checksum and footer are those of the real frame.
  for (const auto& [key, real] : split_frames(bytes)) {
    if (key != "$GRP 2") continue;
    ASSERT_EQ(real.size(), 88u);
    const Bytes body(real.begin() + 8, real.begin() + 82);
    EXPECT_EQ(frame("$GRP", 2, body), real);
    return;
  }
  FAIL() << "no Group 2";
}

TEST(ApplanixFrames, EventsCarryGpsTimeAndPulseNumber) {
  const Bytes s = concat({group3(100.0, kGps, 2300, 18.0), event(5, 100.25, kGps, 7),
                          event(6, 3000.0, kT2Gps, 8, 100.5)});
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(s, d);
  ASSERT_EQ(sink.events.size(), 2u);
  EXPECT_EQ(sink.events[0].input, 1u);
  EXPECT_EQ(sink.events[0].message_id, 5u);
  EXPECT_EQ(sink.events[0].count, 7u);
  EXPECT_EQ(sink.events[0].t_gps, week_seconds(2300, 100.25));
  EXPECT_FALSE(sink.events[0].has_position);
  EXPECT_EQ(sink.events[1].input, 2u);
  EXPECT_EQ(sink.events[1].count, 8u);
  // Time 1 is POS time here (3000 s since power-on); Time 2 is GPS: that one is used.
  EXPECT_EQ(sink.events[1].t_gps, week_seconds(2300, 100.5));
  EXPECT_EQ(d.counters().unknown_messages, 0u);
  test::expect_counters_add_up(d, sink.all.size());
}

TEST(ApplanixFrames, AnEventWithoutGpsTimeIsReportedNotDropped) {
  // Before any week: GPS seconds of week but no week; then POS time only.
  const Bytes s = concat(
      {event(5, 100.25, kGps, 1), group3(100.0, kGps, 2300, 18.0), event(6, 101.0, kPos, 2)});
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(s, d);
  EXPECT_TRUE(sink.events.empty());
  ASSERT_EQ(sink.notes.size(), 2u);
  EXPECT_STREQ(sink.notes[0].text, "event 1 pulse 1: no GPS time (time types 0x01)");
  EXPECT_STREQ(sink.notes[1].text, "event 2 pulse 2: no GPS time (time types 0x00)");
  EXPECT_EQ(sink.notes[1].message_id, 6u);
}

TEST(ApplanixFrames, UtcTimeBecomesGpsTimeWithGroup3Offset) {
  // Group 3 in UTC time: its week is the UTC week. 604790 s UTC + 18 s = 8 s into week 2301 GPS.
  const Bytes s = concat({group1(604789.0, kUtc), group3(604790.0, kUtc, 2300, 18.0),
                          group1(604791.5, kUtc), group1(3.0, kUtc)});
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(s, d);
  ASSERT_EQ(sink.times.size(), 1u);
  EXPECT_EQ(sink.times[0].t_gps, week_seconds(2301, 8.0));
  ASSERT_EQ(sink.navs.size(), 3u);
  EXPECT_FALSE(sink.navs[0].time_valid);  // before Group 3: neither week nor offset
  EXPECT_EQ(sink.navs[1].t_gps, week_seconds(2301, 9.5));
  EXPECT_EQ(sink.navs[2].t_gps, week_seconds(2301, 21.0));  // after the UTC week rollover too
}

TEST(ApplanixFrames, GpsWeekRollsOverBetweenGroup3s) {
  const Bytes s = concat({group3(604799.0, kGps, 2300, 18.0), group1(604799.5, kGps),
                          group1(0.25, kGps), group1(0.5, kGps), group3(1.0, kGps, 2301, 18.0)});
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(s, d);
  ASSERT_EQ(sink.navs.size(), 3u);
  EXPECT_EQ(sink.navs[0].t_gps, week_seconds(2300, 604799.5));
  EXPECT_EQ(sink.navs[1].t_gps, week_seconds(2301, 0.25));
  EXPECT_EQ(sink.navs[2].t_gps, week_seconds(2301, 0.5));
  ASSERT_EQ(sink.times.size(), 2u);
  EXPECT_EQ(sink.times[1].t_gps, week_seconds(2301, 1.0));
  EXPECT_EQ(d.counters().out_of_order_times, 0u);
}

TEST(ApplanixFrames, Group1FieldsAndUnits) {
  const Bytes s = concat({group3(10.0, kGps, 2300, 18.0), group1(10.5, kGps)});
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(s, d);
  ASSERT_EQ(sink.navs.size(), 1u);
  const NavRecord& r = sink.navs[0];
  const Group1 g;
  EXPECT_EQ(r.protocol, Protocol::kApplanix);
  EXPECT_DOUBLE_EQ(r.position.lat_rad, deg_to_rad(g.lat));
  EXPECT_DOUBLE_EQ(r.position.lon_rad, deg_to_rad(g.lon));
  EXPECT_DOUBLE_EQ(r.position.h_ell_m, g.alt);
  EXPECT_EQ(r.v_n_mps, Eigen::Vector3d(60.0, -2.5, 0.25));
  EXPECT_DOUBLE_EQ(r.attitude.roll_rad, deg_to_rad(g.roll));
  EXPECT_DOUBLE_EQ(r.attitude.pitch_rad, deg_to_rad(g.pitch));
  EXPECT_DOUBLE_EQ(r.attitude.heading_rad, deg_to_rad(g.heading));
  EXPECT_EQ(r.status, NavStatus::kGood);
  EXPECT_EQ(r.t_gps, week_seconds(2300, 10.5));
}

TEST(ApplanixFrames, AlignmentStatusMapsToNavStatus) {
  const std::pair<std::uint8_t, NavStatus> table[] = {
      {0, NavStatus::kGood},     {1, NavStatus::kDegraded},  {2, NavStatus::kAligning},
      {3, NavStatus::kAligning}, {4, NavStatus::kAligning},  {5, NavStatus::kAligning},
      {6, NavStatus::kAligning}, {7, NavStatus::kAligning},  {8, NavStatus::kInvalid},
      {9, NavStatus::kInvalid},  {0xFF, NavStatus::kInvalid}};
  for (const auto& [code, status] : table) {
    Group1 g;
    g.alignment = code;
    ApplanixDecoder d;
    const CapturingSink sink = decode_all(group1(5.0, kGps, g), d);
    ASSERT_EQ(sink.navs.size(), 1u);
    EXPECT_EQ(sink.navs[0].status, status) << int{code};
    EXPECT_EQ(sink.navs[0].receiver_status, code);
  }
}

TEST(ApplanixFrames, InvalidValuesLeaveTheirFieldOutAndImpossibleOnesRejectTheFrame) {
  const double nan = std::bit_cast<double>(~std::uint64_t{0});  // ICD Table 85: all bits 1
  Group1 g;
  g.alt = nan;
  g.heading = nan;
  g.vd = std::bit_cast<float>(~std::uint32_t{0});
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(group1(5.0, kGps, g), d);
  ASSERT_EQ(sink.navs.size(), 1u);
  EXPECT_EQ(sink.navs[0].fields, nav_field::kRoll | nav_field::kPitch | nav_field::kStatus);

  Group1 bad;
  bad.lat = 91.0;
  ApplanixDecoder d2;
  const CapturingSink none = decode_all(group1(5.0, kGps, bad), d2);
  EXPECT_TRUE(none.all.empty());
  EXPECT_EQ(d2.counters().malformed, 1u);
  EXPECT_EQ(d2.counters().frames_accepted, 0u);
  test::expect_counters_add_up(d2, 0);
}

TEST(ApplanixFrames, WrongLengthForItsGroupIsMalformed) {
  // A Group 1 four bytes longer than Table 4, with a valid checksum.
  Writer w;
  w.time_fields(5.0, 0.0, kGps);
  for (int i = 0; i < 105; ++i) w.u8(0);
  const Bytes long_group1 = frame("$GRP", 1, w.b);
  ASSERT_EQ(long_group1.size(), 144u);
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(concat({long_group1, group1(6.0, kGps)}), d);
  EXPECT_EQ(d.counters().malformed, 1u);
  EXPECT_EQ(d.counters().frames_accepted, 1u);
  EXPECT_EQ(sink.navs.size(), 1u);
  test::expect_counters_add_up(d, sink.all.size());
}

TEST(ApplanixFrames, BrokenChecksumIsCountedAndTheNextFrameFound) {
  Bytes broken = group1(5.0, kGps);
  broken[40] ^= 0x01;
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(concat({broken, group1(6.0, kGps)}), d);
  EXPECT_EQ(d.counters().checksum_failures, 1u);
  EXPECT_EQ(d.counters().bytes_skipped, broken.size());
  EXPECT_EQ(d.counters().resyncs, 1u);
  EXPECT_EQ(sink.navs.size(), 1u);
  test::expect_counters_add_up(d, sink.all.size());
}

// ---- single-byte checksum corruptions (no fixture needed) ------------------------------------
//
// applanix_decoder.hpp (ICD Table 2): the ushort checksum makes the sum of all little-endian
// 16-bit words of the frame, "$#" included, zero mod 2^16; a wrong sum or a wrong "$#" is a
// checksum failure. Each checksum byte and each terminator byte is corrupted alone (a check of
// only the low byte of the sum passes a corrupted high byte), and a payload byte.

// Group 5 (event 1), spelled out field by field. The checksum was computed outside this file (a
// Python transcription of the rule above); the builder event() must give the same bytes.
const Bytes kEvent5Frame = {
    '$',  'G',  'R',  'P',                           // group start
    0x05, 0x00,                                      // group 5: event 1
    0x24, 0x00,                                      // byte count 36 (= 44 - 8)
    0x00, 0x00, 0x00, 0x00, 0xD1, 0xEB, 0x0B, 0x41,  // Time 1: 228730.125 s (double)
    0x00, 0x00, 0x00, 0x00, 0x00, 0x40, 0x9F, 0x40,  // Time 2: 2000.0 s (double)
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // distance tag 0 m (double)
    0x01,                                            // time types: Time 1 GPS, Time 2 POS
    0x01,                                            // distance type: POS distance
    0x07, 0x00, 0x00, 0x00,                          // event pulse number 7
    0x00, 0x00,                                      // pad to a multiple of 4
    0xBA, 0x96,                                      // checksum 0x96BA
    '$',  '#',                                       // group end
};
constexpr std::size_t kEventPulseAt = 34;
constexpr std::int32_t kEventWeek = 2299;

// Feeds `corrupted` and an event one second later (pulse 8), in one chunk and byte by byte: the
// corrupted frame gives no record, is one checksum failure with all its bytes skipped, and the
// frame after it decodes.
void expect_checksum_failure_then_next_frame(const Bytes& corrupted) {
  const Bytes next = event(5, 228731.125, kGps, 8);
  const Bytes stream = concat({corrupted, next});
  for (const std::size_t max_chunk : {stream.size(), std::size_t{1}}) {
    SCOPED_TRACE(max_chunk);
    ApplanixDecoder d(ApplanixDecoderConfig{kEventWeek});
    CapturingSink sink;
    std::mt19937_64 rng(11);
    test::feed_in_chunks(d, stream, sink, rng, max_chunk);
    test::expect_counters_add_up(d, sink.all.size());
    EXPECT_EQ(d.counters().checksum_failures, 1u);
    EXPECT_EQ(d.counters().malformed + d.counters().oversize, 0u);
    EXPECT_EQ(d.counters().frames_accepted, 1u);
    EXPECT_EQ(d.counters().bytes_skipped, corrupted.size());
    EXPECT_EQ(d.counters().bytes_in_frames, next.size());
    EXPECT_EQ(d.buffered(), 0u);
    ASSERT_EQ(sink.all.size(), 1u);
    ASSERT_EQ(sink.events.size(), 1u);
    EXPECT_EQ(sink.events[0].count, 8u);
    EXPECT_EQ(sink.events[0].t_gps, week_seconds(kEventWeek, 228731.125));
  }
}

TEST(ApplanixChecksum, SpelledOutFrameHasTheDocumentedChecksumAndDecodes) {
  EXPECT_EQ(event(5, 228730.125, kGps, 7), kEvent5Frame);
  ApplanixDecoder d(ApplanixDecoderConfig{kEventWeek});
  const CapturingSink sink = decode_all(kEvent5Frame, d);
  EXPECT_EQ(d.counters().frames_accepted, 1u);
  EXPECT_EQ(d.counters().checksum_failures, 0u);
  ASSERT_EQ(sink.events.size(), 1u);
  EXPECT_EQ(sink.events[0].input, 1u);
  EXPECT_EQ(sink.events[0].count, 7u);
  EXPECT_EQ(sink.events[0].t_gps, week_seconds(kEventWeek, 228730.125));
}

TEST(ApplanixChecksum, EachChecksumAndTerminatorByteAloneWrongIsRejected) {
  const std::size_t n = kEvent5Frame.size();
  const std::pair<const char*, std::size_t> positions[] = {{"checksum low byte", n - 4},
                                                           {"checksum high byte", n - 3},
                                                           {"'$' of $#", n - 2},
                                                           {"'#' of $#", n - 1}};
  for (const auto& [what, at] : positions) {
    SCOPED_TRACE(what);
    Bytes f = kEvent5Frame;
    f[at] ^= 0x01;
    expect_checksum_failure_then_next_frame(f);
  }
}

TEST(ApplanixChecksum, WrongTerminatorIsRejectedEvenWhenTheSumIsZero) {
  // "$#" is part of the frame, not only of the sum: "$$" with the checksum made to match.
  Bytes f = kEvent5Frame;
  f[f.size() - 1] = '$';
  const std::uint16_t delta = ('$' << 8) - ('#' << 8);  // what the changed byte adds to the sum
  const auto checksum =
      static_cast<std::uint16_t>((f[f.size() - 4] | (f[f.size() - 3] << 8)) - delta);
  f[f.size() - 4] = static_cast<std::uint8_t>(checksum);
  f[f.size() - 3] = static_cast<std::uint8_t>(checksum >> 8);
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < f.size(); i += 2) sum += f[i] | (f[i + 1] << 8);
  ASSERT_EQ(sum & 0xFFFFu, 0u);
  expect_checksum_failure_then_next_frame(f);
}

TEST(ApplanixChecksum, PayloadByteWithTheOldChecksumIsRejected) {
  // The pulse number, and the high byte of a word (offset 15, in Time 1): a sum that looked at
  // the low bytes only would miss the second.
  for (const std::size_t at : {kEventPulseAt, std::size_t{15}}) {
    SCOPED_TRACE(at);
    Bytes f = kEvent5Frame;
    f[at] ^= 0x01;
    expect_checksum_failure_then_next_frame(f);
  }
}

TEST(ApplanixChecksum, PayloadByteWithTheChecksumRecomputedDecodesTheNewValue) {
  Bytes f = kEvent5Frame;
  f[kEventPulseAt] = 9;
  // The sum of the words before the checksum, plus "$#": the checksum is its negative.
  std::uint32_t sum = '$' | ('#' << 8);
  for (std::size_t i = 0; i + 4 < f.size(); i += 2) sum += f[i] | (f[i + 1] << 8);
  const auto checksum = static_cast<std::uint16_t>(0x10000u - (sum & 0xFFFFu));
  f[f.size() - 4] = static_cast<std::uint8_t>(checksum);
  f[f.size() - 3] = static_cast<std::uint8_t>(checksum >> 8);
  EXPECT_EQ(f, event(5, 228730.125, kGps, 9));
  ApplanixDecoder d(ApplanixDecoderConfig{kEventWeek});
  const CapturingSink sink = decode_all(f, d);
  EXPECT_EQ(d.counters().checksum_failures, 0u);
  ASSERT_EQ(sink.events.size(), 1u);
  EXPECT_EQ(sink.events[0].count, 9u);
}

TEST(ApplanixFrames, AFrameInsideABrokenOneIsFound) {
  // A header declaring 200 bytes, followed by a complete real frame within those 200 bytes.
  const Bytes real = group1(6.0, kGps);
  Bytes s = {'$', 'G', 'R', 'P', 1, 0, 192, 0, 0xAA, 0x55};
  s.insert(s.end(), real.begin(), real.end());
  s.resize(s.size() + 100, 0x11);  // enough for the false candidate to complete and fail
  for (std::size_t max_chunk : {std::size_t{1}, std::size_t{4096}}) {
    ApplanixDecoder d;
    CapturingSink sink;
    std::mt19937_64 rng(5);
    test::feed_in_chunks(d, s, sink, rng, max_chunk);
    ASSERT_EQ(sink.navs.size(), 1u);
    EXPECT_EQ(sink.navs[0].fields & nav_field::kPosition, nav_field::kPosition);
    EXPECT_EQ(d.counters().checksum_failures, 1u);
    EXPECT_EQ(d.counters().bytes_in_frames, real.size());
    test::expect_counters_add_up(d, sink.all.size());
  }
}

TEST(ApplanixFrames, OversizeAndImpossibleLengthsAreSkipped) {
  const Bytes oversize = {'$', 'G', 'R', 'P', 1, 0, 0xF0, 0xFF};  // 65528 + 8 bytes
  const Bytes odd = {'$', 'M', 'S', 'G', 20, 0, 13, 0};           // 21: not a multiple of 4
  const Bytes tiny = {'$', 'G', 'R', 'P', 1, 0, 4, 0};            // 12 < 40 for a group
  ApplanixDecoder d;
  const CapturingSink sink = decode_all(concat({oversize, odd, tiny, group1(6.0, kGps)}), d);
  EXPECT_EQ(d.counters().oversize, 1u);
  EXPECT_EQ(d.counters().malformed, 2u);
  EXPECT_EQ(sink.navs.size(), 1u);
  EXPECT_EQ(d.counters().bytes_skipped, 24u);
  test::expect_counters_add_up(d, sink.all.size());
}

TEST(ApplanixFrames, MessagesAreAcceptedAsUnknownAndSyncSurvivesSplitHeaders) {
  Writer w;
  w.u16(1);  // transaction number
  w.u16(0);
  const Bytes msg = frame("$MSG", 50, w.b);
  const Bytes s = concat({Bytes{'x', '$', 'G', 'R'}, msg, group1(6.0, kGps)});
  ApplanixDecoder d;
  CapturingSink sink;
  // "$GR" garbage, then the real "$MSG" header split at every byte.
  for (std::uint8_t b : s) {
    d.feed(&b, 1, sink);
    test::expect_counters_add_up(d, sink.all.size());
  }
  EXPECT_EQ(d.counters().frames_accepted, 2u);
  EXPECT_EQ(d.counters().unknown_messages, 1u);
  EXPECT_EQ(d.counters().bytes_skipped, 4u);
  EXPECT_EQ(sink.navs.size(), 1u);
}

TEST(ApplanixFrames, ResetDropsThePartialFrameButKeepsTheWeek) {
  const Bytes g3 = group3(10.0, kGps, 2300, 18.0);
  const Bytes g1 = group1(11.0, kGps);
  ApplanixDecoder d;
  CapturingSink sink;
  d.feed(g3.data(), g3.size(), sink);
  d.feed(g1.data(), 50, sink);
  EXPECT_EQ(d.buffered(), 50u);
  d.reset();
  EXPECT_EQ(d.buffered(), 0u);
  d.feed(g1.data(), g1.size(), sink);
  ASSERT_EQ(sink.navs.size(), 1u);
  EXPECT_EQ(sink.navs[0].t_gps, week_seconds(2300, 11.0));
  test::expect_counters_add_up(d, sink.all.size());
}

TEST(ApplanixFrames, Group3WithoutWeekOrWithAnImpossibleOffsetGivesNoUtcOffset) {
  ApplanixDecoder d;
  const CapturingSink sink =
      decode_all(concat({group3(10.0, kGps, 0, 15.0), group3(11.0, kGps, 2300, 15.5)}), d);
  ASSERT_EQ(sink.times.size(), 2u);
  EXPECT_FALSE(sink.times[0].time_valid);
  EXPECT_FALSE(sink.times[0].utc_offset_valid);
  EXPECT_TRUE(sink.times[1].time_valid);
  EXPECT_FALSE(sink.times[1].utc_offset_valid);
  EXPECT_FALSE(d.utc_offset_known());
}

TEST(ApplanixFrames, OutOfOrderGroup1TimesAreCounted) {
  const Bytes s = concat({group3(10.0, kGps, 2300, 18.0), group1(11.0, kGps), group1(11.0, kGps),
                          group1(10.5, kGps), group1(12.0, kGps)});
  ApplanixDecoder d;
  decode_all(s, d);
  EXPECT_EQ(d.counters().out_of_order_times, 2u);
}

TEST(ApplanixConfig, InitialWeekRange) {
  EXPECT_TRUE(ApplanixDecoder::check({}).ok());
  EXPECT_TRUE(ApplanixDecoder::check({0}).ok());
  EXPECT_TRUE(ApplanixDecoder::check({9998}).ok());
  EXPECT_FALSE(ApplanixDecoder::check({-2}).ok());
  EXPECT_FALSE(ApplanixDecoder::check({9999}).ok());
}

}  // namespace
}  // namespace georef::core::decode
