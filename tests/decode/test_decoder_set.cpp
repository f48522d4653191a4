// Protocol selection per port: `auto` locks onto the family that validates and then gives exactly
// the records the protocol's own decoder gives; NovAtel binary and ASCII interleaved on one port
// are both decoded; names parse.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "georef/core/decode/decoder_set.hpp"
#include "support/decoder_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::core::decode {
namespace {

std::vector<std::string> decode_all(ProtocolSelection selection,
                                    const std::vector<std::uint8_t>& bytes) {
  auto set = std::make_unique<DecoderSet>(selection);
  test::CapturingSink sink;
  set->feed(bytes.data(), bytes.size(), sink);
  return sink.all;
}

struct AutoCase {
  const char* fixture;
  ProtocolSelection own;
};

class AutoSelection : public ::testing::TestWithParam<AutoCase> {};

TEST_P(AutoSelection, LocksOntoTheFamilyAndGivesTheSameRecords) {
  const AutoCase c = GetParam();
  REQUIRE_FIXTURE(bytes, c.fixture);
  auto set = std::make_unique<DecoderSet>(ProtocolSelection::kAuto);
  test::CapturingSink sink;
  set->feed(bytes.data(), bytes.size(), sink);
  EXPECT_TRUE(set->decoders().locked());
  EXPECT_EQ(sink.all, decode_all(c.own, bytes)) << c.fixture;
  // The decoder that found most frames is the port's protocol: no checksum failure in it. (The
  // interleaved partner, NMEA beside UBX, sees '$' inside binary payloads; those are garbage to
  // it, not failures: see the next check.)
  std::size_t leader = 0;
  for (std::size_t i = 1; i < set->decoders().size(); ++i) {
    if (set->decoders().decoder(i).counters().frames_accepted >
        set->decoders().decoder(leader).counters().frames_accepted) {
      leader = i;
    }
  }
  EXPECT_EQ(set->decoders().decoder(leader).counters().checksum_failures, 0u);
  for (std::size_t i = 0; i < set->decoders().size(); ++i) {
    if (!set->decoders().active(i)) continue;
    EXPECT_EQ(set->decoders().decoder(i).counters().checksum_failures, 0u)
        << to_string(set->decoders().decoder(i).protocol()) << " on a clean capture";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fixtures, AutoSelection,
    ::testing::Values(AutoCase{"applanix/clearpath_basic_data_smoke.udp5600.bin",
                               ProtocolSelection::kApplanix},
                      AutoCase{"novatel/oem7_ins1.gps", ProtocolSelection::kNovatel},
                      AutoCase{"novatel/oem7_ins2.gps", ProtocolSelection::kNovatel},
                      AutoCase{"ublox/gpsd_ublox-neo-m8l.log", ProtocolSelection::kUblox},
                      AutoCase{"nmea/gpsd_skytraq-PX1172RH_DS.log", ProtocolSelection::kNmea}));

TEST(DecoderSet, NovatelBinaryAndAsciiInterleavedOnOnePortAreBothDecoded) {
  REQUIRE_FIXTURE(binary, "novatel/oem7_ins1.gps");
  REQUIRE_FIXTURE(ascii, "novatel/ascii_crc_vectors.txt");
  // Alternate blocks of the two streams, as a receiver logging both formats on one port: the
  // receiver writes whole logs, so the binary is cut only before a sync (AA 44 12/13).
  auto next_sync = [&](std::size_t from) {
    while (from + 2 < binary.size() && !(binary[from] == 0xAA && binary[from + 1] == 0x44 &&
                                         (binary[from + 2] == 0x12 || binary[from + 2] == 0x13))) {
      ++from;
    }
    return from + 2 < binary.size() ? from : binary.size();
  };
  std::vector<std::uint8_t> mixed;
  for (std::size_t a = 0, b = 0; a < binary.size() || b < ascii.size(); b += 400) {
    if (a < binary.size()) {
      const std::size_t end = next_sync(std::min(a + 1500, binary.size()));
      mixed.insert(mixed.end(), binary.begin() + static_cast<std::ptrdiff_t>(a),
                   binary.begin() + static_cast<std::ptrdiff_t>(end));
      a = end;
    }
    if (b < ascii.size()) {
      // Cut the ASCII only at line ends so that no log is split by binary bytes.
      std::size_t end = std::min(b + 400, ascii.size());
      while (end < ascii.size() && ascii[end - 1] != '\n') ++end;
      mixed.insert(mixed.end(), ascii.begin() + static_cast<std::ptrdiff_t>(b),
                   ascii.begin() + static_cast<std::ptrdiff_t>(end));
      b = end - 400;
    }
  }
  const auto got = decode_all(ProtocolSelection::kNovatel, mixed);
  auto expected = decode_all(ProtocolSelection::kNovatelBinary, binary);
  const auto expected_ascii = decode_all(ProtocolSelection::kNovatelAscii, ascii);
  std::size_t binary_seen = 0, ascii_seen = 0;
  for (const std::string& s : got) {
    binary_seen += s.find("novatel-binary") != std::string::npos ? 1 : 0;
    ascii_seen += s.find("novatel-ascii") != std::string::npos ? 1 : 0;
  }
  EXPECT_EQ(binary_seen, expected.size());
  EXPECT_EQ(ascii_seen, expected_ascii.size());
}

TEST(DecoderSet, ParsesTheNamesItDocuments) {
  ProtocolSelection s{};
  for (const char* name :
       {"auto", "applanix", "novatel", "novatel-binary", "novatel-ascii", "ubx", "ublox", "nmea"}) {
    EXPECT_TRUE(parse_protocol_selection(name, s)) << name;
    EXPECT_NE(std::string(protocol_selection_names()).find(name), std::string::npos);
  }
  EXPECT_FALSE(parse_protocol_selection("sirf", s));
  EXPECT_FALSE(parse_protocol_selection("", s));
}

}  // namespace
}  // namespace georef::core::decode
