// Capture reading against the fixtures: the pcap's UDP payloads are, byte for byte, the derived
// raw stream the fixture README describes; the pcapng holds a NovAtel TCP stream. Damaged files
// (cut off inside a packet, a damaged length), hand-built and from the fixtures: every complete
// packet before the damage is read, and the damage is reported where it is.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "common/capture_file.hpp"
#include "support/fixtures.hpp"
#include "tools/capture_builder.hpp"

namespace georef::tools {
namespace {

TEST(CaptureFile, PcapUdpPayloadsEqualTheDerivedStream) {
  REQUIRE_FIXTURE(derived, "applanix/clearpath_basic_data_smoke.udp5600.bin");
  const Capture cap =
      read_capture((test::fixtures_dir() / "applanix/clearpath_basic_data_smoke.pcap").string());
  EXPECT_EQ(cap.kind, Capture::Kind::kPcap);
  const std::vector<std::uint8_t> stream = concatenated(cap);
  EXPECT_EQ(stream.size(), derived.size());
  EXPECT_TRUE(stream == derived);
  for (const auto& chunk : cap.chunks) {
    EXPECT_FALSE(chunk.tcp);
    EXPECT_EQ(chunk.dst_port, 5600);  // the POS display port, as the README says
  }
  // Filtering by another port leaves nothing.
  EXPECT_TRUE(
      concatenated(
          read_capture((test::fixtures_dir() / "applanix/clearpath_basic_data_smoke.pcap").string(),
                       1))
          .empty());
}

TEST(CaptureFile, PcapngTcpStreamStartsWithANovatelFrame) {
  REQUIRE_FIXTURE(raw, "novatel/swri_corrimudata.pcapng");
  const Capture cap =
      read_capture((test::fixtures_dir() / "novatel/swri_corrimudata.pcapng").string(), 3001);
  EXPECT_EQ(cap.kind, Capture::Kind::kPcapng);
  ASSERT_FALSE(cap.chunks.empty());
  EXPECT_TRUE(cap.chunks[0].tcp);
  const auto stream = concatenated(cap);
  // Somewhere in the stream there are long binary headers AA 44 12.
  std::size_t syncs = 0;
  for (std::size_t i = 0; i + 2 < stream.size(); ++i) {
    syncs += stream[i] == 0xAA && stream[i + 1] == 0x44 && stream[i + 2] == 0x12 ? 1 : 0;
  }
  EXPECT_GE(syncs, 29u + 28u + 28u);  // CORRIMUDATA, INSPVAX, BESTPOS (README counts)
}

TEST(CaptureFile, PlainFileIsOneChunkOfItsBytes) {
  REQUIRE_FIXTURE(raw, "novatel/oem7_time.gps");
  const Capture cap = read_capture((test::fixtures_dir() / "novatel/oem7_time.gps").string());
  EXPECT_EQ(cap.kind, Capture::Kind::kRaw);
  EXPECT_TRUE(concatenated(cap) == raw);
}

TEST(CaptureFile, MissingFileIsAClearError) {
  EXPECT_THROW(read_capture("/nonexistent/file.pcap"), CaptureError);
}

namespace fs = std::filesystem;
using test::Bytes;

class DamagedCapture : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("georef_capture_damage_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Capture read(const Bytes& bytes, const std::string& name = "capture") {
    const fs::path path = dir_ / name;
    test::write_bytes(path, bytes);
    return read_capture(path.string());
  }

  fs::path dir_;
};

// Same packets in the same order, payload for payload.
void expect_same_chunks(const Capture& got, const Capture& want) {
  ASSERT_EQ(got.chunks.size(), want.chunks.size());
  for (std::size_t i = 0; i < got.chunks.size(); ++i) {
    EXPECT_TRUE(got.chunks[i].bytes == want.chunks[i].bytes) << "packet " << i;
    EXPECT_EQ(got.chunks[i].t_capture_ns, want.chunks[i].t_capture_ns) << "packet " << i;
  }
}

// A file cut at `cut` holds the complete packets that end at or before it; the damage (if the
// cut is inside a packet) is where that packet starts.
void expect_cut(const Capture& c, const std::vector<std::size_t>& starts, std::size_t end,
                std::size_t cut, const Capture& whole) {
  std::size_t complete = 0;
  while (complete < starts.size() &&
         (complete + 1 < starts.size() ? starts[complete + 1] : end) <= cut) {
    ++complete;
  }
  ASSERT_EQ(c.chunks.size(), complete) << "cut at " << cut;
  for (std::size_t i = 0; i < complete; ++i) {
    ASSERT_TRUE(c.chunks[i].bytes == whole.chunks[i].bytes) << "cut at " << cut << ", packet " << i;
  }
  const bool at_boundary = cut == end || (complete < starts.size() && cut == starts[complete]);
  ASSERT_EQ(c.damage.has_value(), !at_boundary) << "cut at " << cut;
  if (c.damage) {
    EXPECT_EQ(c.damage->offset, starts[complete]) << "cut at " << cut;
    EXPECT_EQ(c.damage->packets_before, complete);
    EXPECT_EQ(c.damage->bytes_unread, cut - starts[complete]);
  }
}

TEST_F(DamagedCapture, HandBuiltPcapAndPcapngReadWhole) {
  for (const bool pcapng : {false, true}) {
    const test::BuiltCapture built = test::nmea_capture(8, pcapng);
    const Capture c = read(built.bytes);
    EXPECT_EQ(c.kind, pcapng ? Capture::Kind::kPcapng : Capture::Kind::kPcap);
    EXPECT_FALSE(c.damage.has_value());
    ASSERT_EQ(c.chunks.size(), 8u);
    const std::vector<std::string> sentences = test::nmea_payloads(8);
    for (std::size_t i = 0; i < 8; ++i) {
      EXPECT_EQ(std::string(c.chunks[i].bytes.begin(), c.chunks[i].bytes.end()), sentences[i]);
      EXPECT_EQ(c.chunks[i].dst_port, 5600);
    }
  }
}

TEST_F(DamagedCapture, PcapCutAtEveryByteKeepsTheCompletePackets) {
  const test::BuiltCapture built = test::nmea_capture(6, false);
  const Capture whole = read(built.bytes);
  for (std::size_t cut = 24; cut < built.bytes.size(); ++cut) {
    const Capture c = read(test::prefix(built.bytes, cut));
    expect_cut(c, built.packet_offsets, built.bytes.size(), cut, whole);
    if (c.damage) {
      // Inside the 16-byte record header, or inside the packet data.
      const bool in_header = cut - c.damage->offset < 16;
      EXPECT_NE(
          c.damage->what.find(in_header ? "ends inside a record header" : "ends inside the record"),
          std::string::npos)
          << c.damage->what;
    }
  }
}

TEST_F(DamagedCapture, PcapngCutAtEveryByteKeepsTheCompletePackets) {
  const test::BuiltCapture built = test::nmea_capture(6, true);
  const Capture whole = read(built.bytes);
  for (std::size_t cut = built.packet_offsets.front(); cut < built.bytes.size(); ++cut) {
    expect_cut(read(test::prefix(built.bytes, cut)), built.packet_offsets, built.bytes.size(), cut,
               whole);
  }
}

TEST_F(DamagedCapture, PcapDamagedRecordLengthStopsThere) {
  const test::BuiltCapture built = test::nmea_capture(8, false);
  const Capture clean_prefix = read(test::prefix(built.bytes, built.packet_offsets[5]), "prefix");
  ASSERT_EQ(clean_prefix.chunks.size(), 5u);
  // Beyond any snapshot length (also libpcap's limit, 262144); and plausible but running past
  // the end of the file.
  for (const std::uint32_t length : {0xFFFF0000u, 300000u, 3000u}) {
    Bytes damaged = built.bytes;
    test::put32le(damaged, built.packet_offsets[5] + 8, length);
    const Capture c = read(damaged);
    expect_same_chunks(c, clean_prefix);
    ASSERT_TRUE(c.damage.has_value()) << length;
    EXPECT_EQ(c.damage->offset, built.packet_offsets[5]);
    EXPECT_EQ(c.damage->packets_before, 5u);
    EXPECT_EQ(c.damage->bytes_unread, built.bytes.size() - built.packet_offsets[5]);
    EXPECT_NE(c.damage->what.find(length == 3000u ? "ends inside the record" : "bad record length"),
              std::string::npos)
        << c.damage->what;
    EXPECT_EQ(
        describe_damage(*c.damage).find(
            "damaged at byte " + std::to_string(built.packet_offsets[5]) + " (after packet 5): "),
        0u)
        << describe_damage(*c.damage);
  }
}

TEST_F(DamagedCapture, PcapngDamagedBlockLengthStopsThere) {
  const test::BuiltCapture built = test::nmea_capture(8, true);
  const Capture clean_prefix = read(test::prefix(built.bytes, built.packet_offsets[5]), "prefix");
  ASSERT_EQ(clean_prefix.chunks.size(), 5u);
  const std::size_t at = built.packet_offsets[5];
  const std::uint32_t length = built.bytes[at + 4] | built.bytes[at + 5] << 8;
  // Not a multiple of 4; off by one word (its copy at the end disagrees); past the end; and the
  // packet length inside the block damaged instead.
  struct Case {
    std::size_t field;
    std::uint32_t value;
    const char* what;
  };
  for (const Case& k :
       {Case{4, length + 1, "bad block length"}, Case{4, length + 4, "differs from its copy"},
        Case{4, 0x10000000u, "ends inside the block"},
        Case{20, length, "does not fit its block"}}) {
    Bytes damaged = built.bytes;
    test::put32le(damaged, at + k.field, k.value);
    const Capture c = read(damaged);
    expect_same_chunks(c, clean_prefix);
    ASSERT_TRUE(c.damage.has_value()) << k.what;
    EXPECT_EQ(c.damage->offset, at);
    EXPECT_EQ(c.damage->packets_before, 5u);
    EXPECT_NE(c.damage->what.find(k.what), std::string::npos) << c.damage->what;
  }
}

// The fixtures: a real capture cut in the middle of a packet, and one with a damaged length,
// give exactly the packets of the intact file before that packet.
TEST_F(DamagedCapture, FixturePcapCutAndDamagedLength) {
  REQUIRE_FIXTURE(bytes, "applanix/clearpath_basic_data_smoke.pcap");
  const std::vector<std::size_t> starts = test::pcap_record_offsets(bytes);
  ASSERT_EQ(starts.size(), 241u);
  const std::size_t k = 160, at = starts[k];
  const Capture clean_prefix = read(test::prefix(bytes, at), "prefix.pcap");
  ASSERT_FALSE(clean_prefix.damage.has_value());
  ASSERT_EQ(clean_prefix.packets, k);

  const Capture cut = read(test::prefix(bytes, at + 16 + 100), "cut.pcap");
  expect_same_chunks(cut, clean_prefix);
  ASSERT_TRUE(cut.damage.has_value());
  EXPECT_EQ(cut.damage->offset, at);
  EXPECT_EQ(cut.damage->packets_before, k);

  Bytes damaged = bytes;
  test::put32le(damaged, at + 8, 0x00F00000);
  const Capture bad = read(damaged, "bad.pcap");
  expect_same_chunks(bad, clean_prefix);
  ASSERT_TRUE(bad.damage.has_value());
  EXPECT_EQ(bad.damage->offset, at);
  EXPECT_NE(bad.damage->what.find("bad record length 15728640 (the snapshot length is 1518)"),
            std::string::npos)
      << bad.damage->what;
}

TEST_F(DamagedCapture, FixturePcapngCutAndDamagedLength) {
  REQUIRE_FIXTURE(bytes, "novatel/swri_corrimudata.pcapng");
  const std::vector<std::size_t> starts = test::pcapng_packet_offsets(bytes);
  ASSERT_EQ(starts.size(), 100u);
  const std::size_t k = 47, at = starts[k];
  const Capture clean_prefix = read(test::prefix(bytes, at), "prefix.pcapng");
  ASSERT_FALSE(clean_prefix.damage.has_value());
  ASSERT_EQ(clean_prefix.packets, k);

  const Capture cut = read(test::prefix(bytes, at + 40), "cut.pcapng");
  expect_same_chunks(cut, clean_prefix);
  ASSERT_TRUE(cut.damage.has_value());
  EXPECT_EQ(cut.damage->offset, at);

  Bytes damaged = bytes;
  test::put32le(damaged, at + 4, 12);  // valid in form, but its copy at the block's end differs
  const Capture bad = read(damaged, "bad.pcapng");
  expect_same_chunks(bad, clean_prefix);
  ASSERT_TRUE(bad.damage.has_value());
  EXPECT_EQ(bad.damage->offset, at);
}

TEST_F(DamagedCapture, TruncatedPcapFileHeaderIsAnError) {
  const test::BuiltCapture built = test::nmea_capture(2, false);
  EXPECT_THROW(read(test::prefix(built.bytes, 20)), CaptureError);
}

}  // namespace
}  // namespace georef::tools
