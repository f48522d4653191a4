#include "georef/core/decode/stream_counters.hpp"

#include <algorithm>

namespace georef::core::decode {

StreamCounters stream_counters(const MultiDecoder& decoders) {
  StreamCounters out;
  // Which decoders found the stream, and which of them carry it (emitted records). A decoder
  // dropped by `auto` stopped being fed at the lock: its counters stopped too and are not the
  // port's.
  bool found[MultiDecoder::kMaxDecoders] = {};
  bool carries[MultiDecoder::kMaxDecoders] = {};
  bool any_found = false, any_carries = false, any_active = false;
  std::uint64_t in_frames = 0, min_skipped = 0;
  std::size_t max_buffered = 0;
  for (std::size_t i = 0; i < decoders.size(); ++i) {
    if (!decoders.active(i)) continue;
    const Decoder& d = decoders.decoder(i);
    const DecoderCounters& k = d.counters();
    out.bytes = std::max(out.bytes, k.bytes_in);  // every decoder still fed has had every byte
    min_skipped = any_active ? std::min(min_skipped, k.bytes_skipped) : k.bytes_skipped;
    any_active = true;
    if (k.frames_accepted == 0) continue;
    found[i] = any_found = true;
    carries[i] = k.records > 0;
    any_carries = any_carries || carries[i];
    in_frames += k.bytes_in_frames;
    max_buffered = std::max(max_buffered, d.buffered());
  }
  if (!any_found) {
    for (std::size_t i = 0; i < decoders.size(); ++i) {
      if (decoders.active(i))
        out.checksum_failures += decoders.decoder(i).counters().checksum_failures;
    }
    out.bytes_skipped = min_skipped;
    return out;
  }
  for (std::size_t i = 0; i < decoders.size(); ++i) {
    if (!(any_carries ? carries[i] : found[i])) continue;
    const DecoderCounters& k = decoders.decoder(i).counters();
    out.protocols[out.protocol_count++] = decoders.decoder(i).protocol();
    out.frames += k.frames_accepted;
    out.checksum_failures += k.checksum_failures;
  }
  // The frames of the decoders that found the stream are disjoint parts of it (each validates its
  // own by checksum); what none of them took, and no decoder is still holding, is garbage. Never
  // more than the least any one decoder skipped.
  const std::uint64_t taken = in_frames + max_buffered;
  out.bytes_skipped = out.bytes > taken ? std::min(out.bytes - taken, min_skipped) : 0;
  return out;
}

std::size_t format_protocols(const StreamCounters& counters, char* out, std::size_t capacity) {
  if (capacity == 0) return 0;
  std::size_t n = 0;
  auto put = [&](const char* text) {
    for (; *text != '\0' && n + 1 < capacity; ++text) out[n++] = *text;
  };
  if (counters.protocol_count == 0) put("none");
  for (std::size_t i = 0; i < counters.protocol_count; ++i) {
    if (i > 0) put("+");
    put(to_string(counters.protocols[i]));
  }
  out[n] = '\0';
  return n;
}

}  // namespace georef::core::decode
