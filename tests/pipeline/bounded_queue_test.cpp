#include "pipeline/bounded_queue.h"

#include <atomic>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace tdvio {
namespace {

TEST(BoundedQueue, DeliversInOrderAndNeverHoldsMoreThanItsCapacity) {
  BoundedQueue<int> q(3);
  std::atomic<int> pushed{0};
  std::thread producer([&] {
    for (int i = 0; i < 2000; ++i) {
      ASSERT_TRUE(q.Push(i));
      ++pushed;
    }
    q.Close();
  });
  std::vector<int> got;
  int max_ahead = 0;
  while (std::optional<int> v = q.Pop()) {
    got.push_back(*v);
    // Pushes completed beyond what was popped: at most the capacity (+1 racing the count).
    max_ahead = std::max(max_ahead, pushed.load() - static_cast<int>(got.size()));
  }
  producer.join();
  ASSERT_EQ(got.size(), 2000u);
  for (int i = 0; i < 2000; ++i) ASSERT_EQ(got[i], i);
  EXPECT_LE(max_ahead, 4);
}

TEST(BoundedQueue, CloseWakesAWaitingPopAndAWaitingPush) {
  BoundedQueue<int> empty(1);
  std::optional<int> popped = 7;
  std::thread consumer([&] { popped = empty.Pop(); });
  empty.Close();
  consumer.join();
  EXPECT_FALSE(popped.has_value());

  BoundedQueue<int> full(1);
  ASSERT_TRUE(full.Push(1));
  bool second = true;
  std::thread producer([&] { second = full.Push(2); });
  full.Close();
  producer.join();
  EXPECT_FALSE(second);
  // What was queued before Close is still delivered, then nothing.
  EXPECT_EQ(full.Pop(), std::optional<int>(1));
  EXPECT_FALSE(full.Pop().has_value());
  EXPECT_FALSE(full.Push(3));
}

TEST(BoundedQueue, ZeroCapacityIsOne) {
  BoundedQueue<int> q(0);
  EXPECT_EQ(q.capacity(), 1u);
}

}  // namespace
}  // namespace tdvio
