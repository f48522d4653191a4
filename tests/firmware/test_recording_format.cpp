// The recording format: CRC-32C check values, exact round trip of every record kind, records
// larger than a chunk, file names, never overwriting, the flush interval on an injected clock.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "georef/firmware/recording_reader.hpp"
#include "georef/firmware/recording_writer.hpp"

namespace georef::firmware::rec {
namespace {

struct TempDir {
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "georef-rec-XXXXXX").string();
    path = mkdtemp(pattern.data());
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string file(const std::string& name) const { return path + "/" + name; }
  std::string path;
};

WriterOptions quick(std::size_t chunk = 64 * 1024) {
  WriterOptions o;
  o.chunk_payload_bytes = chunk;
  o.fsync = false;
  o.creator = "test_recording_format";
  return o;
}

std::vector<Record> read_all(const std::string& path, ReadReport* report = nullptr,
                             FileHeader* header = nullptr) {
  RecordingReader reader;
  std::string error;
  EXPECT_TRUE(reader.open(path, &error)) << error;
  std::vector<Record> out;
  Record r;
  while (reader.next(r)) out.push_back(r);
  if (report) *report = reader.report();
  if (header) *header = reader.header();
  return out;
}

std::uintmax_t file_size(const std::string& path) {
  return std::filesystem::file_size(path);
}

TEST(Crc32c, PublishedCheckValues) {
  const char* check = "123456789";
  EXPECT_EQ(crc32c(check, 9), 0xE3069283u);  // the CRC catalogue's check value
  // RFC 3720 (iSCSI) appendix B.4.
  std::uint8_t zeros[32] = {};
  std::uint8_t ones[32];
  std::uint8_t up[32];
  std::uint8_t down[32];
  for (int i = 0; i < 32; ++i) {
    ones[i] = 0xff;
    up[i] = static_cast<std::uint8_t>(i);
    down[i] = static_cast<std::uint8_t>(31 - i);
  }
  EXPECT_EQ(crc32c(zeros, 32), 0x8A9136AAu);
  EXPECT_EQ(crc32c(ones, 32), 0x62A8AB43u);
  EXPECT_EQ(crc32c(up, 32), 0x46DD794Eu);
  EXPECT_EQ(crc32c(down, 32), 0x113FDB5Cu);
  EXPECT_EQ(crc32c(nullptr, 0), 0u);
  // Continuing equals one pass.
  EXPECT_EQ(crc32c_update(crc32c(check, 4), check + 4, 5), 0xE3069283u);
}

// The CPU's instruction (where crc32c_update uses it) against the table, byte by byte: every
// length up to 300 at every alignment, continued at every split, on pseudo-random bytes.
TEST(Crc32c, InstructionMatchesTheTableAtEveryLengthAndAlignment) {
  std::printf("crc32c_update uses the CPU's instruction: %s\n",
              crc32c_uses_cpu_instruction() ? "yes" : "no");
  std::vector<std::uint8_t> bytes(320);
  std::uint32_t x = 12345;
  for (auto& b : bytes) {
    x = x * 1664525u + 1013904223u;
    b = static_cast<std::uint8_t>(x >> 24);
  }
  EXPECT_EQ(crc32c_update_bytewise(0, "123456789", 9), 0xE3069283u);
  for (std::size_t offset = 0; offset < 8; ++offset) {
    for (std::size_t length = 0; length <= 300; ++length) {
      const std::uint8_t* p = bytes.data() + offset;
      const std::uint32_t expected = crc32c_update_bytewise(0, p, length);
      ASSERT_EQ(crc32c(p, length), expected) << "offset " << offset << " length " << length;
      const std::size_t split = length / 3;
      ASSERT_EQ(crc32c_update(crc32c(p, split), p + split, length - split), expected);
    }
  }
}

TEST(RecordingFormat, DefaultsFlushWithinOneSecond) {
  const WriterOptions o;
  EXPECT_GT(o.flush_interval_ns, 0);
  EXPECT_LE(o.flush_interval_ns, 1'000'000'000);
  EXPECT_TRUE(o.fsync);
}

TEST(RecordingFormat, FileNameIsUtcWithCounter) {
  std::tm t{};
  t.tm_year = 2024 - 1900;
  t.tm_mon = 2;
  t.tm_mday = 5;
  t.tm_hour = 6;
  t.tm_min = 7;
  t.tm_sec = 8;
  const DurationNs ns = static_cast<DurationNs>(timegm(&t)) * 1'000'000'000 + 999'999'999;
  EXPECT_EQ(recording_file_name("flight", ns, 7), "flight-20240305-060708-007.grec");
  EXPECT_EQ(recording_file_name("x", 0, 999), "x-19700101-000000-999.grec");
}

// Every kind, with values at the edges of their ranges, comes back exactly.
TEST(RecordingFormat, RoundTripOfEveryKindIsExact) {
  TempDir dir;
  const std::string path = dir.file("a.grec");
  WriterOptions o = quick();
  o.recording_id = 0x0123456789abcdefULL;
  o.flush_interval_ns = 250'000'000;
  RecordingWriter w;
  ASSERT_EQ(w.open(path, o, 1'700'000'000'123'456'789, 42), Status::kOk);

  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  const std::string config = "[serial]\nport = \"/dev/ttyS0\"\n# \xc3\xa9t\xc3\xa9\n";
  const std::string calibration = std::string("{\"version\": 1}\n") + std::string(1, '\0') + "x";
  EdgeRecord e1;
  e1.line = 65535;
  e1.edge = EdgeKind::kFalling;
  e1.source = EdgeSource::kPpsKernel;
  e1.flags = 0xff;
  e1.sequence = std::numeric_limits<std::uint64_t>::max();
  e1.t_kernel_ns = std::numeric_limits<std::int64_t>::min();
  e1.t_source_ns = std::numeric_limits<std::int64_t>::max();
  e1.t_read_ns = -1;
  e1.uncertainty_ns = 0xffffffffu;
  EdgeRecord e2;
  e2.line = 3;
  e2.sequence = 17;
  e2.t_kernel_ns = 1'000'000'123;
  e2.t_source_ns = 1'000'000'123;
  e2.t_read_ns = 1'000'050'000;

  ASSERT_EQ(w.append_blob(100, BlobKind::kConfig, "/etc/georef/georefd.toml", config), Status::kOk);
  ASSERT_EQ(w.append_blob(101, BlobKind::kCalibration, "calibration.json", calibration),
            Status::kOk);
  ASSERT_EQ(w.append_bytes(7, 1'000, all.data(), all.size()), Status::kOk);
  ASSERT_EQ(w.append_bytes(0, 1'001, nullptr, 0), Status::kOk);
  ASSERT_EQ(w.append_edge(e1), Status::kOk);
  ASSERT_EQ(w.append_edge(e2), Status::kOk);
  ASSERT_EQ(w.append_note(std::numeric_limits<std::int64_t>::max(), 9, "takeoff"), Status::kOk);
  ASSERT_EQ(w.append_note(5, 0, ""), Status::kOk);
  ASSERT_EQ(w.append_blob(6, BlobKind::kOther, "", ""), Status::kOk);
  EXPECT_EQ(w.counters().records, 9u);
  ASSERT_EQ(w.close(10), Status::kOk);
  EXPECT_EQ(w.counters().records_dropped, 0u);
  EXPECT_EQ(w.counters().file_bytes, file_size(path));

  ReadReport report;
  FileHeader header;
  const auto r = read_all(path, &report, &header);
  EXPECT_TRUE(report.clean());
  EXPECT_EQ(report.records, 9u);
  EXPECT_EQ(report.chunks, 1u);
  EXPECT_EQ(header.version_major, kVersionMajor);
  EXPECT_EQ(header.version_minor, kVersionMinor);
  EXPECT_EQ(header.recording_id, 0x0123456789abcdefULL);
  EXPECT_EQ(header.created_realtime_ns, 1'700'000'000'123'456'789);
  EXPECT_EQ(header.created_mono_ns, 42);
  EXPECT_EQ(header.chunk_payload_bytes, 64u * 1024u);
  EXPECT_EQ(header.flush_interval_ns, 250'000'000);
  EXPECT_EQ(header.creator, "test_recording_format");

  ASSERT_EQ(r.size(), 9u);
  EXPECT_EQ(r[0].kind, RecordKind::kBlob);
  EXPECT_EQ(r[0].channel, static_cast<std::uint16_t>(BlobKind::kConfig));
  EXPECT_EQ(r[0].t_mono_ns, 100);
  EXPECT_EQ(r[0].name, "/etc/georef/georefd.toml");
  EXPECT_EQ(r[0].text, config);
  EXPECT_EQ(r[1].channel, static_cast<std::uint16_t>(BlobKind::kCalibration));
  EXPECT_EQ(r[1].text, calibration);
  EXPECT_EQ(r[2].kind, RecordKind::kBytes);
  EXPECT_EQ(r[2].channel, 7);
  EXPECT_EQ(r[2].t_mono_ns, 1'000);
  EXPECT_EQ(r[2].bytes, all);
  EXPECT_EQ(r[3].kind, RecordKind::kBytes);
  EXPECT_TRUE(r[3].bytes.empty());
  EXPECT_EQ(r[4].kind, RecordKind::kEdge);
  EXPECT_EQ(r[4].edge, e1);
  EXPECT_EQ(r[4].t_mono_ns, -1);
  EXPECT_EQ(r[4].channel, 65535);
  EXPECT_EQ(r[5].edge, e2);
  EXPECT_EQ(r[6].kind, RecordKind::kNote);
  EXPECT_EQ(r[6].channel, 9);
  EXPECT_EQ(r[6].t_mono_ns, std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(r[6].text, "takeoff");
  EXPECT_EQ(r[7].text, "");
  EXPECT_EQ(r[8].kind, RecordKind::kBlob);
  EXPECT_EQ(r[8].name, "");
  EXPECT_EQ(r[8].text, "");
}

// Records larger than a chunk are split into pieces that fill chunks; a record that fits an
// empty chunk is never split. Every chunk stays within its capacity.
TEST(RecordingFormat, RecordsLargerThanAChunkAreSplitAndReassembled) {
  TempDir dir;
  const std::string path = dir.file("split.grec");
  RecordingWriter w;
  ASSERT_EQ(w.open(path, quick(256), 0, 0), Status::kOk);
  std::mt19937 rng(7);
  std::vector<std::vector<std::uint8_t>> sent;
  for (std::size_t size : {0, 1, 100, 239, 240, 241, 255, 256, 257, 500, 1000, 5000, 3, 240}) {
    std::vector<std::uint8_t> b(size);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(w.append_bytes(static_cast<std::uint16_t>(sent.size()),
                             static_cast<DurationNs>(sent.size()), b.data(), b.size()),
              Status::kOk);
    sent.push_back(b);
  }
  const std::string big(100'000, 'c');
  ASSERT_EQ(w.append_blob(99, BlobKind::kCalibration, "calibration.json", big), Status::kOk);
  EXPECT_GT(w.counters().fragments, 0u);
  ASSERT_EQ(w.close(1), Status::kOk);

  // Walk the chunks: each within 256 bytes of payload.
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)),
                                       std::istreambuf_iterator<char>());
  std::size_t at = kFileHeaderBytes;
  std::size_t chunks = 0;
  while (at < file.size()) {
    ASSERT_LE(at + kChunkHeaderBytes, file.size());
    const std::uint32_t length = get_u32(file.data() + at + 24);
    EXPECT_LE(length, 256u);
    EXPECT_EQ(get_u64(file.data() + at + 16), chunks);
    at += kChunkHeaderBytes + length;
    ++chunks;
  }
  EXPECT_EQ(at, file.size());
  EXPECT_EQ(chunks, w.counters().chunks_written);

  ReadReport report;
  const auto r = read_all(path, &report);
  EXPECT_TRUE(report.clean());
  ASSERT_EQ(r.size(), sent.size() + 1);
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(r[i].kind, RecordKind::kBytes);
    EXPECT_EQ(r[i].channel, i);
    EXPECT_EQ(r[i].t_mono_ns, static_cast<DurationNs>(i));
    EXPECT_EQ(r[i].bytes, sent[i]) << i;
  }
  EXPECT_EQ(r.back().name, "calibration.json");
  EXPECT_EQ(r.back().text, big);
}

TEST(RecordingFormat, SmallRecordsAreNeverSplit) {
  TempDir dir;
  const std::string path = dir.file("small.grec");
  RecordingWriter w;
  ASSERT_EQ(w.open(path, quick(256), 0, 0), Status::kOk);
  std::vector<std::uint8_t> b(240, 0x11);  // 240 + 16 fills a chunk exactly
  for (int i = 0; i < 50; ++i) {
    ASSERT_EQ(w.append_bytes(1, i, b.data(), i == 49 ? 240 : static_cast<std::size_t>(i % 7) * 34),
              Status::kOk);
  }
  EXPECT_EQ(w.counters().fragments, 0u);
  ASSERT_EQ(w.close(1), Status::kOk);
  ReadReport report;
  EXPECT_EQ(read_all(path, &report).size(), 50u);
  EXPECT_TRUE(report.clean());
}

TEST(RecordingFormat, NeverOverwritesAnExistingFile) {
  TempDir dir;
  const std::string path = dir.file("flight.grec");
  { std::ofstream(path) << "precious"; }
  RecordingWriter w;
  EXPECT_EQ(w.open(path, quick(), 0, 0), Status::kExists);
  EXPECT_FALSE(w.is_open());
  std::ifstream in(path);
  std::string content;
  in >> content;
  EXPECT_EQ(content, "precious");

  // A closed recording is not reopened either.
  const std::string rec = dir.file("r.grec");
  ASSERT_EQ(w.open(rec, quick(), 0, 0), Status::kOk);
  ASSERT_EQ(w.append_note(1, 1, "one"), Status::kOk);
  ASSERT_EQ(w.close(2), Status::kOk);
  const auto size = file_size(rec);
  RecordingWriter w2;
  EXPECT_EQ(w2.open(rec, quick(), 0, 0), Status::kExists);
  EXPECT_EQ(file_size(rec), size);
  EXPECT_EQ(read_all(rec).size(), 1u);
}

TEST(RecordingFormat, OpenNewPicksTheNextFreeName) {
  TempDir dir;
  const DurationNs now = 1'700'000'000LL * 1'000'000'000;
  const std::string first = dir.file(recording_file_name("flight", now, 0));
  { std::ofstream(first) << "older"; }
  RecordingWriter a;
  ASSERT_EQ(a.open_new(dir.path, "flight", quick(), now, 0), Status::kOk);
  EXPECT_EQ(a.path(), dir.file(recording_file_name("flight", now, 1)));
  RecordingWriter b;
  ASSERT_EQ(b.open_new(dir.path, "flight", quick(), now, 0), Status::kOk);
  EXPECT_EQ(b.path(), dir.file(recording_file_name("flight", now, 2)));
  EXPECT_EQ(a.close(1), Status::kOk);
  EXPECT_EQ(b.close(1), Status::kOk);
  RecordingWriter c;
  EXPECT_EQ(c.open_new(dir.path + "/missing", "flight", quick(), now, 0), Status::kOpenFailed);
  EXPECT_EQ(c.counters().last_errno, ENOENT);
}

TEST(RecordingFormat, NotARecordingIsRefused) {
  TempDir dir;
  const std::string path = dir.file("x.grec");
  { std::ofstream(path) << "this is not a recording at all, no, not at all"; }
  RecordingReader reader;
  std::string error;
  EXPECT_FALSE(reader.open(path, &error));
  EXPECT_NE(error.find("not a recording"), std::string::npos) << error;
  EXPECT_FALSE(reader.open(dir.file("absent.grec"), &error));
}

TEST(RecordingFormat, AnotherMajorVersionIsRefused) {
  TempDir dir;
  const std::string path = dir.file("v.grec");
  RecordingWriter w;
  ASSERT_EQ(w.open(path, quick(), 0, 0), Status::kOk);
  ASSERT_EQ(w.close(0), Status::kOk);
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
  put_u16(file.data() + 8, 2);
  put_u32(file.data() + 124, crc32c(file.data(), 124));
  RecordingReader reader;
  std::string error;
  EXPECT_FALSE(reader.open_bytes(file.data(), file.size(), &error));
  EXPECT_NE(error.find("version 2.0"), std::string::npos) << error;
}

// Partial chunks reach the file (and fsync) only when the interval has passed on the caller's
// clock; full chunks are written at once without waiting for it.
TEST(RecordingFormat, FlushIntervalFollowsTheInjectedClock) {
  TempDir dir;
  const std::string path = dir.file("clock.grec");
  WriterOptions o;
  o.chunk_payload_bytes = 1024;
  o.flush_interval_ns = 100'000'000;
  o.fsync = true;
  RecordingWriter w;
  const DurationNs t0 = 5'000'000'000;
  ASSERT_EQ(w.open(path, o, 0, t0), Status::kOk);
  const auto fsyncs_at_open = w.counters().fsyncs;
  EXPECT_EQ(fsyncs_at_open, 1u);  // the header is on disk before any record
  EXPECT_EQ(file_size(path), kFileHeaderBytes);

  const std::uint8_t b[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  for (DurationNs t = t0 + 1'000'000; t < t0 + 100'000'000; t += 1'000'000) {
    ASSERT_EQ(w.append_bytes(1, t, b, 8), Status::kOk);  // 24 bytes each: 42 fit a chunk
    ASSERT_EQ(w.maybe_flush(t), Status::kOk);
  }
  // 99 records: two full chunks written on the way, no fsync yet.
  EXPECT_EQ(w.counters().chunks_written, 2u);
  EXPECT_EQ(w.counters().fsyncs, fsyncs_at_open);
  EXPECT_EQ(w.buffered_records(), 99u - 2u * 42u);
  ASSERT_EQ(w.maybe_flush(t0 + 99'999'999), Status::kOk);
  EXPECT_EQ(w.counters().fsyncs, fsyncs_at_open);
  ASSERT_EQ(w.maybe_flush(t0 + 100'000'000), Status::kOk);  // the interval is up
  EXPECT_EQ(w.counters().fsyncs, fsyncs_at_open + 1);
  EXPECT_EQ(w.counters().chunks_written, 3u);
  EXPECT_EQ(w.buffered_records(), 0u);
  EXPECT_EQ(file_size(path), w.counters().file_bytes);

  // Nothing new: the next interval writes nothing and needs no fsync.
  ASSERT_EQ(w.maybe_flush(t0 + 200'000'000), Status::kOk);
  EXPECT_EQ(w.counters().fsyncs, fsyncs_at_open + 1);
  // One record; the interval runs from the last flush (t0 + 200 ms).
  ASSERT_EQ(w.append_bytes(1, t0 + 250'000'000, b, 8), Status::kOk);
  ASSERT_EQ(w.maybe_flush(t0 + 299'999'999), Status::kOk);
  EXPECT_EQ(w.buffered_records(), 1u);
  ASSERT_EQ(w.maybe_flush(t0 + 300'000'000), Status::kOk);
  EXPECT_EQ(w.buffered_records(), 0u);
  EXPECT_EQ(w.counters().fsyncs, fsyncs_at_open + 2);
  ASSERT_EQ(w.append_note(t0 + 301'000'000, 1, "landed"), Status::kOk);
  ASSERT_EQ(w.close(t0 + 302'000'000), Status::kOk);  // close flushes and fsyncs
  EXPECT_EQ(w.counters().fsyncs, fsyncs_at_open + 3);

  ReadReport report;
  const auto r = read_all(path, &report);
  EXPECT_TRUE(report.clean());
  EXPECT_EQ(r.size(), 101u);
  EXPECT_EQ(r.back().text, "landed");
}

TEST(RecordingFormat, NotOpenAndInvalidOptions) {
  RecordingWriter w;
  const std::uint8_t b = 0;
  EXPECT_EQ(w.append_bytes(0, 0, &b, 1), Status::kNotOpen);
  EXPECT_EQ(w.maybe_flush(0), Status::kNotOpen);
  EXPECT_EQ(w.close(0), Status::kNotOpen);
  TempDir dir;
  WriterOptions o = quick(10);
  EXPECT_EQ(w.open(dir.file("a.grec"), o, 0, 0), Status::kInvalid);
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.grec")));
  EXPECT_STREQ(status_name(Status::kDropped), "dropped");
}

}  // namespace
}  // namespace georef::firmware::rec
