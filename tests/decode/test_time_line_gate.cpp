// The time-line gate: one epoch with a wrong week is dropped; a real jump of the receiver's time
// is believed once the next epoch continues it; gaps in the stream are not jumps.
#include <gtest/gtest.h>

#include <vector>

#include "georef/core/decode/time_line_gate.hpp"

namespace georef::core::decode {
namespace {

constexpr DurationNs k10Hz_ns = 100 * kNsPerMillisecond;
const GpsTime kT0 = GpsTime::from_ns(2300 * kNsPerWeek + 3600 * kNsPerSecond);

struct Passed {
  GpsTime t_gps;
  std::int64_t t_arrival_mono_ns;
  bool starts_new_line;
  std::uint32_t message_id;
};

class Collect : public TimedRecordSink {
 public:
  void on_gated_record(const NavRecord& r, std::int64_t t_arrival_mono_ns,
                       bool starts_new_line) override {
    passed.push_back({r.t_gps, t_arrival_mono_ns, starts_new_line, r.message_id});
  }
  std::vector<Passed> passed;
};

NavRecord record(GpsTime t, std::uint32_t message_id = 1) {
  NavRecord r;
  r.t_gps = t;
  r.time_valid = true;
  r.message_id = message_id;
  return r;
}

// A 10 Hz receiver whose bytes arrive 30 ms after each epoch; epoch k's host time is 30 ms + k
// 100 ms on a monotonic clock that started at 1 s.
std::int64_t arrival(std::int64_t k) {
  return kNsPerSecond + 30 * kNsPerMillisecond + k * k10Hz_ns;
}

TimeLineGate configured(bool arrival_known = true) {
  TimeLineGate gate;
  TimeLineGateConfig config;
  config.arrival_times_known = arrival_known;
  EXPECT_TRUE(gate.configure(config).ok());
  return gate;
}

TEST(TimeLineGate, OneEpochAWeekOffIsDroppedWithItsCompanionMessages) {
  for (const bool arrival_known : {true, false}) {
    for (const std::int64_t weeks : {1, -1}) {
      auto gate = configured(arrival_known);
      Collect sink;
      for (std::int64_t k = 0; k < 10; ++k) {
        const GpsTime t = kT0 + k * k10Hz_ns + (k == 5 ? weeks * kNsPerWeek : 0);
        gate.on_record(record(t, 1), arrival(k), sink);  // e.g. position
        gate.on_record(record(t, 2), arrival(k), sink);  // e.g. attitude, same epoch
      }
      ASSERT_EQ(sink.passed.size(), 18u) << arrival_known << weeks;
      for (const Passed& p : sink.passed) {
        EXPECT_FALSE(p.starts_new_line);
        EXPECT_NE(p.t_gps, kT0 + 5 * k10Hz_ns + weeks * kNsPerWeek);
      }
      EXPECT_EQ(gate.counters().held_epochs, 1u);
      EXPECT_EQ(gate.counters().dropped_records, 2u);
      EXPECT_EQ(gate.counters().confirmed_jumps, 0u);
    }
  }
}

TEST(TimeLineGate, ARealJumpIsReleasedOneEpochLateMarkedOnce) {
  // The receiver's time jumps forward by 100 s (host time moves 100 ms) and stays on its new line.
  auto gate = configured();
  Collect sink;
  for (std::int64_t k = 0; k < 8; ++k) {
    const GpsTime t = kT0 + k * k10Hz_ns + (k >= 4 ? 100 * kNsPerSecond : 0);
    gate.on_record(record(t, 1), arrival(k), sink);
    gate.on_record(record(t, 2), arrival(k), sink);
    if (k == 4) {
      EXPECT_EQ(sink.passed.size(), 8u) << "epoch 4 is held until epoch 5";
    }
  }
  ASSERT_EQ(sink.passed.size(), 16u);
  for (std::size_t i = 0; i < sink.passed.size(); ++i) {
    EXPECT_EQ(sink.passed[i].starts_new_line, i == 8) << i;
    // Order and arrival stamps are kept: the held records carry their own arrival times.
    const std::int64_t k = static_cast<std::int64_t>(i / 2);
    EXPECT_EQ(sink.passed[i].t_arrival_mono_ns, arrival(k));
    EXPECT_EQ(sink.passed[i].message_id, i % 2 + 1);
  }
  EXPECT_EQ(gate.counters().confirmed_jumps, 1u);
  EXPECT_EQ(gate.counters().dropped_records, 0u);
}

TEST(TimeLineGate, AJumpBackIsConfirmedLikeAJumpForward) {
  auto gate = configured();
  Collect sink;
  for (std::int64_t k = 0; k < 8; ++k) {
    const GpsTime t = kT0 + k * k10Hz_ns - (k >= 4 ? 3600 * kNsPerSecond : 0);
    gate.on_record(record(t), arrival(k), sink);
  }
  ASSERT_EQ(sink.passed.size(), 8u);
  EXPECT_TRUE(sink.passed[4].starts_new_line);
  EXPECT_EQ(sink.passed[4].t_gps, kT0 + 4 * k10Hz_ns - 3600 * kNsPerSecond);
  EXPECT_EQ(gate.counters().confirmed_jumps, 1u);
}

TEST(TimeLineGate, AGapInTheStreamIsNotAJump) {
  // 20 s of silence: GPS and host time both move 20 s.
  auto gate = configured();
  Collect sink;
  for (std::int64_t k = 0; k < 6; ++k) {
    const std::int64_t step = k >= 3 ? k + 200 : k;
    gate.on_record(record(kT0 + step * k10Hz_ns), arrival(step), sink);
  }
  EXPECT_EQ(sink.passed.size(), 6u);
  EXPECT_EQ(gate.counters().held_epochs, 0u);
}

TEST(TimeLineGate, OneReadOfManyEpochsIsNotAJump) {
  // A reader stalled for 1.5 s: its next read brings 15 epochs, all stamped with the read's
  // time. Against host time the last of them is 1.4 s ahead; they are one read, not a jump.
  auto gate = configured();
  Collect sink;
  gate.on_record(record(kT0), arrival(0), sink);
  const std::int64_t late_read = arrival(16);
  for (std::int64_t k = 1; k <= 15; ++k)
    gate.on_record(record(kT0 + k * k10Hz_ns), late_read, sink);
  gate.on_record(record(kT0 + 16 * k10Hz_ns), arrival(16) + k10Hz_ns, sink);
  EXPECT_EQ(sink.passed.size(), 17u);
  EXPECT_EQ(gate.counters().held_epochs, 0u);
}

TEST(TimeLineGate, TheForwardToleranceIsWhereConfigured) {
  // GPS time moves 100 ms + excess while the host moves 100 ms; tolerance 700 ms.
  for (const DurationNs excess_ns : {650 * kNsPerMillisecond, 750 * kNsPerMillisecond}) {
    auto gate = configured();
    Collect sink;
    gate.on_record(record(kT0), arrival(0), sink);
    gate.on_record(record(kT0 + k10Hz_ns + excess_ns), arrival(1), sink);
    EXPECT_EQ(gate.holding(), excess_ns > 700 * kNsPerMillisecond) << excess_ns;
  }
}

TEST(TimeLineGate, WithoutArrivalTimesOnlyTheForwardLimitJudges) {
  auto gate = configured(false);
  Collect sink;
  gate.on_record(record(kT0), 0, sink);
  gate.on_record(record(kT0 + 59 * kNsPerSecond), 0, sink);  // a gap in a plain file
  EXPECT_FALSE(gate.holding());
  gate.on_record(record(kT0 + 59 * kNsPerSecond + 61 * kNsPerSecond), 0, sink);
  EXPECT_TRUE(gate.holding());
  gate.flush();
  EXPECT_EQ(gate.counters().dropped_records, 1u);
  EXPECT_EQ(sink.passed.size(), 2u);
}

TEST(TimeLineGate, RecordsWithoutTimeAndSmallReordersPass) {
  auto gate = configured();
  Collect sink;
  gate.on_record(record(kT0 + k10Hz_ns), arrival(1), sink);
  NavRecord untimed = record(kT0 + 1000 * kNsPerWeek);
  untimed.time_valid = false;
  gate.on_record(untimed, arrival(1), sink);
  // 30 ms older (within jump_back_ns, 50 ms): a late message, the history's to refuse.
  gate.on_record(record(kT0 + k10Hz_ns - 30 * kNsPerMillisecond), arrival(1), sink);
  EXPECT_EQ(sink.passed.size(), 3u);
  EXPECT_FALSE(gate.holding());
}

TEST(TimeLineGate, TwoBadEpochsInARowAreBothDropped) {
  auto gate = configured();
  Collect sink;
  for (std::int64_t k = 0; k < 8; ++k) {
    GpsTime t = kT0 + k * k10Hz_ns;
    if (k == 3) t = t + kNsPerWeek;
    if (k == 4) t = t - 7 * kNsPerWeek;
    gate.on_record(record(t), arrival(k), sink);
  }
  EXPECT_EQ(sink.passed.size(), 6u);
  EXPECT_EQ(gate.counters().dropped_records, 2u);
  EXPECT_EQ(gate.counters().confirmed_jumps, 0u);
}

TEST(TimeLineGate, RefusesANonPositiveTolerance) {
  TimeLineGate gate;
  TimeLineGateConfig config;
  config.forward_tolerance_ns = 0;
  EXPECT_STREQ(gate.configure(config).field, "time_line.forward_tolerance_ns");
}

}  // namespace
}  // namespace georef::core::decode
