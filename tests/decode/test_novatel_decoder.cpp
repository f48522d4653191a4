// NovAtel OEM6/OEM7 decoders (binary and ASCII): every frame of the real captures in
// ../shared/fixtures/novatel, values against what the sources state (the OEM7 docs examples, the
// oem7 driver's TIMEB capture, the SwRI capture's week and leap seconds) and against each other
// (INSPVAX MSL + undulation vs INSPVAS ellipsoidal height at the same epoch), hand-built frames
// for the logs no capture has (marks, INSPVA, INSSTDEVS), resynchronisation and the corruption
// suite. The CRC, the frame writers and the pcapng reader here are written independently of the
// decoder.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include "georef/core/decode/novatel_crc.hpp"
#include "georef/core/decode/novatel_decoder.hpp"

#include "georef/core/gps_week.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/core/utc.hpp"
#include "support/decoder_harness.hpp"
#include "support/fixtures.hpp"

namespace georef::core::decode {
namespace {

using test::CapturingSink;
using Bytes = std::vector<std::uint8_t>;

// ---- independent test machinery --------------------------------------------------------------

// NovAtel CRC-32 bit by bit (reflected 0xEDB88320, init 0, no final XOR), per APN-030.
std::uint32_t crc_bitwise(const std::uint8_t* p, std::size_t n) {
  std::uint32_t crc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) != 0 ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
  }
  return crc;
}

// Little-endian writer for binary bodies.
struct Writer {
  Bytes b;
  Writer& u8(std::uint8_t v) {
    b.push_back(v);
    return *this;
  }
  Writer& u16(std::uint16_t v) {
    return u8(static_cast<std::uint8_t>(v)).u8(static_cast<std::uint8_t>(v >> 8));
  }
  Writer& u32(std::uint32_t v) {
    return u16(static_cast<std::uint16_t>(v)).u16(static_cast<std::uint16_t>(v >> 16));
  }
  Writer& f32(float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    return u32(u);
  }
  Writer& f64(double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, 8);
    return u32(static_cast<std::uint32_t>(u)).u32(static_cast<std::uint32_t>(u >> 32));
  }
  Writer& zeros(std::size_t n) {
    b.insert(b.end(), n, 0);
    return *this;
  }
};

void append_crc(Bytes& frame) {
  const std::uint32_t crc = crc_bitwise(frame.data(), frame.size());
  for (int k = 0; k < 4; ++k) frame.push_back(static_cast<std::uint8_t>(crc >> (8 * k)));
}

constexpr std::uint8_t kFineSteering = 180, kUnknownTime = 20;

// A long-header binary log: 28-byte header as in the OEM7 "Binary" table.
Bytes long_frame(std::uint16_t id, std::uint16_t week, std::uint32_t ms, const Bytes& body,
                 std::uint8_t time_status = kFineSteering, std::uint8_t message_type = 0) {
  Writer w;
  w.u8(0xAA).u8(0x44).u8(0x12).u8(28).u16(id).u8(message_type).u8(0x20);
  w.u16(static_cast<std::uint16_t>(body.size())).u16(0).u8(100).u8(time_status).u16(week).u32(ms);
  w.u32(0x02000020).u16(0).u16(16809);
  w.b.insert(w.b.end(), body.begin(), body.end());
  append_crc(w.b);
  return w.b;
}

// A short-header binary log (12-byte header).
Bytes short_frame(std::uint16_t id, std::uint16_t week, std::uint32_t ms, const Bytes& body) {
  Writer w;
  w.u8(0xAA).u8(0x44).u8(0x13).u8(static_cast<std::uint8_t>(body.size())).u16(id).u16(week).u32(ms);
  w.b.insert(w.b.end(), body.begin(), body.end());
  append_crc(w.b);
  return w.b;
}

// "#"/"%" + content + "*" + CRC of content, CR LF.
std::string ascii_log(char sync, const std::string& content) {
  char crc[9];
  std::snprintf(crc, sizeof crc, "%08x",
                static_cast<unsigned>(crc_bitwise(
                    reinterpret_cast<const std::uint8_t*>(content.data()), content.size())));
  return std::string(1, sync) + content + "*" + crc + "\r\n";
}

Bytes bytes_of(const std::string& s) {
  return Bytes(s.begin(), s.end());
}

Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// TCP payload, in sequence order, of the packets from `src_port` in a pcapng (or classic pcap)
// capture of Ethernet/IPv4 frames. Retransmitted bytes are taken once; a gap ends the stream.
Bytes tcp_stream(const Bytes& file, std::uint16_t src_port) {
  auto le32 = [&](std::size_t at) {
    return static_cast<std::uint32_t>(file[at] | (file[at + 1] << 8) | (file[at + 2] << 16) |
                                      (static_cast<std::uint32_t>(file[at + 3]) << 24));
  };
  std::vector<std::pair<std::size_t, std::size_t>> packets;  // (offset, captured length)
  if (file.size() >= 24 && le32(0) == 0x0A0D0D0Au) {         // pcapng: blocks
    for (std::size_t at = 0; at + 12 <= file.size();) {
      const std::uint32_t type = le32(at), length = le32(at + 4);
      if (length < 12 || at + length > file.size()) break;
      if (type == 6) packets.emplace_back(at + 28, le32(at + 20));  // Enhanced Packet Block
      at += length;
    }
  } else if (file.size() >= 24 && le32(0) == 0xA1B2C3D4u) {  // classic pcap, little-endian
    for (std::size_t at = 24; at + 16 <= file.size();) {
      const std::uint32_t caplen = le32(at + 8);
      packets.emplace_back(at + 16, caplen);
      at += 16 + caplen;
    }
  }
  Bytes out;
  bool started = false;
  std::uint32_t next_seq = 0;
  for (const auto& [at, len] : packets) {
    const std::uint8_t* p = file.data() + at;
    if (len < 14 + 20 || p[12] != 0x08 || p[13] != 0x00) continue;  // IPv4 only
    const std::uint8_t* ip = p + 14;
    const std::size_t ihl = (ip[0] & 0x0Fu) * 4u;
    const std::size_t ip_len = static_cast<std::size_t>(ip[2] << 8 | ip[3]);
    if (ip[9] != 6 || 14 + ip_len > len) continue;  // TCP only
    const std::uint8_t* tcp = ip + ihl;
    const auto sport = static_cast<std::uint16_t>(tcp[0] << 8 | tcp[1]);
    const std::uint32_t seq = static_cast<std::uint32_t>(tcp[4]) << 24 |
                              static_cast<std::uint32_t>(tcp[5]) << 16 |
                              static_cast<std::uint32_t>(tcp[6]) << 8 | tcp[7];
    const std::size_t data_off = (tcp[12] >> 4) * 4u;
    if (sport != src_port || ihl + data_off > ip_len) continue;
    const std::uint8_t* payload = tcp + data_off;
    const std::size_t n = ip_len - ihl - data_off;
    if (n == 0) continue;
    if (!started) {
      started = true;
      next_seq = seq;
    }
    const std::uint32_t ahead = seq - next_seq;  // mod 2^32: > 0 and < 2^31 is a gap
    if (ahead != 0 && ahead < 0x80000000u) break;
    const std::uint32_t old = next_seq - seq;  // bytes of this segment already taken
    if (old >= n) continue;                    // a complete retransmission
    out.insert(out.end(), payload + old, payload + n);
    next_seq = seq + static_cast<std::uint32_t>(n);
  }
  return out;
}

// ---- decoding helpers --------------------------------------------------------------------------

struct Decoded {
  CapturingSink sink;
  DecoderCounters counters;
  std::size_t buffered = 0;
};

template <class D>
Decoded decode(const Bytes& bytes, std::size_t chunk = 0) {
  D d;
  Decoded run;
  if (chunk == 0) {
    d.feed(bytes.data(), bytes.size(), run.sink);
  } else {
    for (std::size_t at = 0; at < bytes.size(); at += chunk) {
      d.feed(bytes.data() + at, std::min(chunk, bytes.size() - at), run.sink);
    }
  }
  test::expect_counters_add_up(d, run.sink.all.size());
  run.counters = d.counters();
  run.buffered = d.buffered();
  return run;
}

std::map<std::uint32_t, std::size_t> nav_counts(const CapturingSink& s) {
  std::map<std::uint32_t, std::size_t> m;
  for (const NavRecord& r : s.navs) ++m[r.message_id];
  return m;
}

GpsTime week_ms(std::int32_t week, std::int64_t ms) {
  return gps_time_from_week(week, ms * kNsPerMillisecond);
}

GpsTime week_ns(std::int32_t week, std::int64_t ns) {
  return gps_time_from_week(week, ns);
}

constexpr double kDeg = kPi / 180.0;

// Half a unit of the last printed digit of an angle printed with `decimals` decimals, in rad
// (plus double rounding of the conversion).
double deg_tol(int decimals) {
  return 0.5 * std::pow(10.0, -decimals) * kDeg * 1.0001;
}

// ---- CRC ---------------------------------------------------------------------------------------

TEST(NovatelCrc, MatchesTheBitwiseReferenceAndTheCheckValue) {
  const std::string check = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(check.data());
  // The check value of "123456789" for NovAtel's CRC-32 (reflected polynomial 0xEDB88320, initial
  // value 0, no final XOR; APN-030).
  EXPECT_EQ(crc_bitwise(p, check.size()), 0x2DFD2D88u);
  EXPECT_EQ(novatel_crc32(p, check.size()), 0x2DFD2D88u);
  Bytes data(1000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i * 37 + 11);
  EXPECT_EQ(novatel_crc32(data.data(), data.size()), crc_bitwise(data.data(), data.size()));
  // Incremental use continues the same CRC.
  EXPECT_EQ(novatel_crc32(data.data() + 400, 600, novatel_crc32(data.data(), 400)),
            crc_bitwise(data.data(), data.size()));
}

// ---- real binary captures ----------------------------------------------------------------------

struct FixtureExpectation {
  const char* file;
  std::uint64_t frames;
  std::uint64_t unknown;
  std::map<std::uint32_t, std::size_t> navs;  // per message id
  std::size_t times;
  std::uint64_t skipped;  // bytes before the first frame: the receiver's "<OK" / "[COM1]" replies
};

// Frame counts as fixtures/README.md lists them.
const FixtureExpectation kBinaryFixtures[] = {
    // INSCONFIGB x2, INSSTDEVB x29, INSPVASB x243, CORRIMUSB x10
    {"novatel/oem7_ins1.gps", 284, 12, {{2051, 29}, {508, 243}}, 0, 0},
    // INSPVAXB x6, INSCONFIGB x1, IMURATECORRIMUSB x766, INSPVASB x62
    {"novatel/oem7_ins2.gps", 835, 767, {{1465, 6}, {508, 62}}, 0, 0},
    // BESTPOSB x5, BESTVELB x5, PSRDOP2B x2, INSPVAXB x2, BESTUTMB x2, INSPVASB x10
    {"novatel/oem7_bestpos.gps", 26, 14, {{1465, 2}, {508, 10}}, 0, 104},
    // TIMEB x6
    {"novatel/oem7_time.gps", 6, 0, {}, 6, 0},
};

TEST(NovatelBinaryFixtures, EveryFrameOfEveryCaptureDecodesWithoutAChecksumFailure) {
  for (const FixtureExpectation& e : kBinaryFixtures) {
    SCOPED_TRACE(e.file);
    REQUIRE_FIXTURE(bytes, e.file);
    const Decoded run = decode<NovatelBinaryDecoder>(bytes);
    const DecoderCounters& c = run.counters;
    EXPECT_EQ(c.checksum_failures, 0u);
    EXPECT_EQ(c.malformed, 0u);
    EXPECT_EQ(c.oversize, 0u);
    EXPECT_EQ(c.frames_accepted, e.frames);
    EXPECT_EQ(c.unknown_messages, e.unknown);
    EXPECT_EQ(c.bytes_skipped, e.skipped);
    EXPECT_EQ(c.bytes_in_frames, bytes.size() - e.skipped);
    EXPECT_EQ(c.out_of_order_times, 0u);
    EXPECT_EQ(nav_counts(run.sink), e.navs);
    EXPECT_EQ(run.sink.times.size(), e.times);
    EXPECT_TRUE(run.sink.events.empty());
    EXPECT_TRUE(run.sink.notes.empty());
    // Every byte fed alone gives the same records.
    const Decoded bytewise = decode<NovatelBinaryDecoder>(bytes, 1);
    EXPECT_EQ(bytewise.sink.all, run.sink.all);
    EXPECT_EQ(decode<NovatelBinaryDecoder>(bytes, 7).sink.all, run.sink.all);
  }
}

TEST(NovatelBinaryFixtures, TimeLogGivesEighteenLeapSecondsOnTheTenthOfSeptember2019) {
  REQUIRE_FIXTURE(bytes, "novatel/oem7_time.gps");
  const Decoded run = decode<NovatelBinaryDecoder>(bytes);
  ASSERT_EQ(run.sink.times.size(), 6u);
  for (std::size_t i = 0; i < run.sink.times.size(); ++i) {
    const TimeFix& t = run.sink.times[i];
    EXPECT_EQ(t.message_id, 101u);
    EXPECT_EQ(t.protocol, Protocol::kNovatelBinary);
    EXPECT_TRUE(t.time_valid);         // FINESTEERING
    EXPECT_TRUE(t.utc_offset_valid);   // utc_status 1 = VALID
    EXPECT_EQ(t.gps_minus_utc_s, 18);  // utc_offset -18.000000002
    // 1 Hz (LOG TIMEB ONTIME 1), header week 2070.
    EXPECT_EQ(to_week_time(t.t_gps).week, 2070);
    if (i > 0) {
      EXPECT_EQ(t.t_gps - run.sink.times[i - 1].t_gps, kNsPerSecond);
    }
  }
  // The log's own UTC fields say 2019-09-10 18:57:46.000 for the first one: its header GPS time
  // minus the 18 s must be that instant.
  const std::int64_t utc_unix_s =
      days_from_civil(2019, 9, 10) * kSecondsPerDay + 18 * 3600 + 57 * 60 + 46;
  const GpsTime first = run.sink.times.front().t_gps;
  EXPECT_EQ(first.ns / kNsPerSecond - 18, utc_unix_s - kGpsEpochUnixSeconds);
  EXPECT_EQ(first, week_ms(2070, 241'084'000));
}

TEST(NovatelBinaryFixtures, InspvaxMslPlusUndulationEqualsTheEllipsoidalInspvasOfTheSameEpoch) {
  // bestpos.gps logs INSPVASB at 1 Hz and INSPVAXB at 0.25 Hz from the same filter: at a common
  // second both must give the same solution, INSPVAX's height being MSL (1094.19) + undulation
  // (-17.0) and INSPVAS's ellipsoidal (1077.19).
  REQUIRE_FIXTURE(bytes, "novatel/oem7_bestpos.gps");
  const Decoded run = decode<NovatelBinaryDecoder>(bytes);
  std::map<std::int64_t, NavRecord> inspvas;
  for (const NavRecord& r : run.sink.navs) {
    if (r.message_id == 508) inspvas[r.t_gps.ns] = r;
  }
  int compared = 0;
  for (const NavRecord& x : run.sink.navs) {
    if (x.message_id != 1465) continue;
    ASSERT_EQ(inspvas.count(x.t_gps.ns), 1u);
    const NavRecord& s = inspvas[x.t_gps.ns];
    EXPECT_NEAR(x.position.h_ell_m, s.position.h_ell_m, 1e-9);
    EXPECT_NEAR(x.position.lat_rad, s.position.lat_rad, 1e-15);
    EXPECT_NEAR(x.position.lon_rad, s.position.lon_rad, 1e-15);
    EXPECT_NEAR((x.v_n_mps - s.v_n_mps).norm(), 0.0, 1e-12);
    EXPECT_NEAR(x.attitude.heading_rad, s.attitude.heading_rad, 1e-15);
    EXPECT_EQ(x.receiver_status, s.receiver_status);
    if (compared == 0) {
      EXPECT_NEAR(x.position.h_ell_m, 1077.19, 0.01);
    }
    ++compared;
  }
  EXPECT_EQ(compared, 2);
  // Week 2134; the first INSPVAS (506710 s) is still aligning (INS status 1), later ones
  // INS_ALIGNMENT_COMPLETE (7) with azimuth 90 deg (SETINITAZIMUTH 90 5 in the README).
  const NavRecord& first = run.sink.navs.front();
  EXPECT_EQ(first.t_gps, week_ms(2134, 506'710'000));
  EXPECT_EQ(first.status, NavStatus::kAligning);
  EXPECT_EQ(first.receiver_status, 1u);
  const NavRecord& last = run.sink.navs.back();
  EXPECT_EQ(last.status, NavStatus::kDegraded);
  EXPECT_EQ(last.receiver_status, 7u);
  EXPECT_NEAR(last.attitude.heading_rad, 90.0 * kDeg, 0.01 * kDeg);
  EXPECT_TRUE(last.time_valid);
}

TEST(NovatelBinaryFixtures, InspvaxAndInsstdevCarryConvertedSigmas) {
  REQUIRE_FIXTURE(bytes, "novatel/oem7_ins2.gps");
  const Decoded run = decode<NovatelBinaryDecoder>(bytes);
  const NavRecord* x = nullptr;
  for (const NavRecord& r : run.sink.navs) {
    if (r.message_id == 1465 && x == nullptr) x = &r;
  }
  ASSERT_NE(x, nullptr);
  EXPECT_EQ(x->fields, nav_field::kPosition | nav_field::kVelocity | nav_field::kAttitude |
                           nav_field::kStatus | nav_field::kPositionSigma |
                           nav_field::kVelocitySigma | nav_field::kAttitudeSigma);
  EXPECT_EQ(x->t_gps, week_ms(2100, 600'119'000));
  // Calgary (NovAtel's desk, as the docs examples): 51.1504 N, 114.0307 W, ~1080.8 m ellipsoidal.
  EXPECT_NEAR(x->position.lat_rad, 51.1504 * kDeg, 1e-4 * kDeg);
  EXPECT_NEAR(x->position.lon_rad, -114.0307 * kDeg, 1e-4 * kDeg);
  EXPECT_NEAR(x->position.h_ell_m, 1080.77, 0.01);
  // Azimuth sigma ~15.7 deg while the desk unit has seen no dynamics.
  EXPECT_NEAR(x->sigmas.heading_rad, 15.74 * kDeg, 0.01 * kDeg);
  EXPECT_GT(x->sigmas.north_m, 2.0f);

  REQUIRE_FIXTURE(ins1, "novatel/oem7_ins1.gps");
  const Decoded run1 = decode<NovatelBinaryDecoder>(ins1);
  for (const NavRecord& r : run1.sink.navs) {
    if (r.message_id != 2051) continue;
    EXPECT_EQ(r.fields,
              nav_field::kPositionSigma | nav_field::kVelocitySigma | nav_field::kAttitudeSigma);
    EXPECT_TRUE(r.time_valid);
    EXPECT_EQ(to_week_time(r.t_gps).week, 2101);
    EXPECT_NEAR(r.sigmas.heading_rad, 14.44 * kDeg, 0.05 * kDeg);  // 14.41 .. 14.47 deg
  }
}

TEST(NovatelBinaryFixtures, SwriPropak6CaptureWeek1820AndSixteenLeapSecondsIn2014) {
  REQUIRE_FIXTURE(file, "novatel/swri_corrimudata.pcapng");
  const Bytes stream = tcp_stream(file, 3001);
  ASSERT_EQ(stream.size(), 10'872u);
  const Decoded run = decode<NovatelBinaryDecoder>(stream);
  const DecoderCounters& c = run.counters;
  // CORRIMUDATAB x29, INSPVAXB x28, BESTPOSB x28, INSCOVB x2, TIMEB x2; the rest are the
  // receiver's "<OK" replies and "[ICOM1]" prompts.
  EXPECT_EQ(c.checksum_failures, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.frames_accepted, 89u);
  EXPECT_EQ(c.unknown_messages, 59u);
  EXPECT_EQ(c.bytes_skipped, 196u);
  EXPECT_EQ(nav_counts(run.sink), (std::map<std::uint32_t, std::size_t>{{1465, 28}}));
  ASSERT_EQ(run.sink.times.size(), 2u);
  for (const TimeFix& t : run.sink.times) {
    EXPECT_EQ(t.gps_minus_utc_s, 16);  // utc_offset -16.0: correct for November 2014
    EXPECT_TRUE(t.utc_offset_valid);
    EXPECT_EQ(to_week_time(t.t_gps).week, 1820);
  }
  // novatel_gps_tests.cpp: first IMU message week 1820, 160205.9 s; the first INSPVAX has the
  // same header time.
  const NavRecord& first = run.sink.navs.front();
  EXPECT_EQ(first.t_gps, week_ms(1820, 160'205'900));
  EXPECT_EQ(first.status, NavStatus::kGood);  // INS_SOLUTION_GOOD
  EXPECT_EQ(decode<NovatelBinaryDecoder>(stream, 1).sink.all, run.sink.all);

  // The BESTPOS logs of the same stream (GNSS antenna, MSL + undulation), parsed here by hand,
  // agree with the INSPVAX ellipsoidal height within the antenna lever arm (< 1 m).
  std::vector<std::pair<std::int64_t, double>> bestpos_h;  // (header ms, MSL + undulation)
  for (std::size_t at = 0; at + 28 <= stream.size(); ++at) {
    if (stream[at] != 0xAA || stream[at + 1] != 0x44 || stream[at + 2] != 0x12) continue;
    const std::uint16_t id = static_cast<std::uint16_t>(stream[at + 4] | stream[at + 5] << 8);
    if (id != 42) continue;
    double hgt;
    float und;
    std::memcpy(&hgt, &stream[at + 28 + 24], 8);
    std::memcpy(&und, &stream[at + 28 + 32], 4);
    std::uint32_t ms;
    std::memcpy(&ms, &stream[at + 16], 4);
    bestpos_h.emplace_back(ms, hgt + und);
  }
  ASSERT_EQ(bestpos_h.size(), 28u);
  for (const NavRecord& r : run.sink.navs) {
    EXPECT_NEAR(r.position.h_ell_m, bestpos_h.front().second, 1.0);
    EXPECT_NEAR(r.position.lat_rad, 43.4041 * kDeg, 1e-4 * kDeg);
  }
}

// ---- ASCII: the docs examples and the real MARK1PVAA --------------------------------------------

// Data lines of ascii_crc_vectors.txt (comments: "# " or a bare "#").
std::vector<std::string> vector_lines(const Bytes& file) {
  std::vector<std::string> lines;
  std::string line;
  for (std::uint8_t ch : file) {
    if (ch == '\n') {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const bool comment = line == "#" || line.rfind("# ", 0) == 0;
      if (!line.empty() && !comment) lines.push_back(line);
      line.clear();
    } else {
      line.push_back(static_cast<char>(ch));
    }
  }
  return lines;
}

TEST(NovatelAsciiVectors, NineVerifiedLogsDecodeAndTheTwoBadDocExamplesAreRejected) {
  REQUIRE_FIXTURE(file, "novatel/ascii_crc_vectors.txt");
  const std::vector<std::string> lines = vector_lines(file);
  ASSERT_EQ(lines.size(), 11u);
  std::string joined;
  for (const std::string& l : lines) joined += l + "\r\n";
  const Decoded run = decode<NovatelAsciiDecoder>(bytes_of(joined));
  const DecoderCounters& c = run.counters;
  EXPECT_EQ(c.frames_accepted, 9u);
  EXPECT_EQ(c.checksum_failures, 2u);  // MARK1TIMEA *d8502226, INSPVAXA COM3 *ca760b9b
  EXPECT_EQ(c.unknown_messages, 1u);   // BESTPOSA
  EXPECT_EQ(c.malformed, 0u);
  // INSPVAXA x2, INSPVAA, INSPVASA -> nav; MARK1PVAA x2, MARK2PVAA -> events; TIMEA -> time.
  EXPECT_EQ(nav_counts(run.sink),
            (std::map<std::uint32_t, std::size_t>{{1465, 2}, {507, 1}, {508, 1}}));
  EXPECT_EQ(run.sink.events.size(), 3u);
  EXPECT_EQ(run.sink.times.size(), 1u);
  EXPECT_EQ(decode<NovatelAsciiDecoder>(bytes_of(joined), 1).sink.all, run.sink.all);
  // The whole file, comment lines included, gives the same records.
  EXPECT_EQ(decode<NovatelAsciiDecoder>(file).sink.all, run.sink.all);
}

const NavRecord* find_nav(const CapturingSink& s, std::uint32_t id, GpsTime t) {
  for (const NavRecord& r : s.navs) {
    if (r.message_id == id && r.t_gps == t) return &r;
  }
  return nullptr;
}

TEST(NovatelAsciiVectors, DocsInspvaxValuesConvertedToSiAndEllipsoidalHeight) {
  // docs.novatel.com SPAN_Logs/INSPVAX.htm: ...;INS_SOLUTION_GOOD,INS_PPP,51.15043710672,
  // -114.03067871892,1097.3598,-17.0001,-0.0016,0.0002,0.0029,-0.308665944,0.297893298,
  // 157.960833016,0.1816,0.1816,0.1808,0.0018,0.0018,0.0016,0.0292,0.0292,0.0582,13000045,0
  REQUIRE_FIXTURE(file, "novatel/ascii_crc_vectors.txt");
  const Decoded run = decode<NovatelAsciiDecoder>(file);
  const NavRecord* r = find_nav(run.sink, 1465, week_ms(2209, 490'782'000));
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->protocol, Protocol::kNovatelAscii);
  EXPECT_TRUE(r->time_valid);
  EXPECT_NEAR(r->position.lat_rad, 51.15043710672 * kDeg, deg_tol(11));
  EXPECT_NEAR(r->position.lon_rad, -114.03067871892 * kDeg, deg_tol(11));
  EXPECT_NEAR(r->position.h_ell_m, 1097.3598 - 17.0001, 1e-4);  // 1e-4: two 4-decimal values
  EXPECT_NEAR(r->v_n_mps.x(), -0.0016, 5e-5);
  EXPECT_NEAR(r->v_n_mps.y(), 0.0002, 5e-5);
  EXPECT_NEAR(r->v_n_mps.z(), -0.0029, 5e-5);  // up 0.0029 -> down
  EXPECT_NEAR(r->attitude.roll_rad, -0.308665944 * kDeg, deg_tol(9));
  EXPECT_NEAR(r->attitude.pitch_rad, 0.297893298 * kDeg, deg_tol(9));
  EXPECT_NEAR(r->attitude.heading_rad, 157.960833016 * kDeg, deg_tol(9));
  EXPECT_NEAR(r->sigmas.north_m, 0.1816, 5e-5);
  EXPECT_NEAR(r->sigmas.down_m, 0.1808, 5e-5);
  EXPECT_NEAR(r->sigmas.vd_mps, 0.0016, 5e-5);
  EXPECT_NEAR(r->sigmas.heading_rad, 0.0582 * kDeg, deg_tol(4));
  EXPECT_EQ(r->status, NavStatus::kGood);
  EXPECT_EQ(r->receiver_status, 3u);

  // Manual example (COM1, 1695 309428.000): 1063.6093 MSL, -16.9000 undulation.
  const NavRecord* m = find_nav(run.sink, 1465, week_ms(1695, 309'428'000));
  ASSERT_NE(m, nullptr);
  EXPECT_NEAR(m->position.h_ell_m, 1063.6093 - 16.9, 1e-4);
  EXPECT_NEAR(m->attitude.heading_rad, 90.000923268 * kDeg, deg_tol(9));
}

TEST(NovatelAsciiVectors, DocsInspvaAndShortInspvasTakeTheBodyTimeAndEllipsoidalHeight) {
  REQUIRE_FIXTURE(file, "novatel/ascii_crc_vectors.txt");
  const Decoded run = decode<NovatelAsciiDecoder>(file);
  // INSPVA.htm: 2209,490558.000000000,51.15043714042,-114.03067871718,1080.3548,0.0051,-0.0014,
  // -0.0012,-0.296402993,0.311887972,157.992156267,INS_SOLUTION_GOOD
  const NavRecord* a = find_nav(run.sink, 507, week_ms(2209, 490'558'000));
  ASSERT_NE(a, nullptr);
  EXPECT_NEAR(a->position.lat_rad, 51.15043714042 * kDeg, deg_tol(11));
  EXPECT_NEAR(a->position.h_ell_m, 1080.3548, 5e-5);  // already ellipsoidal
  EXPECT_NEAR(a->v_n_mps.z(), 0.0012, 5e-5);
  EXPECT_NEAR(a->attitude.heading_rad, 157.992156267 * kDeg, deg_tol(9));
  EXPECT_EQ(a->fields, nav_field::kPosition | nav_field::kVelocity | nav_field::kAttitude |
                           nav_field::kStatus);
  // INSPVAS.htm, short header "%INSPVASA,2209,490712.000;"
  const NavRecord* s = find_nav(run.sink, 508, week_ms(2209, 490'712'000));
  ASSERT_NE(s, nullptr);
  EXPECT_TRUE(s->time_valid);
  EXPECT_NEAR(s->position.h_ell_m, 1080.3580, 5e-5);
  EXPECT_NEAR(s->attitude.roll_rad, -0.293782412 * kDeg, deg_tol(9));
  // Same place as the INSPVAX example 224 s later: MSL + undulation there = 1080.3597.
  EXPECT_NEAR(s->position.h_ell_m, 1097.3598 - 17.0001, 0.01);
}

TEST(NovatelAsciiVectors, MarkPvaExamplesAndTheRealSpanRecordAreEvents) {
  REQUIRE_FIXTURE(file, "novatel/ascii_crc_vectors.txt");
  const Decoded run = decode<NovatelAsciiDecoder>(file);
  ASSERT_EQ(run.sink.events.size(), 3u);
  // MARKxPVA.htm: #MARK1PVAA,...;1732,247231.454623850,51.11693182283,-114.03885213810,
  // 1047.4525,0.0004,0.0004,-0.0006,0.847121689,1.124640813,278.577037489,INS_SOLUTION_GOOD
  const EventMark& m1 = run.sink.events[0];
  EXPECT_EQ(m1.message_id, 1067u);
  EXPECT_EQ(m1.input, 1);
  EXPECT_EQ(m1.t_gps, week_ns(1732, 247'231'454'623'850));  // the body's ns, not the header's ms
  EXPECT_TRUE(m1.has_position);
  EXPECT_EQ(m1.count, 0u);
  EXPECT_EQ(m1.solution.t_gps, m1.t_gps);
  EXPECT_NEAR(m1.solution.position.lat_rad, 51.11693182283 * kDeg, deg_tol(11));
  EXPECT_NEAR(m1.solution.position.h_ell_m, 1047.4525, 5e-5);
  EXPECT_NEAR(m1.solution.v_n_mps.z(), 0.0006, 5e-5);
  EXPECT_NEAR(m1.solution.attitude.heading_rad, 278.577037489 * kDeg, deg_tol(9));
  EXPECT_EQ(m1.solution.status, NavStatus::kGood);
  const EventMark& m2 = run.sink.events[1];
  EXPECT_EQ(m2.message_id, 1068u);
  EXPECT_EQ(m2.input, 2);
  EXPECT_EQ(m2.t_gps, week_ns(1732, 247'232'271'459'820));
  // Real SPAN output (time status "EXACT"): 1753,238273.050000025,37.856359728,-122.494864165,
  // 110.390118713,16.041177523,-24.789919285,-1.752024973,-3.954175540,4.393638450,32.292000751
  const EventMark& real = run.sink.events[2];
  EXPECT_EQ(real.input, 1);
  EXPECT_EQ(real.t_gps, week_ns(1753, 238'273'050'000'025));
  EXPECT_TRUE(real.solution.time_valid);
  EXPECT_NEAR(real.solution.position.lat_rad, 37.856359728 * kDeg, deg_tol(9));
  EXPECT_NEAR(real.solution.position.lon_rad, -122.494864165 * kDeg, deg_tol(9));
  EXPECT_NEAR(real.solution.position.h_ell_m, 110.390118713, 5e-10);
  EXPECT_NEAR(real.solution.v_n_mps.x(), 16.041177523, 5e-10);
  EXPECT_NEAR(real.solution.v_n_mps.y(), -24.789919285, 5e-10);
  EXPECT_NEAR(real.solution.v_n_mps.z(), 1.752024973, 5e-10);
  EXPECT_NEAR(real.solution.attitude.roll_rad, -3.954175540 * kDeg, deg_tol(9));
  EXPECT_NEAR(real.solution.attitude.pitch_rad, 4.393638450 * kDeg, deg_tol(9));
  EXPECT_NEAR(real.solution.attitude.heading_rad, 32.292000751 * kDeg, deg_tol(9));
}

TEST(NovatelAsciiVectors, DocsTimeExampleGivesGpsMinusUtc) {
  REQUIRE_FIXTURE(file, "novatel/ascii_crc_vectors.txt");
  const Decoded run = decode<NovatelAsciiDecoder>(file);
  ASSERT_EQ(run.sink.times.size(), 1u);
  // TIME.htm: ...,2209,515163.000,...;VALID,-2.501488425e-09,6.133312031e-10,-17.99999999630,
  // 2022,5,13,23,5,45000,VALID
  const TimeFix& t = run.sink.times[0];
  EXPECT_EQ(t.t_gps, week_ms(2209, 515'163'000));
  EXPECT_TRUE(t.time_valid);
  EXPECT_TRUE(t.utc_offset_valid);
  EXPECT_EQ(t.gps_minus_utc_s, 18);
  // Its UTC fields: 2022-05-13 23:05:45.000 = header time - 18 s.
  const std::int64_t utc_unix_s =
      days_from_civil(2022, 5, 13) * kSecondsPerDay + 23 * 3600 + 5 * 60 + 45;
  EXPECT_EQ(t.t_gps.ns / kNsPerSecond - 18, utc_unix_s - kGpsEpochUnixSeconds);
}

TEST(NovatelAscii, DocsInsstdevAndCorrectedMarkTimeAndMarkPos) {
  // docs.novatel.com SPAN_Logs/INSSTDEV.htm example (its CRC b490ddee verifies).
  const std::string insstdev =
      "#INSSTDEVA,USB1,0,66.0,FINESTEERING,2209,491004.000,02000020,2396,16809;0.1813,0.1813,"
      "0.1806,0.0018,0.0018,0.0017,0.0292,0.0291,0.0577,13000045,0,0,7fd1bf,0*b490ddee\r\n";
  // The MARK1TIMEA docs example with its CRC recomputed here (the printed one is wrong).
  const std::string mark1time =
      ascii_log('#',
                "MARK1TIMEA,COM1,0,77.5,FINESTEERING,1358,422621.000,02000000,292e,2214;1358,"
                "422621.000000500,-1.398163614e-08,7.812745577e-08,-14.000000002,VALID");
  // The APN-030 BESTPOSA body as a MARKPOSA (same layout): antenna position at the mark.
  const std::string markpos = ascii_log(
      '#',
      "MARKPOSA,COM1,0,65.5,FINESTEERING,1254,412250.000,00000000,4ca6,34084;SOL_COMPUTED,"
      "SINGLE,51.11638281392,-114.03823667672,1057.5312,-16.2713,WGS84,1.7067,1.3294,2.6578,"
      "\"\",0.000,0.000,8,8,0,0,0,0,0,0");
  // Short-header INSSTDEVS, same body as INSSTDEV.
  const std::string insstdevs = ascii_log(
      '%',
      "INSSTDEVSA,2209,491005.000;0.1813,0.1813,0.1806,0.0018,0.0018,0.0017,0.0292,0.0291,"
      "0.0577,13000045,0,0,7fd1bf,0");
  const Decoded run =
      decode<NovatelAsciiDecoder>(bytes_of(insstdev + mark1time + markpos + insstdevs));
  EXPECT_EQ(run.counters.frames_accepted, 4u);
  EXPECT_EQ(run.counters.bytes_skipped, 0u);  // CR LF belong to the logs
  ASSERT_EQ(run.sink.navs.size(), 2u);
  const NavRecord& s = run.sink.navs[0];
  EXPECT_EQ(s.message_id, 2051u);
  EXPECT_EQ(s.t_gps, week_ms(2209, 491'004'000));
  EXPECT_EQ(s.fields,
            nav_field::kPositionSigma | nav_field::kVelocitySigma | nav_field::kAttitudeSigma);
  EXPECT_NEAR(s.sigmas.east_m, 0.1813, 5e-5);
  EXPECT_NEAR(s.sigmas.vd_mps, 0.0017, 5e-5);
  EXPECT_NEAR(s.sigmas.pitch_rad, 0.0291 * kDeg, deg_tol(4));
  EXPECT_EQ(run.sink.navs[1].message_id, 2052u);
  EXPECT_EQ(run.sink.navs[1].t_gps, week_ms(2209, 491'005'000));
  ASSERT_EQ(run.sink.events.size(), 2u);
  const EventMark& t = run.sink.events[0];
  EXPECT_EQ(t.message_id, 1130u);
  EXPECT_EQ(t.input, 1);
  EXPECT_FALSE(t.has_position);
  EXPECT_EQ(t.t_gps, week_ns(1358, 422'621'000'000'500));  // 500 ns after the second
  const EventMark& p = run.sink.events[1];
  EXPECT_EQ(p.message_id, 181u);
  EXPECT_TRUE(p.has_position);
  EXPECT_EQ(p.t_gps, week_ms(1254, 412'250'000));
  EXPECT_NEAR(p.solution.position.h_ell_m, 1057.5312 - 16.2713, 1e-4);
  EXPECT_NEAR(p.solution.position.lat_rad, 51.11638281392 * kDeg, deg_tol(11));
  EXPECT_NEAR(p.solution.sigmas.down_m, 2.6578, 5e-5);
  // SOL_COMPUTED, SINGLE: an autonomous fix, degraded as GGA quality 1 (fix_status.hpp).
  EXPECT_EQ(p.solution.status, NavStatus::kDegraded);
  EXPECT_EQ(p.solution.fields,
            nav_field::kPosition | nav_field::kPositionSigma | nav_field::kStatus);
}

TEST(NovatelAscii, UnknownTimeStatusMakesMarksNotesAndWrongFieldCountsMalformed) {
  const std::string mark_unknown =
      ascii_log('#',
                "MARK2TIMEA,COM1,0,77.5,UNKNOWN,0,12.000,02000000,292e,2214;0,12.000000500,0,0,0,"
                "INVALID");
  const std::string short_pva = ascii_log(  // 11 body fields instead of 12
      '#',
      "INSPVAA,USB1,0,67.5,FINESTEERING,2209,490558.000,02000020,18bc,16809;2209,"
      "490558.000000000,51.15043714042,-114.03067871718,1080.3548,0.0051,-0.0014,-0.0012,"
      "-0.296402993,0.311887972,157.992156267");
  const std::string unknown_ins =
      ascii_log('#',
                "INSPVAA,USB1,0,67.5,COARSE,2209,490559.000,02000020,18bc,16809;2209,"
                "490559.000000000,51.15043714042,-114.03067871718,1080.3548,0.0051,-0.0014,-0.0012,"
                "-0.296402993,0.311887972,157.992156267,SOMETHING_NEW");
  const std::string odd_time = ascii_log(  // a time status name not in the table
      '#',
      "INSPVAA,USB1,0,67.5,SOMETIME,2209,490560.000,02000020,18bc,16809;2209,"
      "490560.000000000,51.15043714042,-114.03067871718,1080.3548,0.0051,-0.0014,-0.0012,"
      "-0.296402993,0.311887972,157.992156267,INS_SOLUTION_GOOD");
  const Decoded run =
      decode<NovatelAsciiDecoder>(bytes_of(mark_unknown + short_pva + unknown_ins + odd_time));
  EXPECT_EQ(run.counters.malformed, 1u);
  EXPECT_EQ(run.counters.frames_accepted, 3u);
  EXPECT_TRUE(run.sink.events.empty());
  ASSERT_EQ(run.sink.notes.size(), 1u);
  EXPECT_EQ(run.sink.notes[0].message_id, 616u);
  EXPECT_NE(std::string(run.sink.notes[0].text).find("input 2"), std::string::npos);
  ASSERT_EQ(run.sink.navs.size(), 2u);
  EXPECT_EQ(run.sink.navs[0].status, NavStatus::kInvalid);
  EXPECT_EQ(run.sink.navs[0].receiver_status, 0xFFFFu);
  EXPECT_TRUE(run.sink.navs[0].time_valid);  // COARSE is a solved time
  EXPECT_FALSE(run.sink.navs[1].time_valid);
  EXPECT_EQ(run.sink.navs[1].status, NavStatus::kGood);
}

TEST(NovatelAsciiResync, LogsLongerThanTheBufferAreOversize) {
  const std::string good =
      ascii_log('%',
                "INSPVASA,2209,490712.000;2209,490712.000000000,51.15043713712,-114.03067872932,"
                "1080.3580,0.0014,-0.0007,0.0015,-0.293782412,0.302470613,157.989827209,"
                "INS_SOLUTION_GOOD");
  const std::string stream =
      "#" + std::string(5000, 'A') + "*12345678\r\n" + good + "#" + std::string(10, 'B') + good;
  const Decoded run = decode<NovatelAsciiDecoder>(bytes_of(stream), 1);
  EXPECT_EQ(run.counters.oversize, 1u);
  EXPECT_EQ(run.sink.navs.size(), 2u);
}

// ---- hand-built binary frames
// --------------------------------------------------------------------

// The MARK1PVAA docs example as binary MARK1PVA (INSPVA layout): both forms must give the same
// event, apart from the protocol.
Bytes pva_body(std::uint32_t week, double seconds, std::uint32_t ins_status = 3) {
  Writer w;
  w.u32(week).f64(seconds).f64(51.11693182283).f64(-114.03885213810).f64(1047.4525);
  w.f64(0.0004).f64(0.0004).f64(-0.0006).f64(0.847121689).f64(1.124640813).f64(278.577037489);
  w.u32(ins_status);
  return w.b;
}

Bytes mark_time_body(std::int32_t week, double seconds) {
  Writer w;
  w.u32(static_cast<std::uint32_t>(week)).f64(seconds).f64(-1.398163614e-08).f64(7.812745577e-08);
  w.f64(-14.000000002).u32(0);  // utc offset, clock status VALID
  return w.b;
}

Bytes bestpos_body() {  // the APN-030 BESTPOSA values
  Writer w;
  w.u32(0).u32(16).f64(51.11638281392).f64(-114.03823667672).f64(1057.5312).f32(-16.2713f);
  w.u32(61).f32(1.7067f).f32(1.3294f).f32(2.6578f).zeros(4).f32(0.0f).f32(0.0f);
  w.u8(8).u8(8).u8(0).u8(0).u8(0).u8(0).u8(0).u8(0);
  return w.b;
}

TEST(NovatelBinaryHandBuilt, MarkTimeMarkPosAndMarkPvaOnEveryInput) {
  const Bytes stream = concat({
      long_frame(231, 1358, 422'621'000, mark_time_body(1358, 422621.0000005)),   // MARKTIME
      long_frame(1130, 1358, 422'622'000, mark_time_body(1358, 422622.25)),       // MARK1TIME
      long_frame(616, 1358, 422'623'000, mark_time_body(1358, 422623.00000001)),  // MARK2TIME
      long_frame(1075, 1358, 422'624'000, mark_time_body(1358, 422624.0)),        // MARK3TIME
      long_frame(1076, 1358, 422'625'000, mark_time_body(1358, 422625.0)),        // MARK4TIME
      long_frame(181, 1254, 412'250'000, bestpos_body()),                         // MARKPOS
      long_frame(1739, 1254, 412'251'000, bestpos_body()),                        // MARK4POS
      long_frame(1067, 1732, 247'231'455, pva_body(1732, 247231.454623850)),      // MARK1PVA
      long_frame(1119, 1732, 247'232'271, pva_body(1732, 247232.271459820)),      // MARK4PVA
  });
  const Decoded run = decode<NovatelBinaryDecoder>(stream);
  EXPECT_EQ(run.counters.frames_accepted, 9u);
  EXPECT_EQ(run.counters.bytes_in_frames, stream.size());
  ASSERT_EQ(run.sink.events.size(), 9u);
  const std::uint8_t inputs[] = {1, 1, 2, 3, 4, 1, 4, 1, 4};
  for (std::size_t i = 0; i < 9; ++i) EXPECT_EQ(run.sink.events[i].input, inputs[i]) << i;
  EXPECT_EQ(run.sink.events[0].t_gps, week_ns(1358, 422'621'000'000'500));
  EXPECT_EQ(run.sink.events[1].t_gps, week_ns(1358, 422'622'250'000'000));
  EXPECT_EQ(run.sink.events[2].t_gps, week_ns(1358, 422'623'000'000'010));  // 10 ns resolution
  EXPECT_FALSE(run.sink.events[0].has_position);
  const EventMark& pos = run.sink.events[5];
  EXPECT_TRUE(pos.has_position);
  EXPECT_EQ(pos.t_gps, week_ms(1254, 412'250'000));  // MARKPOS: header time = the mark's
  EXPECT_NEAR(pos.solution.position.h_ell_m, 1057.5312 - 16.2713, 1e-5);  // float undulation
  EXPECT_NEAR(pos.solution.sigmas.north_m, 1.7067, 1e-6);
  EXPECT_EQ(pos.solution.receiver_status, 0u);
  const EventMark& pva = run.sink.events[7];
  EXPECT_EQ(pva.message_id, 1067u);
  EXPECT_EQ(pva.t_gps, week_ns(1732, 247'231'454'623'850));
  EXPECT_EQ(pva.solution.status, NavStatus::kGood);

  // The same MARK1PVA in ASCII (docs example): identical event but for the protocol.
  const Bytes ascii = bytes_of(
      "#MARK1PVAA,COM1,0,74.5,FINESTEERING,1732,247231.455,02040020,5790,12002;1732,"
      "247231.454623850,51.11693182283,-114.03885213810,1047.4525,0.0004,0.0004,-0.0006,"
      "0.847121689,1.124640813,278.577037489,INS_SOLUTION_GOOD*47b2778f\r\n");
  const Decoded a = decode<NovatelAsciiDecoder>(ascii);
  ASSERT_EQ(a.sink.events.size(), 1u);
  EventMark from_ascii = a.sink.events[0];
  from_ascii.protocol = from_ascii.solution.protocol = Protocol::kNovatelBinary;
  EXPECT_EQ(test::signature(from_ascii), test::signature(pva));
}

TEST(NovatelBinaryHandBuilt, InspvaLongHeaderAndInsstdevsShortHeader) {
  Writer sig;
  sig.f32(0.1813f).f32(0.1813f).f32(0.1806f).f32(0.0018f).f32(0.0018f).f32(0.0017f);
  sig.f32(0.0292f).f32(0.0291f).f32(0.0577f).u32(0x13000045).u16(0).u16(0).u32(0x7fd1bf).u32(0);
  const Bytes stream = concat({
      long_frame(507, 1732, 247'231'000, pva_body(1732, 247231.0, 7)),
      short_frame(2052, 1732, 247'231'000, sig.b),
      short_frame(508, 1732, 247'232'000, pva_body(1732, 247232.0, 2)),
  });
  const Decoded run = decode<NovatelBinaryDecoder>(stream);
  ASSERT_EQ(run.sink.navs.size(), 3u);
  const NavRecord& pva = run.sink.navs[0];
  EXPECT_EQ(pva.message_id, 507u);
  EXPECT_EQ(pva.t_gps, week_ms(1732, 247'231'000));
  EXPECT_NEAR(pva.position.h_ell_m, 1047.4525, 1e-12);
  EXPECT_NEAR(pva.v_n_mps.z(), 0.0006, 1e-15);
  EXPECT_NEAR(pva.attitude.roll_rad, 0.847121689 * kDeg, 1e-15);
  EXPECT_NEAR(pva.attitude.pitch_rad, 1.124640813 * kDeg, 1e-15);
  EXPECT_EQ(pva.status, NavStatus::kDegraded);  // INS_ALIGNMENT_COMPLETE
  const NavRecord& s = run.sink.navs[1];
  EXPECT_EQ(s.message_id, 2052u);
  EXPECT_TRUE(s.time_valid);
  EXPECT_NEAR(s.sigmas.heading_rad, 0.0577 * kDeg, 1e-8);
  EXPECT_NEAR(s.sigmas.vd_mps, 0.0017, 1e-8);
  EXPECT_EQ(run.sink.navs[2].status, NavStatus::kDegraded);  // INS_HIGH_VARIANCE
}

TEST(NovatelBinaryHandBuilt, TimeStatusUtcStatusResponsesAndMalformedLengths) {
  Writer time_invalid;  // TIME with utc_status INVALID (0): offset not to be trusted
  time_invalid.u32(0).f64(0).f64(0).f64(-18.0).u32(2019).u8(9).u8(10).u8(18).u8(57);
  time_invalid.u32(46000).u32(0);
  Bytes long_pvax_body(127, 0);  // one byte too many for INSPVAX
  const Bytes stream = concat({
      long_frame(101, 2070, 241'084'000, time_invalid.b),
      long_frame(101, 0, 5'000, time_invalid.b, kUnknownTime),
      long_frame(231, 0, 5'000, mark_time_body(0, 5.0), kUnknownTime),  // mark, no time
      long_frame(1465, 2070, 241'084'000, long_pvax_body),              // malformed
      long_frame(507, 2070, 241'084'000, pva_body(2070, 241084.0), kFineSteering, 0x80),
      long_frame(507, 2070, 241'085'000, pva_body(2070, 241085.0)),
      long_frame(507, 2070, 241'084'000, pva_body(2070, 241084.0)),  // back in time
  });
  const Decoded run = decode<NovatelBinaryDecoder>(stream);
  EXPECT_EQ(run.counters.malformed, 1u);
  EXPECT_EQ(run.counters.unknown_messages, 1u);  // the response
  EXPECT_EQ(run.counters.out_of_order_times, 1u);
  EXPECT_EQ(run.counters.checksum_failures, 0u);
  ASSERT_EQ(run.sink.times.size(), 2u);
  EXPECT_FALSE(run.sink.times[0].utc_offset_valid);
  EXPECT_EQ(run.sink.times[0].gps_minus_utc_s, 18);
  EXPECT_TRUE(run.sink.times[0].time_valid);
  EXPECT_FALSE(run.sink.times[1].time_valid);  // UNKNOWN: counting from week 0
  EXPECT_TRUE(run.sink.events.empty());
  ASSERT_EQ(run.sink.notes.size(), 1u);
  EXPECT_EQ(run.sink.notes[0].message_id, 231u);
  EXPECT_EQ(run.sink.navs.size(), 2u);
}

TEST(NovatelAttitude, NovatelMinusZXYSequenceEqualsTheAerospaceSequenceInNed) {
  // NovAtel: from local level (x east, y north, z up) to the vehicle frame (x right, y forward,
  // z up) by -azimuth about z, then pitch about x, then roll about y. The decoder takes the three
  // angles over unchanged as R_n_b = Rz(heading) Ry(pitch) Rx(roll) (NED, body x forward, y
  // right, z down): check that both are the same rotation at large angles.
  const double roll = 35.0, pitch = -20.0, azimuth = 250.0;
  const Bytes frame = long_frame(507, 1732, 1000, [&] {
    Writer w;
    w.u32(1732).f64(1.0).f64(45.0).f64(9.0).f64(100.0).f64(0).f64(0).f64(0);
    w.f64(roll).f64(pitch).f64(azimuth).u32(3);
    return w.b;
  }());
  const Decoded run = decode<NovatelBinaryDecoder>(frame);
  ASSERT_EQ(run.sink.navs.size(), 1u);
  const Eigen::Matrix3d R_n_b = R_n_b_from_rph(run.sink.navs[0].attitude);
  auto axis = [](int i, double deg) {
    return Eigen::Matrix3d(Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::Unit(i)));
  };
  const Eigen::Matrix3d R_enu_vehicle = axis(2, -azimuth) * axis(0, pitch) * axis(1, roll);
  Eigen::Matrix3d S;  // NED <-> ENU and (forward, right, down) <-> (right, forward, up)
  S << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  EXPECT_LT((S * R_enu_vehicle * S - R_n_b).norm(), 1e-12);
}

// ---- resynchronisation
// ---------------------------------------------------------------------------

TEST(NovatelBinaryResync, FindsAFrameHiddenInsideABrokenOneAndAfterGarbage) {
  const Bytes good = long_frame(507, 1732, 247'231'000, pva_body(1732, 247231.0));
  // A false start: a long header claiming 200 body bytes, which swallows the real frame; its
  // CRC fails, one byte is released and the real frame inside is found.
  Bytes fake = {0xAA, 0x44, 0x12, 28, 0xFB, 0x01, 0, 0, 200, 0};
  fake.resize(28, 0x55);
  Bytes tail(200, 0x00);
  const Bytes stream = concat({bytes_of("garbage\xAA\x44"), fake, good, tail, good});
  for (std::size_t chunk : {std::size_t{0}, std::size_t{1}, std::size_t{5}}) {
    const Decoded run = decode<NovatelBinaryDecoder>(stream, chunk);
    EXPECT_EQ(run.sink.navs.size(), 2u) << chunk;
    EXPECT_EQ(run.counters.checksum_failures, 1u);
    EXPECT_EQ(run.counters.bytes_in_frames, 2 * good.size());
    EXPECT_EQ(run.buffered, 0u);
  }
  // Oversize: a declared length beyond the buffer is refused at once.
  Bytes huge = {0xAA, 0x44, 0x12, 28, 0xFB, 0x01, 0, 0, 0xFF, 0xFF};
  const Decoded over = decode<NovatelBinaryDecoder>(concat({huge, good}));
  EXPECT_EQ(over.counters.oversize, 1u);
  EXPECT_EQ(over.sink.navs.size(), 1u);
}

TEST(NovatelBinaryResync, CountersAddUpAfterEveryByte) {
  REQUIRE_FIXTURE(bytes, "novatel/oem7_bestpos.gps");
  Bytes damaged = bytes;
  damaged[300] ^= 0x10;  // inside BESTVEL
  damaged[700] ^= 0x01;  // inside INSPVAX
  NovatelBinaryDecoder d;
  CapturingSink sink;
  for (std::size_t i = 0; i < damaged.size(); ++i) {
    d.feed(&damaged[i], 1, sink);
    const DecoderCounters& c = d.counters();
    ASSERT_EQ(c.bytes_in, c.bytes_in_frames + c.bytes_skipped + d.buffered()) << i;
    ASSERT_EQ(c.records, sink.all.size()) << i;
  }
  EXPECT_EQ(d.counters().checksum_failures, 2u);
  EXPECT_EQ(d.counters().frames_accepted, 24u);
  d.reset();
  EXPECT_EQ(d.buffered(), 0u);
  test::expect_counters_add_up(d, sink.all.size());
}

TEST(NovatelAsciiResync, TruncatedLogFollowedByAGoodOne) {
  const std::string good =
      ascii_log('%',
                "INSPVASA,2209,490712.000;2209,490712.000000000,51.15043713712,-114.03067872932,"
                "1080.3580,0.0014,-0.0007,0.0015,-0.293782412,0.302470613,157.989827209,"
                "INS_SOLUTION_GOOD");
  const std::string stream =
      "$GPGGA,junk\r\n" + good.substr(0, 60) + good + "#INSPVAXA,COM" + good + "%*12345678" + good;
  for (std::size_t chunk : {std::size_t{0}, std::size_t{1}, std::size_t{3}}) {
    const Decoded run = decode<NovatelAsciiDecoder>(bytes_of(stream), chunk);
    EXPECT_EQ(run.sink.navs.size(), 3u) << chunk;
    EXPECT_EQ(run.counters.frames_accepted, 3u);
    EXPECT_EQ(run.counters.bytes_in_frames, 3 * good.size());
  }
}

TEST(NovatelMixedPort, BinaryAndAsciiInterleavedEachDecoderFindsItsOwn) {
  REQUIRE_FIXTURE(binary, "novatel/oem7_bestpos.gps");
  REQUIRE_FIXTURE(ascii_file, "novatel/ascii_crc_vectors.txt");
  const std::vector<std::string> logs = vector_lines(ascii_file);
  // One ASCII log after every binary frame (frame lengths from the headers, read here).
  Bytes stream;
  std::size_t ascii_logs = 0;
  for (std::size_t at = 0; at < binary.size();) {
    std::size_t n = 1;
    if (at + 10 <= binary.size() && binary[at] == 0xAA && binary[at + 1] == 0x44) {
      if (binary[at + 2] == 0x12) n = binary[at + 3] + (binary[at + 8] | binary[at + 9] << 8) + 4u;
      if (binary[at + 2] == 0x13) n = 12u + binary[at + 3] + 4u;
    }
    stream.insert(stream.end(), binary.begin() + static_cast<std::ptrdiff_t>(at),
                  binary.begin() + static_cast<std::ptrdiff_t>(at + n));
    at += n;
    if (n > 1) {
      const Bytes log = bytes_of(logs[ascii_logs++ % logs.size()] + "\r\n");
      stream.insert(stream.end(), log.begin(), log.end());
    }
  }
  ASSERT_EQ(ascii_logs, 26u);
  std::string expected_ascii;
  for (std::size_t i = 0; i < ascii_logs; ++i) expected_ascii += logs[i % logs.size()] + "\r\n";
  const Decoded alone_b = decode<NovatelBinaryDecoder>(binary);
  const Decoded alone_a = decode<NovatelAsciiDecoder>(bytes_of(expected_ascii));
  const Decoded both_b = decode<NovatelBinaryDecoder>(stream, 3);
  const Decoded both_a = decode<NovatelAsciiDecoder>(stream, 3);
  EXPECT_EQ(both_b.sink.all, alone_b.sink.all);
  EXPECT_EQ(both_a.sink.all, alone_a.sink.all);
  EXPECT_EQ(both_b.counters.checksum_failures, 0u);
  EXPECT_EQ(both_a.counters.checksum_failures, alone_a.counters.checksum_failures);
}

// ---- single-byte CRC corruptions (no fixture needed)
// ---------------------------------------------------------
//
// The CRC (novatel_crc.hpp, OEM7 "32-Bit CRC", APN-030) covers sync through body in a binary log,
// stored little-endian after the body, and the text between '#'/'%' and '*' in an ASCII log,
// printed as 8 hex digits. The fixture tests only meet whole-frame damage; here every CRC byte,
// every CRC digit and a payload byte are corrupted alone, and a check that compares only part of
// the CRC fails. The frames are built with crc_bitwise (checked above against the catalogue's
// check value) or spelled out from the OEM7 docs with their printed CRC.

// TIME (101) body: clock status H, offset H+4, offset std H+12, UTC offset H+20, UTC year H+28,
// month, day, hour, minute H+32..35, UTC ms H+36, UTC status H+40 (1 VALID).
Bytes time_body(double utc_offset_s) {
  Writer w;
  w.u32(0).f64(0.0).f64(0.0).f64(utc_offset_s).u32(2019).u8(9).u8(10).u8(18).u8(57);
  w.u32(46'000).u32(1);
  return w.b;
}

// The long-header TIME log of GPS week 2070, 241084 s with a UTC offset of -18 s.
Bytes time_frame(std::uint32_t ms_of_week = 241'084'000, double utc_offset_s = -18.0) {
  return long_frame(101, 2070, ms_of_week, time_body(utc_offset_s));
}

// Feeds `corrupted` and then `next` (one log), in one chunk and byte by byte: the corrupted log
// gives no record, is one CRC failure with all its bytes skipped, and `next` decodes.
template <class D>
void expect_crc_failure_then_next_log(const Bytes& corrupted, const Bytes& next) {
  const Bytes stream = concat({corrupted, next});
  const Decoded alone = decode<D>(next);
  ASSERT_EQ(alone.sink.all.size(), 1u);
  for (const std::size_t chunk_bytes : {std::size_t{0}, std::size_t{1}}) {
    SCOPED_TRACE(chunk_bytes);
    const Decoded run = decode<D>(stream, chunk_bytes);
    EXPECT_EQ(run.counters.checksum_failures, 1u);
    EXPECT_EQ(run.counters.malformed + run.counters.oversize, 0u);
    EXPECT_EQ(run.counters.frames_accepted, 1u);
    EXPECT_EQ(run.counters.bytes_skipped, corrupted.size());
    EXPECT_EQ(run.counters.bytes_in_frames, next.size());
    EXPECT_EQ(run.buffered, 0u);
    EXPECT_EQ(run.sink.all, alone.sink.all);  // only the next log's record
  }
}

TEST(NovatelBinaryCrc, HandBuiltLogDecodes) {
  const Bytes f = time_frame();
  ASSERT_EQ(f.size(), 28u + 44u + 4u);
  const Decoded run = decode<NovatelBinaryDecoder>(f);
  EXPECT_EQ(run.counters.frames_accepted, 1u);
  ASSERT_EQ(run.sink.times.size(), 1u);
  EXPECT_EQ(run.sink.times[0].t_gps, week_ms(2070, 241'084'000));
  EXPECT_EQ(run.sink.times[0].gps_minus_utc_s, 18);
  EXPECT_TRUE(run.sink.times[0].utc_offset_valid);
}

TEST(NovatelBinaryCrc, EachCrcByteAloneWrongIsRejectedAndTheNextLogDecodes) {
  const Bytes good = time_frame();
  for (std::size_t k = 0; k < 4; ++k) {  // the CRC, least significant byte first
    SCOPED_TRACE("CRC byte " + std::to_string(k));
    Bytes f = good;
    f[f.size() - 4 + k] ^= 0x01;
    expect_crc_failure_then_next_log<NovatelBinaryDecoder>(f, time_frame(241'085'000));
  }
}

TEST(NovatelBinaryCrc, HeaderOrBodyByteWithTheOldCrcIsRejected) {
  const Bytes good = time_frame();
  // The low byte of the header's ms of week (offset 16), and the UTC offset's exponent byte
  // (H+20+6: -18.0 = C032000000000000 -> -17.0 = C031000000000000).
  for (const std::size_t at : {std::size_t{16}, std::size_t{28 + 20 + 6}}) {
    SCOPED_TRACE("byte " + std::to_string(at));
    Bytes f = good;
    f[at] ^= 0x03;
    expect_crc_failure_then_next_log<NovatelBinaryDecoder>(f, time_frame(241'085'000));
  }
}

TEST(NovatelBinaryCrc, BodyByteWithTheCrcRecomputedDecodesTheNewValue) {
  // The UTC offset's exponent byte changed (-18.0 -> -17.0) and the CRC recomputed here: the
  // log is accepted and gives the new value, so the rejections above are the CRC's doing.
  Bytes f = time_frame();
  f[28 + 20 + 6] = 0x31;
  f.resize(f.size() - 4);
  append_crc(f);
  EXPECT_EQ(f, time_frame(241'084'000, -17.0));
  const Decoded run = decode<NovatelBinaryDecoder>(f);
  EXPECT_EQ(run.counters.checksum_failures, 0u);
  ASSERT_EQ(run.sink.times.size(), 1u);
  EXPECT_EQ(run.sink.times[0].gps_minus_utc_s, 17);
}

// The MARK1PVAA example of the OEM7 docs with the CRC it prints (47b2778f).
const std::string kMark1PvaContent =
    "MARK1PVAA,COM1,0,74.5,FINESTEERING,1732,247231.455,02040020,5790,12002;1732,"
    "247231.454623850,51.11693182283,-114.03885213810,1047.4525,0.0004,0.0004,-0.0006,"
    "0.847121689,1.124640813,278.577037489,INS_SOLUTION_GOOD";
const std::string kMark1PvaLog = "#" + kMark1PvaContent + "*47b2778f\r\n";

// A short INSPVASA after it, to show the resynchronisation.
Bytes next_ascii_log() {
  return bytes_of(
      ascii_log('%',
                "INSPVASA,2209,490712.000;2209,490712.000000000,51.15043713712,-114.03067872932,"
                "1080.3580,0.0014,-0.0007,0.0015,-0.293782412,0.302470613,157.989827209,"
                "INS_SOLUTION_GOOD"));
}

// Another hex digit (lower case, as NovAtel prints them): the digit's value + 1 mod 16.
char other_hex_digit(char c) {
  const std::string digits = "0123456789abcdef";
  const std::size_t at =
      digits.find(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  return digits[(at + 1) % 16];
}

TEST(NovatelAsciiCrc, DocsExampleHasTheCrcTheTestComputesAndDecodes) {
  EXPECT_EQ(ascii_log('#', kMark1PvaContent), kMark1PvaLog);
  const Decoded run = decode<NovatelAsciiDecoder>(bytes_of(kMark1PvaLog));
  EXPECT_EQ(run.counters.frames_accepted, 1u);
  EXPECT_EQ(run.counters.bytes_skipped, 0u);
  ASSERT_EQ(run.sink.events.size(), 1u);
  EXPECT_EQ(run.sink.events[0].t_gps, week_ns(1732, 247'231'454'623'850));
}

TEST(NovatelAsciiCrc, EachCrcDigitAloneWrongIsRejectedAndTheNextLogDecodes) {
  const std::size_t star = kMark1PvaLog.find('*');
  ASSERT_EQ(star, 1 + kMark1PvaContent.size());
  for (std::size_t k = 1; k <= 8; ++k) {
    SCOPED_TRACE("CRC digit " + std::to_string(k));
    std::string f = kMark1PvaLog;
    f[star + k] = other_hex_digit(f[star + k]);
    expect_crc_failure_then_next_log<NovatelAsciiDecoder>(bytes_of(f), next_ascii_log());
  }
}

TEST(NovatelAsciiCrc, PayloadCharacterWithTheOldCrcIsRejected) {
  // The last digit of the latitude, 51.11693182283 -> ...284.
  const std::size_t at = kMark1PvaLog.find("51.11693182283") + 13;
  std::string f = kMark1PvaLog;
  ASSERT_EQ(f[at], '3');
  f[at] = '4';
  expect_crc_failure_then_next_log<NovatelAsciiDecoder>(bytes_of(f), next_ascii_log());
}

TEST(NovatelAsciiCrc, PayloadCharacterWithTheCrcRecomputedDecodesTheNewValue) {
  std::string content = kMark1PvaContent;
  const std::size_t at = content.find("51.11693182283") + 13;
  content[at] = '4';
  const std::string f = ascii_log('#', content);
  EXPECT_NE(f.substr(f.find('*')), kMark1PvaLog.substr(kMark1PvaLog.find('*')));
  const Decoded run = decode<NovatelAsciiDecoder>(bytes_of(f));
  EXPECT_EQ(run.counters.checksum_failures, 0u);
  ASSERT_EQ(run.sink.events.size(), 1u);
  EXPECT_NEAR(run.sink.events[0].solution.position.lat_rad, 51.11693182284 * kDeg, 1e-15);
}

// ---- corruption suite on every capture
// -----------------------------------------------------------

TEST(NovatelCorruption, BinaryCaptures) {
  const auto make = [] { return std::make_unique<NovatelBinaryDecoder>(); };
  for (const FixtureExpectation& e : kBinaryFixtures) {
    SCOPED_TRACE(e.file);
    REQUIRE_FIXTURE(bytes, e.file);
    test::run_corruption_suite(make, bytes);
  }
  REQUIRE_FIXTURE(file, "novatel/swri_corrimudata.pcapng");
  SCOPED_TRACE("swri_corrimudata.pcapng");
  test::run_corruption_suite(make, tcp_stream(file, 3001));
}

TEST(NovatelCorruption, AsciiVectors) {
  REQUIRE_FIXTURE(file, "novatel/ascii_crc_vectors.txt");
  std::string joined;
  for (const std::string& l : vector_lines(file)) joined += l + "\r\n";
  // Repeated so that the stream is long enough for every kind of damage.
  std::string stream;
  for (int k = 0; k < 8; ++k) stream += joined;
  test::run_corruption_suite([] { return std::make_unique<NovatelAsciiDecoder>(); },
                             bytes_of(stream));
}

}  // namespace
}  // namespace georef::core::decode
