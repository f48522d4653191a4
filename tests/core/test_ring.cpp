// The ring behind the history, the event queue, the clock window and the HAL queues: order across
// the wrap-around, eviction (at capacity and at a smaller runtime limit), and the queue verbs.
#include <gtest/gtest.h>

#include "georef/core/ring.hpp"

namespace georef::core {
namespace {

TEST(Ring, KeepsOrderAcrossTheWrapAround) {
  Ring<int, 4> ring;
  EXPECT_TRUE(ring.empty());
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.push_back(i));
  EXPECT_TRUE(ring.full());
  EXPECT_FALSE(ring.push_back(99)) << "full: nothing stored";
  int out = -1;
  EXPECT_TRUE(ring.pop_front(out));
  EXPECT_EQ(out, 0);
  ring.pop_front();
  EXPECT_TRUE(ring.push_back(4));
  EXPECT_TRUE(ring.push_back(5));  // stored in the slots 0 and 1 freed above
  ASSERT_EQ(ring.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(ring[i], static_cast<int>(i) + 2);
  EXPECT_EQ(ring.back(), 5);
}

TEST(Ring, EvictsTheOldestAtCapacityOrAtALimit) {
  Ring<int, 8> ring;
  int evictions = 0;
  for (int i = 0; i < 20; ++i) evictions += ring.push_back_evicting(i) ? 1 : 0;
  EXPECT_EQ(evictions, 12);
  ASSERT_EQ(ring.size(), 8u);
  EXPECT_EQ(ring[0], 12);
  EXPECT_EQ(ring[7], 19);
  // A runtime limit below the capacity (the clock model's window_pairs).
  ring.clear();
  evictions = 0;
  for (int i = 0; i < 10; ++i) evictions += ring.push_back_evicting(i, 3) ? 1 : 0;
  EXPECT_EQ(evictions, 7);
  ASSERT_EQ(ring.size(), 3u);
  EXPECT_EQ(ring[0], 7);
  EXPECT_EQ(ring[2], 9);
}

TEST(Ring, PopFromEmptyIsRefusedNotUndefined) {
  Ring<int, 2> ring;
  int out = 42;
  EXPECT_FALSE(ring.pop_front(out));
  EXPECT_EQ(out, 42);
  EXPECT_EQ((Ring<int, 2>::capacity()), 2u);
}

}  // namespace
}  // namespace georef::core
