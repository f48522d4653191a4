// The byte-stream interface every receiver input goes through: serial port, pty, pipe, FIFO,
// file, stdin, TCP connection or UDP socket. Reads never block; the caller polls poll_fd() in its
// one event loop and calls read() when it is readable, and maintain() on every loop turn so that a
// device that went away is reopened on schedule.
#pragma once

#include <georef/hal/clock.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace georef::hal {

enum class ReadStatus : std::uint8_t {
  kData,        ///< `bytes` > 0 bytes were read
  kWouldBlock,  ///< nothing to read now (poll again)
  kEnd,         ///< end of a file or of a pipe whose writer left; the stream stays ended
  kDown,        ///< the device is gone or failed; maintain() reopens it with back-off
};

struct ReadResult {
  ReadStatus status = ReadStatus::kWouldBlock;
  std::size_t bytes = 0;
  /// CLOCK_MONOTONIC (or the injected clock) when read() returned: the host time of the chunk.
  DurationNs t_mono_ns = 0;
};

enum class StreamState : std::uint8_t {
  kClosed,  ///< never opened, or closed by the owner
  kOpen,
  kDown,   ///< lost; a reopen is scheduled (or the stream does not reopen: see can_reopen)
  kEnded,  ///< end of data reached (files, pipes)
};

struct StreamCounters {
  std::uint64_t bytes = 0;            ///< bytes delivered
  std::uint64_t reads = 0;            ///< read() calls that delivered bytes
  std::uint64_t empty_reads = 0;      ///< read() calls that found nothing (spurious wake-ups)
  std::uint64_t errors = 0;           ///< failed reads and failed open attempts
  std::uint64_t hangups = 0;          ///< the device went away while open
  std::uint64_t reopen_attempts = 0;  ///< open attempts made by maintain()
  std::uint64_t reopens = 0;          ///< of those, the successful ones
  /// Units of input the source knows were lost before they reached read(): a gap in the byte
  /// stream. UDP: datagrams the kernel dropped (receive buffer full; SO_RXQ_OVFL), counted when
  /// the next datagram is read. 0 for sources that cannot tell (serial, fd, TCP: a TCP drop is a
  /// hang-up, its lost bytes unknown).
  std::uint64_t input_drops = 0;
};

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  ByteStream() = default;
  ByteStream(const ByteStream&) = delete;
  ByteStream& operator=(const ByteStream&) = delete;

  /// Reads up to `cap` bytes without blocking.
  virtual ReadResult read(std::uint8_t* buf, std::size_t cap) = 0;
  /// The descriptor to poll for POLLIN, or -1 while the stream is not open. It can change after
  /// a reopen: re-read it when maintain() returns true.
  virtual int poll_fd() const = 0;
  /// Reopens a lost device when its back-off wait has passed at `now_mono_ns`. Returns true if
  /// the stream was reopened (the poll descriptor changed). Never sleeps.
  virtual bool maintain(DurationNs now_mono_ns) = 0;
  /// When maintain() should next be called (for the poll timeout), or -1 if nothing is due.
  virtual DurationNs next_maintenance_ns() const = 0;

  virtual StreamState state() const = 0;
  virtual const StreamCounters& counters() const = 0;
  /// The last failure as one line "device: operation: reason" (empty if none).
  virtual const std::string& last_error() const = 0;
  /// The device path or label given at open.
  virtual const std::string& name() const = 0;
};

}  // namespace georef::hal
