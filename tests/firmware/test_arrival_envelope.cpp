// The lower envelope of the delivery delay (firmware/src/arrival_envelope.hpp): the minimum over
// the last 4 s of reads, buckets leaving the span as time goes on.
#include "arrival_envelope.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace georef::firmware {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(ArrivalEnvelope, EmptyUntilTheFirstRead) {
  ArrivalEnvelope e;
  std::int64_t offset = 0;
  EXPECT_FALSE(e.min_offset(10'000 * kMs, &offset));
  e.add(10'000 * kMs, -5);
  ASSERT_TRUE(e.min_offset(10'000 * kMs, &offset));
  EXPECT_EQ(offset, -5);
}

TEST(ArrivalEnvelope, SmallestOffsetOfTheLastFourSeconds) {
  ArrivalEnvelope e;
  // Host - GPS clock difference 1e18 ns (negative, as on a real machine), latencies 20..29 ms
  // read every 5 ms; one read at 21.5 s was prompt right on arrival (latency 18 ms).
  const std::int64_t clocks = -1'000'000'000'000'000'000;
  for (std::int64_t t = 20'000 * kMs; t < 24'000 * kMs; t += 5 * kMs) {
    e.add(t, clocks + (20 + (t / kMs) % 10) * kMs);
  }
  e.add(21'500 * kMs, clocks + 18 * kMs);
  std::int64_t offset = 0;
  ASSERT_TRUE(e.min_offset(23'999 * kMs, &offset));
  EXPECT_EQ(offset, clocks + 18 * kMs);
  // 4 s after its bucket began (21.5 s -> bucket [21.5, 21.75)), the 18 ms read has left the
  // span: the smallest of the later reads (20 ms) is the envelope.
  ASSERT_TRUE(e.min_offset(25'750 * kMs, &offset));
  EXPECT_EQ(offset, clocks + 20 * kMs);
  // Nothing read for 4 s: no envelope (the daemon then reads promptly, as without it).
  EXPECT_FALSE(e.min_offset(28'000 * kMs, &offset));
}

TEST(ArrivalEnvelope, ABucketIsReusedForItsNewPeriodNotMerged) {
  ArrivalEnvelope e;
  e.add(0, 100);
  // 16 buckets later the same slot: the old minimum (100) must not survive into the new period.
  e.add(ArrivalEnvelope::kBuckets * ArrivalEnvelope::kBucketNs, 500);
  std::int64_t offset = 0;
  ASSERT_TRUE(e.min_offset(ArrivalEnvelope::kBuckets * ArrivalEnvelope::kBucketNs, &offset));
  EXPECT_EQ(offset, 500);
}

}  // namespace
}  // namespace georef::firmware
