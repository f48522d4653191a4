// The port's counters as georefd's status line shows them (stream_counters.hpp): those of the
// decoder(s) carrying the navigation, on the real u-blox captures and on hand-made streams.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/decode/stream_counters.hpp"
#include "support/decoder_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::core::decode {
namespace {

std::string protocols_of(const StreamCounters& c) {
  char text[64];
  format_protocols(c, text, sizeof text);
  return text;
}

const DecoderCounters& counters_of(const DecoderSet& set, Protocol p) {
  for (std::size_t i = 0; i < set.decoders().size(); ++i) {
    if (set.decoders().decoder(i).protocol() == p) return set.decoders().decoder(i).counters();
  }
  ADD_FAILURE() << "no decoder " << to_string(p);
  static const DecoderCounters none;
  return none;
}

std::string nmea(const std::string& body) {
  unsigned sum = 0;
  for (const char c : body) sum ^= static_cast<unsigned char>(c);
  const char* digits = "0123456789ABCDEF";
  return "$" + body + "*" + digits[(sum >> 4) & 0xF] + digits[sum & 0xF] + "\r\n";
}

// A UBX frame (Fletcher checksum over class..payload).
std::vector<std::uint8_t> ubx(std::uint8_t cls, std::uint8_t id,
                              const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> f = {0xB5,
                                 0x62,
                                 cls,
                                 id,
                                 static_cast<std::uint8_t>(payload.size()),
                                 static_cast<std::uint8_t>(payload.size() >> 8)};
  f.insert(f.end(), payload.begin(), payload.end());
  std::uint8_t a = 0, b = 0;
  for (std::size_t i = 2; i < f.size(); ++i) {
    a = static_cast<std::uint8_t>(a + f[i]);
    b = static_cast<std::uint8_t>(b + a);
  }
  f.push_back(a);
  f.push_back(b);
  return f;
}

// The clean u-blox captures (the F9R sensor-fusion log and the NEO-M8L ADR log), through `auto`
// and `ublox`: UBX carries the navigation, no checksum failure, and the bytes skipped are only
// what is in no frame at all (gpsd's '#' comment header), not the NMEA the UBX decoder skips.
TEST(StreamCounters, CleanUbloxCapturesShowUbxWithoutChecksumFailures) {
  for (const char* fixture : {"ublox/pyubx2_pygpsdata-SF-calibration.log",
                              "ublox/gpsd_ublox-neo-m8l.log", "ublox/gpsd_ublox-neo-m8u-hnr.log"}) {
    const std::vector<std::uint8_t> bytes = test::read_fixture(fixture);
    if (bytes.empty()) GTEST_SKIP() << "fixture " << fixture << " NOT FOUND: did NOT run";
    for (const ProtocolSelection sel : {ProtocolSelection::kAuto, ProtocolSelection::kUblox}) {
      SCOPED_TRACE(std::string(fixture) + (sel == ProtocolSelection::kAuto ? " auto" : " ublox"));
      auto set = std::make_unique<DecoderSet>(sel);
      test::CapturingSink sink;
      set->feed(bytes.data(), bytes.size(), sink);
      const StreamCounters c = stream_counters(set->decoders());
      EXPECT_EQ(protocols_of(c), "ubx");
      EXPECT_EQ(c.bytes, bytes.size());
      EXPECT_EQ(c.checksum_failures, 0u);
      const DecoderCounters& u = counters_of(*set, Protocol::kUbx);
      const DecoderCounters& n = counters_of(*set, Protocol::kNmea);
      EXPECT_EQ(c.frames, u.frames_accepted);
      EXPECT_EQ(n.checksum_failures, 0u) << "'$' bytes inside UBX frames are not NMEA failures";
      EXPECT_EQ(c.bytes_skipped, bytes.size() - u.bytes_in_frames - n.bytes_in_frames);
      EXPECT_LE(c.bytes_skipped, u.bytes_skipped);
    }
  }
}

// The NEO-M8L's gpsd header: 974 bytes of '#' comment lines, nearly all the bytes in no frame.
TEST(StreamCounters, NeoM8lSkipsOnlyTheCommentHeader) {
  REQUIRE_FIXTURE(bytes, "ublox/gpsd_ublox-neo-m8l.log");
  std::size_t comment = 0;
  for (std::size_t i = 0; i < bytes.size() && bytes[i] == '#';) {
    std::size_t end = i;
    while (end < bytes.size() && bytes[end] != '\n') ++end;
    comment += end + 1 - i;
    i = end + 1;
  }
  auto set = std::make_unique<DecoderSet>(ProtocolSelection::kAuto);
  test::CapturingSink sink;
  set->feed(bytes.data(), bytes.size(), sink);
  // And one stray byte between frames.
  EXPECT_EQ(stream_counters(set->decoders()).bytes_skipped, comment + 1);
}

// UBX with a NAV-TIMEGPS (a record) and NMEA GGA interleaved: both carry it, both are named, the
// frames add up, and a '$' inside the UBX payload is no NMEA failure.
TEST(StreamCounters, UbxAndNmeaBothCarryingAreBothShown) {
  // NAV-TIMEGPS: iTOW 1000 ms, fTOW 0, week 2299, leapS 18, valid 7; tAcc. A '$' (0x24) in tAcc.
  const std::vector<std::uint8_t> timegps =
      ubx(0x01, 0x20, {0xE8, 0x03, 0, 0, 0, 0, 0, 0, 0xFB, 0x08, 18, 0x07, 0x24, 0x0D, 0, 0});
  const std::string gga =
      nmea("GPGGA,153153.00,4844.45774,N,00918.70391,E,1,12,0.9,264.5,M,48.0,M,,");
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 4; ++i) {
    stream.insert(stream.end(), timegps.begin(), timegps.end());
    stream.insert(stream.end(), gga.begin(), gga.end());
  }
  auto set = std::make_unique<DecoderSet>(ProtocolSelection::kUblox);
  test::CapturingSink sink;
  set->feed(stream.data(), stream.size(), sink);
  const StreamCounters c = stream_counters(set->decoders());
  EXPECT_EQ(protocols_of(c), "ubx+nmea");
  EXPECT_EQ(c.protocol_count, 2u);
  EXPECT_EQ(c.frames, 8u);
  EXPECT_EQ(c.checksum_failures, 0u);
  EXPECT_EQ(c.bytes_skipped, 0u);
  EXPECT_EQ(counters_of(*set, Protocol::kNmea).checksum_failures, 0u);
}

// A damaged sentence on a u-blox port is still a checksum failure of the NMEA decoder, and shown
// when NMEA carries navigation.
TEST(StreamCounters, ARealNmeaChecksumFailureStillCounts) {
  std::string gga = nmea("GPGGA,153153.00,4844.45774,N,00918.70391,E,1,12,0.9,264.5,M,48.0,M,,");
  std::string bad = gga;
  bad[10] = bad[10] == '1' ? '2' : '1';
  const std::string text = gga + bad + gga;
  auto set = std::make_unique<DecoderSet>(ProtocolSelection::kUblox);
  test::CapturingSink sink;
  set->feed(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), sink);
  const StreamCounters c = stream_counters(set->decoders());
  EXPECT_EQ(protocols_of(c), "nmea");
  EXPECT_EQ(c.frames, 2u);
  EXPECT_EQ(c.checksum_failures, 1u);
  EXPECT_EQ(c.bytes_skipped, bad.size());
}

// Before any frame: no protocol, the failures of every decoder (a port whose every frame fails
// says so), and every byte skipped.
TEST(StreamCounters, NothingFoundYet) {
  auto set = std::make_unique<DecoderSet>(ProtocolSelection::kAuto);
  test::CapturingSink sink;
  StreamCounters c = stream_counters(set->decoders());
  EXPECT_EQ(protocols_of(c), "none");
  EXPECT_EQ(c.frames, 0u);
  std::string bad = nmea("GPGGA,153153.00,4844.45774,N,00918.70391,E,1,12,0.9,264.5,M,48.0,M,,");
  bad[10] = '7';
  const std::string text = "garbage\r\n" + bad;
  set->feed(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), sink);
  c = stream_counters(set->decoders());
  EXPECT_EQ(protocols_of(c), "none");
  EXPECT_EQ(c.bytes, text.size());
  EXPECT_EQ(c.checksum_failures, 1u);
  EXPECT_EQ(c.bytes_skipped, text.size());
}

TEST(StreamCounters, FormatCutsToFit) {
  StreamCounters c;
  c.protocols[0] = Protocol::kNovatelBinary;
  c.protocols[1] = Protocol::kNovatelAscii;
  c.protocol_count = 2;
  char text[64];
  EXPECT_EQ(format_protocols(c, text, sizeof text), 28u);
  EXPECT_STREQ(text, "novatel-binary+novatel-ascii");
  char small[8];
  EXPECT_EQ(format_protocols(c, small, sizeof small), 7u);
  EXPECT_STREQ(small, "novatel");
  EXPECT_EQ(format_protocols(c, small, 0), 0u);
}

}  // namespace
}  // namespace georef::core::decode
