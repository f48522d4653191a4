// UBX decoder: the three real u-blox captures (gpsd NEO-M8L ADR and NEO-M8U UDR, pyubx2 F9R
// sensor fusion) against what gpsd's .chk files print, exact frame counts per message type,
// chunking independence, hand-built frames for what no capture has (TIM-TM2, edge cases of
// time and framing), and the corruption suite.
#include "georef/core/decode/ubx_decoder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/core/utc.hpp"
#include "support/decoder_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::test {
namespace {

using core::GpsTime;
using core::NavStatus;
using core::decode::NavRecord;
using core::decode::UbxDecoder;
using core::decode::UbxDecoderConfig;
namespace nav_field = core::decode::nav_field;

constexpr char kM8l[] = "ublox/gpsd_ublox-neo-m8l.log";
constexpr char kM8u[] = "ublox/gpsd_ublox-neo-m8u-hnr.log";
constexpr char kSf[] = "ublox/pyubx2_pygpsdata-SF-calibration.log";

// gpsd prints lat/lon with 9 decimals of a degree (the wire has 7): half a unit of the 9th.
constexpr double kLatLonTolDeg = 0.5e-9;
// gpsd prints altHAE / epv with 3-4 decimals of a metre (the wire has mm).
constexpr double kHeightTolM = 0.5e-3;
// gpsd prints ATT angles with 3 decimals of a degree (the wire has 1e-5 deg).
constexpr double kAngleTolDeg = 0.5e-3;

double deg(double rad) {
  return core::rad_to_deg(rad);
}

// --- Hand-built frames. The checksum is computed here in closed form, independently of the
// decoder's running sums: CK_A = sum b_i, CK_B = sum (n - i) b_i (mod 256), i = 0..n-1.
std::vector<std::uint8_t> frame(std::uint8_t cls, std::uint8_t id,
                                const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> body = {cls, id, static_cast<std::uint8_t>(payload.size() & 0xFF),
                                    static_cast<std::uint8_t>(payload.size() >> 8)};
  body.insert(body.end(), payload.begin(), payload.end());
  unsigned a = 0, b = 0;
  const std::size_t n = body.size();
  for (std::size_t i = 0; i < n; ++i) {
    a += body[i];
    b += static_cast<unsigned>((n - i) % 256) * body[i];
  }
  std::vector<std::uint8_t> out = {0xB5, 0x62};
  out.insert(out.end(), body.begin(), body.end());
  out.push_back(static_cast<std::uint8_t>(a % 256));
  out.push_back(static_cast<std::uint8_t>(b % 256));
  return out;
}

struct Payload {
  std::vector<std::uint8_t> bytes;
  explicit Payload(std::size_t n) : bytes(n, 0) {}
  Payload& u8(std::size_t at, unsigned v) {
    bytes.at(at) = static_cast<std::uint8_t>(v);
    return *this;
  }
  Payload& u16(std::size_t at, unsigned v) { return u8(at, v & 0xFF).u8(at + 1, v >> 8); }
  Payload& u32(std::size_t at, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) u8(at + static_cast<std::size_t>(k), (v >> (8 * k)) & 0xFF);
    return *this;
  }
  Payload& i32(std::size_t at, std::int32_t v) { return u32(at, static_cast<std::uint32_t>(v)); }
};

std::vector<std::uint8_t> cat(std::initializer_list<std::vector<std::uint8_t>> parts) {
  std::vector<std::uint8_t> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::vector<std::uint8_t> text(const char* s) {
  return std::vector<std::uint8_t>(s, s + std::char_traits<char>::length(s));
}

// NAV-TIMEGPS: iTOW ms, fTOW ns, week, leapS, valid bits.
std::vector<std::uint8_t> timegps(std::uint32_t itow, std::int32_t ftow, unsigned week, int leap,
                                  unsigned valid) {
  Payload p(16);
  p.u32(0, itow).i32(4, ftow).u16(8, week).u8(10, static_cast<unsigned>(leap) & 0xFF).u8(11, valid);
  return frame(0x01, 0x20, p.bytes);
}

// NAV-PVT of a 3-D fix at 48 N 9 E, with a UTC date/time.
std::vector<std::uint8_t> nav_pvt(std::uint32_t itow, unsigned fix_type, unsigned flags,
                                  unsigned valid, unsigned year, unsigned month, unsigned day,
                                  unsigned hour, unsigned minute, unsigned second) {
  Payload p(92);
  p.u32(0, itow).u16(4, year).u8(6, month).u8(7, day).u8(8, hour).u8(9, minute).u8(10, second);
  p.u8(11, valid).i32(16, -422'154).u8(20, fix_type).u8(21, flags);
  p.i32(24, 90'000'000).i32(28, 480'000'000).i32(32, 311'221).i32(36, 263'610);
  p.u32(40, 5'099).u32(44, 11'285).i32(48, -319).i32(52, -285).i32(56, -1'031).u32(68, 313);
  return frame(0x01, 0x07, p.bytes);
}

// NAV-ATT with roll, pitch, heading in 1e-5 deg and accuracies.
std::vector<std::uint8_t> nav_att(std::uint32_t itow, std::int32_t roll, std::int32_t pitch,
                                  std::int32_t heading, std::uint32_t acc_roll) {
  Payload p(32);
  p.u32(0, itow).i32(8, roll).i32(12, pitch).i32(16, heading);
  p.u32(20, acc_roll).u32(24, 32'024).u32(28, 484'862);
  return frame(0x01, 0x05, p.bytes);
}

struct Edge {
  unsigned wn;
  std::uint32_t tow_ms, sub_ns;
};
// TIM-TM2: channel, flags, count, rising and falling edge times.
std::vector<std::uint8_t> tim_tm2(unsigned channel, unsigned flags, unsigned count, Edge rise,
                                  Edge fall) {
  Payload p(28);
  p.u8(0, channel).u8(1, flags).u16(2, count).u16(4, rise.wn).u16(6, fall.wn);
  p.u32(8, rise.tow_ms).u32(12, rise.sub_ns).u32(16, fall.tow_ms).u32(20, fall.sub_ns);
  p.u32(24, 50);
  return frame(0x0D, 0x03, p.bytes);
}

constexpr unsigned kRise = 0x80, kFall = 0x04, kTimeValid = 0x40, kGnss = 1u << 3, kUtc = 2u << 3;

CapturingSink decode(UbxDecoder& d, const std::vector<std::uint8_t>& bytes) {
  CapturingSink sink;
  d.feed(bytes.data(), bytes.size(), sink);
  expect_counters_add_up(d, sink.all.size());
  return sink;
}

GpsTime gps(std::int32_t week, double seconds_of_week) {
  return *core::gps_time_from_week_seconds(week, seconds_of_week);
}

core::UtcDateTime utc_of(GpsTime t) {
  static const core::LeapSeconds leaps;
  return core::to_utc(t, leaps);
}

const NavRecord* find_nav(const CapturingSink& s, std::uint32_t id, GpsTime t) {
  for (const NavRecord& r : s.navs) {
    if (r.message_id == id && r.t_gps == t) return &r;
  }
  return nullptr;
}

std::size_t count_id(const CapturingSink& s, std::uint32_t id) {
  std::size_t n = 0;
  for (const NavRecord& r : s.navs) n += r.message_id == id ? 1 : 0;
  return n;
}

// --- The NEO-M8L capture (gpsd test/daemon/ublox-neo-m8l.log + .chk).

TEST(UbxFixture, NeoM8lFramesPerTypeAndNoFailures) {
  REQUIRE_FIXTURE(bytes, kM8l);
  UbxDecoder d;
  const CapturingSink s = decode(d, bytes);
  const auto& c = d.counters();
  EXPECT_EQ(c.checksum_failures, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.oversize, 0u);
  EXPECT_EQ(c.frames_accepted, 1388u);
  EXPECT_EQ(d.buffered(), 0u);
  const auto& m = d.message_counts();
  EXPECT_EQ(m.nav_pvt, 19u);
  EXPECT_EQ(m.nav_timegps, 19u);
  EXPECT_EQ(m.esf_ins, 19u);
  EXPECT_EQ(m.hnr_pvt, 189u);
  EXPECT_EQ(m.hnr_att, 189u);
  EXPECT_EQ(m.hnr_ins, 189u);
  EXPECT_EQ(m.nav_att + m.nav_pvat + m.tim_tm2, 0u);
  EXPECT_EQ(m.without_week, 0u);  // the first HNR-PVT carries a valid UTC date
  // NAV 01 01/04/11/35/3D/61 x19, ESF-MEAS x612, ESF-STATUS x19, ESF-ALG x19.
  EXPECT_EQ(c.unknown_messages, 6 * 19u + 612u + 19u + 19u);
  EXPECT_EQ(count_id(s, 0x0107), 19u);
  EXPECT_EQ(count_id(s, 0x2800), 189u);
  EXPECT_EQ(count_id(s, 0x2801), 189u);
  EXPECT_EQ(s.times.size(), 19u);
  EXPECT_EQ(c.records, 19u + 189u + 189u + 19u);
  // Comment lines and interleaved NMEA are skipped, nothing else.
  EXPECT_GT(c.bytes_skipped, 0u);
  EXPECT_EQ(c.out_of_order_times, 0u);
}

TEST(UbxFixture, NeoM8lValuesMatchGpsdChk) {
  REQUIRE_FIXTURE(bytes, kM8l);
  UbxDecoder d;
  const CapturingSink s = decode(d, bytes);
  ASSERT_FALSE(s.navs.empty());

  // First TPV: "time":"2024-01-30T15:31:52.100Z","lat":48.740960500,"lon":9.311732800,
  // "altHAE":311.2210, "eph":5.099, "epv":11.285 -- from the first HNR-PVT (status 6 = DR).
  const NavRecord& first = s.navs.front();
  EXPECT_EQ(first.message_id, 0x2800u);
  EXPECT_TRUE(first.time_valid);
  EXPECT_EQ(first.t_gps, gps(2299, 228730.1));
  EXPECT_EQ(utc_of(first.t_gps), (core::UtcDateTime{2024, 1, 30, 15, 31, 52, 100'000'000}));
  EXPECT_NEAR(deg(first.position.lat_rad), 48.740960500, kLatLonTolDeg);
  EXPECT_NEAR(deg(first.position.lon_rad), 9.311732800, kLatLonTolDeg);
  EXPECT_NEAR(first.position.h_ell_m, 311.2210, kHeightTolM);
  EXPECT_NEAR(first.sigmas.north_m, 5.099, 1e-6);
  EXPECT_NEAR(first.sigmas.down_m, 11.285, 1e-6);
  EXPECT_EQ(first.fields & nav_field::kVelocity, 0u);  // HNR-PVT has no NED velocity
  // gpsFix 4 (GNSS + DR), gnssFixOK, and no carrier solution (no NAV-PVT before it says fixed):
  // degraded, as GGA quality 1 (fix_status.hpp).
  EXPECT_EQ(first.status, NavStatus::kDegraded);
  EXPECT_EQ(first.receiver_status, 0x1D04u);

  // First ATT: "time":"2024-01-30T15:31:52.100Z","heading":250.909,"pitch":8.748,"roll":-0.591
  const NavRecord* att = find_nav(s, 0x2801, gps(2299, 228730.1));
  ASSERT_NE(att, nullptr);
  EXPECT_EQ(att->fields, nav_field::kAttitude | nav_field::kAttitudeSigma);
  EXPECT_NEAR(deg(att->attitude.heading_rad), 250.909, kAngleTolDeg);
  EXPECT_NEAR(deg(att->attitude.pitch_rad), 8.748, kAngleTolDeg);
  EXPECT_NEAR(deg(att->attitude.roll_rad), -0.591, kAngleTolDeg);
  // ATT at "2024-01-30T15:31:53.000Z": "heading":229.226,"pitch":8.516,"roll":3.088
  att = find_nav(s, 0x2801, gps(2299, 228731.0));
  ASSERT_NE(att, nullptr);
  EXPECT_NEAR(deg(att->attitude.heading_rad), 229.226, kAngleTolDeg);
  EXPECT_NEAR(deg(att->attitude.pitch_rad), 8.516, kAngleTolDeg);
  EXPECT_NEAR(deg(att->attitude.roll_rad), 3.088, kAngleTolDeg);

  // NAV-PVT TPVs ("status":2, DGPS): 15:31:53.000 lat 48.740962300 lon 9.311731900
  // altHAE 312.5700 epv 11.750 eps 0.33; 15:31:54.000 lat 48.740966200 lon 9.311728500
  // altHAE 312.9560 epv 11.834.
  const NavRecord* pvt = find_nav(s, 0x0107, gps(2299, 228731.0));
  ASSERT_NE(pvt, nullptr);
  EXPECT_EQ(utc_of(pvt->t_gps), (core::UtcDateTime{2024, 1, 30, 15, 31, 53, 0}));
  EXPECT_NEAR(deg(pvt->position.lat_rad), 48.740962300, kLatLonTolDeg);
  EXPECT_NEAR(deg(pvt->position.lon_rad), 9.311731900, kLatLonTolDeg);
  EXPECT_NEAR(pvt->position.h_ell_m, 312.5700, kHeightTolM);
  EXPECT_NEAR(pvt->sigmas.down_m, 11.750, 1e-6);
  EXPECT_NEAR(pvt->sigmas.vn_mps, 0.33, 1e-6);
  // "speed":0.062 is the ground speed of velN -54, velE 30 mm/s.
  EXPECT_NEAR(std::hypot(pvt->v_n_mps.x(), pvt->v_n_mps.y()), 0.062, 0.5e-3);
  EXPECT_NE(pvt->fields & nav_field::kVelocity, 0u);
  EXPECT_EQ(pvt->status, NavStatus::kDegraded);  // fixType 4, flags 0x23: carrSoln none
  pvt = find_nav(s, 0x0107, gps(2299, 228732.0));
  ASSERT_NE(pvt, nullptr);
  EXPECT_NEAR(deg(pvt->position.lat_rad), 48.740966200, kLatLonTolDeg);
  EXPECT_NEAR(deg(pvt->position.lon_rad), 9.311728500, kLatLonTolDeg);
  EXPECT_NEAR(pvt->position.h_ell_m, 312.9560, kHeightTolM);
  EXPECT_NEAR(pvt->sigmas.down_m, 11.834, 1e-6);

  // NAV-TIMEGPS: "leapseconds":18; week 2299, iTOW 228730000 ms, fTOW -422153 ns.
  const auto& tf = s.times.front();
  EXPECT_TRUE(tf.time_valid);
  EXPECT_TRUE(tf.utc_offset_valid);
  EXPECT_EQ(tf.gps_minus_utc_s, 18);
  EXPECT_EQ(tf.t_gps, core::gps_time_from_week(2299, 228'730'000'000'000LL - 422'153));
  for (const auto& t : s.times) EXPECT_EQ(t.gps_minus_utc_s, 18);
}

// --- The NEO-M8U capture (gpsd test/daemon/ublox-neo-m8u-hnr.log + .chk).

TEST(UbxFixture, NeoM8uFramesPerTypeAndValues) {
  REQUIRE_FIXTURE(bytes, kM8u);
  UbxDecoder d;
  const CapturingSink s = decode(d, bytes);
  const auto& c = d.counters();
  EXPECT_EQ(c.checksum_failures, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.frames_accepted, 46u);
  const auto& m = d.message_counts();
  EXPECT_EQ(m.hnr_pvt, 12u);
  EXPECT_EQ(m.hnr_att, 12u);
  EXPECT_EQ(m.hnr_ins, 12u);
  EXPECT_EQ(m.esf_ins, 1u);
  EXPECT_EQ(m.nav_pvt, 1u);
  EXPECT_EQ(m.nav_timegps, 1u);
  EXPECT_EQ(c.unknown_messages, 7u);  // NAV 01 01/04/11/35/61, ESF-STATUS, ESF-ALG
  EXPECT_EQ(s.navs.size(), 25u);

  // First TPV: "time":"2021-06-16T23:46:04.800Z","lat":44.068857800,"lon":-121.314087700,
  // "altHAE":1111.8000,"epv":6.053,"eph":3.024; ATT "heading":235.057,"pitch":-79.055,
  // "roll":0.000.
  const NavRecord& first = s.navs.front();
  EXPECT_EQ(first.message_id, 0x2800u);
  EXPECT_EQ(utc_of(first.t_gps), (core::UtcDateTime{2021, 6, 16, 23, 46, 4, 800'000'000}));
  EXPECT_EQ(first.t_gps, gps(2162, 344782.8));
  EXPECT_NEAR(deg(first.position.lat_rad), 44.068857800, kLatLonTolDeg);
  EXPECT_NEAR(deg(first.position.lon_rad), -121.314087700, kLatLonTolDeg);
  EXPECT_NEAR(first.position.h_ell_m, 1111.8000, kHeightTolM);
  EXPECT_NEAR(first.sigmas.east_m, 3.024, 1e-6);
  EXPECT_NEAR(first.sigmas.down_m, 6.053, 1e-6);
  const NavRecord* att = find_nav(s, 0x2801, first.t_gps);
  ASSERT_NE(att, nullptr);
  EXPECT_NEAR(deg(att->attitude.heading_rad), 235.057, kAngleTolDeg);
  EXPECT_NEAR(deg(att->attitude.pitch_rad), -79.055, kAngleTolDeg);
  EXPECT_NEAR(deg(att->attitude.roll_rad), 0.000, kAngleTolDeg);
  // A later TPV: "time":"2021-06-16T23:46:05.400Z","leapseconds":18,"lat":44.068857900,
  // "lon":-121.314088800,"altHAE":1111.8950.
  const NavRecord* hnr = find_nav(s, 0x2800, gps(2162, 344783.4));
  ASSERT_NE(hnr, nullptr);
  EXPECT_NEAR(deg(hnr->position.lat_rad), 44.068857900, kLatLonTolDeg);
  EXPECT_NEAR(deg(hnr->position.lon_rad), -121.314088800, kLatLonTolDeg);
  EXPECT_NEAR(hnr->position.h_ell_m, 1111.8950, kHeightTolM);
  ASSERT_EQ(s.times.size(), 1u);
  EXPECT_EQ(s.times[0].gps_minus_utc_s, 18);
  EXPECT_TRUE(s.times[0].utc_offset_valid);
}

// --- The pyubx2 F9R sensor-fusion capture: no expected output exists; its 0x01 0x17 frames
// (listed as NAV-COV in the fixture README) are NAV-PVAT. Checked for consistency: the week
// comes from NAV-PVAT's UTC date, and NAV-ATT gives the same attitude at the same iTOW.

TEST(UbxFixture, PyubxSensorFusionFramesPerTypeAndConsistency) {
  REQUIRE_FIXTURE(bytes, kSf);
  UbxDecoder d;
  const CapturingSink s = decode(d, bytes);
  const auto& c = d.counters();
  EXPECT_EQ(c.checksum_failures, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.frames_accepted, 1621u);
  EXPECT_EQ(c.bytes_skipped, 0u);  // a pure UBX stream
  const auto& m = d.message_counts();
  EXPECT_EQ(m.nav_pvat, 527u);
  EXPECT_EQ(m.nav_att, 527u);
  EXPECT_EQ(m.without_week, 0u);
  // ESF-STATUS x527, ACK x1, CFG x1, MON-VER x8 (4 polls), 0x13 0x10 x30 (10 polls).
  EXPECT_EQ(c.unknown_messages, 527u + 1u + 1u + 8u + 30u);
  EXPECT_EQ(s.navs.size(), 2 * 527u);

  // First NAV-PVAT: iTOW 136153000 ms, UTC 2026-04-20 13:48:55 (+18 s = GPS).
  const NavRecord& pvat = s.navs.front();
  EXPECT_EQ(pvat.message_id, 0x0117u);
  EXPECT_EQ(utc_of(pvat.t_gps), (core::UtcDateTime{2026, 4, 20, 13, 48, 55, 0}));
  EXPECT_EQ(core::to_week_time(pvat.t_gps).ns_of_week, 136'153'000'000'000LL);
  EXPECT_NEAR(deg(pvat.position.lat_rad), 51.2623256, 1e-12);
  EXPECT_NEAR(deg(pvat.position.lon_rad), -0.5732272, 1e-12);
  EXPECT_NEAR(pvat.position.h_ell_m, 82.729, 1e-9);
  EXPECT_EQ(pvat.fields & nav_field::kAttitude, nav_field::kAttitude);
  EXPECT_EQ(pvat.status, NavStatus::kDegraded);  // fixType 4, flags 0x3B: carrSoln none
  for (const NavRecord& r : s.navs) {
    if (r.message_id != 0x0105) continue;
    const NavRecord* same = find_nav(s, 0x0117, r.t_gps);
    ASSERT_NE(same, nullptr);
    // Same angles to the 1e-5 deg unit of both messages.
    EXPECT_NEAR(deg(r.attitude.roll_rad), deg(same->attitude.roll_rad), 1e-9);
    EXPECT_NEAR(deg(r.attitude.pitch_rad), deg(same->attitude.pitch_rad), 1e-9);
    EXPECT_NEAR(deg(r.attitude.heading_rad), deg(same->attitude.heading_rad), 1e-9);
    // NAV-ATT accuracies (1e-5 deg) round to NAV-PVAT's (1e-2 deg).
    EXPECT_NEAR(deg(r.sigmas.heading_rad), deg(same->sigmas.heading_rad), 0.0051);
  }
}

// --- Chunking independence and counters at every moment.

TEST(UbxFixture, ByteByByteGivesTheSameRecordsAsOneChunk) {
  for (const char* name : {kM8l, kM8u, kSf}) {
    REQUIRE_FIXTURE(bytes, name);
    UbxDecoder whole;
    const CapturingSink reference = decode(whole, bytes);
    UbxDecoder bytewise;
    CapturingSink sink;
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      bytewise.feed(&bytes[i], 1, sink);
      if (i % 997 == 0) expect_counters_add_up(bytewise, sink.all.size());
    }
    expect_counters_add_up(bytewise, sink.all.size());
    EXPECT_EQ(sink.all, reference.all) << name;
    EXPECT_EQ(bytewise.counters().bytes_skipped, whole.counters().bytes_skipped) << name;
  }
}

TEST(UbxFixture, CorruptionSuite) {
  for (const char* name : {kM8l, kM8u, kSf}) {
    REQUIRE_FIXTURE(bytes, name);
    SCOPED_TRACE(name);
    run_corruption_suite([] { return std::make_unique<UbxDecoder>(); }, bytes);
  }
}

// --- Hand-built frames.

TEST(UbxFrames, TimTm2RisingEdgeInGpsTimeBecomesAnEvent) {
  UbxDecoder d;
  // Week 2299, 228730.123456789 s: towMsR = 228730123 ms, towSubMsR = 456789 ns.
  const auto bytes = tim_tm2(0, kRise | kTimeValid | kGnss | 0x01, 7, {2299, 228'730'123, 456'789},
                             {2299, 228'730'140, 0});
  const CapturingSink s = decode(d, bytes);
  ASSERT_EQ(s.events.size(), 1u);
  const auto& e = s.events[0];
  EXPECT_EQ(e.message_id, 0x0D03u);
  EXPECT_EQ(e.input, 1u);  // EXTINT0
  EXPECT_EQ(e.count, 7u);
  EXPECT_FALSE(e.has_position);
  EXPECT_EQ(e.t_gps, core::gps_time_from_week(2299, 228'730'123'456'789LL));
  EXPECT_EQ(d.message_counts().tim_tm2, 1u);
}

TEST(UbxFrames, TimTm2EdgeSelectionChannelAndMissedEdges) {
  UbxDecoderConfig config;
  config.mark_edge = UbxDecoderConfig::MarkEdge::kBoth;
  UbxDecoder d(config);
  const Edge rise{2299, 1'000, 250}, fall{2299, 1'002, 999'999};
  const auto bytes = cat({tim_tm2(1, kRise | kFall | kTimeValid | kGnss, 10, rise, fall),
                          tim_tm2(1, kRise | kTimeValid | kGnss, 13, {2299, 2'000, 0}, fall)});
  const CapturingSink s = decode(d, bytes);
  ASSERT_EQ(s.events.size(), 3u);
  EXPECT_EQ(s.events[0].t_gps, core::gps_time_from_week(2299, 1'000'000'250LL));
  EXPECT_EQ(s.events[1].t_gps, core::gps_time_from_week(2299, 1'002'999'999LL));
  EXPECT_EQ(s.events[0].input, 2u);  // EXTINT1
  EXPECT_EQ(s.events[2].count, 13u);
  EXPECT_EQ(d.message_counts().marks_missed, 2u);  // counts 11 and 12 never reported

  UbxDecoderConfig falling;
  falling.mark_edge = UbxDecoderConfig::MarkEdge::kFalling;
  UbxDecoder f(falling);
  const CapturingSink sf = decode(f, bytes);
  ASSERT_EQ(sf.events.size(), 1u);  // only the first frame has a new falling edge
  EXPECT_EQ(sf.events[0].t_gps, core::gps_time_from_week(2299, 1'002'999'999LL));
}

TEST(UbxFrames, TimTm2WithoutUsableTimeIsDroppedAndCounted) {
  UbxDecoder d;
  const Edge rise{2299, 5'000, 0}, none{0, 0, 0};
  const auto bytes =
      cat({tim_tm2(0, kRise | kGnss, 1, rise, none),              // time not valid
           tim_tm2(0, kRise | kTimeValid, 2, rise, none),         // receiver time base
           tim_tm2(0, kRise | kTimeValid | kUtc, 3, rise, none),  // UTC, leapS unknown
           timegps(5'000, 0, 2299, 18, 0x07),                     // leapS 18, valid
           tim_tm2(0, kRise | kTimeValid | kUtc, 4, rise, none),  // UTC + 18 s
           tim_tm2(0, kTimeValid | kGnss, 4, rise, none)});       // no new edge
  const CapturingSink s = decode(d, bytes);
  EXPECT_EQ(d.message_counts().marks_without_time, 3u);
  ASSERT_EQ(s.events.size(), 1u);
  EXPECT_EQ(s.events[0].count, 4u);
  EXPECT_EQ(s.events[0].t_gps, core::gps_time_from_week(2299, 5'000'000'000LL + 18'000'000'000LL));
  EXPECT_EQ(d.counters().malformed, 0u);
}

TEST(UbxFrames, TimTm2WithImpossibleSubMillisecondIsMalformed) {
  UbxDecoder d;
  const auto bytes = tim_tm2(0, kRise | kTimeValid | kGnss, 1, {2299, 5'000, 1'000'000}, {});
  const CapturingSink s = decode(d, bytes);
  EXPECT_TRUE(s.events.empty());
  EXPECT_EQ(d.counters().malformed, 1u);
  EXPECT_EQ(d.counters().frames_accepted, 0u);
  EXPECT_EQ(d.counters().bytes_skipped, bytes.size());
}

TEST(UbxFrames, NavPvtStatusMappingAndRawCode) {
  struct Case {
    unsigned fix, flags;
    NavStatus status;
    bool position;
  };
  const Case cases[] = {
      {0, 0x01, NavStatus::kInvalid, false}, {1, 0x01, NavStatus::kDegraded, true},
      {2, 0x01, NavStatus::kDegraded, true}, {3, 0x01, NavStatus::kDegraded, true},
      {4, 0x03, NavStatus::kDegraded, true}, {5, 0x01, NavStatus::kInvalid, false},
      {3, 0x00, NavStatus::kInvalid, true},  {3, 0x81, NavStatus::kGood, true},
      {4, 0x83, NavStatus::kGood, true},     {3, 0x41, NavStatus::kDegraded, true},
      {2, 0x81, NavStatus::kDegraded, true}, {3, 0x80, NavStatus::kInvalid, true}};
  for (const Case& c : cases) {
    UbxDecoder d;
    const CapturingSink s =
        decode(d, nav_pvt(228'730'000, c.fix, c.flags, 0x07, 2024, 1, 30, 15, 31, 52));
    ASSERT_EQ(s.navs.size(), 1u);
    const NavRecord& r = s.navs[0];
    EXPECT_EQ(r.status, c.status) << c.fix << " " << c.flags;
    EXPECT_EQ(r.receiver_status, c.fix | (c.flags << 8));
    EXPECT_EQ((r.fields & nav_field::kPosition) != 0, c.position);
    EXPECT_NE(r.fields & nav_field::kStatus, 0u);
    if (c.position) {
      EXPECT_NEAR(deg(r.position.lat_rad), 48.0, 1e-12);
      EXPECT_NEAR(deg(r.position.lon_rad), 9.0, 1e-12);
      EXPECT_DOUBLE_EQ(r.position.h_ell_m, 311.221);  // height above ellipsoid, not hMSL
      EXPECT_DOUBLE_EQ(r.v_n_mps.z(), -1.031);
      EXPECT_FLOAT_EQ(r.sigmas.vd_mps, 0.313f);
      EXPECT_TRUE(std::isnan(r.sigmas.roll_rad));  // not given by NAV-PVT
    }
  }
}

TEST(UbxFrames, WeekComesFromUtcFieldsOrFromTheLastResolvedTime) {
  UbxDecoder d;
  // NAV-ATT before anything gives the week: withheld. Then NAV-TIMEGPS gives week 2299.
  // Saturday 23:58:20 GPS, 100 s before the end of week 2299.
  const auto bytes =
      cat({nav_att(604'700'000, 100, 200, 300, 10), timegps(604'700'000, -400, 2299, 18, 7),
           nav_att(604'700'000, 100, 200, 300, 10),
           // iTOW just after the rollover: the nearest week is 2300.
           nav_att(1'000, 100, 200, 300, 0)});
  const CapturingSink s = decode(d, bytes);
  EXPECT_EQ(d.message_counts().without_week, 1u);
  ASSERT_EQ(s.navs.size(), 2u);
  EXPECT_EQ(s.navs[0].t_gps, core::gps_time_from_week(2299, 604'700'000'000'000LL));
  EXPECT_EQ(s.navs[1].t_gps, core::gps_time_from_week(2300, 1'000'000'000LL));
  // accRoll 0: roll not available.
  EXPECT_EQ(s.navs[1].fields, nav_field::kPitch | nav_field::kHeading | nav_field::kAttitudeSigma);
  EXPECT_TRUE(std::isnan(s.navs[1].sigmas.roll_rad));
  EXPECT_NEAR(deg(s.navs[0].attitude.heading_rad), 0.003, 1e-12);

  // NAV-PVT on Saturday 2024-02-03 23:59:50 UTC = GPS 2024-02-04 00:00:08 (week 2300, 8 s):
  // the UTC label lies in week 2299, iTOW in week 2300; the nearest week is right.
  UbxDecoder e;
  const CapturingSink t = decode(e, nav_pvt(8'000, 3, 0x01, 0x07, 2024, 2, 3, 23, 59, 50));
  ASSERT_EQ(t.navs.size(), 1u);
  EXPECT_EQ(t.navs[0].t_gps, core::gps_time_from_week(2300, 8'000'000'000LL));
  EXPECT_TRUE(t.navs[0].time_valid);
  // Without validDate/validTime and without any reference: withheld.
  UbxDecoder f;
  const CapturingSink u = decode(f, nav_pvt(8'000, 3, 0x01, 0x00, 2024, 2, 3, 23, 59, 50));
  EXPECT_TRUE(u.navs.empty());
  EXPECT_EQ(f.message_counts().without_week, 1u);
}

TEST(UbxFrames, TimeGpsNegativeFractionCrossesTheWeekStart) {
  UbxDecoder d;
  const CapturingSink s =
      decode(d, cat({timegps(0, -250'000, 2300, 18, 0x07), timegps(0, 0, 2300, 17, 0x03)}));
  ASSERT_EQ(s.times.size(), 2u);
  EXPECT_EQ(s.times[0].t_gps, core::gps_time_from_week(2300, 0) - 250'000);
  EXPECT_TRUE(s.times[0].time_valid);
  EXPECT_TRUE(s.times[0].utc_offset_valid);
  EXPECT_FALSE(s.times[1].utc_offset_valid);  // leapSValid clear
  EXPECT_EQ(s.times[1].gps_minus_utc_s, 17);
}

TEST(UbxFrames, NmeaAndGarbageBetweenFramesAreSkipped) {
  UbxDecoder d;
  const auto pvt = nav_pvt(228'730'000, 3, 0x01, 0x07, 2024, 1, 30, 15, 31, 52);
  const auto nmea =
      text("$GPGGA,153152.10,4844.4576300,N,00918.7039680,E,1,00,,263.61,M,46.091,M,,*74\r\n");
  const std::vector<std::uint8_t> junk = {0xB5, 0x00, 0x62, 0xB5, 0xB5};
  const auto bytes = cat({nmea, pvt, junk, nmea, pvt});
  const CapturingSink s = decode(d, bytes);
  EXPECT_EQ(s.navs.size(), 2u);
  EXPECT_EQ(d.counters().frames_accepted, 2u);
  EXPECT_EQ(d.counters().bytes_skipped, 2 * nmea.size() + junk.size());
  EXPECT_EQ(d.counters().checksum_failures, 0u);
  EXPECT_EQ(d.counters().resyncs, 1u);             // lost sync once, after the first frame
  EXPECT_EQ(d.counters().out_of_order_times, 1u);  // the same NAV-PVT twice
}

TEST(UbxFrames, FrameInsideABrokenFrameIsFound) {
  UbxDecoder d;
  // A header that announces a 40-byte payload, then a real frame right after it: the checksum
  // of the candidate fails; one byte is given up and the inner frame is found.
  std::vector<std::uint8_t> bytes = {0xB5, 0x62, 0x01, 0x99, 40, 0};
  const auto inner = timegps(1'000, 0, 2299, 18, 0x07);
  bytes.insert(bytes.end(), inner.begin(), inner.end());
  bytes.resize(bytes.size() + 40, 0x00);  // enough bytes to complete the false candidate
  CapturingSink s;
  for (std::uint8_t b : bytes) d.feed(&b, 1, s);
  expect_counters_add_up(d, s.all.size());
  ASSERT_EQ(s.times.size(), 1u);
  EXPECT_EQ(d.counters().checksum_failures, 1u);
  EXPECT_EQ(d.counters().bytes_in_frames, inner.size());
}

TEST(UbxFrames, BadChecksumOversizeImpossibleLengthAndPolls) {
  UbxDecoder d;
  auto bad = nav_pvt(228'730'000, 3, 0x01, 0x07, 2024, 1, 30, 15, 31, 52);
  bad[20] ^= 0x01;  // payload bit error: checksum fails
  const std::vector<std::uint8_t> oversize = {0xB5, 0x62, 0x02, 0x15, 0xFF, 0xFF};
  const auto short_pvt = frame(0x01, 0x07, std::vector<std::uint8_t>(40, 0));
  const auto poll = frame(0x01, 0x07, {});
  const auto mon = frame(0x0A, 0x04, std::vector<std::uint8_t>(40, 'x'));
  const CapturingSink s = decode(d, cat({bad, oversize, short_pvt, poll, mon}));
  EXPECT_TRUE(s.all.empty());
  const auto& c = d.counters();
  EXPECT_EQ(c.checksum_failures, 1u);
  EXPECT_EQ(c.oversize, 1u);
  EXPECT_EQ(c.malformed, 1u);
  EXPECT_EQ(c.frames_accepted, 2u);  // the poll and MON-VER
  EXPECT_EQ(c.unknown_messages, 2u);
  EXPECT_EQ(c.bytes_in_frames, poll.size() + mon.size());
  EXPECT_EQ(c.bytes_skipped, bad.size() + oversize.size() + short_pvt.size());
}

// --- Single-byte checksum corruptions, on a frame spelled out here (no fixture needed).
//
// UBX-18010854 "UBX checksum": CK_A and CK_B are the 8-bit Fletcher running sums over class, id,
// length and payload (CK_A += byte; CK_B += CK_A, each mod 256), sent CK_A then CK_B. A test that
// flips a payload bit breaks both bytes at once, so a check of only one of them would still pass
// it; each byte is corrupted alone below.

// NAV-TIMEGPS, week 2299, 228730 s - 422153 ns, leapS 18 s, all valid. CK_A CK_B were computed
// outside this file (a Python transcription of the running sums above).
const std::vector<std::uint8_t> kTimeGpsFrame = {
    0xB5, 0x62,              // sync chars
    0x01, 0x20,              // class NAV, id TIMEGPS
    0x10, 0x00,              // payload length 16, little-endian
    0x90, 0x24, 0xA2, 0x0D,  // iTOW 228730000 ms
    0xF7, 0x8E, 0xF9, 0xFF,  // fTOW -422153 ns
    0xFB, 0x08,              // week 2299
    0x12,                    // leapS 18 s
    0x07,                    // valid: towValid | weekValid | leapSValid
    0x00, 0x00, 0x00, 0x00,  // tAcc 0 ns
    0x2D, 0x33,              // CK_A, CK_B
};
constexpr std::size_t kTimeGpsLeapSAt = 16, kTimeGpsCkAAt = 22, kTimeGpsCkBAt = 23;

// The running sums of the specification, byte by byte (the closed form in frame() is the other
// independent form): rewrites the last two bytes of `f` to match its class..payload.
std::vector<std::uint8_t> with_checksum_recomputed(std::vector<std::uint8_t> f) {
  std::uint8_t ck_a = 0, ck_b = 0;
  for (std::size_t i = 2; i + 2 < f.size(); ++i) {
    ck_a = static_cast<std::uint8_t>(ck_a + f[i]);
    ck_b = static_cast<std::uint8_t>(ck_b + ck_a);
  }
  f[f.size() - 2] = ck_a;
  f[f.size() - 1] = ck_b;
  return f;
}

// Feeds `corrupted` followed by a good NAV-TIMEGPS one second later, in one chunk and byte by
// byte: the corrupted frame gives no record, is one checksum failure and all of its bytes are
// skipped, and the frame after it decodes (the decoder resynchronised).
void expect_checksum_failure_then_next_frame(const std::vector<std::uint8_t>& corrupted) {
  const auto next = timegps(228'731'000, 0, 2299, 18, 0x07);
  const auto stream = cat({corrupted, next});
  for (const std::size_t chunk_bytes : {stream.size(), std::size_t{1}}) {
    SCOPED_TRACE(chunk_bytes);
    UbxDecoder d;
    CapturingSink s;
    for (std::size_t at = 0; at < stream.size(); at += chunk_bytes) {
      d.feed(stream.data() + at, std::min(chunk_bytes, stream.size() - at), s);
    }
    expect_counters_add_up(d, s.all.size());
    const auto& c = d.counters();
    EXPECT_EQ(c.checksum_failures, 1u);
    EXPECT_EQ(c.malformed + c.oversize, 0u);
    EXPECT_EQ(c.frames_accepted, 1u);
    EXPECT_EQ(c.bytes_skipped, corrupted.size());
    EXPECT_EQ(c.bytes_in_frames, next.size());
    EXPECT_EQ(d.buffered(), 0u);
    ASSERT_EQ(s.all.size(), 1u);
    ASSERT_EQ(s.times.size(), 1u);
    EXPECT_EQ(s.times[0].t_gps, core::gps_time_from_week(2299, 228'731'000'000'000LL));
  }
}

TEST(UbxChecksum, SpelledOutFrameHasTheDocumentedChecksumAndDecodes) {
  // Both of the test's checksum forms reproduce the spelled-out bytes.
  EXPECT_EQ(timegps(228'730'000, -422'153, 2299, 18, 0x07), kTimeGpsFrame);
  EXPECT_EQ(with_checksum_recomputed(kTimeGpsFrame), kTimeGpsFrame);
  // Zero-length polls worked by hand: over class, id, 0, 0 the sums are CK_A = class + id and
  // CK_B = 4 class + 3 id (mod 256). CFG-PRT (06 00): 06 18; MON-VER (0A 04): 0E 34.
  EXPECT_EQ(frame(0x06, 0x00, {}),
            (std::vector<std::uint8_t>{0xB5, 0x62, 0x06, 0x00, 0, 0, 0x06, 0x18}));
  EXPECT_EQ(frame(0x0A, 0x04, {}),
            (std::vector<std::uint8_t>{0xB5, 0x62, 0x0A, 0x04, 0, 0, 0x0E, 0x34}));
  UbxDecoder d;
  const CapturingSink s = decode(d, kTimeGpsFrame);
  EXPECT_EQ(d.counters().frames_accepted, 1u);
  EXPECT_EQ(d.counters().checksum_failures, 0u);
  ASSERT_EQ(s.times.size(), 1u);
  EXPECT_EQ(s.times[0].t_gps, core::gps_time_from_week(2299, 228'730'000'000'000LL - 422'153));
  EXPECT_EQ(s.times[0].gps_minus_utc_s, 18);
  EXPECT_TRUE(s.times[0].time_valid);
}

TEST(UbxChecksum, OnlyCkAWrongIsRejectedAndTheNextFrameDecodes) {
  auto f = kTimeGpsFrame;
  f[kTimeGpsCkAAt] ^= 0x01;  // CK_B still right
  expect_checksum_failure_then_next_frame(f);
}

TEST(UbxChecksum, OnlyCkBWrongIsRejectedAndTheNextFrameDecodes) {
  auto f = kTimeGpsFrame;
  f[kTimeGpsCkBAt] ^= 0x01;  // CK_A still right
  expect_checksum_failure_then_next_frame(f);
}

TEST(UbxChecksum, PayloadByteWithTheOldChecksumIsRejected) {
  auto f = kTimeGpsFrame;
  f[kTimeGpsLeapSAt] = 17;
  expect_checksum_failure_then_next_frame(f);
}

TEST(UbxChecksum, PayloadByteWithBothChecksumBytesRecomputedDecodesTheNewValue) {
  // The same change with CK_A and CK_B made to match: accepted, and the decoder reads the new
  // leapS -- so the corruptions above fail on the checksum, not on something else in the frame.
  auto f = kTimeGpsFrame;
  f[kTimeGpsLeapSAt] = 17;
  f = with_checksum_recomputed(f);
  EXPECT_NE(f[kTimeGpsCkAAt], kTimeGpsFrame[kTimeGpsCkAAt]);
  EXPECT_NE(f[kTimeGpsCkBAt], kTimeGpsFrame[kTimeGpsCkBAt]);
  UbxDecoder d;
  const CapturingSink s = decode(d, f);
  EXPECT_EQ(d.counters().checksum_failures, 0u);
  ASSERT_EQ(s.times.size(), 1u);
  EXPECT_EQ(s.times[0].gps_minus_utc_s, 17);
}

TEST(UbxFrames, ResetForgetsThePartialFrame) {
  UbxDecoder d;
  const auto f = timegps(1'000, 0, 2299, 18, 0x07);
  CapturingSink s;
  d.feed(f.data(), 10, s);
  EXPECT_EQ(d.buffered(), 10u);
  d.reset();
  EXPECT_EQ(d.buffered(), 0u);
  d.feed(f.data(), f.size(), s);
  expect_counters_add_up(d, s.all.size());
  EXPECT_EQ(s.times.size(), 1u);
  EXPECT_EQ(d.counters().bytes_skipped, 10u);
}

}  // namespace
}  // namespace georef::test
