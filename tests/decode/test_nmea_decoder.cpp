// NMEA 0183 decoder: the three gpsd captures in shared/fixtures/nmea (every sentence, values
// against gpsd's .chk output), hand-built sentences for what they lack, and the corruption suite.
//
// Tolerances follow the printed precision of gpsd's JSON: lat/lon with 9 decimals (+-5e-10 deg,
// the NMEA minutes themselves are exact to 1e-8 min = 1.7e-10 deg), heights with 4 decimals
// (+-5e-5 m), speed with 3 (+-5e-4 m/s), track and heading with 3-4 decimals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "georef/core/decode/nmea_decoder.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "support/decoder_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::test {
namespace {

using core::GpsTime;
using core::NavStatus;
using core::decode::nmea_message_id;
using core::decode::NmeaConfig;
using core::decode::NmeaDecoder;
namespace nav_field = core::decode::nav_field;

constexpr const char* kRst39 = "nmea/gpsd_rst39.log";
constexpr const char* kSkytraq = "nmea/gpsd_skytraq-PX1172RH_DS.log";
constexpr const char* kFuzzy = "nmea/gpsd_nmea-fuzzy-cases.log";

// --- helpers written independently of the decoder ------------------------------------------

/// The NMEA checksum: XOR of the characters between '$' and '*'.
std::uint8_t xor_checksum(const std::string& body) {
  std::uint8_t x = 0;
  for (const char c : body) x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(c));
  return x;
}

/// "$<body>*hh\r\n" with the checksum computed here.
std::string sentence(const std::string& body, const char* end = "\r\n", char start = '$') {
  char hex[4];
  std::snprintf(hex, sizeof hex, "%02X", xor_checksum(body));
  return start + body + "*" + hex + end;
}

std::vector<std::uint8_t> bytes_of(const std::string& s) {
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

GpsTime gps(std::int32_t week, double seconds_of_week) {
  return *core::gps_time_from_week_seconds(week, seconds_of_week);
}

double deg(double rad) {
  return core::rad_to_deg(rad);
}

struct Decoded {
  CapturingSink sink;
  core::decode::DecoderCounters counters;
};

Decoded decode_all(const std::vector<std::uint8_t>& bytes, const NmeaConfig& config = {}) {
  NmeaDecoder d(config);
  Decoded out;
  d.feed(bytes.data(), bytes.size(), out.sink);
  expect_counters_add_up(d, out.sink.all.size());
  out.counters = d.counters();
  return out;
}

Decoded decode_text(const std::string& text, const NmeaConfig& config = {}) {
  return decode_all(bytes_of(text), config);
}

std::vector<const NavRecord*> navs_of(const Decoded& d, const char* formatter) {
  std::vector<const NavRecord*> out;
  for (const NavRecord& r : d.sink.navs) {
    if (r.message_id == nmea_message_id(formatter)) out.push_back(&r);
  }
  return out;
}

/// Sentences per address ("GPGGA", "PASHR") counted from the text, independently of the decoder.
std::map<std::string, int> count_sentences(const std::vector<std::uint8_t>& bytes) {
  std::map<std::string, int> n;
  const std::string text(bytes.begin(), bytes.end());
  std::size_t at = 0;
  while ((at = text.find('$', at)) != std::string::npos) {
    const std::size_t comma = text.find(',', at);
    n[text.substr(at + 1, comma - at - 1)]++;
    at = comma;
  }
  return n;
}

NmeaConfig with_date(std::int32_t y, std::int32_t m, std::int32_t d) {
  NmeaConfig c;
  c.initial_date = {y, m, d};
  return c;
}

// --- the captures --------------------------------------------------------------------------

// OxTS GPS/IMU, 2014-02-19: PASHR at 25 Hz, GGA at 10 Hz, RMC/ZDA/HDT at 1 Hz.
TEST(NmeaDecoderFixtures, Rst39EveryFrameAndCounts) {
  REQUIRE_FIXTURE(bytes, kRst39);
  const auto text_counts = count_sentences(bytes);
  EXPECT_EQ(text_counts.at("PASHR"), 100);
  EXPECT_EQ(text_counts.at("GPGGA"), 40);
  EXPECT_EQ(text_counts.at("GPRMC"), 4);
  EXPECT_EQ(text_counts.at("GPZDA"), 4);
  EXPECT_EQ(text_counts.at("GPHDT"), 4);
  const Decoded d = decode_all(bytes);
  EXPECT_EQ(d.counters.checksum_failures, 0u);
  EXPECT_EQ(d.counters.malformed, 0u);
  EXPECT_EQ(d.counters.oversize, 0u);
  EXPECT_EQ(d.counters.frames_accepted, 152u);
  EXPECT_EQ(d.counters.unknown_messages, 0u);
  EXPECT_EQ(d.counters.out_of_order_times, 0u);
  EXPECT_EQ(navs_of(d, "ASHR").size(), 100u);
  EXPECT_EQ(navs_of(d, "GGA").size(), 40u);
  EXPECT_EQ(navs_of(d, "RMC").size(), 4u);
  EXPECT_EQ(navs_of(d, "HDT").size(), 4u);
  EXPECT_EQ(d.sink.times.size(), 4u);
  // Only the 6 '#' comment lines are skipped; every CR LF is part of its sentence.
  std::size_t comment_bytes = 0;
  for (std::size_t i = 0, line = 0; i < bytes.size() && bytes[i] == '#'; i = line) {
    line = i;
    while (bytes[line] != '\n') ++line;
    comment_bytes += ++line - i;
  }
  EXPECT_EQ(d.counters.bytes_skipped, comment_bytes);
}

TEST(NmeaDecoderFixtures, Rst39Values) {
  REQUIRE_FIXTURE(bytes, kRst39);
  NmeaConfig config;
  // The GGA leave the geoid separation empty; gpsd's .chk fills in its own model's -33.830 m.
  config.fallback_geoid_separation_m = -33.830;
  const Decoded d = decode_all(bytes, config);
  const auto pashr = navs_of(d, "ASHR");
  const auto gga = navs_of(d, "GGA");
  const auto rmc = navs_of(d, "RMC");
  const auto hdt = navs_of(d, "HDT");
  ASSERT_EQ(pashr.size(), 100u);
  ASSERT_EQ(gga.size(), 40u);

  // The first PASHR precedes the first RMC: no date yet.
  EXPECT_FALSE(pashr[0]->time_valid);
  EXPECT_EQ(pashr[0]->t_gps.ns, 0);
  EXPECT_TRUE(pashr[1]->time_valid);

  // ZDA 204133.000, 19 02 2014 -> GPS week 1780, 333709 s (GPS - UTC = 16 s in 2014). gpsd's .chk
  // dates this capture 2033-10-05 (its week-rollover guess); the ZDA says 2014.
  ASSERT_EQ(d.sink.times.size(), 4u);
  EXPECT_EQ(d.sink.times[0].t_gps, gps(1780, 333709.0));
  EXPECT_EQ(d.sink.times[0].gps_minus_utc_s, 16);
  EXPECT_FALSE(d.sink.times[0].utc_offset_valid);
  EXPECT_TRUE(d.sink.times[0].time_valid);
  EXPECT_EQ(d.sink.times[3].t_gps, gps(1780, 333712.0));

  // GGA 204132.20 (.chk TPV): lat 42.095565767, lon -88.034013950, altHAE 188.0825 (altMSL
  // 221.912 + gpsd's geoid; its printed -33.830 is rounded, hence 1 mm).
  const NavRecord& g = *gga[1];
  EXPECT_EQ(g.fields, nav_field::kPosition | nav_field::kStatus);
  EXPECT_NEAR(deg(g.position.lat_rad), 42.095565767, 5e-10);
  EXPECT_NEAR(deg(g.position.lon_rad), -88.034013950, 5e-10);
  EXPECT_NEAR(g.position.h_ell_m, 188.0825, 1e-3);
  EXPECT_EQ(g.status, NavStatus::kDegraded);  // quality 2, DGPS
  EXPECT_EQ(g.receiver_status, 2);
  EXPECT_EQ(g.t_gps, gps(1780, 333708.2));

  // RMC 204132.00: 9.415 kn at 21.404 deg -> .chk speed 4.843 m/s, track 21.4040.
  ASSERT_EQ(rmc.size(), 4u);
  const NavRecord& v = *rmc[0];
  // Mode D: DGPS or (NMEA 2.3) RTK, no class of its own; the GGA of the epoch gives the status.
  EXPECT_EQ(v.fields, nav_field::kVelocity);
  EXPECT_NEAR(std::hypot(v.v_n_mps.x(), v.v_n_mps.y()), 4.843, 5e-4);
  EXPECT_NEAR(deg(std::atan2(v.v_n_mps.y(), v.v_n_mps.x())), 21.4040, 5e-5);
  EXPECT_TRUE(std::isnan(v.v_n_mps.z()));  // NMEA has no vertical velocity
  EXPECT_EQ(v.t_gps, gps(1780, 333708.0));
  EXPECT_EQ(v.receiver_status, ('A' << 8) | 'D');

  // HDT: .chk ATT headings 25.500, 43.310, 61.490, 74.790, at the epoch of the GGA before each.
  ASSERT_EQ(hdt.size(), 4u);
  const double headings[] = {25.500, 43.310, 61.490, 74.790};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(deg(hdt[i]->attitude.heading_rad), headings[i], 5e-4);
    EXPECT_EQ(hdt[i]->fields, nav_field::kHeading);
    EXPECT_EQ(hdt[i]->t_gps, d.sink.times[i].t_gps);  // the ZDA that follows has the same time
  }

  // PASHR 204133.000,025.50,T,+00.19,-00.74,-00.84..,0.151,0.088,0.569,1,0 (the log's text; the
  // .chk has no ATT for OxTS PASHR).
  const NavRecord* p = nullptr;
  for (const NavRecord* r : pashr) {
    if (r->t_gps == gps(1780, 333709.0)) p = r;
  }
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->fields, nav_field::kAttitude | nav_field::kAttitudeSigma | nav_field::kStatus);
  EXPECT_NEAR(deg(p->attitude.heading_rad), 25.50, 1e-12);
  EXPECT_NEAR(deg(p->attitude.roll_rad), 0.19, 1e-12);
  EXPECT_NEAR(deg(p->attitude.pitch_rad), -0.74, 1e-12);
  EXPECT_NEAR(deg(p->sigmas.roll_rad), 0.151, 1e-6);
  EXPECT_NEAR(deg(p->sigmas.pitch_rad), 0.088, 1e-6);
  EXPECT_NEAR(deg(p->sigmas.heading_rad), 0.569, 1e-6);
  EXPECT_EQ(p->receiver_status, (1 << 8) | 0);
  EXPECT_EQ(p->status, NavStatus::kAligning);  // two-level dialect: INS flag 0
  // 25 Hz: consecutive PASHR 40 ms apart.
  EXPECT_EQ(pashr[2]->t_gps - pashr[1]->t_gps, 40 * core::kNsPerMillisecond);
}

// Skytraq PX1172RH dual antenna, 2022-03-29: HDT/THS headings, GGA quality 5, much unknown.
TEST(NmeaDecoderFixtures, SkytraqEveryFrameAndValues) {
  REQUIRE_FIXTURE(bytes, kSkytraq);
  const auto text_counts = count_sentences(bytes);
  EXPECT_EQ(text_counts.at("GPGGA"), 9);
  EXPECT_EQ(text_counts.at("GNRMC"), 9);
  EXPECT_EQ(text_counts.at("GNZDA"), 9);
  EXPECT_EQ(text_counts.at("GNTHS"), 9);
  EXPECT_EQ(text_counts.at("GNHDT"), 9);
  EXPECT_EQ(text_counts.at("PSTI"), 54);
  const Decoded d = decode_all(bytes);
  EXPECT_EQ(d.counters.checksum_failures, 0u);
  EXPECT_EQ(d.counters.malformed, 0u);
  EXPECT_EQ(d.counters.oversize, 0u);
  EXPECT_EQ(d.counters.frames_accepted, 195u);
  // GSV 42, GSA 36, GLL 9, VTG 9, PSTI 54.
  EXPECT_EQ(d.counters.unknown_messages, 150u);
  EXPECT_EQ(navs_of(d, "GGA").size(), 9u);
  EXPECT_EQ(navs_of(d, "RMC").size(), 9u);
  EXPECT_EQ(navs_of(d, "THS").size(), 9u);
  EXPECT_EQ(navs_of(d, "HDT").size(), 9u);
  EXPECT_EQ(d.sink.times.size(), 9u);
  EXPECT_EQ(d.counters.out_of_order_times, 0u);

  // GGA 003832.000 comes before any RMC/ZDA: position without a valid time.
  const auto gga = navs_of(d, "GGA");
  EXPECT_FALSE(gga[0]->time_valid);
  // .chk TPV: lat 44.068785103, lon -121.314063962, altHAE 1107.3300 (1127.630 - 20.300).
  EXPECT_NEAR(deg(gga[0]->position.lat_rad), 44.068785103, 5e-10);
  EXPECT_NEAR(deg(gga[0]->position.lon_rad), -121.314063962, 5e-10);
  EXPECT_NEAR(gga[0]->position.h_ell_m, 1107.3300, 5e-5);
  EXPECT_EQ(gga[0]->status, NavStatus::kDegraded);  // quality 5, RTK float
  EXPECT_EQ(gga[0]->receiver_status, 5);
  // The second GGA (003833.000) is dated by the RMC/ZDA of 2022-03-29: week 2203, 175131 s.
  EXPECT_TRUE(gga[1]->time_valid);
  EXPECT_EQ(gga[1]->t_gps, gps(2203, 175131.0));

  // ZDA 003832.000 29 03 2022 -> GPS - UTC 18 s.
  EXPECT_EQ(d.sink.times[0].t_gps, gps(2203, 175130.0));
  EXPECT_EQ(d.sink.times[0].gps_minus_utc_s, 18);

  // THS 244.28,A and HDT 244.28 (.chk ATT heading 244.280), stamped with the ZDA/PSTI epoch.
  const auto ths = navs_of(d, "THS");
  const auto hdt = navs_of(d, "HDT");
  EXPECT_NEAR(deg(ths[0]->attitude.heading_rad), 244.280, 5e-4);
  EXPECT_EQ(ths[0]->fields, nav_field::kHeading | nav_field::kStatus);
  EXPECT_EQ(ths[0]->status, NavStatus::kGood);
  EXPECT_EQ(ths[0]->receiver_status, 'A');
  EXPECT_NEAR(deg(hdt[0]->attitude.heading_rad), 244.280, 5e-4);
  EXPECT_EQ(hdt[0]->t_gps, gps(2203, 175130.0));
  EXPECT_NEAR(deg(hdt[1]->attitude.heading_rad), 244.65, 5e-4);
  EXPECT_EQ(hdt[1]->t_gps, gps(2203, 175131.0));

  // RMC 000.0 kn, mode F (float RTK): zero velocity, degraded.
  const auto rmc = navs_of(d, "RMC");
  EXPECT_EQ(rmc[0]->status, NavStatus::kDegraded);
  EXPECT_EQ(rmc[0]->v_n_mps.head<2>().norm(), 0.0);
  EXPECT_EQ(rmc[0]->t_gps, gps(2203, 175130.0));
}

// Trimble RTK with 8-decimal minutes (gpsd's float rounding cases), LF line ends.
TEST(NmeaDecoderFixtures, FuzzyCasesEveryFrameAndValues) {
  REQUIRE_FIXTURE(bytes, kFuzzy);
  const auto text_counts = count_sentences(bytes);
  EXPECT_EQ(text_counts.at("GPGGA") + text_counts.at("GNGGA"), 14);
  EXPECT_EQ(text_counts.at("GPRMC") + text_counts.at("GNRMC"), 14);
  const Decoded d = decode_all(bytes);
  // Some exact values lie halfway between two 9-decimal numbers (4134.49822493' = 41.5749704155
  // deg, gpsd prints 41.574970416): half a unit of the last digit plus the double rounding.
  constexpr double kTie = 5e-10 + 1e-12;
  EXPECT_EQ(d.counters.checksum_failures, 0u);
  EXPECT_EQ(d.counters.malformed, 0u);
  EXPECT_EQ(d.counters.frames_accepted, 28u);
  EXPECT_EQ(d.counters.unknown_messages, 0u);
  const auto gga = navs_of(d, "GGA");
  const auto rmc = navs_of(d, "RMC");
  ASSERT_EQ(gga.size(), 14u);
  ASSERT_EQ(rmc.size(), 14u);

  // GGA 132820.60 (.chk): lat 41.574970205, lon -93.750558641, altHAE 246.5780; before the
  // first RMC, so undated.
  EXPECT_NEAR(deg(gga[0]->position.lat_rad), 41.574970205, kTie);
  EXPECT_NEAR(deg(gga[0]->position.lon_rad), -93.750558641, kTie);
  EXPECT_NEAR(gga[0]->position.h_ell_m, 246.5780, 5e-5);
  EXPECT_FALSE(gga[0]->time_valid);
  // RMC 132820.60 (.chk): time 2020-03-18T13:28:20.600Z, speed 1.673, track 92.3080.
  EXPECT_EQ(rmc[0]->t_gps, gps(2097, 307718.6));
  EXPECT_NEAR(std::hypot(rmc[0]->v_n_mps.x(), rmc[0]->v_n_mps.y()), 1.673, 5e-4);
  EXPECT_NEAR(deg(std::atan2(rmc[0]->v_n_mps.y(), rmc[0]->v_n_mps.x())), 92.3080, 5e-5);
  // GGA 132820.70 (.chk): lat 41.574970416, lon -93.750557864, altHAE 246.5530, dated now.
  EXPECT_NEAR(deg(gga[1]->position.lat_rad), 41.574970416, kTie);
  EXPECT_NEAR(deg(gga[1]->position.lon_rad), -93.750557864, kTie);
  EXPECT_NEAR(gga[1]->position.h_ell_m, 246.5530, 5e-5);
  EXPECT_EQ(gga[1]->t_gps, gps(2097, 307718.7));
  // GNGGA 133900.00, quality 4 (RTK fixed) (.chk time 13:39:00.000Z): lat 41.575030054,
  // lon -93.750597764, altHAE 249.3850.
  const NavRecord& fixed = *gga[10];
  EXPECT_EQ(fixed.status, NavStatus::kGood);
  EXPECT_NEAR(deg(fixed.position.lat_rad), 41.575030054, kTie);
  EXPECT_NEAR(deg(fixed.position.lon_rad), -93.750597764, kTie);
  EXPECT_NEAR(fixed.position.h_ell_m, 249.3850, 5e-5);
  EXPECT_EQ(fixed.t_gps, gps(2097, 308358.0));  // 307718.6 s + 10 min 39.4 s
  EXPECT_TRUE(gga[13]->time_valid);
  EXPECT_EQ(d.counters.out_of_order_times, 0u);
}

TEST(NmeaDecoderFixtures, ByteByByteEqualsOneChunk) {
  for (const char* name : {kRst39, kSkytraq, kFuzzy}) {
    REQUIRE_FIXTURE(bytes, name);
    const Decoded whole = decode_all(bytes);
    NmeaDecoder d;
    CapturingSink sink;
    for (const std::uint8_t b : bytes) {
      d.feed(&b, 1, sink);
      expect_counters_add_up(d, sink.all.size());
    }
    EXPECT_EQ(sink.all, whole.sink.all) << name;
    EXPECT_EQ(d.counters().bytes_skipped, whole.counters.bytes_skipped) << name;
    EXPECT_EQ(d.counters().frames_accepted, whole.counters.frames_accepted) << name;
  }
}

// --- hand-built sentences --------------------------------------------------------------------

TEST(NmeaDecoderSentences, ChecksumIsTheXorBetweenDollarAndStar) {
  // A real GST (NOAA R/V Sally Ride, 2019): its printed checksum is what the test's XOR gives.
  const std::string gst = "GPGST,195959.00,0.30,0.35,0.20,292.62,0.23,0.33,0.71";
  EXPECT_EQ(sentence(gst), "$" + gst + "*62\r\n");
  EXPECT_EQ(sentence("GPHDT,228.02,T"), "$GPHDT,228.02,T*0F\r\n");
}

TEST(NmeaDecoderSentences, GstGivesPositionSigmas) {
  const Decoded d = decode_text(sentence("GPGST,195959.00,0.30,0.35,0.20,292.62,0.23,0.33,0.71"));
  ASSERT_EQ(d.sink.navs.size(), 1u);
  const NavRecord& r = d.sink.navs[0];
  EXPECT_EQ(r.message_id, nmea_message_id("GST"));
  EXPECT_EQ(r.fields, nav_field::kPositionSigma);
  EXPECT_FLOAT_EQ(r.sigmas.north_m, 0.23f);
  EXPECT_FLOAT_EQ(r.sigmas.east_m, 0.33f);
  EXPECT_FLOAT_EQ(r.sigmas.down_m, 0.71f);
  EXPECT_TRUE(std::isnan(r.sigmas.roll_rad));
  EXPECT_FALSE(r.time_valid);
  // Empty sigma fields: no record, still a decoded frame.
  const Decoded e = decode_text(sentence("GPGST,195959.00,,,,,,,"));
  EXPECT_EQ(e.sink.navs.size(), 0u);
  EXPECT_EQ(e.counters.frames_accepted, 1u);
  EXPECT_EQ(e.counters.malformed, 0u);
}

TEST(NmeaDecoderSentences, TalkersOfEveryConstellation) {
  const std::string gga = "GGA,120000.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,";
  std::string text;
  for (const char* talker : {"GP", "GL", "GA", "GB", "BD", "GQ", "GN", "GI", "IN"}) {
    text += sentence(std::string(talker) + gga);
  }
  text += sentence("XXGGA" + gga.substr(3));  // not a known talker: unknown, not decoded
  text += sentence("GPGSV,1,1,01,05,40,146,47");
  text += sentence("AIVDM,1,1,,A,13aEOK?P00PD2wVMdLDRhgvL289?,0", "\r\n", '!');
  const Decoded d = decode_text(text);
  EXPECT_EQ(d.sink.navs.size(), 9u);
  EXPECT_EQ(d.counters.frames_accepted, 12u);
  EXPECT_EQ(d.counters.unknown_messages, 3u);
  EXPECT_EQ(d.counters.checksum_failures, 0u);
  for (const NavRecord& r : d.sink.navs) {
    EXPECT_NEAR(deg(r.position.lat_rad), 48.0 + 7.038 / 60.0, 1e-12);
    EXPECT_NEAR(deg(r.position.lon_rad), 11.0 + 31.0 / 60.0, 1e-12);
    EXPECT_NEAR(r.position.h_ell_m, 545.4 + 46.9, 1e-9);
    EXPECT_EQ(r.status, NavStatus::kDegraded);
  }
}

TEST(NmeaDecoderSentences, ChecksumRules) {
  const std::string body = "GNHDT,123.4,T";  // checksum 2F: has a letter
  std::string lower = sentence(body);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  lower = "$" + body + lower.substr(1 + body.size());  // lower-case hex digits only
  const std::string text = sentence("GPZDA,120000.00,01,06,2023,00,00") +  // an epoch for HDT
                           lower +                                         // accepted
                           "$" + body + "\r\n" +                           // no checksum
                           "$" + body + "*00\r\n" +                        // wrong checksum
                           "$" + body + "*4\r\n";                          // one digit
  const Decoded d = decode_text(text);
  EXPECT_EQ(d.counters.frames_accepted, 2u);
  EXPECT_EQ(d.counters.checksum_failures, 3u);
  ASSERT_EQ(navs_of(d, "HDT").size(), 1u);
  EXPECT_NEAR(deg(d.sink.navs[0].attitude.heading_rad), 123.4, 1e-12);
}

// --- single-character checksum corruptions (no fixture needed) --------------------------------
//
// nmea_decoder.hpp (gpsd packet.c nmea_checksum): "*hh", the 8-bit XOR of the characters
// between '$' and '*', in two hex digits. Each digit is corrupted alone (a check of only one of
// them passes the other), and a payload character.

// The real GST of ChecksumIsTheXorBetweenDollarAndStar, with its printed checksum 62.
const std::string kGstSentence = "$GPGST,195959.00,0.30,0.35,0.20,292.62,0.23,0.33,0.71*62\r\n";
// A GGA after it, to show the resynchronisation.
const std::string kNextGga =
    sentence("GPGGA,120000.00,4807.038,N,01131.000,E,4,08,0.9,545.4,M,46.9,M,,");

// Feeds `corrupted` and then kNextGga, in one chunk and byte by byte: the corrupted sentence gives
// no record, is one checksum failure with all its bytes skipped, and the GGA decodes.
void expect_checksum_failure_then_next_sentence(const std::string& corrupted) {
  const std::vector<std::uint8_t> stream = bytes_of(corrupted + kNextGga);
  for (const std::size_t chunk_bytes : {stream.size(), std::size_t{1}}) {
    SCOPED_TRACE(chunk_bytes);
    NmeaDecoder d;
    CapturingSink sink;
    for (std::size_t at = 0; at < stream.size(); at += chunk_bytes) {
      d.feed(stream.data() + at, std::min(chunk_bytes, stream.size() - at), sink);
    }
    expect_counters_add_up(d, sink.all.size());
    const auto& c = d.counters();
    EXPECT_EQ(c.checksum_failures, 1u);
    EXPECT_EQ(c.malformed + c.oversize, 0u);
    EXPECT_EQ(c.frames_accepted, 1u);
    EXPECT_EQ(c.bytes_skipped, corrupted.size());
    EXPECT_EQ(c.bytes_in_frames, kNextGga.size());
    ASSERT_EQ(sink.all.size(), 1u);
    ASSERT_EQ(sink.navs.size(), 1u);
    EXPECT_EQ(sink.navs[0].message_id, nmea_message_id("GGA"));
    EXPECT_EQ(sink.navs[0].status, NavStatus::kGood);
  }
}

TEST(NmeaChecksum, RealSentenceHasTheChecksumTheTestComputesAndDecodes) {
  EXPECT_EQ(sentence("GPGST,195959.00,0.30,0.35,0.20,292.62,0.23,0.33,0.71"), kGstSentence);
  const Decoded d = decode_text(kGstSentence);
  EXPECT_EQ(d.counters.frames_accepted, 1u);
  EXPECT_EQ(d.counters.bytes_skipped, 0u);
  ASSERT_EQ(d.sink.navs.size(), 1u);
  EXPECT_FLOAT_EQ(d.sink.navs[0].sigmas.down_m, 0.71f);
}

TEST(NmeaChecksum, EachChecksumDigitAloneWrongIsRejectedAndTheNextSentenceDecodes) {
  const std::size_t star = kGstSentence.find('*');
  for (const auto& [digit, replacement] : {std::pair{std::size_t{1}, '7'},     // 62 -> 72
                                           std::pair{std::size_t{2}, '3'},     // 62 -> 63
                                           std::pair{std::size_t{1}, 'A'},     // 62 -> A2
                                           std::pair{std::size_t{2}, 'f'}}) {  // 62 -> 6f
    std::string s = kGstSentence;
    s[star + digit] = replacement;
    SCOPED_TRACE(s);
    expect_checksum_failure_then_next_sentence(s);
  }
}

TEST(NmeaChecksum, PayloadCharacterWithTheOldChecksumIsRejected) {
  std::string s = kGstSentence;
  const std::size_t at = s.find(",0.71*") + 3;  // the altitude sigma 0.71 -> 0.61
  ASSERT_EQ(s[at], '7');
  s[at] = '6';
  expect_checksum_failure_then_next_sentence(s);
}

TEST(NmeaChecksum, PayloadCharacterWithTheChecksumRecomputedDecodesTheNewValue) {
  const std::string s = sentence("GPGST,195959.00,0.30,0.35,0.20,292.62,0.23,0.33,0.61");
  EXPECT_EQ(s.substr(s.find('*')), "*63\r\n");  // '7' ^ '6' = 0x01 flips the low digit
  const Decoded d = decode_text(s);
  EXPECT_EQ(d.counters.checksum_failures, 0u);
  ASSERT_EQ(d.sink.navs.size(), 1u);
  EXPECT_FLOAT_EQ(d.sink.navs[0].sigmas.down_m, 0.61f);
}

TEST(NmeaDecoderSentences, OversizeAndResync) {
  const std::string gga =
      sentence("GPGGA,120000.00,4807.038,N,01131.000,E,4,08,0.9,545.4,M,46.9,M,,");
  std::string longer = "GPTXT,01,01,02," + std::string(300, 'x');
  const std::string text = sentence(longer) + gga;
  const Decoded d = decode_text(text);
  EXPECT_EQ(d.counters.oversize, 1u);
  ASSERT_EQ(d.sink.navs.size(), 1u);
  EXPECT_EQ(d.sink.navs[0].status, NavStatus::kGood);  // quality 4
  EXPECT_EQ(d.counters.bytes_in_frames, gga.size());
  // A 200-character sentence is accepted (real devices exceed the standard's 82).
  const Decoded ok = decode_text(sentence("GPTXT,01,01,02," + std::string(180, 'y')));
  EXPECT_EQ(ok.counters.oversize, 0u);
  EXPECT_EQ(ok.counters.unknown_messages, 1u);
}

TEST(NmeaDecoderSentences, ASentenceCutShortByTheNextOne) {
  const std::string gga =
      sentence("GPGGA,120000.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  const std::string text = gga.substr(0, 30) + gga + gga.substr(0, 40) + "\r\n" + gga;
  const Decoded d = decode_text(text);
  EXPECT_EQ(d.sink.navs.size(), 2u);
  EXPECT_EQ(d.counters.checksum_failures, 2u);
  EXPECT_EQ(d.counters.bytes_skipped, 30u + 42u);
}

TEST(NmeaDecoderSentences, LineEndings) {
  const std::string body = "GPGGA,120000.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,";
  const std::string text = sentence(body, "\r\n") + sentence(body, "\n") + sentence(body, "\r") +
                           sentence(body, "\r\r\n");
  const Decoded d = decode_text(text);
  EXPECT_EQ(d.sink.navs.size(), 4u);
  EXPECT_EQ(d.counters.bytes_skipped, 0u);
  EXPECT_EQ(d.counters.bytes_in_frames, text.size());
}

TEST(NmeaDecoderSentences, GgaHeightNeedsTheGeoidSeparation) {
  const std::string text = sentence("GPGGA,120000.00,4807.038,S,01131.000,W,6,08,0.9,545.4,M,,M,,");
  const Decoded nan_height = decode_text(text);
  ASSERT_EQ(nan_height.sink.navs.size(), 1u);
  EXPECT_TRUE(std::isnan(nan_height.sink.navs[0].position.h_ell_m));
  EXPECT_LT(nan_height.sink.navs[0].position.lat_rad, 0.0);         // S
  EXPECT_LT(nan_height.sink.navs[0].position.lon_rad, 0.0);         // W
  EXPECT_EQ(nan_height.sink.navs[0].status, NavStatus::kDegraded);  // 6: dead reckoning
  NmeaConfig config;
  config.fallback_geoid_separation_m = 47.5;
  const Decoded fallback = decode_text(text, config);
  EXPECT_NEAR(fallback.sink.navs[0].position.h_ell_m, 545.4 + 47.5, 1e-9);
  // No fix: status only.
  const Decoded nofix = decode_text(sentence("GPGGA,120000.00,,,,,0,00,99.9,,,,,,"));
  ASSERT_EQ(nofix.sink.navs.size(), 1u);
  EXPECT_EQ(nofix.sink.navs[0].fields, nav_field::kStatus);
  EXPECT_EQ(nofix.sink.navs[0].status, NavStatus::kInvalid);
}

TEST(NmeaDecoderSentences, MalformedFieldsAreRejected) {
  std::string text;
  text += sentence("GPGGA,120000.00,4867.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");  // 67 min
  text += sentence("GPGGA,250000.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");  // 25 h
  text += sentence("GPGGA,120000.00,4807.038,X,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");  // X
  text += sentence("GPGGA,120000.00,4807.0a8,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  text += sentence("GPRMC,120000.00,A,4807.038,N,01131.000,E,1.0,10.0,310423,,,A");  // 31 April
  text += sentence("GPHDT,400.0,T");
  text += sentence("GPGGA,120000.00,4807.038,N");  // too few fields
  const Decoded d = decode_text(text);
  EXPECT_EQ(d.counters.malformed, 7u);
  EXPECT_EQ(d.sink.all.size(), 0u);
  EXPECT_EQ(d.counters.frames_accepted, 0u);
}

TEST(NmeaDecoderSentences, RmcStatusAndVelocity) {
  std::string text;
  text += sentence("GNRMC,120000.00,A,4807.038,N,01131.000,E,10.0,90.0,010623,,,R");
  text += sentence("GNRMC,120001.00,V,4807.038,N,01131.000,E,10.0,90.0,010623,,,N");
  text += sentence("GNRMC,120002.00,A,4807.038,N,01131.000,E,10.0,,010623,,,A");  // no course
  const Decoded d = decode_text(text);
  ASSERT_EQ(d.sink.navs.size(), 3u);
  const NavRecord& a = d.sink.navs[0];
  EXPECT_EQ(a.status, NavStatus::kGood);  // FAA mode R, RTK integer
  EXPECT_NEAR(a.v_n_mps.x(), 0.0, 1e-12);
  EXPECT_NEAR(a.v_n_mps.y(), 10.0 * 1852.0 / 3600.0, 1e-12);
  EXPECT_EQ(a.t_gps, *core::gps_time_from_week_seconds(2264, 4 * 86400 + 12 * 3600 + 18));
  EXPECT_EQ(d.sink.navs[1].status, NavStatus::kInvalid);
  EXPECT_EQ(d.sink.navs[1].fields, nav_field::kStatus);
  EXPECT_TRUE(d.sink.navs[1].time_valid);                // dated by the first RMC
  EXPECT_EQ(d.sink.navs[2].fields, nav_field::kStatus);  // speed without a course
}

TEST(NmeaDecoderSentences, MidnightAndNewYear) {
  std::string text;
  text += sentence("GPRMC,235959.50,A,4807.038,N,01131.000,E,0.0,,311222,,,A");
  text += sentence("GPGGA,000000.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  text += sentence("GPGGA,235959.90,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");  // late
  text += sentence("GPGGA,000001.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  const Decoded d = decode_text(text);
  ASSERT_EQ(d.sink.navs.size(), 4u);
  // 2022-12-31T23:59:59.5Z = GPS 2023-01-01T00:00:17.5: week 2243, second 17.5.
  EXPECT_EQ(d.sink.navs[0].t_gps, gps(2243, 17.5));
  EXPECT_EQ(d.sink.navs[1].t_gps, gps(2243, 18.5));
  EXPECT_EQ(d.sink.navs[2].t_gps, gps(2243, 17.9));  // from before midnight, not a day later
  EXPECT_EQ(d.sink.navs[3].t_gps, gps(2243, 19.5));
  EXPECT_EQ(d.counters.out_of_order_times, 1u);
}

TEST(NmeaDecoderSentences, LeapSecondInZda) {
  // 2016-12-31T23:59:60.5Z, inside the leap second: GPS - UTC was 17 s, 18 s after it.
  const Decoded d = decode_text(sentence("GPZDA,235960.50,31,12,2016,00,00") +
                                sentence("GPZDA,000000.50,01,01,2017,00,00") +
                                sentence("GPZDA,235960.50,30,12,2016,00,00"));  // no leap then
  ASSERT_EQ(d.sink.times.size(), 2u);
  EXPECT_EQ(d.sink.times[1].t_gps - d.sink.times[0].t_gps, core::kNsPerSecond);
  EXPECT_EQ(d.sink.times[1].gps_minus_utc_s, 18);
  EXPECT_EQ(d.sink.times[1].t_gps, gps(1930, 18.5));
  EXPECT_EQ(d.counters.malformed, 1u);
}

TEST(NmeaDecoderSentences, ADifferentDateNeedsConfirmation) {
  const std::string gga = "GPGGA,120001.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,";
  std::string text;
  text += sentence("GPZDA,120000.00,01,06,2023,00,00");
  text += sentence("GPZDA,120000.50,01,07,2023,00,00");  // once: not adopted
  text += sentence(gga);
  text += sentence("GPZDA,120001.50,01,07,2023,00,00");  // again: adopted
  text += sentence("GPGGA,120002.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  const Decoded d = decode_text(text);
  const auto g = navs_of(d, "GGA");
  ASSERT_EQ(g.size(), 2u);
  const GpsTime june = gps(2264, 4 * 86400 + 12 * 3600 + 1 + 18);
  EXPECT_EQ(g[0]->t_gps, june);
  EXPECT_EQ(g[1]->t_gps - june, 30 * 86400 * core::kNsPerSecond + core::kNsPerSecond);
}

TEST(NmeaDecoderSentences, InitialDateFromTheConfiguration) {
  const std::string gga =
      sentence("GPGGA,120000.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  EXPECT_FALSE(decode_text(gga).sink.navs[0].time_valid);
  const Decoded d = decode_text(gga, with_date(2023, 6, 1));
  EXPECT_TRUE(d.sink.navs[0].time_valid);
  EXPECT_EQ(d.sink.navs[0].t_gps, gps(2264, 4 * 86400 + 12 * 3600 + 18));
}

TEST(NmeaDecoderSentences, UntimedHeadingsNeedAnIntactEpoch) {
  const std::string zda = sentence("GPZDA,120000.00,01,06,2023,00,00");
  const std::string hdt = sentence("GPHDT,10.0,T");
  const std::string ths_v = sentence("GNTHS,10.0,V");
  const std::string ths_e = sentence("GNTHS,11.0,E");
  // No epoch yet; then an epoch; then garbage breaks it; then a new epoch.
  const Decoded d = decode_text(hdt + zda + hdt + ths_v + ths_e + "junk" + hdt + zda + hdt);
  const auto h = navs_of(d, "HDT");
  const auto t = navs_of(d, "THS");
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0]->t_gps, d.sink.times[0].t_gps);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0]->fields, nav_field::kStatus);  // V: not valid, no heading
  EXPECT_EQ(t[0]->status, NavStatus::kInvalid);
  EXPECT_EQ(t[1]->status, NavStatus::kDegraded);  // E: estimated
  EXPECT_NEAR(deg(t[1]->attitude.heading_rad), 11.0, 1e-12);
  EXPECT_EQ(d.counters.frames_accepted, 8u);
}

TEST(NmeaDecoderSentences, PashrDialects) {
  const std::string trimble =
      sentence("PASHR,120000.000,090.00,T,-01.50,+02.25,,0.010,0.020,0.050,4,4");
  const std::string ashtech = sentence("PASHR,POS,0,06,120000.00,4807.038,N,01131.000,E,545.4");
  const Decoded two_level = decode_text(trimble + ashtech);
  ASSERT_EQ(two_level.sink.navs.size(), 1u);
  EXPECT_EQ(two_level.counters.unknown_messages, 1u);  // Ashtech $PASHR,POS
  const NavRecord& r = two_level.sink.navs[0];
  EXPECT_NEAR(deg(r.attitude.heading_rad), 90.0, 1e-12);
  EXPECT_NEAR(deg(r.attitude.roll_rad), -1.5, 1e-12);
  EXPECT_NEAR(deg(r.attitude.pitch_rad), 2.25, 1e-12);
  EXPECT_NEAR(deg(r.sigmas.heading_rad), 0.05, 1e-6);
  EXPECT_EQ(r.status, NavStatus::kInvalid);  // INS flag 4 means nothing in the two-level form
  NmeaConfig config;
  config.pashr_dialect = core::decode::PashrDialect::kTrimble;
  EXPECT_EQ(decode_text(trimble, config).sink.navs[0].status, NavStatus::kGood);  // full nav
  // Without the status fields (NovAtel before 7.03): attitude only.
  const Decoded old = decode_text(sentence("PASHR,120000.000,090.00,T,-01.50,+02.25,+0.01"));
  ASSERT_EQ(old.sink.navs.size(), 1u);
  EXPECT_EQ(old.sink.navs[0].fields, nav_field::kAttitude);
}

TEST(NmeaDecoderSentences, GstWithoutAltitudeSigma) {
  const Decoded d = decode_text(sentence("GNGST,120000.00,1.2,,,,0.5,0.6,"));
  ASSERT_EQ(d.sink.navs.size(), 1u);
  EXPECT_FLOAT_EQ(d.sink.navs[0].sigmas.north_m, 0.5f);
  EXPECT_FLOAT_EQ(d.sink.navs[0].sigmas.east_m, 0.6f);
  EXPECT_TRUE(std::isnan(d.sink.navs[0].sigmas.down_m));  // not given
}

TEST(NmeaDecoderSentences, ResetDropsThePartialSentenceAndTheEpoch) {
  const std::string zda = sentence("GPZDA,120000.00,01,06,2023,00,00");
  const std::string hdt = sentence("GPHDT,10.0,T");
  NmeaDecoder d;
  CapturingSink sink;
  const std::string text = zda + hdt.substr(0, 5);
  d.feed(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), sink);
  EXPECT_EQ(d.buffered(), 5u);
  d.reset();
  EXPECT_EQ(d.buffered(), 0u);
  EXPECT_EQ(d.counters().bytes_skipped, 5u);
  d.feed(reinterpret_cast<const std::uint8_t*>(hdt.data()), hdt.size(), sink);
  EXPECT_EQ(sink.navs.size(), 0u);  // its epoch may be gone: no heading without a time
  EXPECT_TRUE(d.date_known());      // the date survives a reset
  expect_counters_add_up(d, sink.all.size());
}

// --- corruption ------------------------------------------------------------------------------

// With the 8-bit XOR a corrupted sentence passes when its errors cancel in every bit column (one
// flipped bit always changes the XOR; two flips in the same bit position of two characters do
// not), i.e. with probability ~1/256 for a sentence with many errors, and the field checks
// (digits, ranges, hemispheres, units, modes) reject much of what passes; what remains is
// typically two digits changed in a heading or a coordinate, which no check can see. Measured
// over 400 streams per case (seeds other than the harness's): the worst stream had 2 foreign
// records (rst39 at 1e-3 and 1e-2, and with truncations), the mean at most 0.15 per stream.
// A bound of 4 is twice the worst seen, and still fails a decoder that skips the field checks or
// the checksum of one kind of sentence (tens of foreign records at 1e-2). The decoders get the
// capture's date from the configuration (NmeaConfig::initial_date), so that losing the first
// RMC/ZDA to a bit error does not make every later record differ for want of a date -- that is
// lost context, not an accepted bad frame.
constexpr std::size_t kMaxForeignWeak = 4;

std::function<std::unique_ptr<core::decode::Decoder>()> maker(const NmeaConfig& config) {
  return [config] { return std::make_unique<NmeaDecoder>(config); };
}

TEST(NmeaDecoderCorruption, Rst39) {
  REQUIRE_FIXTURE(bytes, kRst39);
  run_corruption_suite(maker(with_date(2014, 2, 19)), bytes, true, kMaxForeignWeak);
}

TEST(NmeaDecoderCorruption, Skytraq) {
  REQUIRE_FIXTURE(bytes, kSkytraq);
  run_corruption_suite(maker(with_date(2022, 3, 29)), bytes, true, kMaxForeignWeak);
}

TEST(NmeaDecoderCorruption, FuzzyCases) {
  REQUIRE_FIXTURE(bytes, kFuzzy);
  run_corruption_suite(maker(with_date(2020, 3, 18)), bytes, true, kMaxForeignWeak);
}

// At a bit-error rate of 1e-4 (a poor serial line) no corrupted sentence may get through: two
// errors in one sentence are then rare (~2e-3 per 600-bit sentence, 1/8 of them in the same bit
// position) and must still pass the field checks. Measured: one foreign record in ~140 rst39
// streams (21,000 sentences), none in 400 Skytraq streams; 20 fixed seeds per capture here.
TEST(NmeaDecoderCorruption, NoForeignRecordAtBitErrorRate1e4) {
  const struct {
    const char* name;
    NmeaConfig config;
  } cases[] = {{kRst39, with_date(2014, 2, 19)},
               {kSkytraq, with_date(2022, 3, 29)},
               {kFuzzy, with_date(2020, 3, 18)}};
  for (const auto& c : cases) {
    REQUIRE_FIXTURE(bytes, c.name);
    CapturingSink clean;
    {
      NmeaDecoder d(c.config);
      d.feed(bytes.data(), bytes.size(), clean);
    }
    const std::set<std::string> known(clean.all.begin(), clean.all.end());
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      std::mt19937_64 rng(seed);
      const auto corrupted = flip_bits(bytes, 1e-4, rng);
      NmeaDecoder d(c.config);
      CapturingSink sink;
      feed_in_chunks(d, corrupted, sink, rng, 64);
      for (const std::string& s : sink.all) {
        EXPECT_EQ(known.count(s), 1u) << c.name << " seed " << seed << ": " << s;
      }
      expect_counters_add_up(d, sink.all.size());
    }
  }
}

}  // namespace
}  // namespace georef::test
