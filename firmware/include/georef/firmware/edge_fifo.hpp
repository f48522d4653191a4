// The replay twin of the GPIO edge input: edges arrive as text lines on a FIFO (or pipe, pty),
// written by a stream player (tools/player) or a test:
//   edge <line> <rise|fall> <t_mono_ns>\n
// t_mono_ns is the edge on this machine's CLOCK_MONOTONIC, as the kernel would stamp it in the
// interrupt handler; the writer computes it, so the pipe's latency does not move the edge. One
// FIFO may carry several lines (camera and PPS); each consumer takes its own line number.
// Fixed memory: one line buffer; a line longer than it, or malformed, is counted and skipped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "georef/hal/fd_stream.hpp"

namespace georef::firmware {

struct FifoEdge {
  unsigned int line = 0;
  bool rising = true;
  std::int64_t t_mono_ns = 0;  ///< the edge (writer's stamp)
  std::int64_t t_read_ns = 0;  ///< when the daemon read it
};

struct EdgeFifoCounters {
  std::uint64_t lines = 0;      ///< well-formed edge lines
  std::uint64_t malformed = 0;  ///< lines that did not parse (skipped)
  std::uint64_t too_long = 0;   ///< lines longer than the buffer (skipped)
};

/// Parses one line (without its newline). Pure; for the reader and the tests.
bool parse_edge_line(const char* text, std::size_t length, FifoEdge& out);

class EdgeFifo {
 public:
  static constexpr std::size_t kLineBytes = 128;

  /// Opens the FIFO for reading (created by the writer or beforehand; a FIFO without a writer has
  /// nothing to read). Reopens by path when the writer leaves.
  bool open(const std::string& path);
  hal::FdStream& stream() { return stream_; }
  const hal::FdStream& stream() const { return stream_; }

  /// Reads what is there and calls on_edge(const FifoEdge&) per complete line. Returns false when
  /// the stream is down or ended (maintain() it).
  template <typename OnEdge>
  bool service(OnEdge&& on_edge) {
    std::uint8_t buf[512];
    for (;;) {
      const hal::ReadResult r = stream_.read(buf, sizeof buf);
      if (r.status != hal::ReadStatus::kData) return r.status == hal::ReadStatus::kWouldBlock;
      for (std::size_t i = 0; i < r.bytes; ++i) {
        FifoEdge edge;
        if (take(static_cast<char>(buf[i]), edge)) {
          edge.t_read_ns = r.t_mono_ns;
          on_edge(edge);
        }
      }
    }
  }

  const EdgeFifoCounters& counters() const { return counters_; }

 private:
  bool take(char c, FifoEdge& out);

  hal::FdStream stream_{hal::FdOptions{false, 0, {}, &hal::monotonic_ns}};
  char line_[kLineBytes] = {};
  std::size_t length_ = 0;
  bool overflow_ = false;
  EdgeFifoCounters counters_;
};

}  // namespace georef::firmware
