// The lower envelope of the receiver's delivery delay, for georefd's quiet prompt windows.
//
// For each solution read promptly, offset = (host CLOCK_MONOTONIC time of the read, ns) - (its
// time of validity, GPS ns): its latency plus the (constant, unknown) difference of the two
// clocks. The smallest offset of the last kBuckets * kBucketNs of reads says how early a solution
// of time of validity t can be read at the soonest: t + min offset. Buckets of fixed length keep
// it O(1) and allocation-free; a bucket older than the span no longer counts, so that a change of
// the latency (or a jump of the receiver's time) is followed within the span. Over the 4 s span
// the host clock drifts from GPS time by at most max_drift (500 ppm) x 4 s = 2 ms, which the
// caller's margin covers.
#pragma once

#include <array>
#include <cstdint>

namespace georef::firmware {

class ArrivalEnvelope {
 public:
  static constexpr int kBuckets = 16;
  static constexpr std::int64_t kBucketNs = 250'000'000;  ///< 16 x 250 ms: the last 4 s

  /// One prompt read: read at host time `read_mono_ns` (>= 0), offset as above (ns).
  void add(std::int64_t read_mono_ns, std::int64_t offset_ns) {
    const std::int64_t id = read_mono_ns / kBucketNs;
    Bucket& b = buckets_[static_cast<std::size_t>(id % kBuckets)];
    if (!b.used || b.id != id) {
      b = Bucket{id, offset_ns, true};
    } else if (offset_ns < b.min_offset_ns) {
      b.min_offset_ns = offset_ns;
    }
  }

  /// The smallest offset of the reads within the span before `now_mono_ns`; false when none.
  [[nodiscard]] bool min_offset(std::int64_t now_mono_ns, std::int64_t* offset_ns) const {
    const std::int64_t now_id = now_mono_ns / kBucketNs;
    bool found = false;
    for (const Bucket& b : buckets_) {
      if (!b.used || b.id > now_id || b.id <= now_id - kBuckets) continue;
      if (!found || b.min_offset_ns < *offset_ns) *offset_ns = b.min_offset_ns;
      found = true;
    }
    return found;
  }

 private:
  struct Bucket {
    std::int64_t id = 0;
    std::int64_t min_offset_ns = 0;
    bool used = false;
  };
  std::array<Bucket, kBuckets> buckets_{};
};

}  // namespace georef::firmware
