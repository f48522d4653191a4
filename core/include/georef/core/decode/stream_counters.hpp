// The counters of one port as the daemon's status line shows them: those of the decoder(s) that
// carry the navigation, not of every decoder the port was configured with. On a u-blox port the
// NMEA decoder sees every UBX byte as garbage (and UBX every NMEA byte), so neither decoder's own
// "bytes skipped" is the port's, and the counters of a decoder that found nothing say nothing.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "georef/core/decode/multi_decoder.hpp"

namespace georef::core::decode {

struct StreamCounters {
  /// The decoders counted: those still fed that emitted records; before any record, those that
  /// accepted frames; before any frame, none (protocol_count 0).
  std::array<Protocol, MultiDecoder::kMaxDecoders> protocols{};
  std::size_t protocol_count = 0;
  std::uint64_t bytes = 0;   ///< bytes fed to the port's decoders
  std::uint64_t frames = 0;  ///< frames accepted by the decoders counted
  /// Checksum failures of the decoders counted; before any frame, of every decoder still fed (a
  /// port whose every frame fails must say so).
  std::uint64_t checksum_failures = 0;
  /// Bytes in no frame accepted by any decoder still fed (the port's garbage): the NMEA of a
  /// u-blox port is not skipped because the UBX decoder skips it.
  std::uint64_t bytes_skipped = 0;
};

/// The counters of `decoders` (DecoderSet::decoders()) right now.
StreamCounters stream_counters(const MultiDecoder& decoders);

/// "ubx", "ubx+nmea", "none" into `out` (NUL-terminated, cut to fit); returns the length written.
std::size_t format_protocols(const StreamCounters& counters, char* out, std::size_t capacity);

}  // namespace georef::core::decode
