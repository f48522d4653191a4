// The recording format against docs/recording.md, byte by byte. The other recording tests go from
// the writer to the reader, so a change made to both (a field moved, a CRC range changed) passes
// them; here the writer's file is compared with bytes spelled out from the document's tables, and
// the reader is given bytes built by hand from the same tables, including what version 1.0
// readers must accept from a newer minor version (a longer header, a longer edge body, an unknown
// record kind). The CRC-32C is computed here bit by bit from the documented definition.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "georef/firmware/recording_reader.hpp"
#include "georef/firmware/recording_writer.hpp"

namespace georef::firmware::rec {
namespace {

using Bytes = std::vector<std::uint8_t>;

// CRC-32C as docs/recording.md defines it: reflected polynomial 0x82F63B78, initial value and
// final xor 0xFFFFFFFF. Bit by bit, independent of the firmware's table and CPU instruction.
std::uint32_t crc32c_bitwise(const std::uint8_t* p, std::size_t n, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) != 0 ? (crc >> 1) ^ 0x82F63B78u : crc >> 1;
  }
  return ~crc;
}

std::uint32_t le32_at(const Bytes& b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | static_cast<std::uint32_t>(b[at + 1]) << 8 |
         static_cast<std::uint32_t>(b[at + 2]) << 16 | static_cast<std::uint32_t>(b[at + 3]) << 24;
}

// --- The writer's file, spelled out ------------------------------------------------------------

constexpr std::uint64_t kRecordingId = 0x0123456789ABCDEFULL;
constexpr DurationNs kCreatedRealtimeNs = 1'700'000'000'123'456'789;  // 2023-11-14 22:13:20 UTC
constexpr DurationNs kCreatedMonoNs = 5'000'000'000;
constexpr std::uint8_t kPortBytes[] = {0xAA, 0x44, 0x12, 0x1C};

// Bodies too long to spell out: 300 bytes i mod 256 (split over two chunks), 150 bytes 7i mod 256.
Bytes body300() {
  Bytes b(300);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i);
  return b;
}
Bytes body150() {
  Bytes b(150);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(7 * i);
  return b;
}

EdgeRecord kernel_pps_edge() {
  EdgeRecord e;
  e.line = 1;
  e.edge = EdgeKind::kRising;
  e.source = EdgeSource::kPpsKernel;
  e.flags = 0x05;
  e.sequence = 42;
  e.t_kernel_ns = 5'000'001'500;
  e.t_source_ns = 1'700'000'001'000'000'000;  // CLOCK_REALTIME for /dev/ppsN
  e.t_read_ns = 5'000'002'000;
  e.uncertainty_ns = 250;
  return e;
}

EdgeRecord gpio_falling_edge() {
  EdgeRecord e;
  e.line = 0;
  e.edge = EdgeKind::kFalling;
  e.source = EdgeSource::kGpio;
  e.sequence = 7;
  e.t_kernel_ns = 6'000'000'500;
  e.t_source_ns = 6'000'000'500;
  e.t_read_ns = 6'000'001'000;
  return e;
}

// 256-byte chunks: the start-up records in chunk 0 (flushed), a 300-byte read split over chunks
// 1 and 2, an edge after its last piece, then a 150-byte read that does not fit the rest of
// chunk 2 but fits an empty chunk, so it starts chunk 3 whole; close() writes chunk 3.
void write_golden_recording(const std::string& path) {
  WriterOptions o;
  o.chunk_payload_bytes = 256;
  o.flush_interval_ns = 500'000'000;
  o.fsync = false;
  o.creator = "golden-test 1.0";
  o.recording_id = kRecordingId;
  RecordingWriter w;
  ASSERT_EQ(w.open(path, o, kCreatedRealtimeNs, kCreatedMonoNs), Status::kOk);
  ASSERT_EQ(w.append_blob(5'000'000'100, BlobKind::kConfig, "g.toml", "rate = 200\n"), Status::kOk);
  ASSERT_EQ(w.append_note(5'000'000'200, 1, "georefd start"), Status::kOk);
  ASSERT_EQ(w.append_bytes(3, 5'000'001'000, kPortBytes, sizeof kPortBytes), Status::kOk);
  ASSERT_EQ(w.append_edge(kernel_pps_edge()), Status::kOk);
  ASSERT_EQ(w.append_bytes(3, 5'000'003'000, nullptr, 0), Status::kOk);
  ASSERT_EQ(w.flush(5'400'000'000), Status::kOk);
  const Bytes long_read = body300(), second_read = body150();
  ASSERT_EQ(w.append_bytes(4, 6'000'000'000, long_read.data(), long_read.size()), Status::kOk);
  ASSERT_EQ(w.append_edge(gpio_falling_edge()), Status::kOk);
  ASSERT_EQ(w.append_bytes(5, 6'000'002'000, second_read.data(), second_read.size()), Status::kOk);
  ASSERT_EQ(w.append_note(6'000'003'000, 2, "georefd stop"), Status::kOk);
  ASSERT_EQ(w.close(6'000'004'000), Status::kOk);
  EXPECT_EQ(w.counters().chunks_written, 4u);
  EXPECT_EQ(w.counters().fragments, 1u);
}

// File offsets of the four chunks below.
constexpr std::size_t kChunkAt[] = {128, 332, 644, 824};
constexpr std::size_t kGoldenBytes = 1074;

// write_golden_recording()'s file from the tables of docs/recording.md. Every integer
// little-endian; "N:" is the file offset. The CRC values were computed outside this file (a
// Python transcription of the documented CRC-32C); GoldenCrcFieldsAreTheDocumentedCrc32c checks
// them against crc32c_bitwise.
Bytes golden_recording() {
  Bytes b;
  const auto add = [&b](std::initializer_list<int> bytes) {
    for (const int x : bytes) b.push_back(static_cast<std::uint8_t>(x));
  };
  const auto text = [&b](std::string_view s) { b.insert(b.end(), s.begin(), s.end()); };
  const auto body = [&b](const Bytes& bytes, std::size_t from, std::size_t to) {
    b.insert(b.end(), bytes.begin() + static_cast<std::ptrdiff_t>(from),
             bytes.begin() + static_cast<std::ptrdiff_t>(to));
  };
  const Bytes long_read = body300(), second_read = body150();

  // ---- File header (128 bytes in version 1.0)
  add({0x89, 'G', 'R', 'E', 'C', '\r', '\n', 0x1A});      // 0: file magic
  add({0x01, 0x00});                                      // 8: version major 1
  add({0x00, 0x00});                                      // 10: version minor 0
  add({0x80, 0x00, 0x00, 0x00});                          // 12: header length H = 128
  add({0xEF, 0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01});  // 16: recording id
  add({0x15, 0xCD, 0x85, 0x3D, 0xFE, 0x9C, 0x97, 0x17});  // 24: created, realtime ns
  add({0x00, 0xF2, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 32: created, mono ns (5 s)
  add({0x00, 0x01, 0x00, 0x00});                          // 40: chunk payload capacity 256
  add({0x00, 0x00, 0x00, 0x00});                          // 44: reserved
  add({0x00, 0x65, 0xCD, 0x1D, 0x00, 0x00, 0x00, 0x00});  // 48: flush interval 0.5 s
  text("golden-test 1.0");                                // 56: creator, 15 bytes ...
  b.resize(120, 0x00);                                    // 71: ... NUL-padded to 64 bytes
  add({0x00, 0x00, 0x00, 0x00});                          // 120: reserved
  add({0xFF, 0x97, 0xB6, 0xEC});                          // 124: CRC-32C of bytes 0..123

  // ---- Chunk 0 at 128: 56-byte header + 148-byte payload (the records before the flush)
  add({0xA5, 0x47, 0x52, 0x43, 0x48, 0x4B, 0x0D, 0x5A});  // 128: sync marker
  add({0xEF, 0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01});  // 136: recording id
  add({0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // 144: sequence 0
  add({0x94, 0x00, 0x00, 0x00});                          // 152: payload length 148
  add({0x05, 0x00, 0x00, 0x00});                          // 156: 5 records
  add({0x64, 0xF2, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 160: first record 5000000100 ns
  add({0xB8, 0xFD, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 168: last record 5000003000 ns
  add({0x20, 0x46, 0x63, 0x5D});                          // 176: header CRC (bytes 0..47)
  add({0xCA, 0xF8, 0x1C, 0xDC});                          // 180: chunk CRC (0..51 + payload)
  //   blob record
  add({0x03});                                            // 184: kind 3 blob
  add({0x00});                                            // 185: flags none
  add({0x01, 0x00});                                      // 186: channel 1 configuration
  add({0x13, 0x00, 0x00, 0x00});                          // 188: body length 19
  add({0x64, 0xF2, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 192: time 5000000100 ns
  add({0x06, 0x00});                                      // 200: name length 6
  text("g.toml");                                         // 202: name
  text("rate = 200\n");                                   // 208: content
  //   note record
  add({0x04});                                            // 219: kind 4 note
  add({0x00});                                            // 220: flags none
  add({0x01, 0x00});                                      // 221: code 1
  add({0x0D, 0x00, 0x00, 0x00});                          // 223: body length 13
  add({0xC8, 0xF2, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 227: time 5000000200 ns
  text("georefd start");                                  // 235: text
  //   bytes record
  add({0x01});                                            // 248: kind 1 bytes
  add({0x00});                                            // 249: flags none
  add({0x03, 0x00});                                      // 250: port 3
  add({0x04, 0x00, 0x00, 0x00});                          // 252: body length 4
  add({0xE8, 0xF5, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 256: time 5000001000 ns
  add({0xAA, 0x44, 0x12, 0x1C});                          // 264: the bytes read
  //   edge record (kernel PPS)
  add({0x02});                                            // 268: kind 2 edge
  add({0x00});                                            // 269: flags none
  add({0x01, 0x00});                                      // 270: line 1
  add({0x20, 0x00, 0x00, 0x00});                          // 272: body length 32
  add({0xD0, 0xF9, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 276: time = t_read 5000002000 ns
  add({0xDC, 0xF7, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 284: +0 t_kernel 5000001500 ns
  add({0x00, 0xCA, 0xC4, 0x71, 0xFE, 0x9C, 0x97, 0x17});  // 292: +8 t_source (realtime)
  add({0x2A, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // 300: +16 sequence 42
  add({0xFA, 0x00, 0x00, 0x00});                          // 308: +24 uncertainty 250 ns
  add({0x00});                                            // 312: +28 edge 0 rising
  add({0x02});                                            // 313: +29 source 2 kernel PPS
  add({0x05});                                            // 314: +30 flags 0x05
  add({0x00});                                            // 315: +31 reserved
  //   bytes record, empty
  add({0x01});                                            // 316: kind 1 bytes
  add({0x00});                                            // 317: flags none
  add({0x03, 0x00});                                      // 318: port 3
  add({0x00, 0x00, 0x00, 0x00});                          // 320: body length 0
  add({0xB8, 0xFD, 0x05, 0x2A, 0x01, 0x00, 0x00, 0x00});  // 324: time 5000003000 ns

  // ---- Chunk 1 at 332: 56 + 256 bytes, the first piece of the 300-byte read
  add({0xA5, 0x47, 0x52, 0x43, 0x48, 0x4B, 0x0D, 0x5A});  // 332: sync marker
  add({0xEF, 0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01});  // 340: recording id
  add({0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // 348: sequence 1
  add({0x00, 0x01, 0x00, 0x00});                          // 356: payload length 256 (full)
  add({0x01, 0x00, 0x00, 0x00});                          // 360: 1 record
  add({0x00, 0xBC, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 364: first record 6000000000 ns
  add({0x00, 0xBC, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 372: last record, the same
  add({0xF8, 0x94, 0xB4, 0x87});                          // 380: header CRC
  add({0xCC, 0xC1, 0x44, 0x74});                          // 384: chunk CRC
  add({0x01});                                            // 388: kind 1 bytes
  add({0x01});                                            // 389: flags: more
  add({0x04, 0x00});                                      // 390: port 4
  add({0xF0, 0x00, 0x00, 0x00});                          // 392: body length 240
  add({0x00, 0xBC, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 396: time 6000000000 ns
  body(long_read, 0, 240);                                // 404: bytes 0..239 of the read

  // ---- Chunk 2 at 644: 56 + 124 bytes, the last piece and an edge
  add({0xA5, 0x47, 0x52, 0x43, 0x48, 0x4B, 0x0D, 0x5A});  // 644: sync marker
  add({0xEF, 0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01});  // 652: recording id
  add({0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // 660: sequence 2
  add({0x7C, 0x00, 0x00, 0x00});                          // 668: payload length 124
  add({0x02, 0x00, 0x00, 0x00});                          // 672: 2 records
  add({0x00, 0xBC, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 676: first record 6000000000 ns
  add({0xE8, 0xBF, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 684: last record 6000001000 ns
  add({0xFA, 0x9C, 0xD6, 0x80});                          // 692: header CRC
  add({0xE5, 0xF9, 0x50, 0x56});                          // 696: chunk CRC
  add({0x01});                                            // 700: kind 1 bytes
  add({0x02});                                            // 701: flags: continues
  add({0x04, 0x00});                                      // 702: port 4 (repeated)
  add({0x3C, 0x00, 0x00, 0x00});                          // 704: body length 60
  add({0x00, 0xBC, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 708: time 6000000000 (repeated)
  body(long_read, 240, 300);                              // 716: bytes 240..299 of the read
  add({0x02});                                            // 776: kind 2 edge
  add({0x00});                                            // 777: flags none
  add({0x00, 0x00});                                      // 778: line 0
  add({0x20, 0x00, 0x00, 0x00});                          // 780: body length 32
  add({0xE8, 0xBF, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 784: time = t_read 6000001000 ns
  add({0xF4, 0xBD, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 792: +0 t_kernel 6000000500 ns
  add({0xF4, 0xBD, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 800: +8 t_source, the same
  add({0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // 808: +16 sequence 7
  add({0x00, 0x00, 0x00, 0x00});                          // 816: +24 uncertainty 0: none
  add({0x01});                                            // 820: +28 edge 1 falling
  add({0x00});                                            // 821: +29 source 0 GPIO line
  add({0x00});                                            // 822: +30 flags none
  add({0x00});                                            // 823: +31 reserved

  // ---- Chunk 3 at 824: 56 + 194 bytes, written by close()
  add({0xA5, 0x47, 0x52, 0x43, 0x48, 0x4B, 0x0D, 0x5A});  // 824: sync marker
  add({0xEF, 0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01});  // 832: recording id
  add({0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // 840: sequence 3
  add({0xC2, 0x00, 0x00, 0x00});                          // 848: payload length 194
  add({0x02, 0x00, 0x00, 0x00});                          // 852: 2 records
  add({0xD0, 0xC3, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 856: first record 6000002000 ns
  add({0xB8, 0xC7, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 864: last record 6000003000 ns
  add({0xB2, 0xDF, 0x27, 0x90});                          // 872: header CRC
  add({0x83, 0x1D, 0x70, 0x7E});                          // 876: chunk CRC
  add({0x01});                                            // 880: kind 1 bytes
  add({0x00});                                            // 881: flags none (not split)
  add({0x05, 0x00});                                      // 882: port 5
  add({0x96, 0x00, 0x00, 0x00});                          // 884: body length 150
  add({0xD0, 0xC3, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 888: time 6000002000 ns
  body(second_read, 0, 150);                              // 896: the bytes read
  add({0x04});                                            // 1046: kind 4 note
  add({0x00});                                            // 1047: flags none
  add({0x02, 0x00});                                      // 1048: code 2
  add({0x0C, 0x00, 0x00, 0x00});                          // 1050: body length 12
  add({0xB8, 0xC7, 0xA0, 0x65, 0x01, 0x00, 0x00, 0x00});  // 1054: time 6000003000 ns
  text("georefd stop");                                   // 1062: text
  return b;
}

// The records of write_golden_recording(), as the reader must give them.
struct Expected {
  RecordKind kind;
  std::uint16_t channel;
  DurationNs t_mono_ns;
  Bytes bytes;
  EdgeRecord edge;
  std::string name, text;
  std::uint64_t chunk_sequence;
};

std::vector<Expected> golden_records() {
  return {
      {RecordKind::kBlob, 1, 5'000'000'100, {}, {}, "g.toml", "rate = 200\n", 0},
      {RecordKind::kNote, 1, 5'000'000'200, {}, {}, "", "georefd start", 0},
      {RecordKind::kBytes,
       3,
       5'000'001'000,
       Bytes(std::begin(kPortBytes), std::end(kPortBytes)),
       {},
       "",
       "",
       0},
      {RecordKind::kEdge, 1, 5'000'002'000, {}, kernel_pps_edge(), "", "", 0},
      {RecordKind::kBytes, 3, 5'000'003'000, {}, {}, "", "", 0},
      {RecordKind::kBytes, 4, 6'000'000'000, body300(), {}, "", "", 2},  // its last piece: 2
      {RecordKind::kEdge, 0, 6'000'001'000, {}, gpio_falling_edge(), "", "", 2},
      {RecordKind::kBytes, 5, 6'000'002'000, body150(), {}, "", "", 3},
      {RecordKind::kNote, 2, 6'000'003'000, {}, {}, "", "georefd stop", 3},
  };
}

void expect_records(const std::vector<Record>& got, const std::vector<Expected>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE("record " + std::to_string(i));
    EXPECT_EQ(got[i].kind, want[i].kind);
    EXPECT_EQ(got[i].channel, want[i].channel);
    EXPECT_EQ(got[i].t_mono_ns, want[i].t_mono_ns);
    EXPECT_EQ(got[i].bytes, want[i].bytes);
    if (want[i].kind == RecordKind::kEdge) {
      EXPECT_EQ(got[i].edge, want[i].edge);
    }
    EXPECT_EQ(got[i].name, want[i].name);
    EXPECT_EQ(got[i].text, want[i].text);
    EXPECT_EQ(got[i].chunk_sequence, want[i].chunk_sequence);
  }
}

std::vector<Record> read_bytes(const Bytes& file, ReadReport& report, FileHeader& header) {
  RecordingReader reader;
  std::string error;
  EXPECT_TRUE(reader.open_bytes(file.data(), file.size(), &error)) << error;
  std::vector<Record> out;
  Record r;
  while (reader.next(r)) out.push_back(r);
  report = reader.report();
  header = reader.header();
  return out;
}

struct TempFile {
  TempFile() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "georef-golden-XXXXXX").string();
    dir = mkdtemp(pattern.data());
    path = dir + "/golden.grec";
  }
  ~TempFile() { std::filesystem::remove_all(dir); }
  std::string dir, path;
};

Bytes file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

TEST(RecordingGolden, TheTestCrcIsTheDocumentedCrc32c) {
  const auto* check = reinterpret_cast<const std::uint8_t*>("123456789");
  EXPECT_EQ(crc32c_bitwise(check, 9), 0xE3069283u);  // the check value docs/recording.md gives
  const std::uint8_t zeros[32] = {};
  EXPECT_EQ(crc32c_bitwise(zeros, 32), 0x8A9136AAu);  // RFC 3720 B.4
}

TEST(RecordingGolden, GoldenCrcFieldsAreTheDocumentedCrc32c) {
  const Bytes g = golden_recording();
  ASSERT_EQ(g.size(), kGoldenBytes);
  EXPECT_EQ(le32_at(g, 124), crc32c_bitwise(g.data(), 124)) << "file header CRC";
  for (const std::size_t at : kChunkAt) {
    SCOPED_TRACE("chunk at " + std::to_string(at));
    const std::size_t payload = le32_at(g, at + 24);
    EXPECT_EQ(le32_at(g, at + 48), crc32c_bitwise(g.data() + at, 48)) << "header CRC";
    EXPECT_EQ(le32_at(g, at + 52),
              crc32c_bitwise(g.data() + at + 56, payload, crc32c_bitwise(g.data() + at, 52)))
        << "chunk CRC";
  }
  // The chunks tile the file: each starts where the previous one's payload ends.
  for (std::size_t k = 0; k + 1 < std::size(kChunkAt); ++k) {
    EXPECT_EQ(kChunkAt[k] + 56 + le32_at(g, kChunkAt[k] + 24), kChunkAt[k + 1]);
  }
  EXPECT_EQ(kChunkAt[3] + 56 + le32_at(g, kChunkAt[3] + 24), g.size());
}

TEST(RecordingGolden, TheWriterWritesExactlyTheDocumentedBytes) {
  TempFile f;
  ASSERT_NO_FATAL_FAILURE(write_golden_recording(f.path));
  const Bytes written = file_bytes(f.path);
  const Bytes golden = golden_recording();
  // The differing offsets (the comments of golden_recording() say which field each is).
  std::string differing;
  std::size_t count = 0;
  for (std::size_t i = 0; i < std::min(written.size(), golden.size()); ++i) {
    if (written[i] == golden[i]) continue;
    if (++count <= 16) {
      differing += " " + std::to_string(i) + " (written " + std::to_string(written[i]) +
                   ", documented " + std::to_string(golden[i]) + ")";
    }
  }
  EXPECT_EQ(written.size(), golden.size());
  EXPECT_EQ(count, 0u) << "bytes differ at offsets" << differing;
}

TEST(RecordingGolden, TheReaderReadsTheDocumentedBytes) {
  ReadReport report;
  FileHeader header;
  const std::vector<Record> records = read_bytes(golden_recording(), report, header);
  expect_records(records, golden_records());
  EXPECT_TRUE(report.clean());
  EXPECT_TRUE(report.header_valid);
  EXPECT_EQ(report.chunks, 4u);
  EXPECT_EQ(report.records, 9u);
  EXPECT_EQ(report.sequence_gaps + report.incomplete_records + report.unknown_records +
                report.malformed_chunks + report.malformed_records,
            0u);
  EXPECT_EQ(header.version_major, 1u);
  EXPECT_EQ(header.version_minor, 0u);
  EXPECT_EQ(header.header_bytes, 128u);
  EXPECT_EQ(header.recording_id, kRecordingId);
  EXPECT_EQ(header.created_realtime_ns, kCreatedRealtimeNs);
  EXPECT_EQ(header.created_mono_ns, kCreatedMonoNs);
  EXPECT_EQ(header.chunk_payload_bytes, 256u);
  EXPECT_EQ(header.flush_interval_ns, 500'000'000);
  EXPECT_EQ(header.creator, "golden-test 1.0");
}

// --- What a newer minor version may write (docs/recording.md: "a newer minor only adds: new
// record kinds, longer bodies, a longer header"), built by hand --------------------------------

// Little-endian field writer for files built by hand.
struct Builder {
  Bytes b;
  Builder& u8(std::uint8_t v) {
    b.push_back(v);
    return *this;
  }
  Builder& u16(std::uint16_t v) {
    return u8(static_cast<std::uint8_t>(v)).u8(static_cast<std::uint8_t>(v >> 8));
  }
  Builder& u32(std::uint32_t v) {
    return u16(static_cast<std::uint16_t>(v)).u16(static_cast<std::uint16_t>(v >> 16));
  }
  Builder& u64(std::uint64_t v) {
    return u32(static_cast<std::uint32_t>(v)).u32(static_cast<std::uint32_t>(v >> 32));
  }
  Builder& i64(std::int64_t v) { return u64(static_cast<std::uint64_t>(v)); }
  Builder& text(std::string_view s) {
    b.insert(b.end(), s.begin(), s.end());
    return *this;
  }
  Builder& fill(std::size_t n, std::uint8_t v) {
    b.insert(b.end(), n, v);
    return *this;
  }
  // A record header (16 bytes) and its body.
  Builder& record(std::uint8_t kind, std::uint16_t channel, DurationNs t, const Bytes& body) {
    u8(kind).u8(0).u16(channel).u32(static_cast<std::uint32_t>(body.size())).i64(t);
    b.insert(b.end(), body.begin(), body.end());
    return *this;
  }
};

// A chunk: 56-byte header with both CRCs, then `payload` (`count` records).
Bytes chunk(std::uint64_t id, std::uint64_t sequence, std::uint32_t count, DurationNs first_ns,
            DurationNs last_ns, const Bytes& payload) {
  Builder h;
  h.u8(0xA5).text("GRCHK").u8(0x0D).u8(0x5A);  // sync marker
  h.u64(id).u64(sequence).u32(static_cast<std::uint32_t>(payload.size())).u32(count);
  h.i64(first_ns).i64(last_ns);
  h.u32(crc32c_bitwise(h.b.data(), 48));  // header CRC: bytes 0..47
  const std::uint32_t over_header = crc32c_bitwise(h.b.data(), 52);
  h.u32(crc32c_bitwise(payload.data(), payload.size(), over_header));  // + the payload
  h.b.insert(h.b.end(), payload.begin(), payload.end());
  return h.b;
}

TEST(RecordingGolden, TheReaderAcceptsWhatANewerMinorVersionMayAdd) {
  constexpr std::uint64_t kId = 0x5EED5EED5EED5EEDULL;
  constexpr std::uint32_t kHeaderBytes = 136;  // 8 bytes longer than version 1.0's
  Builder header;
  header.u8(0x89).text("GREC").u8('\r').u8('\n').u8(0x1A);        // 0: file magic
  header.u16(1).u16(1);                                           // 8: version 1.1
  header.u32(kHeaderBytes);                                       // 12: header length H
  header.u64(kId);                                                // 16: recording id
  header.i64(1'600'000'000'000'000'000);                          // 24: created, realtime
  header.i64(77);                                                 // 32: created, mono
  header.u32(4096).u32(0);                                        // 40: chunk capacity, reserved
  header.i64(250'000'000);                                        // 48: flush interval
  header.text("newer writer").fill(64 - 12, 0);                   // 56: creator, NUL-padded
  header.u32(0);                                                  // 120: reserved
  header.fill(8, 0xEE);                                           // 124: a field 1.0 does not know
  header.u32(crc32c_bitwise(header.b.data(), kHeaderBytes - 4));  // H-4: CRC of 0..H-5
  ASSERT_EQ(header.b.size(), kHeaderBytes);

  Bytes edge_body(40, 0xEE);  // 32 documented bytes, then 8 a newer writer added
  Builder edge;
  edge.i64(1'000).i64(2'000);  // +0 t_kernel, +8 t_source
  edge.u64(3).u32(4);          // +16 sequence, +24 uncertainty 4 ns
  edge.u8(1).u8(1);            // +28 falling, +29 PPS on a GPIO line
  edge.u8(0x02).u8(0);         // +30 flags, +31 reserved
  std::copy(edge.b.begin(), edge.b.end(), edge_body.begin());
  Builder blob;
  blob.u16(8).text("cal.json");  // a file with no content
  Builder payload0;
  payload0.record(9, 0, 100, {'n', 'e', 'w'});  // a kind this reader does not know
  payload0.record(2, 6, 200, edge_body);
  payload0.record(3, 2, 300, blob.b);
  Builder payload1;
  payload1.record(4, 7, 400, {'b', 'y', 'e'});

  Bytes file = header.b;
  for (const Bytes& c :
       {chunk(kId, 0, 3, 100, 300, payload0.b), chunk(kId, 1, 1, 400, 400, payload1.b)}) {
    file.insert(file.end(), c.begin(), c.end());
  }
  ReadReport report;
  FileHeader h;
  const std::vector<Record> records = read_bytes(file, report, h);
  EdgeRecord edge_record;
  edge_record.line = 6;
  edge_record.t_kernel_ns = 1'000;
  edge_record.t_source_ns = 2'000;
  edge_record.sequence = 3;
  edge_record.uncertainty_ns = 4;
  edge_record.edge = EdgeKind::kFalling;
  edge_record.source = EdgeSource::kPpsGpio;
  edge_record.flags = 0x02;
  edge_record.t_read_ns = 200;
  expect_records(records, {
                              {RecordKind::kEdge, 6, 200, {}, edge_record, "", "", 0},
                              {RecordKind::kBlob, 2, 300, {}, {}, "cal.json", "", 0},
                              {RecordKind::kNote, 7, 400, {}, {}, "", "bye", 1},
                          });
  EXPECT_TRUE(report.header_valid);
  EXPECT_TRUE(report.clean());
  EXPECT_EQ(report.unknown_records, 1u);
  EXPECT_EQ(report.malformed_chunks + report.malformed_records, 0u);
  EXPECT_EQ(h.version_minor, 1u);
  EXPECT_EQ(h.header_bytes, kHeaderBytes);
  EXPECT_EQ(h.recording_id, kId);
  EXPECT_EQ(h.creator, "newer writer");
}

}  // namespace
}  // namespace georef::firmware::rec
