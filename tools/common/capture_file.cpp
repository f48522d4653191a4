#include "common/capture_file.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <span>
#include <utility>

namespace georef::tools {
namespace {

// Link-layer types (tcpdump.org/linktypes.html).
constexpr std::uint32_t kLinkEthernet = 1;
constexpr std::uint32_t kLinkRaw = 101;
constexpr std::uint32_t kLinkLinuxSll = 113;
constexpr std::uint32_t kLinkIpv4 = 228;
constexpr std::uint32_t kLinkIpv6 = 229;
constexpr std::uint32_t kLinkLinuxSll2 = 276;

using Bytes = std::span<const std::uint8_t>;

struct Reader {
  Bytes data;
  bool swap = false;
  std::uint32_t u32(std::size_t at) const {
    std::uint32_t v;
    std::memcpy(&v, data.data() + at, 4);
    return swap ? __builtin_bswap32(v) : v;
  }
  std::uint16_t u16(std::size_t at) const {
    std::uint16_t v;
    std::memcpy(&v, data.data() + at, 2);
    return swap ? __builtin_bswap16(v) : v;
  }
};

std::uint16_t be16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] << 8 | p[1]);
}

// Extracts the UDP/TCP payload of one packet; false when the packet carries none we can read.
bool transport_payload(const std::uint8_t* p, std::size_t n, std::uint32_t link,
                       CaptureChunk& out) {
  std::uint16_t ethertype = 0;
  std::size_t off = 0;
  switch (link) {
    case kLinkEthernet:
      if (n < 14) return false;
      ethertype = be16(p + 12);
      off = 14;
      while ((ethertype == 0x8100 || ethertype == 0x88A8) && n >= off + 4) {  // VLAN tags
        ethertype = be16(p + off + 2);
        off += 4;
      }
      break;
    case kLinkLinuxSll:
      if (n < 16) return false;
      ethertype = be16(p + 14);
      off = 16;
      break;
    case kLinkLinuxSll2:
      if (n < 20) return false;
      ethertype = be16(p);
      off = 20;
      break;
    case kLinkRaw:
    case kLinkIpv4:
    case kLinkIpv6:
      if (n < 1) return false;
      ethertype = (p[0] >> 4) == 6 ? 0x86DD : 0x0800;
      break;
    default:
      return false;
  }
  std::uint8_t protocol = 0;
  std::size_t ip_end = n;
  if (ethertype == 0x0800) {
    if (n < off + 20) return false;
    const std::size_t ihl = static_cast<std::size_t>(p[off] & 0x0F) * 4;
    const std::size_t total = be16(p + off + 2);
    if ((be16(p + off + 6) & 0x1FFF) != 0) return false;  // a later IP fragment
    protocol = p[off + 9];
    ip_end = std::min(n, off + total);
    off += ihl;
  } else if (ethertype == 0x86DD) {
    if (n < off + 40) return false;
    protocol = p[off + 6];
    ip_end = std::min(n, off + 40 + be16(p + off + 4));
    off += 40;
  } else {
    return false;
  }
  if (protocol == 17) {  // UDP
    if (ip_end < off + 8) return false;
    out.src_port = be16(p + off);
    out.dst_port = be16(p + off + 2);
    out.tcp = false;
    off += 8;
  } else if (protocol == 6) {  // TCP
    if (ip_end < off + 20) return false;
    out.src_port = be16(p + off);
    out.dst_port = be16(p + off + 2);
    out.tcp = true;
    off += static_cast<std::size_t>(p[off + 12] >> 4) * 4;
  } else {
    return false;
  }
  if (off >= ip_end) return false;
  out.bytes.assign(p + off, p + ip_end);
  return true;
}

void add_packet(Capture& cap, const std::uint8_t* p, std::size_t n, std::uint32_t link,
                std::int64_t t_ns, std::uint16_t port) {
  ++cap.packets;
  CaptureChunk chunk;
  chunk.t_capture_ns = t_ns;
  if (!transport_payload(p, n, link, chunk) ||
      (port != 0 && chunk.src_port != port && chunk.dst_port != port)) {
    ++cap.packets_skipped;
    return;
  }
  cap.chunks.push_back(std::move(chunk));
}

// Reading stops at the first damage: after a bad length nothing says where the next record
// starts. What was read before it is kept.
void stop_at_damage(Capture& cap, std::size_t at, std::size_t size, std::string what) {
  cap.damage = CaptureDamage{at, cap.packets, size - at, std::move(what)};
}

std::string of_bytes(std::size_t have, std::size_t need) {
  return "(" + std::to_string(have) + " of " + std::to_string(need) + " bytes)";
}

// libpcap refuses a record longer than this whatever the file's snapshot length says
// (MAXIMUM_SNAPLEN): a longer one is a damaged length, not a packet.
constexpr std::size_t kMaxSnaplen = 262144;

void read_pcap(const std::string& path, Bytes d, Capture& cap, std::uint16_t port) {
  Reader r{d};
  const std::uint32_t magic = r.u32(0);
  bool nanos = false;
  if (magic == 0xA1B2C3D4 || magic == 0xA1B23C4D) {
    nanos = magic == 0xA1B23C4D;
  } else {
    r.swap = true;
    nanos = r.u32(0) == 0xA1B23C4D;
  }
  if (d.size() < 24) throw CaptureError(path + ": pcap header truncated");
  const std::size_t snaplen = r.u32(16);
  const std::size_t max_caplen = std::max(snaplen, kMaxSnaplen);
  const std::uint32_t link = r.u32(20);
  std::size_t at = 24;
  while (at < d.size()) {
    const std::size_t left = d.size() - at;
    if (left < 16) {
      return stop_at_damage(cap, at, d.size(),
                            "the file ends inside a record header " + of_bytes(left, 16));
    }
    const std::int64_t sec = r.u32(at), frac = r.u32(at + 4);
    const std::size_t caplen = r.u32(at + 8);
    if (caplen > max_caplen) {
      return stop_at_damage(cap, at, d.size(),
                            "bad record length " + std::to_string(caplen) +
                                " (the snapshot length is " + std::to_string(snaplen) + ")");
    }
    if (caplen > left - 16) {
      return stop_at_damage(cap, at, d.size(),
                            "the file ends inside the record " + of_bytes(left - 16, caplen));
    }
    add_packet(cap, d.data() + at + 16, caplen, link,
               sec * 1'000'000'000 + frac * (nanos ? 1 : 1000), port);
    at += 16 + caplen;
  }
}

// Why the block at `at` (of `left` bytes to the end of the file) cannot be read; empty if it can.
std::string pcapng_block_damage(const Reader& r, std::size_t at, std::size_t left) {
  const std::size_t length = r.u32(at + 4);
  if (length < 12 || length % 4 != 0) return "bad block length " + std::to_string(length);
  if (length > left) return "the file ends inside the block " + of_bytes(left, length);
  // Every block repeats its length at its end: a length that was damaged does not match.
  const std::size_t trailer = r.u32(at + length - 4);
  if (trailer != length) {
    return "block length " + std::to_string(length) +
           " differs from its copy at the block's end (" + std::to_string(trailer) + ")";
  }
  if (r.u32(at) == 6 && length >= 32) {  // enhanced packet: 28 header bytes, data, ..., trailer
    const std::size_t caplen = r.u32(at + 20);
    if (32 + caplen > length) {
      return "packet length " + std::to_string(caplen) + " does not fit its block of " +
             std::to_string(length) + " bytes";
    }
  }
  return {};
}

void read_pcapng(Bytes d, Capture& cap, std::uint16_t port) {
  Reader r{d};
  std::vector<std::uint32_t> links;  // per interface of the current section
  std::size_t at = 0;
  while (at < d.size()) {
    const std::size_t left = d.size() - at;
    if (left < 12) {
      return stop_at_damage(cap, at, d.size(),
                            "the file ends inside a block header " + of_bytes(left, 12));
    }
    std::uint32_t raw_type;
    std::memcpy(&raw_type, d.data() + at, 4);
    if (raw_type == 0x0A0D0D0A) {  // same in both byte orders
      // Section header: its byte-order magic decides the endianness of the section.
      std::uint32_t bom;
      std::memcpy(&bom, d.data() + at + 8, 4);
      if (bom != 0x1A2B3C4D && bom != 0x4D3C2B1A) {
        return stop_at_damage(cap, at, d.size(), "section header with a bad byte-order magic");
      }
      r.swap = bom == 0x4D3C2B1A;
    }
    if (std::string damage = pcapng_block_damage(r, at, left); !damage.empty()) {
      return stop_at_damage(cap, at, d.size(), std::move(damage));
    }
    const std::uint32_t type = r.u32(at);
    const std::size_t length = r.u32(at + 4);
    if (type == 0x0A0D0D0A) {
      links.clear();
    } else if (type == 1 && length >= 20) {  // interface description
      links.push_back(r.u16(at + 8));
    } else if (type == 6 && length >= 32) {  // enhanced packet
      const std::uint32_t iface = r.u32(at + 8);
      const std::uint64_t ts = (static_cast<std::uint64_t>(r.u32(at + 12)) << 32) | r.u32(at + 16);
      const std::size_t caplen = r.u32(at + 20);
      const std::uint32_t link = iface < links.size() ? links[iface] : kLinkEthernet;
      // Default timestamp resolution: microseconds (if_tsresol not read).
      add_packet(cap, d.data() + at + 28, caplen, link, static_cast<std::int64_t>(ts) * 1000, port);
    } else if (type == 3 && length >= 16) {  // simple packet
      const std::size_t caplen = length - 16;
      add_packet(cap, d.data() + at + 12, caplen, links.empty() ? kLinkEthernet : links[0], 0,
                 port);
    }
    at += length;
  }
}

}  // namespace

namespace {
bool is_packet_magic(std::uint32_t magic) {
  return magic == 0xA1B2C3D4 || magic == 0xD4C3B2A1 || magic == 0xA1B23C4D || magic == 0x4D3CB2A1 ||
         magic == 0x0A0D0D0A;
}
}  // namespace

bool is_packet_capture(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint32_t magic = 0;
  if (!in.read(reinterpret_cast<char*>(&magic), 4)) return false;
  return is_packet_magic(magic);
}

namespace {

// A packet capture is mapped, not read: its payloads are copied out once, into the chunks,
// with no zero-filled buffer and no second copy of the file (100 MB pcap: 0.7 s before, most of it
// page faults and memset).
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw CaptureError(path + ": cannot open for reading");
    struct stat st {};
    void* p = MAP_FAILED;
    if (::fstat(fd_, &st) == 0) {
      size_ = static_cast<std::size_t>(st.st_size);
      if (size_ == 0) return;
      p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
    }
    if (p == MAP_FAILED) {
      ::close(fd_);  // the destructor does not run for a constructor that throws
      throw CaptureError(path + ": cannot map for reading");
    }
    data_ = static_cast<const std::uint8_t*>(p);
    ::madvise(p, size_, MADV_SEQUENTIAL);
  }
  ~MappedFile() {
    if (data_ != nullptr) ::munmap(const_cast<std::uint8_t*>(data_), size_);
    if (fd_ >= 0) ::close(fd_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  [[nodiscard]] Bytes bytes() const { return {data_, size_}; }

 private:
  int fd_ = -1;
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace

Capture read_capture(const std::string& path, std::uint16_t port) {
  Capture cap;
  if (is_packet_capture(path)) {
    const MappedFile file(path);
    const Bytes d = file.bytes();
    // The magic was there when is_packet_capture looked: a pipe (nothing to map) or a file cut
    // since then has none now.
    if (d.size() < 4) throw CaptureError(path + ": not a regular capture file (nothing to map)");
    std::uint32_t magic;
    std::memcpy(&magic, d.data(), 4);
    if (magic == 0x0A0D0D0A) {
      cap.kind = Capture::Kind::kPcapng;
      read_pcapng(d, cap, port);
    } else {
      cap.kind = Capture::Kind::kPcap;
      read_pcap(path, d, cap, port);
    }
    return cap;
  }
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw CaptureError(path + ": cannot open for reading");
  const std::streamoff length = in.tellg();
  std::vector<std::uint8_t> d(length > 0 ? static_cast<std::size_t>(length) : 0);
  in.seekg(0);
  if (!d.empty() && !in.read(reinterpret_cast<char*>(d.data()), length)) {
    throw CaptureError(path + ": read failed");
  }
  cap.chunks.push_back(CaptureChunk{0, 0, 0, false, std::move(d)});
  return cap;
}

std::string describe_damage(const CaptureDamage& damage) {
  return "damaged at byte " + std::to_string(damage.offset) + " (after packet " +
         std::to_string(damage.packets_before) + "): " + damage.what + "; the " +
         std::to_string(damage.packets_before) + " packets before it are read, the last " +
         std::to_string(damage.bytes_unread) + " bytes are not";
}

std::vector<std::uint8_t> concatenated(const Capture& capture) {
  std::vector<std::uint8_t> out;
  for (const auto& c : capture.chunks) out.insert(out.end(), c.bytes.begin(), c.bytes.end());
  return out;
}

}  // namespace georef::tools
