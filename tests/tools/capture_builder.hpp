// Small pcap and pcapng files built by the tests themselves (so that the damage tests run without
// ../shared/fixtures): Ethernet / IPv4 / UDP packets whose payloads are NMEA sentences, one per
// packet, each of which `georef decode` turns into one record.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace georef::test {

using Bytes = std::vector<std::uint8_t>;

/// "$BODY*CS\r\n" with its XOR checksum.
inline std::string nmea_sentence(const std::string& body) {
  unsigned sum = 0;
  for (const char c : body) sum ^= static_cast<unsigned char>(c);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X\r\n", sum);
  return "$" + body + tail;
}

/// `n` sentences, RMC and GGA in turn, one second apart for each pair.
inline std::vector<std::string> nmea_payloads(int n) {
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) {
    char time[24];
    std::snprintf(time, sizeof time, "1235%02d.00", 10 + i / 2);
    const std::string t = time;
    out.push_back(nmea_sentence(
        i % 2 == 0 ? "GPRMC," + t + ",A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"
                   : "GPGGA," + t + ",4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"));
  }
  return out;
}

inline void put16be(Bytes& b, std::size_t at, std::uint32_t v) {
  b[at] = static_cast<std::uint8_t>(v >> 8);
  b[at + 1] = static_cast<std::uint8_t>(v);
}

inline void append32le(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

inline void put32le(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

/// An Ethernet frame carrying `payload` in UDP from port 5601 to 5600 (checksum 0: none).
inline Bytes ethernet_udp(const std::string& payload) {
  Bytes f(14 + 20 + 8, 0);
  put16be(f, 12, 0x0800);  // IPv4
  f[14] = 0x45;            // version 4, 20-byte header
  put16be(f, 16, static_cast<std::uint32_t>(20 + 8 + payload.size()));
  f[14 + 8] = 64;  // TTL
  f[14 + 9] = 17;  // UDP
  put16be(f, 34, 5601);
  put16be(f, 36, 5600);
  put16be(f, 38, static_cast<std::uint32_t>(8 + payload.size()));
  f.insert(f.end(), payload.begin(), payload.end());
  return f;
}

struct BuiltCapture {
  Bytes bytes;
  std::vector<std::size_t> packet_offsets;  ///< where each packet's record (block) starts
};

/// A little-endian microsecond pcap (link type Ethernet, snapshot length 65535).
inline BuiltCapture pcap_of(const std::vector<Bytes>& frames) {
  BuiltCapture c;
  append32le(c.bytes, 0xA1B2C3D4);
  append32le(c.bytes, 2 | (4u << 16));  // version 2.4
  append32le(c.bytes, 0);               // thiszone
  append32le(c.bytes, 0);               // sigfigs
  append32le(c.bytes, 65535);           // snaplen
  append32le(c.bytes, 1);               // Ethernet
  for (std::size_t i = 0; i < frames.size(); ++i) {
    c.packet_offsets.push_back(c.bytes.size());
    append32le(c.bytes, 1'700'000'000u + static_cast<std::uint32_t>(i));
    append32le(c.bytes, 250'000);
    append32le(c.bytes, static_cast<std::uint32_t>(frames[i].size()));
    append32le(c.bytes, static_cast<std::uint32_t>(frames[i].size()));
    c.bytes.insert(c.bytes.end(), frames[i].begin(), frames[i].end());
  }
  return c;
}

/// A little-endian pcapng: section header, one Ethernet interface, an enhanced packet block per
/// frame (data padded to 4 bytes).
inline BuiltCapture pcapng_of(const std::vector<Bytes>& frames) {
  BuiltCapture c;
  append32le(c.bytes, 0x0A0D0D0A);  // section header
  append32le(c.bytes, 28);
  append32le(c.bytes, 0x1A2B3C4D);
  append32le(c.bytes, 1);           // version 1.0
  append32le(c.bytes, 0xFFFFFFFF);  // section length unknown (64 bits)
  append32le(c.bytes, 0xFFFFFFFF);
  append32le(c.bytes, 28);
  append32le(c.bytes, 1);  // interface description
  append32le(c.bytes, 20);
  append32le(c.bytes, 1);  // Ethernet, reserved 0
  append32le(c.bytes, 65535);
  append32le(c.bytes, 20);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    c.packet_offsets.push_back(c.bytes.size());
    const std::size_t padded = (frames[i].size() + 3) / 4 * 4;
    const auto length = static_cast<std::uint32_t>(32 + padded);
    const std::uint64_t ts = 1'700'000'000'000'000ull + i * 250'000ull;
    append32le(c.bytes, 6);
    append32le(c.bytes, length);
    append32le(c.bytes, 0);  // interface 0
    append32le(c.bytes, static_cast<std::uint32_t>(ts >> 32));
    append32le(c.bytes, static_cast<std::uint32_t>(ts));
    append32le(c.bytes, static_cast<std::uint32_t>(frames[i].size()));
    append32le(c.bytes, static_cast<std::uint32_t>(frames[i].size()));
    c.bytes.insert(c.bytes.end(), frames[i].begin(), frames[i].end());
    c.bytes.resize(c.bytes.size() + padded - frames[i].size(), 0);
    append32le(c.bytes, length);
  }
  return c;
}

/// `n` NMEA packets as a pcap (or pcapng).
inline BuiltCapture nmea_capture(int n, bool pcapng) {
  std::vector<Bytes> frames;
  for (const std::string& s : nmea_payloads(n)) frames.push_back(ethernet_udp(s));
  return pcapng ? pcapng_of(frames) : pcap_of(frames);
}

/// Where the packet records of a pcap start (walking the record lengths of an intact file).
inline std::vector<std::size_t> pcap_record_offsets(const Bytes& d) {
  std::vector<std::size_t> out;
  for (std::size_t at = 24; at + 16 <= d.size();) {
    out.push_back(at);
    at += 16 + (d[at + 8] | d[at + 9] << 8 | d[at + 10] << 16 |
                static_cast<std::size_t>(d[at + 11]) << 24);
  }
  return out;
}

/// Where the enhanced packet blocks of a little-endian pcapng start.
inline std::vector<std::size_t> pcapng_packet_offsets(const Bytes& d) {
  std::vector<std::size_t> out;
  for (std::size_t at = 0; at + 12 <= d.size();) {
    const auto u32 = [&](std::size_t p) {
      return static_cast<std::size_t>(d[p] | d[p + 1] << 8 | d[p + 2] << 16) |
             static_cast<std::size_t>(d[p + 3]) << 24;
    };
    if (u32(at) == 6) out.push_back(at);
    at += u32(at + 4);
  }
  return out;
}

inline Bytes prefix(const Bytes& b, std::size_t n) {
  return Bytes(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
}

inline Bytes read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

inline void write_bytes(const std::filesystem::path& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

}  // namespace georef::test
