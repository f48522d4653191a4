// The recording format (".grec"): what georefd receives, with host time, for replay.
// Byte-by-byte reference: docs/recording.md. This header holds the constants of the layout, the
// record types shared by the writer (recording_writer.hpp) and the reader (recording_reader.hpp),
// and the CRC-32C both use. Every integer in a file is little-endian.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "georef/core/gps_time.hpp"

namespace georef::firmware::rec {

using core::DurationNs;

// --- Layout (docs/recording.md) -----------------------------------------------------------------

/// File magic, the first 8 bytes of a recording: "\x89GREC\r\n\x1a" (PNG-style: a high byte, the
/// name, CR LF and ^Z, so that text-mode transfers and `cat` are detected).
inline constexpr std::array<std::uint8_t, 8> kFileMagic = {0x89, 'G',  'R',  'E',
                                                           'C',  '\r', '\n', 0x1a};
/// Chunk sync marker, the first 8 bytes of every chunk. Resynchronisation looks for it.
inline constexpr std::array<std::uint8_t, 8> kChunkMagic = {0xa5, 'G', 'R',  'C',
                                                            'H',  'K', 0x0d, 0x5a};

inline constexpr std::uint16_t kVersionMajor = 1;  ///< a reader refuses another major version
inline constexpr std::uint16_t kVersionMinor = 0;  ///< additions only (new kinds, longer bodies)

inline constexpr std::size_t kFileHeaderBytes = 128;  ///< version 1.0 writes 128
inline constexpr std::size_t kCreatorBytes = 64;      ///< creator text field, NUL-padded
inline constexpr std::size_t kChunkHeaderBytes = 56;
inline constexpr std::size_t kRecordHeaderBytes = 16;
inline constexpr std::size_t kEdgeBodyBytes = 32;

/// Largest chunk payload a reader accepts (a larger length field is damage). Writers use less.
inline constexpr std::uint32_t kMaxChunkPayload = 16u << 20;
/// Largest record body (after reassembly of fragments) the writer accepts and the reader rebuilds.
inline constexpr std::uint32_t kMaxRecordBody = 64u << 20;

// --- Records ------------------------------------------------------------------------------------

enum class RecordKind : std::uint8_t {
  kBytes = 1,  ///< a chunk of bytes received on a port (channel = port id)
  kEdge = 2,   ///< a GPIO or PPS edge (channel = line id)
  kBlob = 3,   ///< a configuration or calibration file in force (channel = BlobKind)
  kNote = 4,   ///< a note or marker (channel = a code of the caller's choosing)
};

/// Record flag bits (byte 1 of a record header).
enum RecordFlag : std::uint8_t {
  /// This record is a fragment and the next record continues it (same kind, channel, time).
  kRecordMore = 1u << 0,
  /// This record continues the previous one (it is the second or a later fragment).
  kRecordContinues = 1u << 1,
};

enum class EdgeKind : std::uint8_t { kRising = 0, kFalling = 1 };
enum class EdgeSource : std::uint8_t {
  kGpio = 0,       ///< a camera/event GPIO line
  kPpsGpio = 1,    ///< PPS through a GPIO line
  kPpsKernel = 2,  ///< PPS through /dev/ppsN (t_source_ns is CLOCK_REALTIME)
};

enum class BlobKind : std::uint16_t {
  kConfig = 1,       ///< georefd.toml
  kCalibration = 2,  ///< calibration.json
  kOther = 3,
};

/// A GPIO/PPS edge as the HAL delivered it (hal::EdgeEvent, hal::PpsPulse).
struct EdgeRecord {
  std::uint16_t line = 0;  ///< the recorder's line id (the daemon's numbering)
  EdgeKind edge = EdgeKind::kRising;
  EdgeSource source = EdgeSource::kGpio;
  std::uint8_t flags = 0;            ///< hal EdgeFlag / PpsFlag bits, as given
  std::uint64_t sequence = 0;        ///< the source's edge/pulse number
  DurationNs t_kernel_ns = 0;        ///< the edge on CLOCK_MONOTONIC (kernel stamp or converted)
  DurationNs t_source_ns = 0;        ///< the stamp as the source gave it (realtime for kernel PPS)
  DurationNs t_read_ns = 0;          ///< host CLOCK_MONOTONIC of the read (the record's time)
  std::uint32_t uncertainty_ns = 0;  ///< bound on a conversion error (0: none)

  friend bool operator==(const EdgeRecord&, const EdgeRecord&) = default;
};

// --- CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, init and final xor 0xFFFFFFFF) -------

/// Continues a CRC-32C: crc32c_update(0, ...) starts one; pass the previous result to continue.
/// crc32c("123456789") == 0xE3069283 (the published check value).
std::uint32_t crc32c_update(std::uint32_t crc, const void* data, std::size_t length) noexcept;
inline std::uint32_t crc32c(const void* data, std::size_t length) noexcept {
  return crc32c_update(0, data, length);
}
/// The same from a table, a byte at a time: the reference that crc32c_update() matches, and what
/// it runs where the CPU has no CRC-32C instruction (x86-64 without SSE4.2, ARMv8 without CRC).
std::uint32_t crc32c_update_bytewise(std::uint32_t crc, const void* data,
                                     std::size_t length) noexcept;
/// Whether crc32c_update() runs the CPU's instruction (SSE4.2 crc32, ARMv8 crc32c*).
bool crc32c_uses_cpu_instruction() noexcept;

// --- Little-endian helpers (shared by writer and reader) ----------------------------------------

inline void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_u64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_i64(std::uint8_t* p, std::int64_t v) noexcept {
  put_u64(p, static_cast<std::uint64_t>(v));
}
inline std::uint16_t get_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline std::uint64_t get_u64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline std::int64_t get_i64(const std::uint8_t* p) noexcept {
  return static_cast<std::int64_t>(get_u64(p));
}

}  // namespace georef::firmware::rec
