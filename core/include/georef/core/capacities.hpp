// Every capacity of the core, in one place. The core allocates nothing after initialisation, so
// these numbers are the whole of its memory; docs/performance.md lists the resulting state size
// (bench_core prints it) against the budget of 512 KiB.
#pragma once

#include <cstddef>

namespace georef::core::capacity {

/// Navigation samples kept for interpolation: 2048 = 10.2 s at 200 Hz, 20 s at 100 Hz. An event
/// whose mid-exposure time has already left the ring is emitted flagged "late", never guessed.
inline constexpr std::size_t kNavHistorySamples = 2048;

/// Camera events waiting for the navigation to bracket them: 64 = 32 s at 2 exposures per second,
/// far beyond the latency of any receiver. What happens when it is full is
/// GeoreferencerConfig::queue_full_policy, and it is counted.
inline constexpr std::size_t kPendingEvents = 64;

/// (PPS edge, GPS second) pairs the clock model fits over: 64 s of a 1 Hz PPS.
inline constexpr std::size_t kClockWindowPairs = 64;

/// Leap-second transitions the UTC conversion knows: the 18 built into utc.cpp (1981 to 2017) and
/// room for 14 more from receivers. Leap seconds are to be discontinued by 2035 (CGPM 2022).
inline constexpr std::size_t kLeapSecondTransitions = 32;

/// Longest frame a receiver decoder buffers, bytes. Covers every message the decoders read
/// (the longest, NovAtel INSPVAX / Applanix Group 1-6 / UBX NAV-PVT, are under 200 bytes) and
/// most others; a longer frame is skipped and counted as oversize.
inline constexpr std::size_t kDecoderFrameBytes = 4096;

/// GPIO edge events queued per line between the HAL's service() and the event loop: 64 = 32 s of
/// a 2 Hz camera with both edges, far longer than one event-loop turn. When full, the newest edge
/// is rejected and counted, so that the queue stays in time order.
inline constexpr std::size_t kEdgeQueueEvents = 64;

/// Records of one epoch held off the receiver's time line until the next epoch confirms or
/// refutes a jump (decode::TimeLineGate): 32, where an NMEA epoch has about ten timed sentences
/// and the binary protocols two to four messages. Beyond it the epoch's further records are
/// dropped and counted.
inline constexpr std::size_t kHeldRecords = 32;

}  // namespace georef::core::capacity
