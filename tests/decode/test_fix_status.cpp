// The one table of fix types -> NavStatus (fix_status.hpp, docs/protocols.md "Fix type to
// navigation status"): every code of every protocol field against the table as the documentation
// writes it, and the same epoch through two messages or two protocols of a real capture gets the
// same status.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/decode/fix_status.hpp"
#include "georef/core/decode/nmea_decoder.hpp"
#include "georef/core/decode/novatel_decoder.hpp"
#include "georef/core/decode/ubx_decoder.hpp"
#include "support/decoder_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::core::decode {
namespace {

using fix_status::kUbxCarrierFixed;
using fix_status::kUbxCarrierFloat;
using fix_status::kUbxCarrierNone;

constexpr NavStatus G = NavStatus::kGood;
constexpr NavStatus D = NavStatus::kDegraded;
constexpr NavStatus A = NavStatus::kAligning;
constexpr NavStatus I = NavStatus::kInvalid;

// --- every code, as docs/protocols.md lists it; anything not listed is invalid --------------

TEST(FixStatusTable, NmeaGgaQualityEveryCode) {
  const std::map<std::uint32_t, NavStatus> doc = {{0, I}, {1, D}, {2, D}, {3, D}, {4, G},
                                                  {5, D}, {6, D}, {7, I}, {8, I}, {9, D}};
  for (std::uint32_t q = 0; q < 300; ++q) {
    const auto it = doc.find(q);
    EXPECT_EQ(fix_status::nmea_gga_quality(q), it == doc.end() ? I : it->second) << q;
  }
}

TEST(FixStatusTable, NmeaRmcEveryStatusAndMode) {
  const std::map<char, NavStatus> doc = {{'A', D}, {'P', D}, {'F', D}, {'E', D},
                                         {'R', G}, {'N', I}, {'M', I}, {'S', I}};
  for (int c = 0; c < 128; ++c) {
    const char mode = static_cast<char>(c);
    const auto it = doc.find(mode);
    NavStatus got = NavStatus::kGood;
    // D, no mode and modes outside NMEA's list: no class (the epoch's GGA says it).
    EXPECT_EQ(fix_status::nmea_rmc('A', mode, got), it != doc.end()) << c;
    if (it != doc.end()) {
      EXPECT_EQ(got, it->second) << c;
    }
    ASSERT_TRUE(fix_status::nmea_rmc('V', mode, got));  // the receiver's warning rules
    EXPECT_EQ(got, I) << c;
  }
}

TEST(FixStatusTable, NmeaThsEveryMode) {
  for (int c = 0; c < 128; ++c) {
    const char mode = static_cast<char>(c);
    const NavStatus want = mode == 'A' ? G : mode == 'E' ? D : I;
    EXPECT_EQ(fix_status::nmea_ths_mode(mode), want) << c;
  }
}

TEST(FixStatusTable, PashrTwoLevelEveryPair) {
  for (std::uint32_t gnss = 0; gnss < 10; ++gnss) {
    for (std::uint32_t ins = 0; ins < 10; ++ins) {
      const NavStatus want = ins == 0 ? A : ins == 1 ? (gnss == 2 ? G : D) : I;
      EXPECT_EQ(fix_status::nmea_pashr_two_level(gnss, ins), want) << gnss << " " << ins;
    }
  }
}

TEST(FixStatusTable, PashrTrimbleEveryAlignment) {
  const NavStatus doc[] = {D, A, D, D, G};
  for (std::uint32_t ins = 0; ins < 20; ++ins) {
    EXPECT_EQ(fix_status::nmea_pashr_trimble(ins), ins < 5 ? doc[ins] : I) << ins;
  }
}

TEST(FixStatusTable, UbxEveryFixTypeFlagAndCarrierSolution) {
  for (unsigned fix = 0; fix < 256; ++fix) {
    for (const bool ok : {false, true}) {
      for (std::uint8_t carrier = 0; carrier < 4; ++carrier) {
        NavStatus want = I;
        if (ok && (fix == 1 || fix == 2)) want = D;
        if (ok && (fix == 3 || fix == 4)) want = carrier == kUbxCarrierFixed ? G : D;
        EXPECT_EQ(fix_status::ubx_fix(static_cast<std::uint8_t>(fix), ok, carrier), want)
            << fix << " " << ok << " " << int{carrier};
      }
    }
  }
  // carrSoln is flags bits 6-7.
  EXPECT_EQ(fix_status::ubx_carrier_solution(0x01), kUbxCarrierNone);
  EXPECT_EQ(fix_status::ubx_carrier_solution(0x43), kUbxCarrierFloat);
  EXPECT_EQ(fix_status::ubx_carrier_solution(0x83), kUbxCarrierFixed);
}

TEST(FixStatusTable, NovatelInsEveryCode) {
  const std::map<std::uint32_t, NavStatus> doc = {{0, I}, {1, A}, {2, D},  {3, G},  {6, D}, {7, D},
                                                  {8, A}, {9, A}, {10, A}, {11, A}, {12, A}};
  for (std::uint32_t s = 0; s < 300; ++s) {
    const auto it = doc.find(s);
    EXPECT_EQ(fix_status::novatel_ins(s), it == doc.end() ? I : it->second) << s;
  }
  EXPECT_EQ(fix_status::novatel_ins(0xFFFF), I);  // ASCII: a name not in the table
}

TEST(FixStatusTable, NovatelPositionTypeEveryCodeAndName) {
  struct Row {
    const char* name;
    std::uint32_t code;
    NavStatus status;
  };
  const Row doc[] = {{"NONE", 0, I},
                     {"FIXEDPOS", 1, I},
                     {"FIXEDHEIGHT", 2, I},
                     {"FLOATCONV", 4, D},
                     {"WIDELANE", 5, G},
                     {"NARROWLANE", 6, G},
                     {"DOPPLER_VELOCITY", 8, D},
                     {"SINGLE", 16, D},
                     {"PSRDIFF", 17, D},
                     {"WAAS", 18, D},
                     {"PROPAGATED", 19, D},
                     {"OMNISTAR", 20, D},
                     {"L1_FLOAT", 32, D},
                     {"IONOFREE_FLOAT", 33, D},
                     {"NARROW_FLOAT", 34, D},
                     {"L1_INT", 48, G},
                     {"WIDE_INT", 49, G},
                     {"NARROW_INT", 50, G},
                     {"RTK_DIRECT_INS", 51, D},
                     {"INS_SBAS", 52, D},
                     {"INS_PSRSP", 53, D},
                     {"INS_PSRDIFF", 54, D},
                     {"INS_RTKFLOAT", 55, D},
                     {"INS_RTKFIXED", 56, G},
                     {"INS_OMNISTAR", 57, D},
                     {"INS_OMNISTAR_HP", 58, D},
                     {"INS_OMNISTAR_XP", 59, D},
                     {"OMNISTAR_HP", 64, D},
                     {"OMNISTAR_XP", 65, D},
                     {"PPP_CONVERGING", 68, D},
                     {"PPP", 69, D},
                     {"OPERATIONAL", 70, D},
                     {"WARNING", 71, D},
                     {"OUT_OF_BOUNDS", 72, I},
                     {"INS_PPP_CONVERGING", 73, D},
                     {"INS_PPP", 74, D},
                     {"PPP_BASIC_CONVERGING", 77, D},
                     {"PPP_BASIC", 78, D},
                     {"INS_PPP_BASIC_CONVERGING", 79, D},
                     {"INS_PPP_BASIC", 80, D}};
  std::map<std::uint32_t, NavStatus> by_code;
  for (const Row& r : doc) {
    by_code[r.code] = r.status;
    std::uint32_t code = 12345;
    ASSERT_TRUE(fix_status::novatel_position_type_from_name(r.name, code)) << r.name;
    EXPECT_EQ(code, r.code) << r.name;
  }
  for (std::uint32_t t = 0; t < 300; ++t) {
    const auto it = by_code.find(t);
    EXPECT_EQ(fix_status::novatel_position(0, t), it == by_code.end() ? I : it->second) << t;
    for (std::uint32_t sol = 1; sol < 25; ++sol) {
      EXPECT_EQ(fix_status::novatel_position(sol, t), I) << sol << " " << t;  // not SOL_COMPUTED
    }
  }
  std::uint32_t code = 0;
  EXPECT_FALSE(fix_status::novatel_position_type_from_name("NARROW_INTX", code));
  EXPECT_FALSE(fix_status::novatel_position_type_from_name("", code));
}

TEST(FixStatusTable, ApplanixEveryAlignmentCode) {
  const NavStatus doc[] = {G, D, A, A, A, A, A, A, I};
  for (unsigned a = 0; a < 256; ++a) {
    EXPECT_EQ(fix_status::applanix_alignment(static_cast<std::uint8_t>(a)), a < 9 ? doc[a] : I)
        << a;
  }
}

// --- the decoders use the table -----------------------------------------------------------

// Every nav record with a status: its status is the table's value of its own raw code.
TEST(FixStatusDecoders, EveryFixtureRecordHasTheTablesStatusOfItsRawCode) {
  struct Case {
    const char* fixture;
    ProtocolSelection selection;
  };
  const Case cases[] = {
      {"ublox/gpsd_ublox-neo-m8l.log", ProtocolSelection::kUblox},
      {"ublox/pyubx2_pygpsdata-SF-calibration.log", ProtocolSelection::kUblox},
      {"novatel/oem7_bestpos.gps", ProtocolSelection::kNovatel},
      {"novatel/oem7_ins2.gps", ProtocolSelection::kNovatel},
      {"nmea/gpsd_nmea-fuzzy-cases.log", ProtocolSelection::kNmea},
      {"nmea/gpsd_skytraq-PX1172RH_DS.log", ProtocolSelection::kNmea},
      {"applanix/clearpath_basic_data_smoke.udp5600.bin", ProtocolSelection::kApplanix}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.fixture);
    const std::vector<std::uint8_t> bytes = test::read_fixture(c.fixture);
    if (bytes.empty()) GTEST_SKIP() << "fixture " << c.fixture << " NOT FOUND: did NOT run";
    auto set = std::make_unique<DecoderSet>(c.selection);
    test::CapturingSink sink;
    set->feed(bytes.data(), bytes.size(), sink);
    std::size_t checked = 0;
    for (const NavRecord& r : sink.navs) {
      if ((r.fields & nav_field::kStatus) == 0) continue;
      const std::uint16_t raw = r.receiver_status;
      NavStatus want = r.status;
      switch (r.protocol) {
        case Protocol::kUbx:
          if (r.message_id == 0x2800) continue;  // HNR-PVT: carrSoln of NAV-PVT, checked below
          want = fix_status::ubx_fix(
              static_cast<std::uint8_t>(raw & 0xFF), (raw & 0x0100) != 0,
              fix_status::ubx_carrier_solution(static_cast<std::uint8_t>((raw >> 8) & 0xFF)));
          break;
        case Protocol::kNovatelBinary:
        case Protocol::kNovatelAscii:
          want = fix_status::novatel_ins(raw);
          break;
        case Protocol::kApplanix:
          want = fix_status::applanix_alignment(static_cast<std::uint8_t>(raw));
          break;
        case Protocol::kNmea:
          if (r.message_id == nmea_message_id("GGA")) want = fix_status::nmea_gga_quality(raw);
          if (r.message_id == nmea_message_id("RMC")) {
            EXPECT_TRUE(fix_status::nmea_rmc(static_cast<char>(raw >> 8),
                                             static_cast<char>(raw & 0xFF), want));
          }
          if (r.message_id == nmea_message_id("THS")) {
            want = fix_status::nmea_ths_mode(static_cast<char>(raw));
          }
          break;
      }
      EXPECT_EQ(r.status, want) << to_string(r.protocol) << " " << r.message_id << " " << raw;
      ++checked;
    }
    EXPECT_GT(checked, 0u);
  }
}

// --- the same epoch through two messages / two protocols ---------------------------------

// Status of each (message id, time) of a capture.
std::map<std::pair<std::uint32_t, std::int64_t>, NavStatus> statuses(
    ProtocolSelection selection, const std::vector<std::uint8_t>& bytes) {
  auto set = std::make_unique<DecoderSet>(selection);
  test::CapturingSink sink;
  set->feed(bytes.data(), bytes.size(), sink);
  std::map<std::pair<std::uint32_t, std::int64_t>, NavStatus> out;
  for (const NavRecord& r : sink.navs) {
    if ((r.fields & nav_field::kStatus) != 0 && r.time_valid) {
      out[{r.message_id, r.t_gps.ns}] = r.status;
    }
  }
  return out;
}

// Counts the epochs at which both messages have a status, and expects them equal.
std::size_t expect_same_status(const std::map<std::pair<std::uint32_t, std::int64_t>, NavStatus>& s,
                               std::uint32_t a, std::uint32_t b) {
  std::size_t shared = 0;
  for (const auto& [key, status] : s) {
    if (key.first != a) continue;
    const auto other = s.find({b, key.second});
    if (other == s.end()) continue;
    ++shared;
    EXPECT_EQ(status, other->second) << a << " vs " << b << " at " << key.second << " ns";
  }
  return shared;
}

// u-blox NEO-M8L: NAV-PVT (1 Hz) and HNR-PVT (10 Hz) of the same iTOW. Before, NAV-PVT said good
// and so did HNR-PVT; now both say degraded (fixType 4, no carrier solution) -- the same class
// as this receiver's GGA quality 1 would be.
TEST(FixStatusSameEpoch, UbxNavPvtAndHnrPvtOfTheSameEpoch) {
  REQUIRE_FIXTURE(bytes, "ublox/gpsd_ublox-neo-m8l.log");
  const auto s = statuses(ProtocolSelection::kUblox, bytes);
  EXPECT_GE(expect_same_status(s, 0x0107, 0x2800), 15u);
  for (const auto& [key, status] : s) EXPECT_EQ(status, D) << key.first;
}

// NovAtel OEM7: INSPVAX and INSPVAS of the same time (the INS status is their one status field;
// INSPVAX's position type is not used, because INSPVAS has none).
TEST(FixStatusSameEpoch, NovatelInspvaxAndInspvasOfTheSameTime) {
  for (const char* fixture : {"novatel/oem7_bestpos.gps", "novatel/oem7_ins2.gps"}) {
    SCOPED_TRACE(fixture);
    const std::vector<std::uint8_t> bytes = test::read_fixture(fixture);
    if (bytes.empty()) GTEST_SKIP() << "fixture " << fixture << " NOT FOUND: did NOT run";
    EXPECT_GE(expect_same_status(statuses(ProtocolSelection::kNovatel, bytes), 1465, 508), 1u);
  }
}

// NMEA: GGA quality and RMC mode of the same epoch (SkyTraq: quality 5 with mode F). Trimble's
// NMEA 2.3 RMC says D beside GGA 4 (RTK fixed) and 2: mode D carries no class, so its RMC has no
// status to disagree with.
TEST(FixStatusSameEpoch, NmeaGgaAndRmcOfTheSameEpoch) {
  std::size_t shared = 0;
  for (const char* fixture : {"nmea/gpsd_nmea-fuzzy-cases.log", "nmea/gpsd_skytraq-PX1172RH_DS.log",
                              "nmea/gpsd_rst39.log"}) {
    SCOPED_TRACE(fixture);
    const std::vector<std::uint8_t> bytes = test::read_fixture(fixture);
    if (bytes.empty()) GTEST_SKIP() << "fixture " << fixture << " NOT FOUND: did NOT run";
    shared += expect_same_status(statuses(ProtocolSelection::kNmea, bytes), nmea_message_id("GGA"),
                                 nmea_message_id("RMC"));
  }
  EXPECT_GE(shared, 8u);  // SkyTraq: 9 epochs, the first one undated
}

// u-blox's own NMEA beside its UBX: no capture holds both a NAV-PVT and the receiver's GGA of the
// same epoch (the M8L's NMEA is TXT only), so the epoch of the M8L's first NAV-PVT is written
// as GGA and RMC the way u-blox's NMEA reports that fix (quality 1 / mode A for a 3-D or GNSS+DR
// fix without carrier solution; 4 / R with carrSoln fixed; 5 / F float) and fed on the same port.
std::string nmea_sentence(const std::string& body) {
  unsigned sum = 0;
  for (const char c : body) sum ^= static_cast<unsigned char>(c);
  char hex[3];
  const char* digits = "0123456789ABCDEF";
  hex[0] = digits[(sum >> 4) & 0xF];
  hex[1] = digits[sum & 0xF];
  hex[2] = '\0';
  return "$" + body + "*" + hex + "\r\n";
}

TEST(FixStatusSameEpoch, UbxNavPvtAndTheReceiversGgaRmcOfTheSameEpoch) {
  REQUIRE_FIXTURE(bytes, "ublox/gpsd_ublox-neo-m8l.log");
  // The first NAV-PVT of the capture and its raw flags.
  auto ubx = std::make_unique<UbxDecoder>();
  test::CapturingSink sink;
  ubx->feed(bytes.data(), bytes.size(), sink);
  const NavRecord* pvt = nullptr;
  for (const NavRecord& r : sink.navs) {
    if (r.message_id == 0x0107) {
      pvt = &r;
      break;
    }
  }
  ASSERT_NE(pvt, nullptr);
  const auto fix_type = static_cast<std::uint8_t>(pvt->receiver_status & 0xFF);
  const auto flags = static_cast<std::uint8_t>((pvt->receiver_status >> 8) & 0xFF);
  ASSERT_EQ(fix_type, 4u);  // GNSS + dead reckoning
  struct Class {
    std::uint8_t carrier;
    char quality, mode;
  };
  for (const Class c : {Class{kUbxCarrierNone, '1', 'A'}, Class{kUbxCarrierFloat, '5', 'F'},
                        Class{kUbxCarrierFixed, '4', 'R'}}) {
    SCOPED_TRACE(c.quality);
    const NavStatus through_ubx = fix_status::ubx_fix(fix_type, (flags & 0x01) != 0, c.carrier);
    // 2024-01-30 15:31:53 UTC, the M8L's first NAV-PVT epoch.
    const std::string nmea =
        nmea_sentence("GNRMC,153153.00,A,4844.45774,N,00918.70391,E,0.12,,300124,,," +
                      std::string(1, c.mode)) +
        nmea_sentence("GNGGA,153153.00,4844.45774,N,00918.70391,E," + std::string(1, c.quality) +
                      ",12,0.9,264.5,M,48.0,M,,");
    auto set = std::make_unique<DecoderSet>(ProtocolSelection::kUblox);
    test::CapturingSink both;
    set->feed(reinterpret_cast<const std::uint8_t*>(nmea.data()), nmea.size(), both);
    std::size_t seen = 0;
    for (const NavRecord& r : both.navs) {
      if (r.protocol != Protocol::kNmea || (r.fields & nav_field::kStatus) == 0) continue;
      EXPECT_EQ(r.status, through_ubx) << r.message_id;
      ++seen;
    }
    EXPECT_EQ(seen, 2u);
  }
}

}  // namespace
}  // namespace georef::core::decode
