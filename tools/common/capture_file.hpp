// Reading receiver captures: a plain byte file, or the UDP/TCP payloads of a pcap or pcapng file
// (Ethernet, Linux cooked SLL/SLL2 or raw IP link layers; IPv4 and IPv6, VLAN tags). TCP payloads
// are taken in capture order without reassembly: a retransmitted segment appears twice, which the
// decoders treat as duplicated bytes.
//
// A damaged pcap/pcapng (cut off inside a packet by a killed tcpdump or a full disk, or a record
// whose length cannot be right) is read up to the damage: every complete packet before it is kept
// and the damage is reported in Capture::damage, never thrown, so that the callers decode what
// the file still holds.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace georef::tools {

struct CaptureChunk {
  std::int64_t t_capture_ns = 0;  ///< capture timestamp (0 for plain files)
  std::uint16_t src_port = 0;     ///< 0 for plain files
  std::uint16_t dst_port = 0;
  bool tcp = false;
  std::vector<std::uint8_t> bytes;
};

/// Where a pcap/pcapng stopped being readable. Reading stops there: after a bad length nothing
/// says where the next record starts.
struct CaptureDamage {
  std::size_t offset = 0;          ///< byte offset of the damaged record (pcap) or block (pcapng)
  std::size_t packets_before = 0;  ///< complete packets read before it (all kept)
  std::size_t bytes_unread = 0;    ///< from `offset` to the end of the file
  std::string what;                ///< what was wrong, e.g. "the file ends inside it"
};

struct Capture {
  enum class Kind { kRaw, kPcap, kPcapng } kind = Kind::kRaw;
  std::vector<CaptureChunk> chunks;     ///< in capture order; one chunk for a plain file
  std::size_t packets = 0;              ///< packets read (pcap/pcapng)
  std::size_t packets_skipped = 0;      ///< packets without a UDP/TCP payload we can read
  std::optional<CaptureDamage> damage;  ///< set if the file is damaged (the packets before kept)
};

class CaptureError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads `path`; pcap/pcapng are recognised by their magic numbers, anything else is raw bytes.
/// `port` (if non-zero) keeps only packets from or to that UDP/TCP port. Throws CaptureError only
/// when nothing can be read (unreadable file, truncated pcap file header); damage further on is
/// reported in Capture::damage.
Capture read_capture(const std::string& path, std::uint16_t port = 0);

/// The damage in one line, without the file's name and newline: "damaged at byte N (after packet
/// K): WHAT; the K packets before it are read, the last B bytes are not".
std::string describe_damage(const CaptureDamage& damage);

/// True if the file starts with a pcap or pcapng magic number (false if unreadable or shorter).
bool is_packet_capture(const std::string& path);

/// All payload bytes in capture order.
std::vector<std::uint8_t> concatenated(const Capture& capture);

}  // namespace georef::tools
